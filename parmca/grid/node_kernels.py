"""numba kernels of the grid's nodes: forces from the zones' corner forces, velocity and
position updates, sources and dashpots (array layout: :mod:`parmca.grid.kernels`).

Values of the node and zone state are widened with ``np.float64(...)`` where they are
loaded: with ``GridSpec.precision = "single"`` the arrays are float32 and the arithmetic
stays float64 (numba would otherwise add two float32 values in float32); on float64
arrays the widening is no operation and changes no bit.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .jit import OPTS

# -- node side -------------------------------------------------------------------------
@njit(**OPTS, inline="always")
def _south(Z, i, k, c):
    """SW + SE contributions (component ``c``) to node (i, k)."""
    return ((np.float64(Z[i - 1, 8 + c, k - 1]) - np.float64(Z[i - 1, 4 + c, k - 1]))
            - (np.float64(Z[i, 6 + c, k - 1]) + np.float64(Z[i, 8 + c, k - 1])))


@njit(**OPTS, inline="always")
def _north(Z, i, k, c):
    """NW + NE contributions (component ``c``) to node (i, k)."""
    return np.float64(Z[i - 1, 6 + c, k]) + np.float64(Z[i, 4 + c, k])


@njit(**OPTS, inline="always")
def _dashpot_update(v, f, m, c, dt, fac):
    """Velocity update with a centred dashpot ``-c (v_old + v_new) / 2`` (exact 0 if c = 0)."""
    hc = 0.5 * dt * c
    return ((v * (m - hc) + dt * f) / (m + hc)) * fac


@njit(**OPTS, inline="always")
def _small_update(v, f, m, im, c, dt, fac):
    """Small-strain velocity update: ``(v + dt F / m) * fac`` with the stored ``1 / m``
    where the node has no dashpot (``c = 0``), :func:`_dashpot_update` where it has one."""
    if c == 0.0:
        return (v + dt * (f * im)) * fac
    return _dashpot_update(v, f, m, c, dt, fac)


@njit(**OPTS, inline="always")
def _set_vel_pos(P, i, k, fx, fz, m, im, cx, cz, dt, facx, facz, mode):
    """Velocity (and position) update of node (i, k); ``mode`` 0: Lagrangian (moves the
    node), 1: small strain, 2: small strain on a node known to have no dashpot."""
    ux = np.float64(P[i, 2, k])
    uz = np.float64(P[i, 3, k])
    if mode == 0:
        vx = _dashpot_update(ux, fx, m, cx, dt, facx)
        vz = _dashpot_update(uz, fz, m, cz, dt, facz)
    elif mode == 2:
        vx = (ux + dt * (fx * im)) * facx
        vz = (uz + dt * (fz * im)) * facz
    else:
        vx = _small_update(ux, fx, m, im, cx, dt, facx)
        vz = _small_update(uz, fz, m, im, cz, dt, facz)
    P[i, 2, k] = vx
    P[i, 3, k] = vz
    if mode == 0:
        P[i, 0, k] = P[i, 0, k] + dt * vx
        P[i, 1, k] = P[i, 1, k] + dt * vz


@njit(**OPTS, inline="always")
def _node_row(P, Z, mass, invm, i, k, dt, ecol, dcol, cfx, cfz, rowfac, mode):
    fx = (_south(Z, i, k, 0) + _north(Z, i, k, 0)) + ecol[0, k]
    fz = (_south(Z, i, k, 1) + _north(Z, i, k, 1)) + ecol[1, k]
    _set_vel_pos(P, i, k, fx, fz, mass[i, k], invm[i, k], dcol[0, k], dcol[1, k], dt, cfx * rowfac[0, k],
                 cfz * rowfac[1, k], mode)


@njit(**OPTS)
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


@njit(**OPTS, inline="always")
def _south_b(W, E, k, c):
    """:func:`_south` from the corner-force columns ``W`` (zone column ``i - 1``) and ``E``
    (zone column ``i``), (6, nz) each as rows 4-9 of ``Z``: the same sum, the same bits."""
    return ((np.float64(W[4 + c, k - 1]) - np.float64(W[c, k - 1]))
            - (np.float64(E[2 + c, k - 1]) + np.float64(E[4 + c, k - 1])))


@njit(**OPTS, inline="always")
def _north_b(W, E, k, c):
    """:func:`_north` from the corner-force columns ``W`` and ``E``."""
    return np.float64(W[2 + c, k]) + np.float64(E[c, k])


@njit(**OPTS, inline="always")
def _node_row_b(P, W, E, mass, invm, i, k, dt, ecol, dcol, cfx, cfz, rowfac, mode):
    fx = (_south_b(W, E, k, 0) + _north_b(W, E, k, 0)) + ecol[0, k]
    fz = (_south_b(W, E, k, 1) + _north_b(W, E, k, 1)) + ecol[1, k]
    _set_vel_pos(P, i, k, fx, fz, mass[i, k], invm[i, k], dcol[0, k], dcol[1, k], dt, cfx * rowfac[0, k],
                 cfz * rowfac[1, k], mode)


@njit(**OPTS)
def _node_column_b(P, W, E, mass, invm, i, nz, dt, ecol, dcol, dbot, dtop, cfx, cfz, rowfac, mode):
    """:func:`_node_column` (small-strain ``mode`` 1 or 2) with the forces of the zone
    columns ``i - 1`` and ``i`` from the corner-force columns ``W`` and ``E``."""
    k = 0
    fx = _north_b(W, E, k, 0) + ecol[0, k]
    fz = _north_b(W, E, k, 1) + ecol[1, k]
    _set_vel_pos(P, i, k, fx, fz, mass[i, k], invm[i, k], dcol[0, k] + dbot[i, 0], dcol[1, k] + dbot[i, 1], dt,
                 cfx * rowfac[0, k], cfz * rowfac[1, k], 1)
    if mode == 2:
        for k in range(1, nz):
            _node_row_b(P, W, E, mass, invm, i, k, dt, ecol, dcol, cfx, cfz, rowfac, 2)
    else:
        for k in range(1, nz):
            _node_row_b(P, W, E, mass, invm, i, k, dt, ecol, dcol, cfx, cfz, rowfac, 1)
    k = nz
    fx = _south_b(W, E, k, 0) + ecol[0, k]
    fz = _south_b(W, E, k, 1) + ecol[1, k]
    _set_vel_pos(P, i, k, fx, fz, mass[i, k], invm[i, k], dcol[0, k] + dtop[i, 0], dcol[1, k] + dtop[i, 1], dt,
                 cfx * rowfac[0, k], cfz * rowfac[1, k], 1)


@njit(**OPTS, inline="always")
def _node_mode(small, ck):
    """:func:`_set_vel_pos` mode of a node column: ``ck`` its ``colkind`` (0: no side dashpots)."""
    if not small:
        return 0
    return 2 if ck == 0 else 1


@njit(**OPTS)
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


@njit(**OPTS)
def _load_column_sources(i, nk, ext_idx, ext_f, p, ecol):
    """Copy the source forces of column ``i`` into ``ecol`` (2, nk); returns the next entry."""
    n_ext = ext_idx.shape[0]
    while p < n_ext and ext_idx[p] < (i + 1) * nk:
        k = ext_idx[p] - i * nk
        ecol[0, k] = ext_f[p, 0]
        ecol[1, k] = ext_f[p, 1]
        p += 1
    return p


@njit(**OPTS)
def _clear_column_sources(i, nk, ext_idx, p0, p1, ecol):
    for q in range(p0, p1):
        k = ext_idx[q] - i * nk
        ecol[0, k] = 0.0
        ecol[1, k] = 0.0


@njit(**OPTS)
def _first_source(i0, nk, ext_idx):
    p = 0
    while p < ext_idx.shape[0] and ext_idx[p] < i0 * nk:
        p += 1
    return p


@njit(**OPTS, inline="always")
def _select_dashpots(ck, dleft, dright, dzero):
    if ck == 1:
        return dleft
    if ck == 2:
        return dright
    return dzero


@njit(**OPTS)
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


@njit(**OPTS)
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


@njit(**OPTS)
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
                        f += np.float64(Z[i - 1, 8 + c, k - 1]) - np.float64(Z[i - 1, 4 + c, k - 1])
                    if k < nz:
                        f += np.float64(Z[i - 1, 6 + c, k])
                elif side == 1:
                    if k > 0:
                        f -= np.float64(Z[i, 6 + c, k - 1]) + np.float64(Z[i, 8 + c, k - 1])
                    if k < nz:
                        f += np.float64(Z[i, 4 + c, k])
                elif side == 2:
                    if k > 0:
                        f = _south(Z, i, k, c)
                elif k < nz:
                    f = _north(Z, i, k, c)
                out[i - i0, k - k0, c] = f


@njit(**OPTS)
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
            ux = np.float64(P[i, 2, k])
            uz = np.float64(P[i, 3, k])
            if small:
                im = invm[i, k]
                P[i, 2, k] = _small_update(ux, force[i, k, 0], m, im, cx, dt, cfx * rowfac[0, k])
                P[i, 3, k] = _small_update(uz, force[i, k, 1], m, im, cz, dt, cfz * rowfac[1, k])
            else:
                P[i, 2, k] = _dashpot_update(ux, force[i, k, 0], m, cx, dt, cfx * rowfac[0, k])
                P[i, 3, k] = _dashpot_update(uz, force[i, k, 1], m, cz, dt, cfz * rowfac[1, k])


@njit(**OPTS)
def advance_position(P, i0, i1, nz, dt):
    """``x <- x + dt v`` on node columns ``i0 <= i < i1``."""
    for i in range(i0, i1):
        for k in range(nz + 1):
            P[i, 0, k] = P[i, 0, k] + dt * P[i, 2, k]
            P[i, 1, k] = P[i, 1, k] + dt * P[i, 3, k]
