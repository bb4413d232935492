"""numba kernels of the grid's zones: strain rate, stress update (Lagrangian with the
Jaumann rotation and radial return, or small strain), artificial viscosity and hourglass
control, corner forces (array layout: :mod:`parmca.grid.kernels`).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .jit import OPTS

# -- material of a zone column ----------------------------------------------------------
# ``mcols`` (1 + nc, 6, nz) holds, from entry 1 on, the material table (``mtab`` on the
# Lagrangian path, ``stab`` on the small-strain one) laid out as rows for the ``nc`` most
# common zone columns of the rank (a layered or uniform model has one or a few), and
# ``zcol`` (nzc,) the entry of each zone column: those loops read their constants as
# contiguous rows, with no gather through ``zidx`` per zone and step.  Entry 0 is a
# scratch column: a zone column with ``zcol = 0`` gathers its material into it first.
# The same values either way, so the same bits.

@njit(**OPTS)
def _material(zidx, tab, mcols, zcol, j, nz):
    """The (6, nz) rows of ``tab`` for zone column ``j``: its table entry, or gathered
    into the scratch ``mcols[0]``."""
    c = zcol[j]
    if c == 0:
        M = mcols[0]
        for k in range(nz):
            m = zidx[j, k]
            M[0, k] = tab[m, 0]
            M[1, k] = tab[m, 1]
            M[2, k] = tab[m, 2]
            M[3, k] = tab[m, 3]
            M[4, k] = tab[m, 4]
            M[5, k] = tab[m, 5]
    return mcols[c]


@njit(**OPTS)
def _material_rows(zidx, tab, mcols, zcol, j, nz, r0, r1, r2):
    """:func:`_material` where the caller reads only rows ``r0, r1, r2`` (only those are
    gathered)."""
    c = zcol[j]
    if c == 0:
        M = mcols[0]
        for k in range(nz):
            m = zidx[j, k]
            M[r0, k] = tab[m, r0]
            M[r1, k] = tab[m, r1]
            M[r2, k] = tab[m, r2]
    return mcols[c]


# -- zone side -------------------------------------------------------------------------
@njit(**OPTS)
def _zone_column(P, Z, zidx, mtab, mcols, zcol, j, nz, dt, v0, c0sq, c1, kappa4, zcf, zrowfac, plastic):
    """Stress update of zone column ``j`` from the node state at n+1/2 (velocity), n+1 (position).

    Velocity gradient from the half-step geometry ``x - dt/2 v``; strain rate ``D``
    and spin ``w = (dvx/dz - dvz/dx)/2``; Jaumann update of the deviator
    ``S += dt (2 G D' + W S - S W)``; pressure from the volume change in rate form
    ``P -= dt K div v`` (``P = -K ln(V/V0)``: computed from the velocities, it does not
    suffer the round-off of areas of large coordinates); von Mises radial return
    ``S *= Y / sqrt(3 J2)``; artificial viscosity ``q`` in compression;
    Flanagan-Belytschko hourglass force from the n+1 geometry, viscous
    ``-(kappa/4) rho c_p sqrt(A) q`` plus elastic ``Q_s += -dt K_hg q`` (``K_hg`` the
    hourglass stiffness of the fully integrated bilinear element: without it the
    element's bilinear, bending-like deformation has no stiffness and surface waves
    run slow); the stress state is
    multiplied by the Cerjan strip factor ``zcf * zrowfac[k]`` (exactly 1 outside the
    strips).  Writes the state to ``Z[j, 0:4]`` and the corner forces to ``Z[j, 4:10]``.
    ``plastic``: the column has a zone of finite ``Y`` (else the return, which would
    give exactly 1, is skipped with its division and square root).
    """
    # material of the column as contiguous rows (6, nz), so that the main loop has no
    # indirect loads and vectorises
    mcol = _material(zidx, mtab, mcols, zcol, j, nz)
    hdt = 0.5 * dt
    # the loop twice, with and without the radial return: a flag inside the loop
    # would be if-converted by the vectoriser (both sides computed), and the body as
    # an inlined function does not vectorise at all
    if plastic:
        for k in range(nz):
            x0 = P[j, 0, k]
            z0 = P[j, 1, k]
            u0 = P[j, 2, k]
            w0 = P[j, 3, k]
            x1 = P[j + 1, 0, k]
            z1 = P[j + 1, 1, k]
            u1 = P[j + 1, 2, k]
            w1 = P[j + 1, 3, k]
            x2 = P[j + 1, 0, k + 1]
            z2 = P[j + 1, 1, k + 1]
            u2 = P[j + 1, 2, k + 1]
            w2 = P[j + 1, 3, k + 1]
            x3 = P[j, 0, k + 1]
            z3 = P[j, 1, k + 1]
            u3 = P[j, 2, k + 1]
            w3 = P[j, 3, k + 1]
            du02 = u0 - u2
            du13 = u1 - u3
            dw02 = w0 - w2
            dw13 = w1 - w3
            # half-step geometry
            hx02 = (x0 - hdt * u0) - (x2 - hdt * u2)
            hx13 = (x1 - hdt * u1) - (x3 - hdt * u3)
            hz02 = (z0 - hdt * w0) - (z2 - hdt * w2)
            hz13 = (z1 - hdt * w1) - (z3 - hdt * w3)
            bx0 = 0.5 * hz13
            bx1 = -0.5 * hz02
            bz0 = -0.5 * hx13
            bz1 = 0.5 * hx02
            ah = bx0 * hx02 + bx1 * hx13
            iah = 1.0 / ah
            lxx = (bx0 * du02 + bx1 * du13) * iah
            lxz = (bz0 * du02 + bz1 * du13) * iah
            lzx = (bx0 * dw02 + bx1 * dw13) * iah
            lzz = (bz0 * dw02 + bz1 * dw13) * iah
            div = lxx + lzz
            third = div * (1.0 / 3.0)
            dxz = 0.5 * (lxz + lzx)
            spin = 0.5 * (lxz - lzx)
            kb = mcol[0, k]
            g2 = 2.0 * mcol[1, k]
            ys = mcol[2, k]
            rho0 = mcol[3, k]
            cp = mcol[4, k]
            sxx = Z[j, 0, k]
            szz = Z[j, 1, k]
            sxz = Z[j, 2, k]
            pn = Z[j, 3, k] - dt * (kb * div)
            nxx = sxx + dt * (g2 * (lxx - third) + 2.0 * spin * sxz)
            nzz = szz + dt * (g2 * (lzz - third) - 2.0 * spin * sxz)
            nxz = sxz + dt * (g2 * dxz + spin * (szz - sxx))
            nyy = -(nxx + nzz)
            j2x2 = nxx * nxx + nzz * nzz + nyy * nyy + 2.0 * nxz * nxz
            # radial return, branch-free: r = 1 exactly inside the yield surface
            # (and for Y = inf), so elastic zones are untouched
            r = min(1.0, ys / np.sqrt(1.5 * j2x2))
            g = zcf * zrowfac[k]
            r = r * g
            nxx *= r
            nzz *= r
            nxz *= r
            pn *= g
            Z[j, 0, k] = nxx
            Z[j, 1, k] = nzz
            Z[j, 2, k] = nxz
            Z[j, 3, k] = pn
            # geometry at n+1
            ex02 = x0 - x2
            ex13 = x1 - x3
            ez02 = z0 - z2
            ez13 = z1 - z3
            cx0 = 0.5 * ez13
            cx1 = -0.5 * ez02
            cz0 = -0.5 * ex13
            cz1 = 0.5 * ex02
            a1 = cx0 * ex02 + cx1 * ex13
            ia1 = 1.0 / a1
            sa1 = np.sqrt(a1)
            # artificial viscosity, compression only (adds exactly 0 when off)
            comp = max(-div, 0.0)
            rho = rho0 * v0 * ia1
            pq = pn + rho * (c0sq * a1 * comp * comp + c1 * cp * sa1 * comp)
            # Flanagan-Belytschko hourglass
            hx = (x0 - x1 + x2 - x3) * ia1
            hz = (z0 - z1 + z2 - z3) * ia1
            qx = (u0 - u1 + u2 - u3) - hx * (cx0 * du02 + cx1 * du13) - hz * (cz0 * du02 + cz1 * du13)
            qz = (w0 - w1 + w2 - w3) - hx * (cx0 * dw02 + cx1 * dw13) - hz * (cz0 * dw02 + cz1 * dw13)
            coef = -kappa4 * rho * cp * sa1  # rho sqrt(A) = rho0 V0 / sqrt(A)
            # elastic part, Q_s += -dt K_hg q (exactly 0 when K_hg = 0), Cerjan-damped
            khg = dt * mcol[5, k]
            qsx = (Z[j, 10, k] - khg * qx) * g
            qsz = (Z[j, 11, k] - khg * qz) * g
            Z[j, 10, k] = qsx
            Z[j, 11, k] = qsz
            qhx = coef * qx + qsx
            qhz = coef * qz + qsz
            txx = (nxx - pq) + qhx * hx
            txz = nxz + qhx * hz
            tzx = nxz + qhz * hx
            tzz = (nzz - pq) + qhz * hz
            # corner forces f0 = -T b0 + Q, f1 = -T b1 - Q, and 2 Q
            Z[j, 4, k] = qhx - (txx * cx0 + txz * cz0)
            Z[j, 5, k] = qhz - (tzx * cx0 + tzz * cz0)
            Z[j, 6, k] = -(txx * cx1 + txz * cz1) - qhx
            Z[j, 7, k] = -(tzx * cx1 + tzz * cz1) - qhz
            Z[j, 8, k] = 2.0 * qhx
            Z[j, 9, k] = 2.0 * qhz
    else:
        for k in range(nz):
            x0 = P[j, 0, k]
            z0 = P[j, 1, k]
            u0 = P[j, 2, k]
            w0 = P[j, 3, k]
            x1 = P[j + 1, 0, k]
            z1 = P[j + 1, 1, k]
            u1 = P[j + 1, 2, k]
            w1 = P[j + 1, 3, k]
            x2 = P[j + 1, 0, k + 1]
            z2 = P[j + 1, 1, k + 1]
            u2 = P[j + 1, 2, k + 1]
            w2 = P[j + 1, 3, k + 1]
            x3 = P[j, 0, k + 1]
            z3 = P[j, 1, k + 1]
            u3 = P[j, 2, k + 1]
            w3 = P[j, 3, k + 1]
            du02 = u0 - u2
            du13 = u1 - u3
            dw02 = w0 - w2
            dw13 = w1 - w3
            # half-step geometry
            hx02 = (x0 - hdt * u0) - (x2 - hdt * u2)
            hx13 = (x1 - hdt * u1) - (x3 - hdt * u3)
            hz02 = (z0 - hdt * w0) - (z2 - hdt * w2)
            hz13 = (z1 - hdt * w1) - (z3 - hdt * w3)
            bx0 = 0.5 * hz13
            bx1 = -0.5 * hz02
            bz0 = -0.5 * hx13
            bz1 = 0.5 * hx02
            ah = bx0 * hx02 + bx1 * hx13
            iah = 1.0 / ah
            lxx = (bx0 * du02 + bx1 * du13) * iah
            lxz = (bz0 * du02 + bz1 * du13) * iah
            lzx = (bx0 * dw02 + bx1 * dw13) * iah
            lzz = (bz0 * dw02 + bz1 * dw13) * iah
            div = lxx + lzz
            third = div * (1.0 / 3.0)
            dxz = 0.5 * (lxz + lzx)
            spin = 0.5 * (lxz - lzx)
            kb = mcol[0, k]
            g2 = 2.0 * mcol[1, k]
            ys = mcol[2, k]
            rho0 = mcol[3, k]
            cp = mcol[4, k]
            sxx = Z[j, 0, k]
            szz = Z[j, 1, k]
            sxz = Z[j, 2, k]
            pn = Z[j, 3, k] - dt * (kb * div)
            nxx = sxx + dt * (g2 * (lxx - third) + 2.0 * spin * sxz)
            nzz = szz + dt * (g2 * (lzz - third) - 2.0 * spin * sxz)
            nxz = sxz + dt * (g2 * dxz + spin * (szz - sxx))
            nyy = -(nxx + nzz)
            j2x2 = nxx * nxx + nzz * nzz + nyy * nyy + 2.0 * nxz * nxz
            # elastic column: the return would give r = 1 exactly (Y = inf)
            r = 1.0
            g = zcf * zrowfac[k]
            r = r * g
            nxx *= r
            nzz *= r
            nxz *= r
            pn *= g
            Z[j, 0, k] = nxx
            Z[j, 1, k] = nzz
            Z[j, 2, k] = nxz
            Z[j, 3, k] = pn
            # geometry at n+1
            ex02 = x0 - x2
            ex13 = x1 - x3
            ez02 = z0 - z2
            ez13 = z1 - z3
            cx0 = 0.5 * ez13
            cx1 = -0.5 * ez02
            cz0 = -0.5 * ex13
            cz1 = 0.5 * ex02
            a1 = cx0 * ex02 + cx1 * ex13
            ia1 = 1.0 / a1
            sa1 = np.sqrt(a1)
            # artificial viscosity, compression only (adds exactly 0 when off)
            comp = max(-div, 0.0)
            rho = rho0 * v0 * ia1
            pq = pn + rho * (c0sq * a1 * comp * comp + c1 * cp * sa1 * comp)
            # Flanagan-Belytschko hourglass
            hx = (x0 - x1 + x2 - x3) * ia1
            hz = (z0 - z1 + z2 - z3) * ia1
            qx = (u0 - u1 + u2 - u3) - hx * (cx0 * du02 + cx1 * du13) - hz * (cz0 * du02 + cz1 * du13)
            qz = (w0 - w1 + w2 - w3) - hx * (cx0 * dw02 + cx1 * dw13) - hz * (cz0 * dw02 + cz1 * dw13)
            coef = -kappa4 * rho * cp * sa1  # rho sqrt(A) = rho0 V0 / sqrt(A)
            # elastic part, Q_s += -dt K_hg q (exactly 0 when K_hg = 0), Cerjan-damped
            khg = dt * mcol[5, k]
            qsx = (Z[j, 10, k] - khg * qx) * g
            qsz = (Z[j, 11, k] - khg * qz) * g
            Z[j, 10, k] = qsx
            Z[j, 11, k] = qsz
            qhx = coef * qx + qsx
            qhz = coef * qz + qsz
            txx = (nxx - pq) + qhx * hx
            txz = nxz + qhx * hz
            tzx = nxz + qhz * hx
            tzz = (nzz - pq) + qhz * hz
            # corner forces f0 = -T b0 + Q, f1 = -T b1 - Q, and 2 Q
            Z[j, 4, k] = qhx - (txx * cx0 + txz * cz0)
            Z[j, 5, k] = qhz - (tzx * cx0 + tzz * cz0)
            Z[j, 6, k] = -(txx * cx1 + txz * cz1) - qhx
            Z[j, 7, k] = -(tzx * cx1 + tzz * cz1) - qhz
            Z[j, 8, k] = 2.0 * qhx
            Z[j, 9, k] = 2.0 * qhz


@njit(**OPTS)
def _zone_column_small(P, Z, zidx, stab, mcols, zcol, j, nz, dt, ih2, hh, zcf, zrowfac, forces):
    """Small-strain stress update of zone column ``j`` from the node velocities at n+1/2.

    The geometry is the initial mesh of square zones of side ``h``: no half-step or
    new geometry, no Jaumann rotation, no radial return (the path is elastic, see
    :class:`.GridSpec`).  The Wilkins gradient operator of the square is ``b_0 =
    (-h/2, -h/2)``, ``b_1 = (h/2, -h/2)`` over the area ``h^2``, so ``L = (1 / 2h)
    (...)`` with ``ih2 = 1 / (2 h)``; the hourglass shape vector ``h = (Gamma . x) /
    A`` is 0 and the density the initial one.  ``stab`` (nmat, 6) holds per material
    the constants ``(K, 2 G, rho0 c0^2 h^2, rho0 c1 c_p h, -(kappa/4) rho0 c_p h,
    K_hg)``, so the update has no division and no square root.  To first order in the
    strains this is the update of :func:`_zone_column` on the same mesh
    (tests/physics/test_grid_smallstrain.py).

    Writes the state ``Z[j, 0:4]`` and ``Z[j, 10:12]``; the corner forces ``Z[j, 4:10]``
    only if ``forces`` (the phase path), with :func:`small_corner_forces` from the new
    state and the same velocities.  The fused step does not store them: its node pass
    computes them from the state when it needs them (:func:`.kernels.sweep`), so the
    step streams 6 rows per zone fewer.
    """
    mcol = _material_rows(zidx, stab, mcols, zcol, j, nz, 0, 1, 5)
    for k in range(nz):
        # widened on load: float32 state (GridSpec.precision = "single"), float64 arithmetic
        u0 = np.float64(P[j, 2, k])
        w0 = np.float64(P[j, 3, k])
        u1 = np.float64(P[j + 1, 2, k])
        w1 = np.float64(P[j + 1, 3, k])
        u2 = np.float64(P[j + 1, 2, k + 1])
        w2 = np.float64(P[j + 1, 3, k + 1])
        u3 = np.float64(P[j, 2, k + 1])
        w3 = np.float64(P[j, 3, k + 1])
        du02 = u0 - u2
        du13 = u1 - u3
        dw02 = w0 - w2
        dw13 = w1 - w3
        lxx = ih2 * (du13 - du02)
        lxz = -ih2 * (du02 + du13)
        lzx = ih2 * (dw13 - dw02)
        lzz = -ih2 * (dw02 + dw13)
        div = lxx + lzz
        third = div * (1.0 / 3.0)
        dxz = 0.5 * (lxz + lzx)
        kb = mcol[0, k]
        g2 = mcol[1, k]
        g = zcf * zrowfac[k]
        Z[j, 3, k] = (np.float64(Z[j, 3, k]) - dt * (kb * div)) * g
        Z[j, 0, k] = (np.float64(Z[j, 0, k]) + dt * (g2 * (lxx - third))) * g
        Z[j, 1, k] = (np.float64(Z[j, 1, k]) + dt * (g2 * (lzz - third))) * g
        Z[j, 2, k] = (np.float64(Z[j, 2, k]) + dt * (g2 * dxz)) * g
        # elastic hourglass force; h = 0 on the square, so q is the hourglass velocity
        qx = (u0 - u1) + (u2 - u3)
        qz = (w0 - w1) + (w2 - w3)
        khg = dt * mcol[5, k]
        Z[j, 10, k] = (np.float64(Z[j, 10, k]) - khg * qx) * g
        Z[j, 11, k] = (np.float64(Z[j, 11, k]) - khg * qz) * g
    if forces:
        small_corner_forces(P, Z, zidx, stab, mcols, zcol, j, nz, ih2, hh, Z[j], 4)


@njit(**OPTS)
def small_corner_forces(P, Z, zidx, stab, mcols, zcol, j, nz, ih2, hh, out, o):
    """Corner forces of the small-strain zone column ``j`` into rows ``o .. o + 5`` of
    ``out`` (., nz): ``(f0_x, f0_z, f1_x, f1_z, 2Q_x, 2Q_z)`` from the state ``Z[j, 0:4]``,
    ``Z[j, 10:12]`` and the node velocities the state was updated with (n+1/2).

    ``f = -T b +- Q`` with ``b`` of the square (``hh = h / 2``), ``T = S - (P + q) I``,
    ``q`` the artificial viscosity in compression and ``Q = -(kappa/4) rho0 c_p h q_v +
    Q_s`` (``q_v`` the hourglass velocity): the expressions of the update itself, so
    the values are those it would store (rounded to the dtype of ``out``).
    """
    mcol = _material_rows(zidx, stab, mcols, zcol, j, nz, 2, 3, 4)
    for k in range(nz):
        u0 = np.float64(P[j, 2, k])
        w0 = np.float64(P[j, 3, k])
        u1 = np.float64(P[j + 1, 2, k])
        w1 = np.float64(P[j + 1, 3, k])
        u2 = np.float64(P[j + 1, 2, k + 1])
        w2 = np.float64(P[j + 1, 3, k + 1])
        u3 = np.float64(P[j, 2, k + 1])
        w3 = np.float64(P[j, 3, k + 1])
        du02 = u0 - u2
        du13 = u1 - u3
        dw02 = w0 - w2
        dw13 = w1 - w3
        lxx = ih2 * (du13 - du02)
        lzz = -ih2 * (dw02 + dw13)
        div = lxx + lzz
        # artificial viscosity, compression only (adds exactly 0 when off)
        comp = max(-div, 0.0)
        pq = np.float64(Z[j, 3, k]) + comp * (mcol[2, k] * comp + mcol[3, k])
        qx = (u0 - u1) + (u2 - u3)
        qz = (w0 - w1) + (w2 - w3)
        qhx = mcol[4, k] * qx + np.float64(Z[j, 10, k])
        qhz = mcol[4, k] * qz + np.float64(Z[j, 11, k])
        nxz = np.float64(Z[j, 2, k])
        txx = np.float64(Z[j, 0, k]) - pq
        tzz = np.float64(Z[j, 1, k]) - pq
        # corner forces f0 = -T b0 + Q, f1 = -T b1 - Q, and 2 Q
        out[o, k] = qhx + hh * (txx + nxz)
        out[o + 1, k] = qhz + hh * (nxz + tzz)
        out[o + 2, k] = hh * (nxz - txx) - qhx
        out[o + 3, k] = hh * (tzz - nxz) - qhz
        out[o + 4, k] = 2.0 * qhx
        out[o + 5, k] = 2.0 * qhz


@njit(**OPTS)
def small_forces_or_zero(P, Z, zidx, stab, mcols, zcol, j, nz, ih2, hh, out, jr0, jr1):
    """:func:`small_corner_forces` of zone column ``j`` into ``out`` (6, nz) if it is one
    the rank updates (``jr0 <= j < jr1``), else zeros: the inert dummy columns beyond
    the physical edges, whose stored corner forces stay 0."""
    if jr0 <= j < jr1:
        small_corner_forces(P, Z, zidx, stab, mcols, zcol, j, nz, ih2, hh, out, 0)
    else:
        out[:, :] = 0.0


@njit(**OPTS)
def small_corner_forces_columns(P, Z, zidx, stab, mcols, zcol, j0, j1, nz, ih2, hh):
    """:func:`small_corner_forces` of zone columns ``j0 <= j < j1`` into ``Z[j, 4:10]``."""
    for j in range(j0, j1):
        small_corner_forces(P, Z, zidx, stab, mcols, zcol, j, nz, ih2, hh, Z[j], 4)


@njit(**OPTS, inline="always")
def _zone_any(P, Z, zidx, mtab, stab, mcols, zcol, j, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcf, zrowfac,
              plastic, forces):
    """:func:`_zone_column_small` if ``small`` (corner forces stored if ``forces``), else
    :func:`_zone_column` (which always stores them)."""
    if small:
        _zone_column_small(P, Z, zidx, stab, mcols, zcol, j, nz, dt, ih2, hh, zcf, zrowfac, forces)
    else:
        _zone_column(P, Z, zidx, mtab, mcols, zcol, j, nz, dt, v0, c0sq, c1, kappa4, zcf, zrowfac, plastic)


@njit(**OPTS)
def zone_pass(P, Z, zidx, mtab, stab, mcols, zcol, j0, j1, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac,
              zrowfac, zplastic, forces):
    """Stress update of zone columns ``j0 <= j < j1`` (see :func:`_zone_column`, and
    :func:`_zone_column_small` if ``small``, with its ``forces``; a band of rows is
    updated by passing views of the arrays that start at its first row)."""
    for j in range(j0, j1):
        _zone_any(P, Z, zidx, mtab, stab, mcols, zcol, j, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac[j],
                  zrowfac, zplastic[j], forces)
