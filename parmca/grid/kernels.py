"""numba kernels of the Wilkins plane-strain scheme: one fused sweep over node and zone columns.

Array layout (C-contiguous, x the leading axis, local column indices; one row of
``nk = nz + 1`` nodes or ``nz`` zones per component, so every inner loop runs over
contiguous memory and LLVM vectorises it):

``P`` : (nnc, 4, nk)
    node state ``(x, z, v_x, v_z)`` (m, m/s).  ``GridSolver.node_position`` and
    ``node_velocity`` are (nnc, nk, 2) views of it.
``force`` : (nnc, nk, 2)
    nodal force (N/m), filled only by the separate phase :func:`node_forces`.
``mass`` : (nnc, nk)
    lumped node mass per unit thickness (kg/m).
``Z`` : (nzc, 12, nz)
    per zone: rows 0-3 the stress state ``(S_xx, S_zz, S_xz, P)`` (Pa; the deviator,
    ``S_yy = -(S_xx + S_zz)`` in plane strain, and the pressure, positive in
    compression); rows 4-9 what the node sweep needs, the zone's force on its corners
    ``A = f_0``, ``B = f_1`` and ``C = 2 Q`` (x, z each), from which
    ``f_2 = C - A`` and ``f_3 = -(B + C)``.  ``f_a = -T b_a + Q Gamma_a``: ``T = sigma +
    Q (x) h`` with ``sigma = S - (P + q) I`` the total in-plane stress, ``Q`` the
    Flanagan-Belytschko generalised hourglass force, ``h = (Gamma . x) / A``,
    ``b_a = (dA/dx_a, dA/dz_a)`` (``b_2 = -b_0``, ``b_3 = -b_1``) and ``Gamma = (+1, -1,
    +1, -1)``: the Wilkins contour integral ``F_ax = -1/2 [s_xx (z_c - z_b) + s_xz
    (x_b - x_c)]`` plus the hourglass force ``Q gamma_a``, ``gamma_a = Gamma_a - h . b_a``.
    Rows 10-11: the elastic part ``Q_s`` of the hourglass force (state, see
    :func:`_zone_column`).
``zidx`` : (nzc, nz) small unsigned integers into ``mtab`` (nmat, 6) = ``(K, G, Y,
    rho0, c_p, K_hg)``: one byte per zone instead of 48.

Zone ``j`` has the node columns ``j`` and ``j + 1`` and rows ``k``, ``k + 1``; its
corners are numbered counter-clockwise ``n0 = (j, k)``, ``n1 = (j+1, k)``,
``n2 = (j+1, k+1)``, ``n3 = (j, k+1)``.

A node gathers the contributions of its (up to) four zones in the fixed order
``((SW + SE) + (NW + NE)) + external``; the Lysmer dashpots enter the velocity update,
centred in time.  That order does not depend on the decomposition, so results are
bit-for-bit identical for any number of ranks.  No kernel uses fastmath (which would
let LLVM reassociate and contract the sums); vectorising the element-wise column loops
does not change a bit.

Vectorisation needs LLVM to check at run time that the ~30 rows a column loop touches
do not overlap; its default limit is 8 such checks, which the zone loop exceeds, so
importing this module raises LLVM's limits (``-runtime-memory-check-threshold`` and
friends, process-wide; they only let more loops vectorise, results are unchanged).
"""
from __future__ import annotations

import llvmlite.binding as _llvm
import numpy as np
from numba import njit

for _opt in ("-runtime-memory-check-threshold=1024", "-memory-check-merge-threshold=1024",
             "-vectorize-memory-check-threshold=1024"):
    try:
        _llvm.set_option("parmca", _opt)
    except Exception:  # pragma: no cover - an LLVM without the option: scalar code, same results
        pass

_OPTS = dict(cache=True, fastmath=False, nogil=True, error_model="numpy", boundscheck=False)


# -- node side -------------------------------------------------------------------------
@njit(**_OPTS, inline="always")
def _south(Z, i, k, c):
    """SW + SE contributions (component ``c``) to node (i, k)."""
    return (Z[i - 1, 8 + c, k - 1] - Z[i - 1, 4 + c, k - 1]) - (Z[i, 6 + c, k - 1] + Z[i, 8 + c, k - 1])


@njit(**_OPTS, inline="always")
def _north(Z, i, k, c):
    """NW + NE contributions (component ``c``) to node (i, k)."""
    return Z[i - 1, 6 + c, k] + Z[i, 4 + c, k]


@njit(**_OPTS, inline="always")
def _dashpot_update(v, f, m, c, dt, fac):
    """Velocity update with a centred dashpot ``-c (v_old + v_new) / 2`` (exact 0 if c = 0)."""
    hc = 0.5 * dt * c
    return ((v * (m - hc) + dt * f) / (m + hc)) * fac


@njit(**_OPTS, inline="always")
def _small_update(v, f, m, im, c, dt, fac):
    """Small-strain velocity update: ``(v + dt F / m) * fac`` with the stored ``1 / m``
    where the node has no dashpot (``c = 0``), :func:`_dashpot_update` where it has one."""
    if c == 0.0:
        return (v + dt * (f * im)) * fac
    return _dashpot_update(v, f, m, c, dt, fac)


@njit(**_OPTS, inline="always")
def _set_vel_pos(P, i, k, fx, fz, m, im, cx, cz, dt, facx, facz, mode):
    """Velocity (and position) update of node (i, k); ``mode`` 0: Lagrangian (moves the
    node), 1: small strain, 2: small strain on a node known to have no dashpot."""
    if mode == 0:
        vx = _dashpot_update(P[i, 2, k], fx, m, cx, dt, facx)
        vz = _dashpot_update(P[i, 3, k], fz, m, cz, dt, facz)
    elif mode == 2:
        vx = (P[i, 2, k] + dt * (fx * im)) * facx
        vz = (P[i, 3, k] + dt * (fz * im)) * facz
    else:
        vx = _small_update(P[i, 2, k], fx, m, im, cx, dt, facx)
        vz = _small_update(P[i, 3, k], fz, m, im, cz, dt, facz)
    P[i, 2, k] = vx
    P[i, 3, k] = vz
    if mode == 0:
        P[i, 0, k] = P[i, 0, k] + dt * vx
        P[i, 1, k] = P[i, 1, k] + dt * vz


@njit(**_OPTS, inline="always")
def _node_row(P, Z, mass, invm, i, k, dt, ecol, dcol, cfx, cfz, rowfac, mode):
    fx = (_south(Z, i, k, 0) + _north(Z, i, k, 0)) + ecol[0, k]
    fz = (_south(Z, i, k, 1) + _north(Z, i, k, 1)) + ecol[1, k]
    _set_vel_pos(P, i, k, fx, fz, mass[i, k], invm[i, k], dcol[0, k], dcol[1, k], dt, cfx * rowfac[0, k],
                 cfz * rowfac[1, k], mode)


@njit(**_OPTS)
def _node_column(P, Z, mass, invm, i, nz, dt, ecol, dcol, dbot, dtop, cfx, cfz, rowfac, mode):
    """Forces, velocity (n+1/2) and, for ``mode`` 0, position (n+1) of node column ``i`` in one
    pass (``mode`` as in :func:`_set_vel_pos`; 2 for a small-strain column without side
    dashpots, whose inner rows then have neither division nor branch).  The inner rows
    are one loop per mode with the mode a constant, so that each vectorises."""
    edge = min(mode, 1)
    k = 0
    fx = _north(Z, i, k, 0) + ecol[0, k]
    fz = _north(Z, i, k, 1) + ecol[1, k]
    _set_vel_pos(P, i, k, fx, fz, mass[i, k], invm[i, k], dcol[0, k] + dbot[i, 0], dcol[1, k] + dbot[i, 1], dt,
                 cfx * rowfac[0, k], cfz * rowfac[1, k], edge)
    if mode == 0:
        for k in range(1, nz):
            _node_row(P, Z, mass, invm, i, k, dt, ecol, dcol, cfx, cfz, rowfac, 0)
    elif mode == 2:
        for k in range(1, nz):
            _node_row(P, Z, mass, invm, i, k, dt, ecol, dcol, cfx, cfz, rowfac, 2)
    else:
        for k in range(1, nz):
            _node_row(P, Z, mass, invm, i, k, dt, ecol, dcol, cfx, cfz, rowfac, 1)
    k = nz
    fx = _south(Z, i, k, 0) + ecol[0, k]
    fz = _south(Z, i, k, 1) + ecol[1, k]
    _set_vel_pos(P, i, k, fx, fz, mass[i, k], invm[i, k], dcol[0, k] + dtop[i, 0], dcol[1, k] + dtop[i, 1], dt,
                 cfx * rowfac[0, k], cfz * rowfac[1, k], edge)


@njit(**_OPTS, inline="always")
def _node_mode(small, ck):
    """:func:`_set_vel_pos` mode of a node column: ``ck`` its ``colkind`` (0: no side dashpots)."""
    if not small:
        return 0
    return 2 if ck == 0 else 1


@njit(**_OPTS)
def _force_column(Z, i, nz, ecol, out):
    """Forces of node column ``i`` into ``out`` (nk, 2): the same sums as :func:`_node_column`."""
    k = 0
    out[k, 0] = _north(Z, i, k, 0) + ecol[0, k]
    out[k, 1] = _north(Z, i, k, 1) + ecol[1, k]
    for k in range(1, nz):
        out[k, 0] = (_south(Z, i, k, 0) + _north(Z, i, k, 0)) + ecol[0, k]
        out[k, 1] = (_south(Z, i, k, 1) + _north(Z, i, k, 1)) + ecol[1, k]
    k = nz
    out[k, 0] = _south(Z, i, k, 0) + ecol[0, k]
    out[k, 1] = _south(Z, i, k, 1) + ecol[1, k]


@njit(**_OPTS)
def _load_column_sources(i, nk, ext_idx, ext_f, p, ecol):
    """Copy the source forces of column ``i`` into ``ecol`` (2, nk); returns the next entry."""
    n_ext = ext_idx.shape[0]
    while p < n_ext and ext_idx[p] < (i + 1) * nk:
        k = ext_idx[p] - i * nk
        ecol[0, k] = ext_f[p, 0]
        ecol[1, k] = ext_f[p, 1]
        p += 1
    return p


@njit(**_OPTS)
def _clear_column_sources(i, nk, ext_idx, p0, p1, ecol):
    for q in range(p0, p1):
        k = ext_idx[q] - i * nk
        ecol[0, k] = 0.0
        ecol[1, k] = 0.0


@njit(**_OPTS)
def _first_source(i0, nk, ext_idx):
    p = 0
    while p < ext_idx.shape[0] and ext_idx[p] < i0 * nk:
        p += 1
    return p


@njit(**_OPTS, inline="always")
def _select_dashpots(ck, dleft, dright, dzero):
    if ck == 1:
        return dleft
    if ck == 2:
        return dright
    return dzero


@njit(**_OPTS)
def node_forces(Z, force, i0, i1, nz, ext_idx, ext_f, ecol):
    """Assemble ``force`` (stress, hourglass, sources) on node columns ``i0 <= i < i1``.

    ``ext_idx`` (sorted flat node indices ``i*(nz+1)+k``) and ``ext_f`` (n, 2) are the
    source forces at this time; ``ecol`` (2, nz+1) a zeroed scratch column.
    """
    nk = nz + 1
    p = _first_source(i0, nk, ext_idx)
    for i in range(i0, i1):
        p0 = p
        p = _load_column_sources(i, nk, ext_idx, ext_f, p, ecol)
        _force_column(Z, i, nz, ecol, force[i])
        _clear_column_sources(i, nk, ext_idx, p0, p, ecol)


@njit(**_OPTS)
def node_forces_rows(Z, force, i0, i1, k0, k1, nz, ext_idx, ext_f, ecol):
    """:func:`node_forces` on the nodes ``k0 <= k < k1`` of columns ``i0 <= i < i1`` only
    (the same sums; for the sub-stepped rows at a horizontal matching line)."""
    nk = nz + 1
    p = _first_source(i0, nk, ext_idx)
    for i in range(i0, i1):
        p0 = p
        p = _load_column_sources(i, nk, ext_idx, ext_f, p, ecol)
        for k in range(k0, k1):
            for c in range(2):
                if k == 0:
                    f = _north(Z, i, k, c) + ecol[c, k]
                elif k == nz:
                    f = _south(Z, i, k, c) + ecol[c, k]
                else:
                    f = (_south(Z, i, k, c) + _north(Z, i, k, c)) + ecol[c, k]
                force[i, k, c] = f
        _clear_column_sources(i, nk, ext_idx, p0, p, ecol)


@njit(**_OPTS)
def side_forces(Z, i0, i1, k0, k1, nz, side, out):
    """The forces on nodes ``i0 <= i < i1``, ``k0 <= k < k1`` of the zones on one side
    only, into ``out`` (i1 - i0, k1 - k0, 2): ``side`` 0 the west zones (SW + NW), 1 the
    east ones (SE + NE), 2 the south ones (SW + SE), 3 the north ones (NW + NE).

    For the boundary column (row) of a sub-stepped edge, whose zones on one side are
    fine (see ``GridSolver.subcycle_edge``); each corner force is the one
    :func:`node_forces` adds.
    """
    for i in range(i0, i1):
        for k in range(k0, k1):
            for c in range(2):
                f = 0.0
                if side == 0:
                    if k > 0:
                        f += Z[i - 1, 8 + c, k - 1] - Z[i - 1, 4 + c, k - 1]
                    if k < nz:
                        f += Z[i - 1, 6 + c, k]
                elif side == 1:
                    if k > 0:
                        f -= Z[i, 6 + c, k - 1] + Z[i, 8 + c, k - 1]
                    if k < nz:
                        f += Z[i, 4 + c, k]
                elif side == 2:
                    if k > 0:
                        f = _south(Z, i, k, c)
                elif k < nz:
                    f = _north(Z, i, k, c)
                out[i - i0, k - k0, c] = f


@njit(**_OPTS)
def advance_velocity(P, force, mass, invm, i0, i1, nz, dt, colfac, rowfac, colkind, dleft, dright, dzero, dbot, dtop,
                     small):
    """``v <- ((v (m - c dt/2) + dt F) / (m + c dt/2)) * colfac * rowfac`` on columns ``i0 <= i < i1``.

    ``c`` is the Lysmer dashpot coefficient of the node (0 off the absorbing edges),
    so the dashpot is centred in time and unconditionally stable.  ``colkind[i]`` is
    1 for the global left edge column, 2 for the right one, else 0; ``dleft/dright``
    (2, nk) and ``dbot/dtop`` (nnc, 2) are the dashpot coefficients (N s/m^2) for
    (x, z); ``colfac`` (nnc, 2) / ``rowfac`` (2, nk) the damping-strip and wall factors.
    ``small``: the small-strain update :func:`_small_update` (``invm`` = 1 / ``mass``),
    as :func:`sweep` does it.
    """
    for i in range(i0, i1):
        dcol = _select_dashpots(colkind[i], dleft, dright, dzero)
        cfx = colfac[i, 0]
        cfz = colfac[i, 1]
        for k in range(nz + 1):
            cx = dcol[0, k]
            cz = dcol[1, k]
            if k == 0:
                cx += dbot[i, 0]
                cz += dbot[i, 1]
            if k == nz:
                cx += dtop[i, 0]
                cz += dtop[i, 1]
            m = mass[i, k]
            if small:
                im = invm[i, k]
                P[i, 2, k] = _small_update(P[i, 2, k], force[i, k, 0], m, im, cx, dt, cfx * rowfac[0, k])
                P[i, 3, k] = _small_update(P[i, 3, k], force[i, k, 1], m, im, cz, dt, cfz * rowfac[1, k])
            else:
                P[i, 2, k] = _dashpot_update(P[i, 2, k], force[i, k, 0], m, cx, dt, cfx * rowfac[0, k])
                P[i, 3, k] = _dashpot_update(P[i, 3, k], force[i, k, 1], m, cz, dt, cfz * rowfac[1, k])


@njit(**_OPTS)
def advance_position(P, i0, i1, nz, dt):
    """``x <- x + dt v`` on node columns ``i0 <= i < i1``."""
    for i in range(i0, i1):
        for k in range(nz + 1):
            P[i, 0, k] = P[i, 0, k] + dt * P[i, 2, k]
            P[i, 1, k] = P[i, 1, k] + dt * P[i, 3, k]


# -- zone side -------------------------------------------------------------------------
@njit(**_OPTS)
def _zone_column(P, Z, zidx, mtab, mcol, j, nz, dt, v0, c0sq, c1, kappa4, zcf, zrowfac, plastic):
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
    # material of the column into the contiguous scratch ``mcol`` (6, nz), so that the
    # main loop has no indirect loads and vectorises
    for k in range(nz):
        m = zidx[j, k]
        mcol[0, k] = mtab[m, 0]
        mcol[1, k] = mtab[m, 1]
        mcol[2, k] = mtab[m, 2]
        mcol[3, k] = mtab[m, 3]
        mcol[4, k] = mtab[m, 4]
        mcol[5, k] = mtab[m, 5]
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


@njit(**_OPTS)
def _zone_column_small(P, Z, zidx, stab, mcol, j, nz, dt, ih2, hh, zcf, zrowfac):
    """Small-strain stress update of zone column ``j`` from the node velocities at n+1/2.

    The geometry is the initial mesh of square zones of side ``h``: no half-step or
    new geometry, no Jaumann rotation, no radial return (the path is elastic, see
    :class:`.GridSpec`).  The Wilkins gradient operator of the square is ``b_0 =
    (-h/2, -h/2)``, ``b_1 = (h/2, -h/2)`` over the area ``h^2``, so ``L = (1 / 2h)
    (...)`` with ``ih2 = 1 / (2 h)``, and the corner forces are ``f = -T b`` with
    ``hh = h / 2``; the hourglass shape vector ``h = (Gamma . x) / A`` is 0 and the
    density the initial one.  ``stab`` (nmat, 6) holds per material the constants ``(K,
    2 G, rho0 c0^2 h^2, rho0 c1 c_p h, -(kappa/4) rho0 c_p h, K_hg)``, so the update
    has no division and no square root.  To first order in the strains this is the
    update of :func:`_zone_column` on the same mesh (tests/physics/test_grid_smallstrain.py).
    """
    for k in range(nz):
        m = zidx[j, k]
        mcol[0, k] = stab[m, 0]
        mcol[1, k] = stab[m, 1]
        mcol[2, k] = stab[m, 2]
        mcol[3, k] = stab[m, 3]
        mcol[4, k] = stab[m, 4]
        mcol[5, k] = stab[m, 5]
    for k in range(nz):
        u0 = P[j, 2, k]
        w0 = P[j, 3, k]
        u1 = P[j + 1, 2, k]
        w1 = P[j + 1, 3, k]
        u2 = P[j + 1, 2, k + 1]
        w2 = P[j + 1, 3, k + 1]
        u3 = P[j, 2, k + 1]
        w3 = P[j, 3, k + 1]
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
        pn = (Z[j, 3, k] - dt * (kb * div)) * g
        nxx = (Z[j, 0, k] + dt * (g2 * (lxx - third))) * g
        nzz = (Z[j, 1, k] + dt * (g2 * (lzz - third))) * g
        nxz = (Z[j, 2, k] + dt * (g2 * dxz)) * g
        Z[j, 0, k] = nxx
        Z[j, 1, k] = nzz
        Z[j, 2, k] = nxz
        Z[j, 3, k] = pn
        # artificial viscosity, compression only (adds exactly 0 when off)
        comp = max(-div, 0.0)
        pq = pn + comp * (mcol[2, k] * comp + mcol[3, k])
        # Flanagan-Belytschko hourglass: h = 0 on the square, so q is the hourglass velocity
        qx = (u0 - u1) + (u2 - u3)
        qz = (w0 - w1) + (w2 - w3)
        khg = dt * mcol[5, k]
        qsx = (Z[j, 10, k] - khg * qx) * g
        qsz = (Z[j, 11, k] - khg * qz) * g
        Z[j, 10, k] = qsx
        Z[j, 11, k] = qsz
        qhx = mcol[4, k] * qx + qsx
        qhz = mcol[4, k] * qz + qsz
        txx = nxx - pq
        tzz = nzz - pq
        # corner forces f0 = -T b0 + Q, f1 = -T b1 - Q, and 2 Q
        Z[j, 4, k] = qhx + hh * (txx + nxz)
        Z[j, 5, k] = qhz + hh * (nxz + tzz)
        Z[j, 6, k] = hh * (nxz - txx) - qhx
        Z[j, 7, k] = hh * (tzz - nxz) - qhz
        Z[j, 8, k] = 2.0 * qhx
        Z[j, 9, k] = 2.0 * qhz


@njit(**_OPTS, inline="always")
def _zone_any(P, Z, zidx, mtab, stab, mcol, j, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcf, zrowfac, plastic):
    """:func:`_zone_column_small` if ``small``, else :func:`_zone_column`."""
    if small:
        _zone_column_small(P, Z, zidx, stab, mcol, j, nz, dt, ih2, hh, zcf, zrowfac)
    else:
        _zone_column(P, Z, zidx, mtab, mcol, j, nz, dt, v0, c0sq, c1, kappa4, zcf, zrowfac, plastic)


@njit(**_OPTS)
def zone_pass(P, Z, zidx, mtab, stab, mcol, j0, j1, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac,
              zrowfac, zplastic):
    """Stress update of zone columns ``j0 <= j < j1`` (see :func:`_zone_column`, and
    :func:`_zone_column_small` if ``small``; a band of rows is updated by passing views
    of the arrays that start at its first row)."""
    for j in range(j0, j1):
        _zone_any(P, Z, zidx, mtab, stab, mcol, j, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac[j],
                  zrowfac, zplastic[j])


@njit(**_OPTS)
def sweep(P, Z, mass, invm, zidx, mtab, stab, mcol, a, b, zlo, zhi, nz, dt, colkind, dleft, dright, dzero, dbot, dtop,
          ext_idx, ext_f, colfac, rowfac, ecol, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac, zrowfac, zplastic):
    """Fused step over node columns ``a <= i < b``: forces, velocity and position of column
    ``i``, then immediately the stress of zone column ``i - 1`` if ``zlo <= i - 1 < zhi``.

    Bit-for-bit the same as the separate phases (:func:`node_forces`,
    :func:`advance_velocity`, :func:`advance_position`, :func:`zone_pass`): the zone
    corner forces ``Z[., 4:10]`` of the columns ``i - 1`` and ``i`` are read before
    zone ``i - 1`` is overwritten, and zone ``i - 1`` sees both of its node columns at
    n+1/2 and n+1.  The node and zone data of a column are used while in cache, so the
    step streams through memory once.  ``small``: the small-strain path (no position
    update, :func:`_zone_column_small`).
    """
    nk = nz + 1
    p = _first_source(a, nk, ext_idx)
    for i in range(a, b):
        p0 = p
        p = _load_column_sources(i, nk, ext_idx, ext_f, p, ecol)
        dcol = _select_dashpots(colkind[i], dleft, dright, dzero)
        _node_column(P, Z, mass, invm, i, nz, dt, ecol, dcol, dbot, dtop, colfac[i, 0], colfac[i, 1], rowfac,
                     _node_mode(small, colkind[i]))
        _clear_column_sources(i, nk, ext_idx, p0, p, ecol)
        j = i - 1
        if zlo <= j < zhi:
            _zone_any(P, Z, zidx, mtab, stab, mcol, j, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac[j],
                      zrowfac, zplastic[j])


# -- dispersion-corrected mass ----------------------------------------------------------
# With ``mass = "corrected"`` the acceleration is
# ``a = a0 + alpha M_L^-1 (M_L - M_C) a0`` with ``a0 = M_L^-1 F`` (one Neumann term of the
# inverse of ``M_L - alpha (M_L - M_C)``).  Zone ``z`` of mass ``m_z`` adds to node ``s``
# of it ``(m_z / 36) (2 (a0_s - a0_h) + 2 (a0_s - a0_v) + (a0_s - a0_d))``: the row of
# ``m_z/4 I - m_z/36 [[4,2,1,2],...]`` written as differences with its horizontal (h),
# vertical (v) and diagonal (d) neighbour in the zone, which is exactly zero for a
# uniform acceleration (rows of M_L - M_C sum to zero, so momentum is untouched).
#
# ``a0`` columns are (2, nz + 3) arrays: entry ``k + 1`` holds node ``k`` (the padding
# entries 0 and nz + 2 stay 0), so the stencil needs no branch at the top and bottom
# rows; ``zmass`` (nzc, nz + 2) is the zone mass padded the same way with zeros, also
# for the dummy zone columns beyond the physical edges.  Constrained components (walls)
# have ``a0 = 0``: their true acceleration, which the neighbours' correction must see.

@njit(**_OPTS)
def _accel_column(Z, invm, i, nz, ecol, cmx, cmz, rowmask, out):
    """``a0 = F / m`` of node column ``i`` into ``out`` (2, nz + 3), with the wall masks.

    ``F`` is the same sum as in :func:`_node_column`; ``cmx, cmz`` the column's and
    ``rowmask`` (2, nk) the rows' 0/1 wall masks; ``invm`` the stored ``1 / m`` (the
    value ``1.0 / m`` computed here before, so the same bits without a division).
    """
    k = 0
    im = invm[i, k]
    out[0, 1] = ((_north(Z, i, k, 0) + ecol[0, k]) * im) * (cmx * rowmask[0, k])
    out[1, 1] = ((_north(Z, i, k, 1) + ecol[1, k]) * im) * (cmz * rowmask[1, k])
    for k in range(1, nz):
        fx = (_south(Z, i, k, 0) + _north(Z, i, k, 0)) + ecol[0, k]
        fz = (_south(Z, i, k, 1) + _north(Z, i, k, 1)) + ecol[1, k]
        im = invm[i, k]
        out[0, k + 1] = (fx * im) * (cmx * rowmask[0, k])
        out[1, k + 1] = (fz * im) * (cmz * rowmask[1, k])
    k = nz
    im = invm[i, k]
    out[0, k + 1] = ((_south(Z, i, k, 0) + ecol[0, k]) * im) * (cmx * rowmask[0, k])
    out[1, k + 1] = ((_south(Z, i, k, 1) + ecol[1, k]) * im) * (cmz * rowmask[1, k])


@njit(**_OPTS, inline="always")
def _zone_term(ms, s, h, v, d):
    return ms * ((2.0 * (s - h) + 2.0 * (s - v)) + (s - d))


@njit(**_OPTS, inline="always")
def _correction(aL, aC, aR, c, p, m_sw, m_se, m_nw, m_ne):
    """``36 ((M_L - M_C) a0)`` of component ``c`` at padded row ``p``, zones in fixed order."""
    s = aC[c, p]
    return ((_zone_term(m_sw, s, aL[c, p], aC[c, p - 1], aL[c, p - 1])
             + _zone_term(m_se, s, aR[c, p], aC[c, p - 1], aR[c, p - 1]))
            + (_zone_term(m_nw, s, aL[c, p], aC[c, p + 1], aL[c, p + 1])
               + _zone_term(m_ne, s, aR[c, p], aC[c, p + 1], aR[c, p + 1])))


@njit(**_OPTS, inline="always")
def _corrected_node(P, mass, invm, zmass, i, k, dt, alpha36, aL, aC, aR, cx, cz, facx, facz, mode):
    """``mode`` as in :func:`_set_vel_pos` (and -1: Lagrangian without the position
    update); the small-strain modes take ``alpha / m`` from
    the stored ``1 / m`` and ``v + dt a`` where there is no dashpot."""
    p = k + 1
    m = mass[i, k]
    m_sw = zmass[i - 1, k]
    m_se = zmass[i, k]
    m_nw = zmass[i - 1, k + 1]
    m_ne = zmass[i, k + 1]
    if mode <= 0:
        am = alpha36 / m
    else:
        am = alpha36 * invm[i, k]
    ax = aC[0, p] + am * _correction(aL, aC, aR, 0, p, m_sw, m_se, m_nw, m_ne)
    az = aC[1, p] + am * _correction(aL, aC, aR, 1, p, m_sw, m_se, m_nw, m_ne)
    if mode <= 0:
        vx = _dashpot_update(P[i, 2, k], m * ax, m, cx, dt, facx)
        vz = _dashpot_update(P[i, 3, k], m * az, m, cz, dt, facz)
    elif mode == 2:
        vx = (P[i, 2, k] + dt * ax) * facx
        vz = (P[i, 3, k] + dt * az) * facz
    else:
        vx = (P[i, 2, k] + dt * ax) * facx if cx == 0.0 else _dashpot_update(P[i, 2, k], m * ax, m, cx, dt, facx)
        vz = (P[i, 3, k] + dt * az) * facz if cz == 0.0 else _dashpot_update(P[i, 3, k], m * az, m, cz, dt, facz)
    P[i, 2, k] = vx
    P[i, 3, k] = vz
    if mode == 0:
        P[i, 0, k] = P[i, 0, k] + dt * vx
        P[i, 1, k] = P[i, 1, k] + dt * vz


@njit(**_OPTS)
def _corrected_column(P, mass, invm, zmass, i, nz, dt, alpha36, aL, aC, aR, dcol, dbot, dtop, cfx, cfz, rowfac,
                      mode, move):
    """Velocity (n+1/2) and, if ``move`` (mode 0 only), position (n+1) of node column ``i`` with
    the corrected mass (``mode`` as in :func:`_node_column`).

    ``aL, aC, aR`` are the ``a0`` columns ``i - 1, i, i + 1``; the zones are summed in
    the fixed order ``(SW + SE) + (NW + NE)``, so the result does not depend on the
    decomposition.  The dashpots stay centred on the lumped diagonal, as in
    :func:`_dashpot_update`, with ``m a`` in place of ``F``.  The bottom and top nodes
    are peeled off so that the loop over the rows has no branch and vectorises.
    """
    if mode == 0 and not move:
        mode = -1  # Lagrangian velocities without the position update (the phase path)
    edge = min(mode, 1)
    k = 0
    _corrected_node(P, mass, invm, zmass, i, k, dt, alpha36, aL, aC, aR, dcol[0, k] + dbot[i, 0],
                    dcol[1, k] + dbot[i, 1], cfx * rowfac[0, k], cfz * rowfac[1, k], edge)
    if mode == 0:
        for k in range(1, nz):
            _corrected_node(P, mass, invm, zmass, i, k, dt, alpha36, aL, aC, aR, dcol[0, k], dcol[1, k],
                            cfx * rowfac[0, k], cfz * rowfac[1, k], 0)
    elif mode == -1:
        for k in range(1, nz):
            _corrected_node(P, mass, invm, zmass, i, k, dt, alpha36, aL, aC, aR, dcol[0, k], dcol[1, k],
                            cfx * rowfac[0, k], cfz * rowfac[1, k], -1)
    elif mode == 2:
        for k in range(1, nz):
            _corrected_node(P, mass, invm, zmass, i, k, dt, alpha36, aL, aC, aR, dcol[0, k], dcol[1, k],
                            cfx * rowfac[0, k], cfz * rowfac[1, k], 2)
    else:
        for k in range(1, nz):
            _corrected_node(P, mass, invm, zmass, i, k, dt, alpha36, aL, aC, aR, dcol[0, k], dcol[1, k],
                            cfx * rowfac[0, k], cfz * rowfac[1, k], 1)
    k = nz
    _corrected_node(P, mass, invm, zmass, i, k, dt, alpha36, aL, aC, aR, dcol[0, k] + dtop[i, 0],
                    dcol[1, k] + dtop[i, 1], cfx * rowfac[0, k], cfz * rowfac[1, k], edge)


@njit(**_OPTS)
def accel_columns(Z, invm, a, b, nz, ext_idx, ext_f, ecol, cmask, rowmask, acc):
    """``a0`` of node columns ``a <= i < b`` from the zone forces and sources into ``acc[i]``."""
    nk = nz + 1
    p = _first_source(a, nk, ext_idx)
    for i in range(a, b):
        p0 = p
        p = _load_column_sources(i, nk, ext_idx, ext_f, p, ecol)
        _accel_column(Z, invm, i, nz, ecol, cmask[i, 0], cmask[i, 1], rowmask, acc[i])
        _clear_column_sources(i, nk, ext_idx, p0, p, ecol)


@njit(**_OPTS)
def accel_from_force(force, invm, i0, i1, nz, cmask, rowmask, acc):
    """``a0 = force / m`` (wall-masked) of node columns ``i0 <= i < i1`` into ``acc``
    (the phase path, where the coupling may have added forces to ``force``)."""
    for i in range(i0, i1):
        for k in range(nz + 1):
            im = invm[i, k]  # as in _accel_column, bit for bit
            acc[i, 0, k + 1] = (force[i, k, 0] * im) * (cmask[i, 0] * rowmask[0, k])
            acc[i, 1, k + 1] = (force[i, k, 1] * im) * (cmask[i, 1] * rowmask[1, k])


@njit(**_OPTS)
def corrected_update(P, mass, invm, zmass, i0, i1, nz, dt, alpha36, acc, colkind, dleft, dright, dzero, dbot, dtop,
                     colfac, rowfac, small, move):
    """Corrected velocity (and, if ``move`` and not ``small``, position) update of node
    columns ``i0 <= i < i1`` from ``acc`` (complete on columns ``i0 - 1 .. i1``)."""
    for i in range(i0, i1):
        dcol = _select_dashpots(colkind[i], dleft, dright, dzero)
        _corrected_column(P, mass, invm, zmass, i, nz, dt, alpha36, acc[i - 1], acc[i], acc[i + 1], dcol, dbot,
                          dtop, colfac[i, 0], colfac[i, 1], rowfac, _node_mode(small, colkind[i]), move)


@njit(**_OPTS)
def sweep_corrected(P, Z, mass, invm, zmass, zidx, mtab, stab, mcol, a, b, cut, zlo, zhi, nz, dt, alpha36, ring, acc,
                    colkind, dleft, dright, dzero, dbot, dtop, ext_idx, ext_f, colfac, rowfac, cmask, rowmask,
                    ecol, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac, zrowfac, zplastic):
    """Fused corrected step over node columns ``a <= i < b`` (see :func:`sweep`).

    Node column ``i`` needs ``a0`` of columns ``i - 1 .. i + 1``: the sweep computes
    ``a0`` of column ``i + 1`` (from zone columns ``i, i + 1``, not yet updated) into
    the three-column ring buffer ``ring`` (3, 2, nz + 3), then moves node column ``i``
    and updates zone column ``i - 1`` if ``zlo <= i - 1 < zhi``.  Columns ``a - 1``,
    ``a`` and those ``>= cut`` are taken from ``acc`` (computed before the call, around
    the halo exchange), so the buffer never holds a value the full-array path would
    not.
    """
    nk = nz + 1
    ring[(a - 1) % 3, :, :] = acc[a - 1]
    ring[a % 3, :, :] = acc[a]
    p = _first_source(a + 1, nk, ext_idx)
    for i in range(a, b):
        n = i + 1
        if n >= cut:
            ring[n % 3, :, :] = acc[n]
        else:
            p0 = p
            p = _load_column_sources(n, nk, ext_idx, ext_f, p, ecol)
            _accel_column(Z, invm, n, nz, ecol, cmask[n, 0], cmask[n, 1], rowmask, ring[n % 3])
            _clear_column_sources(n, nk, ext_idx, p0, p, ecol)
        dcol = _select_dashpots(colkind[i], dleft, dright, dzero)
        _corrected_column(P, mass, invm, zmass, i, nz, dt, alpha36, ring[(i - 1) % 3], ring[i % 3], ring[n % 3],
                          dcol, dbot, dtop, colfac[i, 0], colfac[i, 1], rowfac, _node_mode(small, colkind[i]), True)
        j = i - 1
        if zlo <= j < zhi:
            _zone_any(P, Z, zidx, mtab, stab, mcol, j, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac[j],
                      zrowfac, zplastic[j])


# -- diagnostics -----------------------------------------------------------------------
@njit(**_OPTS)
def zone_area(P, j, k):
    """Area (m^2 per unit thickness) of zone (j, k)."""
    ex02 = P[j, 0, k] - P[j + 1, 0, k + 1]
    ex13 = P[j + 1, 0, k] - P[j, 0, k + 1]
    ez02 = P[j, 1, k] - P[j + 1, 1, k + 1]
    ez13 = P[j + 1, 1, k] - P[j, 1, k + 1]
    return 0.5 * ez13 * ex02 - 0.5 * ez02 * ex13


@njit(**_OPTS)
def strain_energy(P, Z, zidx, mtab, j0, j1, nz):
    """Sum over zones of ``A (S:S / (4 G) + P^2 / (2 K))`` (J/m)."""
    e = 0.0
    for j in range(j0, j1):
        for k in range(nz):
            a = zone_area(P, j, k)
            p = Z[j, 3, k]
            sxx = Z[j, 0, k]
            szz = Z[j, 1, k]
            sxz = Z[j, 2, k]
            syy = -(sxx + szz)
            ss = sxx * sxx + szz * szz + syy * syy + 2.0 * sxz * sxz
            m = zidx[j, k]
            g = mtab[m, 1]
            w = p * p / (2.0 * mtab[m, 0])
            if g > 0.0:
                w += ss / (4.0 * g)
            e += a * w
            khg = mtab[m, 5]
            if khg > 0.0:  # elastic hourglass energy Q_s^2 / (2 K_hg)
                e += (Z[j, 10, k] * Z[j, 10, k] + Z[j, 11, k] * Z[j, 11, k]) / (2.0 * khg)
    return e


@njit(**_OPTS)
def mass_difference_energy(P, zmass, j0, j1, nz):
    """``sum over zones j0 <= j < j1 of v_z . (M_L - M_C)_z v_z`` (both components, kg m^2/s^2 per m).

    Written as ``(m_z / 36) (2 sum_edges + sum_diagonals) |v_a - v_b|^2`` (the element
    matrix has zero row sums), so it is >= 0 and exact for a uniform velocity.
    """
    e = 0.0
    for j in range(j0, j1):
        for k in range(nz):
            w = 0.0
            for c in (2, 3):
                v0 = P[j, c, k]
                v1 = P[j + 1, c, k]
                v2 = P[j + 1, c, k + 1]
                v3 = P[j, c, k + 1]
                w += 2.0 * ((v0 - v1) ** 2 + (v1 - v2) ** 2 + (v2 - v3) ** 2 + (v3 - v0) ** 2)
                w += (v0 - v2) ** 2 + (v1 - v3) ** 2
            e += zmass[j, k + 1] * w
    return e / 36.0


@njit(**_OPTS)
def zone_fields(Z, j0, j1, nz, pressure, von_mises):
    """Pressure P (Pa, without q) and von Mises stress sqrt(3 J2) of zone columns j0..j1."""
    for j in range(j0, j1):
        for k in range(nz):
            pressure[j - j0, k] = Z[j, 3, k]
            sxx = Z[j, 0, k]
            szz = Z[j, 1, k]
            sxz = Z[j, 2, k]
            syy = -(sxx + szz)
            von_mises[j - j0, k] = np.sqrt(1.5 * (sxx * sxx + szz * szz + syy * syy + 2.0 * sxz * sxz))


@njit(**_OPTS)
def min_transit_time(P, zidx, mtab, j0, j1, nz):
    """``min over zones of l / c_p`` with ``l = sqrt(2) A / max(diagonal)`` (``= dx`` for squares)."""
    t = np.inf
    for j in range(j0, j1):
        for k in range(nz):
            a = zone_area(P, j, k)
            d02 = np.hypot(P[j, 0, k] - P[j + 1, 0, k + 1], P[j, 1, k] - P[j + 1, 1, k + 1])
            d13 = np.hypot(P[j + 1, 0, k] - P[j, 0, k + 1], P[j + 1, 1, k] - P[j, 1, k + 1])
            ll = np.sqrt(2.0) * a / max(d02, d13)
            t = min(t, ll / mtab[zidx[j, k], 4])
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
