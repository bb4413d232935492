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
    :func:`parmca.grid.zone_kernels._zone_column`).  The fused small-strain step
    (:func:`sweep_small`, :func:`.mass_kernels.sweep_corrected_small`) neither writes
    nor reads rows 4-9: its node pass computes them from rows 0-3 and 10-11.
``P`` and ``Z`` are float64, or float32 with ``GridSpec.precision = "single"``: the
kernels widen each value they load (``np.float64(...)``), so the arithmetic is float64
in both and the float32 state is rounded once per store.
``zidx`` : (nzc, nz) small unsigned integers into ``mtab`` (nmat, 6) = ``(K, G, Y,
    rho0, c_p, K_hg)``: one byte per zone instead of 48.  The loops read the material
    as rows ``mcols[zcol[j]]`` (1 + nc, 6, nz): stored for a rank's most common zone
    columns (all of them in a uniform or layered model), gathered once per column and
    step into the scratch ``mcols[0]`` for the others (:func:`.zone_kernels._material`).

Zone ``j`` has the node columns ``j`` and ``j + 1`` and rows ``k``, ``k + 1``; its
corners are numbered counter-clockwise ``n0 = (j, k)``, ``n1 = (j+1, k)``,
``n2 = (j+1, k+1)``, ``n3 = (j, k+1)``.

A node gathers the contributions of its (up to) four zones in the fixed order
``((SW + SE) + (NW + NE)) + external``; the Lysmer dashpots enter the velocity update,
centred in time.  That order does not depend on the decomposition, so results are
bit-for-bit identical for any number of ranks (no fastmath: :mod:`.jit`).

The kernels live by job: :mod:`.node_kernels` (nodes), :mod:`.zone_kernels` (zones),
:mod:`.mass_kernels` (the corrected mass); this module holds the fused sweep over both
and the diagnostics, and is the one namespace the solver calls (``K.name``).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .jit import OPTS
# the kernels the solver calls, by module (the fused sweep below uses the private pieces)
from .mass_kernels import (accel_columns, accel_columns_small, accel_from_force, corrected_update, sweep_corrected,
                           sweep_corrected_small)
from .node_kernels import (_clear_column_sources, _first_source, _load_column_sources, _node_column, _node_column_b,
                           _node_mode, _select_dashpots, advance_position, advance_velocity, node_forces,
                           node_forces_rows, side_forces)
from .zone_kernels import (_zone_any, _zone_column_small, small_corner_forces_columns, small_forces_or_zero,
                           zone_pass)

__all__ = ["accel_columns", "accel_columns_small", "accel_from_force", "advance_position", "advance_velocity",
           "corrected_update", "mass_difference_energy", "min_transit_time", "node_forces", "node_forces_rows",
           "side_forces", "small_corner_forces_columns", "strain_energy", "sum_sources", "sweep", "sweep_corrected",
           "sweep_corrected_small", "sweep_small", "zone_area", "zone_fields", "zone_pass"]


@njit(**OPTS)
def sweep(P, Z, mass, invm, zidx, mtab, stab, mcols, zcol, a, b, zlo, zhi, nz, dt, colkind, dleft, dright, dzero, dbot,
          dtop, ext_idx, ext_f, colfac, rowfac, ecol, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac, zrowfac, zplastic):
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
            _zone_any(P, Z, zidx, mtab, stab, mcols, zcol, j, nz, dt, v0, c0sq, c1, kappa4, ih2, hh, small, zcolfac[j],
                      zrowfac, zplastic[j], True)


@njit(**OPTS)
def sweep_small(P, Z, mass, invm, zidx, stab, mcols, zcol, a, b, zlo, zhi, nz, dt, colkind, dleft, dright, dzero, dbot,
                dtop, ext_idx, ext_f, colfac, rowfac, ecol, ih2, hh, zcolfac, zrowfac, bufs, w0, west_given, elast,
                east_given, jr0, jr1):
    """:func:`sweep` on the small-strain path without stored corner forces.

    Node column ``i`` needs the corner forces of zone columns ``i - 1`` and ``i`` at
    ``t_n``, which are functions of their state and of the velocities at n-1/2 of node
    columns ``i - 1 .. i + 1`` (:func:`.zone_kernels.small_corner_forces`); column
    ``i - 1`` has already moved on to n+1/2, so each column's east zone column is
    computed into the two-column buffer ``bufs`` (2, 6, nz) before the column moves and
    serves the next column as its west one.  ``bufs[w0]`` is the west column of the
    first node column ``a`` (``w0`` 0 or 1): computed here unless ``west_given``; ``elast`` is the east
    column of the last node column ``b - 1`` if ``east_given`` (both for columns whose
    neighbour moved in an earlier call).  Zone columns outside ``[jr0, jr1)``, the
    rank's updated ones, are the inert dummies beyond the edges: zero forces.  The zone updates store no corner force, so
    the step reads and writes 6 zone rows fewer than :func:`sweep`, with the same bits
    (the forces are the expressions the update would have stored, rounded to the
    dtype of ``bufs``, that of ``Z``).
    """
    nk = nz + 1
    p = _first_source(a, nk, ext_idx)
    w = w0
    if not west_given and b > a:
        small_forces_or_zero(P, Z, zidx, stab, mcols, zcol, a - 1, nz, ih2, hh, bufs[w], jr0, jr1)
    for i in range(a, b):
        if east_given and i == b - 1:
            E = elast
        else:
            small_forces_or_zero(P, Z, zidx, stab, mcols, zcol, i, nz, ih2, hh, bufs[1 - w], jr0, jr1)
            E = bufs[1 - w]
        p0 = p
        p = _load_column_sources(i, nk, ext_idx, ext_f, p, ecol)
        dcol = _select_dashpots(colkind[i], dleft, dright, dzero)
        _node_column_b(P, bufs[w], E, mass, invm, i, nz, dt, ecol, dcol, dbot, dtop, colfac[i, 0], colfac[i, 1],
                       rowfac, _node_mode(True, colkind[i]))
        _clear_column_sources(i, nk, ext_idx, p0, p, ecol)
        j = i - 1
        if zlo <= j < zhi:
            _zone_column_small(P, Z, zidx, stab, mcols, zcol, j, nz, dt, ih2, hh, zcolfac[j], zrowfac, False)
        w = 1 - w


# -- diagnostics -----------------------------------------------------------------------
@njit(**OPTS)
def zone_area(P, j, k):
    """Area (m^2 per unit thickness) of zone (j, k)."""
    ex02 = P[j, 0, k] - P[j + 1, 0, k + 1]
    ex13 = P[j + 1, 0, k] - P[j, 0, k + 1]
    ez02 = P[j, 1, k] - P[j + 1, 1, k + 1]
    ez13 = P[j + 1, 1, k] - P[j, 1, k + 1]
    return 0.5 * ez13 * ex02 - 0.5 * ez02 * ex13


@njit(**OPTS)
def strain_energy(P, Z, zidx, mtab, j0, j1, nz):
    """Sum over zones of ``A (S:S / (4 G) + P^2 / (2 K))`` (J/m)."""
    e = 0.0
    for j in range(j0, j1):
        for k in range(nz):
            a = zone_area(P, j, k)
            p = np.float64(Z[j, 3, k])
            sxx = np.float64(Z[j, 0, k])
            szz = np.float64(Z[j, 1, k])
            sxz = np.float64(Z[j, 2, k])
            syy = -(sxx + szz)
            ss = sxx * sxx + szz * szz + syy * syy + 2.0 * sxz * sxz
            m = zidx[j, k]
            g = mtab[m, 1]
            # a void zone (an automata zone's hole) has neither stiffness nor stress
            w = p * p / (2.0 * mtab[m, 0]) if mtab[m, 0] > 0.0 else 0.0
            if g > 0.0:
                w += ss / (4.0 * g)
            e += a * w
            khg = mtab[m, 5]
            if khg > 0.0:  # elastic hourglass energy Q_s^2 / (2 K_hg)
                qx = np.float64(Z[j, 10, k])
                qz = np.float64(Z[j, 11, k])
                e += (qx * qx + qz * qz) / (2.0 * khg)
    return e


@njit(**OPTS)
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
                v0 = np.float64(P[j, c, k])
                v1 = np.float64(P[j + 1, c, k])
                v2 = np.float64(P[j + 1, c, k + 1])
                v3 = np.float64(P[j, c, k + 1])
                w += 2.0 * ((v0 - v1) ** 2 + (v1 - v2) ** 2 + (v2 - v3) ** 2 + (v3 - v0) ** 2)
                w += (v0 - v2) ** 2 + (v1 - v3) ** 2
            e += zmass[j, k + 1] * w
    return e / 36.0


@njit(**OPTS)
def zone_fields(Z, j0, j1, nz, pressure, von_mises):
    """Pressure P (Pa, without q) and von Mises stress sqrt(3 J2) of zone columns j0..j1."""
    for j in range(j0, j1):
        for k in range(nz):
            pressure[j - j0, k] = Z[j, 3, k]
            sxx = np.float64(Z[j, 0, k])
            szz = np.float64(Z[j, 1, k])
            sxz = np.float64(Z[j, 2, k])
            syy = -(sxx + szz)
            von_mises[j - j0, k] = np.sqrt(1.5 * (sxx * sxx + szz * szz + syy * syy + 2.0 * sxz * sxz))


@njit(**OPTS)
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


@njit(**OPTS)
def sum_sources(amps, weights, out):
    """``out[n] = sum_s amps[s] * weights[s, n]`` in source order (weights (ns, n, 2))."""
    out[:, :] = 0.0
    for s in range(weights.shape[0]):
        a = amps[s]
        for n in range(weights.shape[1]):
            out[n, 0] += a * weights[s, n, 0]
            out[n, 1] += a * weights[s, n, 1]
