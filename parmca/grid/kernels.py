"""numba kernels of the Wilkins plane-strain scheme (one pass over nodes, one over zones).

Array layout (all C-contiguous, x the leading axis, local column indices):

``pos``, ``vel``, ``force`` : (nnc, nz+1, 2)
    node position (m), velocity (m/s) and force (N/m); last axis (x, z).
``mass`` : (nnc, nz+1)
    lumped node mass per unit thickness (kg/m).
``zs`` : (nzc, nz, 4)
    zone stress state ``(S_xx, S_zz, S_xz, P)`` (Pa): the deviator (``S_yy =
    -(S_xx + S_zz)`` in plane strain) and the pressure (positive in compression).
``zt`` : (nzc, nz, 6)
    what the node pass needs from a zone: the "force tensor"
    ``(T_xx, T_xz, T_zx, T_zz, Q_x, Q_z)`` with ``T = sigma + Q (x) h`` where
    ``sigma = S - (P + q) I`` is the total in-plane stress, ``Q`` the
    Flanagan-Belytschko generalised hourglass force and ``h = (Gamma . x) / A`` its
    geometric correction.  The force on corner ``a`` of the zone is then
    ``f_a = -T b_a + Q Gamma_a`` with ``b_a = (dA/dx_a, dA/dz_a)`` and
    ``Gamma = (+1, -1, +1, -1)``, i.e. the Wilkins contour integral
    ``F_ax = -1/2 [s_xx (z_c - z_b) + s_xz (x_b - x_c)]`` plus ``Q gamma_a`` with
    ``gamma_a = Gamma_a - h . b_a``.
``zmat`` : (nzc, nz, 5)
    ``(K, G, Y, rho0, c_p)`` per zone.

Zone ``j`` has the nodes ``j`` and ``j + 1`` (columns) and rows ``k``, ``k + 1``; its
corners are numbered counter-clockwise ``n0 = (j, k)``, ``n1 = (j+1, k)``,
``n2 = (j+1, k+1)``, ``n3 = (j, k+1)``.

A node gathers the contributions of its (up to) four zones in the fixed order
south-west, south-east, north-west, north-east, then adds the external forces; the
Lysmer dashpots enter the velocity update, centred in time; that order does not depend on the decomposition, so results are
bit-for-bit identical for any number of ranks.  No kernel uses fastmath (which would
let LLVM reassociate and contract the sums).
"""
from __future__ import annotations

import numpy as np
from numba import njit

_OPTS = dict(cache=True, fastmath=False, nogil=True, error_model="numpy", boundscheck=False)


# -- node pass -------------------------------------------------------------------------
@njit(**_OPTS, inline="always")
def _corner(zt, j, k, bx, bz, gamma):
    """Force (N/m) of zone (j, k) on one of its corners with area gradient (bx, bz)."""
    fx = -(zt[j, k, 0] * bx + zt[j, k, 1] * bz) + gamma * zt[j, k, 4]
    fz = -(zt[j, k, 2] * bx + zt[j, k, 3] * bz) + gamma * zt[j, k, 5]
    return fx, fz


@njit(**_OPTS, inline="always")
def _south(pos, zt, i, k):
    """Contributions of the zones south-west and south-east of node (i, k)."""
    xs = pos[i, k - 1, 0]
    zs = pos[i, k - 1, 1]
    xw = pos[i - 1, k, 0]
    zw = pos[i - 1, k, 1]
    xe = pos[i + 1, k, 0]
    ze = pos[i + 1, k, 1]
    # SW zone (i-1, k-1): node is its corner n2; b = S, c = W
    fx1, fz1 = _corner(zt, i - 1, k - 1, 0.5 * (zw - zs), 0.5 * (xs - xw), 1.0)
    # SE zone (i, k-1): node is n3; b = E, c = S
    fx2, fz2 = _corner(zt, i, k - 1, 0.5 * (zs - ze), 0.5 * (xe - xs), -1.0)
    return fx1 + fx2, fz1 + fz2


@njit(**_OPTS, inline="always")
def _north(pos, zt, i, k):
    """Contributions of the zones north-west and north-east of node (i, k)."""
    xn = pos[i, k + 1, 0]
    zn = pos[i, k + 1, 1]
    xw = pos[i - 1, k, 0]
    zw = pos[i - 1, k, 1]
    xe = pos[i + 1, k, 0]
    ze = pos[i + 1, k, 1]
    # NW zone (i-1, k): node is n1; b = W, c = N
    fx3, fz3 = _corner(zt, i - 1, k, 0.5 * (zn - zw), 0.5 * (xw - xn), -1.0)
    # NE zone (i, k): node is n0; b = N, c = E
    fx4, fz4 = _corner(zt, i, k, 0.5 * (ze - zn), 0.5 * (xn - xe), 1.0)
    return fx3 + fx4, fz3 + fz4


@njit(**_OPTS)
def _column_forces(pos, zt, i, nz, ecol, out):
    """Forces on the nodes of column ``i`` into ``out`` (nz+1, 2).

    Per node: (south zones + north zones) + external, in this order.  The edge rows
    are peeled off so that the interior loop has no branches.
    """
    k = 0
    fx, fz = _north(pos, zt, i, k)
    out[k, 0] = fx + ecol[k, 0]
    out[k, 1] = fz + ecol[k, 1]
    for k in range(1, nz):
        sx, sz = _south(pos, zt, i, k)
        nx_, nz_ = _north(pos, zt, i, k)
        out[k, 0] = (sx + nx_) + ecol[k, 0]
        out[k, 1] = (sz + nz_) + ecol[k, 1]
    k = nz
    fx, fz = _south(pos, zt, i, k)
    out[k, 0] = fx + ecol[k, 0]
    out[k, 1] = fz + ecol[k, 1]


@njit(**_OPTS)
def _load_column_sources(i, nk, ext_idx, ext_f, p, ecol):
    """Copy the source forces of column ``i`` into ``ecol``; returns the next entry."""
    n_ext = ext_idx.shape[0]
    while p < n_ext and ext_idx[p] < (i + 1) * nk:
        k = ext_idx[p] - i * nk
        ecol[k, 0] = ext_f[p, 0]
        ecol[k, 1] = ext_f[p, 1]
        p += 1
    return p


@njit(**_OPTS)
def _clear_column_sources(i, nk, ext_idx, p0, p1, ecol):
    for q in range(p0, p1):
        k = ext_idx[q] - i * nk
        ecol[k, 0] = 0.0
        ecol[k, 1] = 0.0


@njit(**_OPTS)
def _first_source(i0, nk, ext_idx):
    p = 0
    while p < ext_idx.shape[0] and ext_idx[p] < i0 * nk:
        p += 1
    return p


@njit(**_OPTS)
def node_forces(pos, zt, force, i0, i1, nz, ext_idx, ext_f, ecol):
    """Assemble ``force`` (stress, hourglass, sources) on node columns ``i0 <= i < i1``.

    ``ext_idx`` (sorted flat node indices ``i*(nz+1)+k``) and ``ext_f`` (n, 2) are the
    source forces at this time; ``ecol`` (nz+1, 2) a zeroed scratch column.
    """
    nk = nz + 1
    p = _first_source(i0, nk, ext_idx)
    for i in range(i0, i1):
        p0 = p
        p = _load_column_sources(i, nk, ext_idx, ext_f, p, ecol)
        _column_forces(pos, zt, i, nz, ecol, force[i])
        _clear_column_sources(i, nk, ext_idx, p0, p, ecol)


@njit(**_OPTS, inline="always")
def _dashpot_update(v, f, m, c, dt, fac):
    """Velocity update with a centred dashpot ``-c (v_old + v_new) / 2`` (exact 0 if c = 0)."""
    hc = 0.5 * dt * c
    return ((v * (m - hc) + dt * f) / (m + hc)) * fac


@njit(**_OPTS)
def _column_velocity(vel, fcol, mass, i, nz, dt, cfx, cfz, rowfac, dcol, dbot, dtop):
    """``v <- ((v (m - c dt/2) + dt F) / (m + c dt/2)) * colfac * rowfac`` on column ``i``.

    ``c`` is the Lysmer dashpot coefficient of the node (0 off the absorbing edges),
    so the dashpot is centred in time and unconditionally stable.
    """
    k = 0
    m = mass[i, k]
    vel[i, k, 0] = _dashpot_update(vel[i, k, 0], fcol[k, 0], m, dcol[k, 0] + dbot[i, 0], dt, cfx * rowfac[k, 0])
    vel[i, k, 1] = _dashpot_update(vel[i, k, 1], fcol[k, 1], m, dcol[k, 1] + dbot[i, 1], dt, cfz * rowfac[k, 1])
    for k in range(1, nz):
        m = mass[i, k]
        vel[i, k, 0] = _dashpot_update(vel[i, k, 0], fcol[k, 0], m, dcol[k, 0], dt, cfx * rowfac[k, 0])
        vel[i, k, 1] = _dashpot_update(vel[i, k, 1], fcol[k, 1], m, dcol[k, 1], dt, cfz * rowfac[k, 1])
    k = nz
    m = mass[i, k]
    vel[i, k, 0] = _dashpot_update(vel[i, k, 0], fcol[k, 0], m, dcol[k, 0] + dtop[i, 0], dt, cfx * rowfac[k, 0])
    vel[i, k, 1] = _dashpot_update(vel[i, k, 1], fcol[k, 1], m, dcol[k, 1] + dtop[i, 1], dt, cfz * rowfac[k, 1])


@njit(**_OPTS, inline="always")
def _select_dashpots(ck, dleft, dright, dzero):
    if ck == 1:
        return dleft
    if ck == 2:
        return dright
    return dzero


@njit(**_OPTS)
def advance_velocity(vel, force, mass, i0, i1, nz, dt, colfac, rowfac, colkind, dleft, dright, dzero,
                     dbot, dtop):
    """Velocity update of node columns ``i0 <= i < i1`` (see :func:`_column_velocity`).

    ``colkind[i]`` is 1 for the global left edge column, 2 for the right one, else 0;
    ``dleft/dright`` (nz+1, 2) and ``dbot/dtop`` (nnc, 2) are the Lysmer dashpot
    coefficients (N s/m^2) for (x, z); ``colfac``/``rowfac`` the damping-strip and
    wall factors.
    """
    for i in range(i0, i1):
        dcol = _select_dashpots(colkind[i], dleft, dright, dzero)
        _column_velocity(vel, force[i], mass, i, nz, dt, colfac[i, 0], colfac[i, 1], rowfac, dcol, dbot, dtop)


@njit(**_OPTS, inline="always")
def _column_position(pos, vel, i, nz, dt):
    for k in range(nz + 1):
        pos[i, k, 0] = pos[i, k, 0] + dt * vel[i, k, 0]
        pos[i, k, 1] = pos[i, k, 1] + dt * vel[i, k, 1]


@njit(**_OPTS)
def advance_position(pos, vel, i0, i1, nz, dt):
    """``x <- x + dt v`` on node columns ``i0 <= i < i1``."""
    for i in range(i0, i1):
        _column_position(pos, vel, i, nz, dt)


@njit(**_OPTS)
def node_pass(pos, vel, zt, mass, i0, i1, nz, dt, colkind, dleft, dright, dzero, dbot, dtop,
              ext_idx, ext_f, colfac, rowfac, ecol, fcol):
    """Fused :func:`node_forces` + :func:`advance_velocity` + :func:`advance_position`.

    Bit-for-bit the same as the three separate kernels.  The forces of one column go
    to the cache-resident scratch ``fcol`` (nz+1, 2); positions of column ``i-1`` are
    advanced once column ``i`` (which still needs their old values) is done.
    """
    nk = nz + 1
    p = _first_source(i0, nk, ext_idx)
    for i in range(i0, i1):
        p0 = p
        p = _load_column_sources(i, nk, ext_idx, ext_f, p, ecol)
        _column_forces(pos, zt, i, nz, ecol, fcol)
        _clear_column_sources(i, nk, ext_idx, p0, p, ecol)
        dcol = _select_dashpots(colkind[i], dleft, dright, dzero)
        _column_velocity(vel, fcol, mass, i, nz, dt, colfac[i, 0], colfac[i, 1], rowfac, dcol, dbot, dtop)
        if i > i0:
            _column_position(pos, vel, i - 1, nz, dt)
    if i1 > i0:
        _column_position(pos, vel, i1 - 1, nz, dt)


# -- zone pass -------------------------------------------------------------------------
@njit(**_OPTS)
def zone_pass(pos, vel, zs, zt, zmat, j0, j1, nz, dt, v0, c0sq, c1, kappa4, zcolfac, zrowfac):
    """Stress update of zone columns ``j0 <= j < j1`` from velocities at n+1/2.

    Velocity gradient from the half-step geometry ``x - dt/2 v``; strain rate ``D``
    and spin ``w = (dvx/dz - dvz/dx)/2``; Jaumann update of the deviator
    ``S += dt (2 G D' + W S - S W)``; pressure from the volume change in rate form
    ``P -= dt K div v`` (``P = -K ln(V/V0)``: computed from the velocities, it does not
    suffer the round-off of areas of large coordinates); von Mises radial return ``S *= Y / sqrt(3 J2)``; artificial viscosity
    ``q`` in compression; Flanagan-Belytschko hourglass force from the n+1 geometry;
    the stress state is multiplied by the Cerjan strip factor ``zcolfac[j] *
    zrowfac[k]`` (exactly 1 outside the strips).  Writes the deviator to ``zs`` and the node-pass quantities to ``zt``.
    """
    hdt = 0.5 * dt
    for j in range(j0, j1):
        for k in range(nz):
            x0 = pos[j, k, 0]
            z0 = pos[j, k, 1]
            x1 = pos[j + 1, k, 0]
            z1 = pos[j + 1, k, 1]
            x2 = pos[j + 1, k + 1, 0]
            z2 = pos[j + 1, k + 1, 1]
            x3 = pos[j, k + 1, 0]
            z3 = pos[j, k + 1, 1]
            u0 = vel[j, k, 0]
            w0 = vel[j, k, 1]
            u1 = vel[j + 1, k, 0]
            w1 = vel[j + 1, k, 1]
            u2 = vel[j + 1, k + 1, 0]
            w2 = vel[j + 1, k + 1, 1]
            u3 = vel[j, k + 1, 0]
            w3 = vel[j, k + 1, 1]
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
            kb = zmat[j, k, 0]
            g2 = 2.0 * zmat[j, k, 1]
            ys = zmat[j, k, 2]
            rho0 = zmat[j, k, 3]
            cp = zmat[j, k, 4]
            sxx = zs[j, k, 0]
            szz = zs[j, k, 1]
            sxz = zs[j, k, 2]
            pn = zs[j, k, 3] - dt * (kb * div)
            nxx = sxx + dt * (g2 * (lxx - third) + 2.0 * spin * sxz)
            nzz = szz + dt * (g2 * (lzz - third) - 2.0 * spin * sxz)
            nxz = sxz + dt * (g2 * dxz + spin * (szz - sxx))
            nyy = -(nxx + nzz)
            j2x2 = nxx * nxx + nzz * nzz + nyy * nyy + 2.0 * nxz * nxz
            # radial return, branch-free: r = 1 exactly inside the yield surface
            # (and for Y = inf), so elastic zones are untouched
            r = min(1.0, ys / np.sqrt(1.5 * j2x2))
            g = zcolfac[j] * zrowfac[k]
            r = r * g
            nxx *= r
            nzz *= r
            nxz *= r
            pn *= g
            zs[j, k, 0] = nxx
            zs[j, k, 1] = nzz
            zs[j, k, 2] = nxz
            zs[j, k, 3] = pn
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
            qhx = coef * qx
            qhz = coef * qz
            zt[j, k, 0] = (nxx - pq) + qhx * hx
            zt[j, k, 1] = nxz + qhx * hz
            zt[j, k, 2] = nxz + qhz * hx
            zt[j, k, 3] = (nzz - pq) + qhz * hz
            zt[j, k, 4] = qhx
            zt[j, k, 5] = qhz


# -- diagnostics -----------------------------------------------------------------------
@njit(**_OPTS)
def zone_area(pos, j, k):
    """Area (m^2 per unit thickness) of zone (j, k)."""
    ex02 = pos[j, k, 0] - pos[j + 1, k + 1, 0]
    ex13 = pos[j + 1, k, 0] - pos[j, k + 1, 0]
    ez02 = pos[j, k, 1] - pos[j + 1, k + 1, 1]
    ez13 = pos[j + 1, k, 1] - pos[j, k + 1, 1]
    return 0.5 * ez13 * ex02 - 0.5 * ez02 * ex13


@njit(**_OPTS)
def strain_energy(pos, zs, zmat, j0, j1, nz):
    """Sum over zones of ``A (S:S / (4 G) + P^2 / (2 K))`` (J/m)."""
    e = 0.0
    for j in range(j0, j1):
        for k in range(nz):
            a = zone_area(pos, j, k)
            p = zs[j, k, 3]
            sxx = zs[j, k, 0]
            szz = zs[j, k, 1]
            sxz = zs[j, k, 2]
            syy = -(sxx + szz)
            ss = sxx * sxx + szz * szz + syy * syy + 2.0 * sxz * sxz
            g = zmat[j, k, 1]
            w = p * p / (2.0 * zmat[j, k, 0])
            if g > 0.0:
                w += ss / (4.0 * g)
            e += a * w
    return e


@njit(**_OPTS)
def zone_fields(zs, j0, j1, nz, pressure, von_mises):
    """Pressure P (Pa, without q) and von Mises stress sqrt(3 J2) of zone columns j0..j1."""
    for j in range(j0, j1):
        for k in range(nz):
            pressure[j - j0, k] = zs[j, k, 3]
            sxx = zs[j, k, 0]
            szz = zs[j, k, 1]
            sxz = zs[j, k, 2]
            syy = -(sxx + szz)
            von_mises[j - j0, k] = np.sqrt(1.5 * (sxx * sxx + szz * szz + syy * syy + 2.0 * sxz * sxz))


@njit(**_OPTS)
def min_transit_time(pos, zmat, j0, j1, nz):
    """``min over zones of l / c_p`` with ``l = sqrt(2) A / max(diagonal)`` (``= dx`` for squares)."""
    t = np.inf
    for j in range(j0, j1):
        for k in range(nz):
            a = zone_area(pos, j, k)
            d02 = np.hypot(pos[j, k, 0] - pos[j + 1, k + 1, 0], pos[j, k, 1] - pos[j + 1, k + 1, 1])
            d13 = np.hypot(pos[j + 1, k, 0] - pos[j, k + 1, 0], pos[j + 1, k, 1] - pos[j, k + 1, 1])
            ll = np.sqrt(2.0) * a / max(d02, d13)
            t = min(t, ll / zmat[j, k, 4])
    return t


@njit(**_OPTS)
def sum_sources(amps, weights, out):
    """``out[n] = sum_s amps[s] * weights[s, n]`` in source order (weights (ns, n, 2))."""
    out[:, :] = 0.0
    for s in range(weights.shape[0]):
        a = amps[s]
        for n in range(weights.shape[1]):
            out[n, 0] += a * weights[s, n, 0]
            out[n, 1] += a * weights[s, n, 1]
