"""numba kernels of the dispersion-corrected node mass (``grid.mass = "corrected"``): the
blend of lumped and consistent mass applied explicitly to first order (array layout:
:mod:`parmca.grid.kernels`).
"""
from __future__ import annotations

from numba import njit

from .jit import OPTS
# the node pieces the corrected update shares with the lumped one (same package)
from .node_kernels import (_clear_column_sources, _dashpot_update, _first_source, _load_column_sources, _node_mode,
                           _north, _north_b, _select_dashpots, _south, _south_b)
from .zone_kernels import _zone_any, _zone_column_small, small_forces_or_zero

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

@njit(**OPTS)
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


@njit(**OPTS)
def _accel_column_b(W, E, invm, nz, ecol, cmx, cmz, rowmask, out):
    """:func:`_accel_column` with the forces of zone columns ``i - 1``, ``i`` from the
    corner-force columns ``W``, ``E`` (:func:`.kernels.sweep_small`); ``invm`` is the
    column's ``1 / m`` (nk,)."""
    k = 0
    im = invm[k]
    out[0, 1] = ((_north_b(W, E, k, 0) + ecol[0, k]) * im) * (cmx * rowmask[0, k])
    out[1, 1] = ((_north_b(W, E, k, 1) + ecol[1, k]) * im) * (cmz * rowmask[1, k])
    for k in range(1, nz):
        fx = (_south_b(W, E, k, 0) + _north_b(W, E, k, 0)) + ecol[0, k]
        fz = (_south_b(W, E, k, 1) + _north_b(W, E, k, 1)) + ecol[1, k]
        im = invm[k]
        out[0, k + 1] = (fx * im) * (cmx * rowmask[0, k])
        out[1, k + 1] = (fz * im) * (cmz * rowmask[1, k])
    k = nz
    im = invm[k]
    out[0, k + 1] = ((_south_b(W, E, k, 0) + ecol[0, k]) * im) * (cmx * rowmask[0, k])
    out[1, k + 1] = ((_south_b(W, E, k, 1) + ecol[1, k]) * im) * (cmz * rowmask[1, k])


@njit(**OPTS, inline="always")
def _zone_term(ms, s, h, v, d):
    return ms * ((2.0 * (s - h) + 2.0 * (s - v)) + (s - d))


@njit(**OPTS, inline="always")
def _correction(aL, aC, aR, c, p, m_sw, m_se, m_nw, m_ne):
    """``36 ((M_L - M_C) a0)`` of component ``c`` at padded row ``p``, zones in fixed order."""
    s = aC[c, p]
    return ((_zone_term(m_sw, s, aL[c, p], aC[c, p - 1], aL[c, p - 1])
             + _zone_term(m_se, s, aR[c, p], aC[c, p - 1], aR[c, p - 1]))
            + (_zone_term(m_nw, s, aL[c, p], aC[c, p + 1], aL[c, p + 1])
               + _zone_term(m_ne, s, aR[c, p], aC[c, p + 1], aR[c, p + 1])))


@njit(**OPTS, inline="always")
def _corrected_node(P, mass, amass, zmass, i, k, dt, aL, aC, aR, cx, cz, facx, facz, mode):
    """``mode`` as in :func:`_set_vel_pos` (and -1: Lagrangian without the position
    update); the small-strain modes take ``v + dt a`` where there is no dashpot.
    ``amass`` is the stored ``(alpha / 36) / m`` (``alpha36 * (1 / m)`` on the small-strain
    path): the values computed here per node and step before, so the same bits."""
    p = k + 1
    m = mass[i, k]
    m_sw = zmass[i - 1, k]
    m_se = zmass[i, k]
    m_nw = zmass[i - 1, k + 1]
    m_ne = zmass[i, k + 1]
    am = amass[i, k]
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


@njit(**OPTS)
def _corrected_column(P, mass, amass, zmass, i, nz, dt, aL, aC, aR, dcol, dbot, dtop, cfx, cfz, rowfac, mode,
                      move):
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
    _corrected_node(P, mass, amass, zmass, i, k, dt, aL, aC, aR, dcol[0, k] + dbot[i, 0],
                    dcol[1, k] + dbot[i, 1], cfx * rowfac[0, k], cfz * rowfac[1, k], edge)
    if mode == 0:
        for k in range(1, nz):
            _corrected_node(P, mass, amass, zmass, i, k, dt, aL, aC, aR, dcol[0, k], dcol[1, k],
                            cfx * rowfac[0, k], cfz * rowfac[1, k], 0)
    elif mode == -1:
        for k in range(1, nz):
            _corrected_node(P, mass, amass, zmass, i, k, dt, aL, aC, aR, dcol[0, k], dcol[1, k],
                            cfx * rowfac[0, k], cfz * rowfac[1, k], -1)
    elif mode == 2:
        for k in range(1, nz):
            _corrected_node(P, mass, amass, zmass, i, k, dt, aL, aC, aR, dcol[0, k], dcol[1, k],
                            cfx * rowfac[0, k], cfz * rowfac[1, k], 2)
    else:
        for k in range(1, nz):
            _corrected_node(P, mass, amass, zmass, i, k, dt, aL, aC, aR, dcol[0, k], dcol[1, k],
                            cfx * rowfac[0, k], cfz * rowfac[1, k], 1)
    k = nz
    _corrected_node(P, mass, amass, zmass, i, k, dt, aL, aC, aR, dcol[0, k] + dtop[i, 0],
                    dcol[1, k] + dtop[i, 1], cfx * rowfac[0, k], cfz * rowfac[1, k], edge)


@njit(**OPTS)
def accel_columns(Z, invm, a, b, nz, ext_idx, ext_f, ecol, cmask, rowmask, acc):
    """``a0`` of node columns ``a <= i < b`` from the zone forces and sources into ``acc[i]``."""
    nk = nz + 1
    p = _first_source(a, nk, ext_idx)
    for i in range(a, b):
        p0 = p
        p = _load_column_sources(i, nk, ext_idx, ext_f, p, ecol)
        _accel_column(Z, invm, i, nz, ecol, cmask[i, 0], cmask[i, 1], rowmask, acc[i])
        _clear_column_sources(i, nk, ext_idx, p0, p, ecol)


@njit(**OPTS)
def accel_from_force(force, invm, i0, i1, nz, cmask, rowmask, acc):
    """``a0 = force / m`` (wall-masked) of node columns ``i0 <= i < i1`` into ``acc``
    (the phase path, where the coupling may have added forces to ``force``)."""
    for i in range(i0, i1):
        for k in range(nz + 1):
            im = invm[i, k]  # as in _accel_column, bit for bit
            acc[i, 0, k + 1] = (force[i, k, 0] * im) * (cmask[i, 0] * rowmask[0, k])
            acc[i, 1, k + 1] = (force[i, k, 1] * im) * (cmask[i, 1] * rowmask[1, k])


@njit(**OPTS)
def corrected_update(P, mass, zmass, i0, i1, nz, dt, amass, acc, colkind, dleft, dright, dzero, dbot, dtop,
                     colfac, rowfac, small, move):
    """Corrected velocity (and, if ``move`` and not ``small``, position) update of node
    columns ``i0 <= i < i1`` from ``acc`` (complete on columns ``i0 - 1 .. i1``)."""
    for i in range(i0, i1):
        dcol = _select_dashpots(colkind[i], dleft, dright, dzero)
        _corrected_column(P, mass, amass, zmass, i, nz, dt, acc[i - 1], acc[i], acc[i + 1], dcol, dbot,
                          dtop, colfac[i, 0], colfac[i, 1], rowfac, _node_mode(small, colkind[i]), move)


@njit(**OPTS)
def sweep_corrected(P, Z, mass, invm, zmass, zidx, mtab, stab, mcols, zcol, a, b, cut, zlo, zhi, nz, dt, amass, ring,
                    acc, colkind, dleft, dright, dzero, dbot, dtop, ext_idx, ext_f, colfac, rowfac, cmask, rowmask,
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
        _corrected_column(P, mass, amass, zmass, i, nz, dt, ring[(i - 1) % 3], ring[i % 3], ring[n % 3],
                          dcol, dbot, dtop, colfac[i, 0], colfac[i, 1], rowfac, _node_mode(small, colkind[i]), True)
        j = i - 1
        if zlo <= j < zhi:
            _zone_any(P, Z, zidx, mtab, stab, mcols, zcol, j, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac[j],
                      zrowfac, zplastic[j], True)


@njit(**OPTS)
def accel_columns_small(P, Z, zidx, stab, mcols, zcol, ih2, hh, bufs, invm, a, b, nz, ext_idx, ext_f, ecol, cmask,
                        rowmask, acc, jr0, jr1):
    """:func:`accel_columns` on the small-strain path without stored corner forces: the
    corner forces of zone columns ``i - 1`` and ``i`` computed into ``bufs`` (2, 6, nz)
    from their state and the velocities (none of columns ``a - 1 .. b`` has moved;
    zero for the dummy columns outside ``[jr0, jr1)``)."""
    nk = nz + 1
    p = _first_source(a, nk, ext_idx)
    for i in range(a, b):
        small_forces_or_zero(P, Z, zidx, stab, mcols, zcol, i - 1, nz, ih2, hh, bufs[0], jr0, jr1)
        small_forces_or_zero(P, Z, zidx, stab, mcols, zcol, i, nz, ih2, hh, bufs[1], jr0, jr1)
        p0 = p
        p = _load_column_sources(i, nk, ext_idx, ext_f, p, ecol)
        _accel_column_b(bufs[0], bufs[1], invm[i], nz, ecol, cmask[i, 0], cmask[i, 1], rowmask, acc[i])
        _clear_column_sources(i, nk, ext_idx, p0, p, ecol)


@njit(**OPTS)
def sweep_corrected_small(P, Z, mass, invm, zmass, zidx, stab, mcols, zcol, a, b, cut, zlo, zhi, nz, dt, amass, ring,
                          acc, colkind, dleft, dright, dzero, dbot, dtop, ext_idx, ext_f, colfac, rowfac, cmask,
                          rowmask, ecol, ih2, hh, zcolfac, zrowfac, bufs, jr0, jr1):
    """:func:`sweep_corrected` on the small-strain path without stored corner forces.

    ``a0`` of node column ``n = i + 1`` needs the corner forces of zone columns ``i``
    and ``i + 1`` (the velocities of node columns ``i .. i + 2``, none of which has
    moved yet): zone column ``n``'s forces are computed into the two-column buffer
    ``bufs`` (2, 6, nz) and serve column ``n + 1`` as its west ones, as in
    :func:`.kernels.sweep_small`; the zone updates store no corner force.
    """
    nk = nz + 1
    ring[(a - 1) % 3, :, :] = acc[a - 1]
    ring[a % 3, :, :] = acc[a]
    p = _first_source(a + 1, nk, ext_idx)
    w = 0
    if a + 1 < cut and b > a:
        small_forces_or_zero(P, Z, zidx, stab, mcols, zcol, a, nz, ih2, hh, bufs[w], jr0, jr1)
    for i in range(a, b):
        n = i + 1
        if n >= cut:
            ring[n % 3, :, :] = acc[n]
        else:
            small_forces_or_zero(P, Z, zidx, stab, mcols, zcol, n, nz, ih2, hh, bufs[1 - w], jr0, jr1)
            p0 = p
            p = _load_column_sources(n, nk, ext_idx, ext_f, p, ecol)
            _accel_column_b(bufs[w], bufs[1 - w], invm[n], nz, ecol, cmask[n, 0], cmask[n, 1], rowmask,
                            ring[n % 3])
            _clear_column_sources(n, nk, ext_idx, p0, p, ecol)
            w = 1 - w
        dcol = _select_dashpots(colkind[i], dleft, dright, dzero)
        _corrected_column(P, mass, amass, zmass, i, nz, dt, ring[(i - 1) % 3], ring[i % 3], ring[n % 3],
                          dcol, dbot, dtop, colfac[i, 0], colfac[i, 1], rowfac, _node_mode(True, colkind[i]), True)
        j = i - 1
        if zlo <= j < zhi:
            _zone_column_small(P, Z, zidx, stab, mcols, zcol, j, nz, dt, ih2, hh, zcolfac[j], zrowfac, False)
