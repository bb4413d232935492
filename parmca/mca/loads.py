"""Loads and damping of the automata: line-load sources, plane waves, pressurised cavities,
prescribed-velocity groups and the absorbing boundaries (the sponge and Lysmer dashpots; the
grid's strip, :attr:`MCASpec.strip`, is applied by the solver).

Sources and plane waves are tabulated once per run on global ids (the same on any
number of ranks); :func:`local_loads` maps them to the owned automata after each
neighbour search, and :func:`source_terms` evaluates them at a time as (index, value)
lists in the order in which the solver adds them.
"""
from __future__ import annotations

import math

import numpy as np

from .packing import centre
from ..loads import Cavity, Force, PlaneWave
from .spec import MCASpec
from .surface import correctable_sides


def damping_rates(spec: MCASpec, geo, ncols, nrows, x, z, col, row, rho, vp, vs, mass):
    """Damping rates (n, 3) (1/s; vx, vz, omega): sponge strip + Lysmer dashpots on the
    boundary layer.

    Sponge: ``eta = eta_max ((W - s)/W)^2`` for a centre at distance ``s < W`` from an
    absorbing edge, ``eta_max = 3 vp ln(1/R) / W`` (round-trip amplitude
    ``exp(-eta_max W / (3 vp)) = R`` at normal incidence). Dashpots (Lysmer &
    Kuhlemeyer 1969): the outermost layer gets ``rho vp L / m`` normal and
    ``rho vs L / m`` tangential to the side (L = boundary length the automaton
    represents). With ``spec.strip`` (the grid's strip, which the hybrid model gives the
    automata of every case unless ``boundaries.mca_absorbing = "sponge"``) there is no
    sponge: the solver applies the strip's factors (:class:`MCASpec`).
    """
    sp, g = spec, geo
    eta = np.zeros((x.size, 3))
    W = sp.absorbing_width
    R = sp.absorbing_reflection
    dist = {"left": x - sp.x0, "right": sp.x1 - x, "top": sp.z1 - z, "bottom": z - sp.z0}
    layer = {"left": col == 0, "right": col == ncols - 1, "top": row == 0, "bottom": row == nrows - 1}
    for side in ("left", "right", "top", "bottom"):
        if sp.boundary(side) != "absorbing":
            continue
        if W > 0 and sp.strip is None:
            s = np.clip(dist[side], 0.0, None)
            prof = np.where(s < W, ((W - s) / W) ** 2, 0.0)
            e = prof * 3.0 * vp * math.log(1.0 / R) / W
            eta += e[:, None]
        L = g.side_length_z if side in ("left", "right") else g.side_length_x
        sel = layer[side]
        normal = 0 if side in ("left", "right") else 1
        eta[sel, normal] += (rho * vp * L / mass)[sel]
        eta[sel, 1 - normal] += (rho * vs * L / mass)[sel]
    return eta


def strip_factors(spec: MCASpec, x, z):
    """The factors per step of ``spec.strip`` at points ``(x, z)``, checked."""
    x = np.asarray(x, dtype=float)
    f = np.asarray(spec.strip(x, np.asarray(z, dtype=float)), dtype=float)
    if f.shape != x.shape or not np.all((f > 0) & (f <= 1)):
        raise ValueError("MCASpec.strip must give one factor 0 < f <= 1 per point")
    return f


def _row_of(spec: MCASpec, geo, nrows, zq):
    """The row whose centres lie nearest to depth ``zq``."""
    k = int(round((spec.z1 - 0.5 * spec.d - zq) / geo.row_spacing))
    return min(max(k, 0), nrows - 1)


def _row_centres(spec: MCASpec, ncols, nrows, k):
    """Global ids and x of the centres of row ``k``."""
    i = np.arange(ncols)
    x, _ = centre(spec.packing, spec.d, spec.x0, spec.z1, i, k)
    return i * nrows + k, x


#: shares of the three top rows of an extrapolated surface load
#: (``MCASpec.surface_load = "extrapolated"``): the quadratic extrapolation of their
#: centres, one row spacing apart, to the material surface half a row spacing above the first
SURFACE_LOAD_ROWS = (15.0 / 8.0, -5.0 / 4.0, 3.0 / 8.0)
#: its spread ``a`` along each row, ``(1 - 2a, a, a)`` at ``0, -d, +d``: fitted with the
#: modal analysis (:func:`parmca.mca.dispersion.surface_response`) so that the Rayleigh
#: wave's vertical response is within 1 % up to 11.5 automata per wavelength
#: (docs/mca-dispersion.md, section 6)
SURFACE_LOAD_SPREAD = {"square": 0.2, "hex": 0.3}


def source_weights(spec: MCASpec, geo, ncols, nrows, f: Force):
    """Global ids and weights (summing to 1) of the automata that carry a line load:
    the row nearest to its depth, a hat of half-width ``max(width/2, d)`` along x (the
    nearest automaton alone when no centre lies under the hat). With
    ``spec.surface_load = "extrapolated"`` a load on the top row is put on the three top
    rows (:data:`SURFACE_LOAD_ROWS`, spread along each by :data:`SURFACE_LOAD_SPREAD`:
    the hats at ``x, x - d, x + d`` with those shares; some weights are negative) when the
    top is a free surface (free or absorbing, not a matching line: :mod:`.surface`)."""
    k = _row_of(spec, geo, nrows, f.z)
    if spec.surface_load == "extrapolated" and k == 0 and "top" in correctable_sides(spec.boundaries,
                                                                                      spec.coupled_sides):
        if nrows < 3:
            raise ValueError(f"MCASpec.surface_load = 'extrapolated' needs at least 3 rows of automata; "
                             f"the region has {nrows}")
        a = SURFACE_LOAD_SPREAD[spec.packing]
        acc = {}
        for r, wr in enumerate(SURFACE_LOAD_ROWS):
            for dx, wx in ((0.0, 1.0 - 2.0 * a), (-spec.d, a), (spec.d, a)):
                g, w = _row_weights(spec, ncols, nrows, r, f.x + dx, f.width)
                for gi, wi in zip(g.tolist(), w.tolist()):
                    acc[gi] = acc.get(gi, 0.0) + wr * wx * wi
        gids = np.array(sorted(acc), np.int64)
        w = np.array([acc[g] for g in gids.tolist()])
        keep = w != 0.0
        return gids[keep], w[keep]
    return _row_weights(spec, ncols, nrows, k, f.x, f.width)


def _row_weights(spec: MCASpec, ncols, nrows, k, xf, width):
    """Global ids and weights (summing to 1) of a hat of half-width ``max(width/2, d)``
    at ``xf`` on row ``k`` (the nearest automaton alone when no centre lies under it)."""
    gids, x = _row_centres(spec, ncols, nrows, k)
    if spec.present is not None:
        # the row's sites that hold an automaton (MCASpec.present)
        _, zr = centre(spec.packing, spec.d, spec.x0, spec.z1, np.arange(ncols), k)
        keep = np.asarray(spec.present(x, zr), dtype=bool)
        gids, x = gids[keep], x[keep]
    h = max(0.5 * width, spec.d)
    w = np.clip(1.0 - np.abs(x - xf) / h, 0.0, None)
    if w.sum() == 0:
        w[np.argmin(np.abs(x - xf))] = 1.0
    w = w / w.sum()
    keep = w > 0
    return gids[keep], w[keep]


def plane_wave_weights(spec: MCASpec, geo, ncols, nrows, pw: PlaneWave):
    """Global ids of the automata a plane wave's traction acts on, the boundary length
    each carries (m) and the unit direction of the traction.

    The side's outer layer, each automaton with its boundary length; with
    ``spec.surface_load = "extrapolated"`` on square packing the three outer layers, with
    the shares :data:`SURFACE_LOAD_ROWS` of that length (the quadratic extrapolation of
    their centres to the side; the total is the layer's). With :attr:`MCASpec.present`
    (zones sharing a packing) only the lines across the side whose outer site holds an
    automaton: the zones that touch the side (their three outer layers held there,
    counting the zones they touch, :func:`parmca.case.zones.check_case_zones`), whose
    stretch of the side the grid then leaves to them.
    """
    g = geo

    def layer(j):
        """Global ids and boundary lengths of the ``j``-th layer in from the side, in the
        same order along the side for every ``j``."""
        if pw.side in ("top", "bottom"):
            ids, _ = _row_centres(spec, ncols, nrows, j if pw.side == "top" else nrows - 1 - j)
            return ids, np.full(ids.size, g.side_length_x)
        c = j if pw.side == "left" else ncols - 1 - j
        return c * nrows + np.arange(nrows), np.full(nrows, g.side_length_z)

    shares = (1.0,)
    if spec.surface_load == "extrapolated" and spec.packing == "square":
        n = nrows if pw.side in ("top", "bottom") else ncols
        if n < 3:
            raise ValueError(f"MCASpec.surface_load = 'extrapolated' needs at least 3 layers of automata "
                             f"along the {pw.side} side of a plane wave; the region has {n}")
        shares = SURFACE_LOAD_ROWS
    parts = [layer(j) for j in range(len(shares))]
    keep = np.ones(parts[0][0].size, dtype=bool)
    if spec.present is not None:
        # the lines across the side whose outer site is held (a zone on the side)
        ids = parts[0][0]
        xc, zc = centre(spec.packing, spec.d, spec.x0, spec.z1, ids // nrows, ids % nrows)
        keep = np.asarray(spec.present(xc, zc), dtype=bool)
    gids = np.concatenate([p[0][keep] for p in parts])
    L = np.concatenate([w * p[1][keep] for w, p in zip(shares, parts)])
    return gids, L, pw.direction()


def cavity_wall(spec: MCASpec, geo, ncols, nrows, cav: Cavity):
    """Global ids of the automata on a cavity's wall and the vector ``sum L n`` (m) of each
    (its pressure force per pascal).

    The wall is made of the faces between a held lattice site outside the hole and a
    linked lattice neighbour inside it (distance ``d``): each face has its cell's contact
    length ``L`` (:attr:`PackingGeometry.contact`) and the unit normal ``n`` from the
    hole's site to the automaton. Those faces are the boundary of the union of the hole's
    cells, so ``sum L n`` over the wall is zero (to round-off): a uniform pressure puts no
    net force on the medium, and momentum stays what the other loads make it. The
    vectors stay those of the initial lattice (the wall's faces are not rotated with the
    automata; the pressure of a blast acts while the wall's motion is small).
    """
    d = spec.d
    reach = cav.radius + 2.0 * d
    i0 = max(int(math.floor((cav.x - reach - spec.x0) / d)), 0)
    i1 = min(int(math.ceil((cav.x + reach - spec.x0) / d)), ncols - 1)
    k0 = max(int(math.floor((spec.z1 - (cav.z + reach)) / geo.row_spacing)), 0)
    k1 = min(int(math.ceil((spec.z1 - (cav.z - reach)) / geo.row_spacing)), nrows - 1)
    I, Kr = np.meshgrid(np.arange(i0, i1 + 1), np.arange(k0, k1 + 1), indexing="ij")
    I, Kr = I.ravel(), Kr.ravel()
    x, z = centre(spec.packing, d, spec.x0, spec.z1, I, Kr)
    rr = np.hypot(x - cav.x, z - cav.z)
    hole = cav.contains(x, z)
    held = ~hole if spec.present is None else (~hole & np.asarray(spec.present(x, z), dtype=bool))
    # the wall's candidates and the hole's outer sites: within one neighbour distance
    wall = np.flatnonzero(held & (rr < cav.radius + 1.01 * d))
    rim = np.flatnonzero(hole & (rr > cav.radius - 1.01 * d))
    dx = x[wall][:, None] - x[rim][None, :]
    dz = z[wall][:, None] - z[rim][None, :]
    linked = np.abs(np.hypot(dx, dz) - d) < 1e-6 * d
    vec = np.column_stack([(linked * dx).sum(axis=1), (linked * dz).sum(axis=1)]) * (geo.contact / d)
    on = linked.any(axis=1)
    gids = (I[wall] * nrows + Kr[wall])[on]
    o = np.argsort(gids, kind="stable")
    return gids[o].astype(np.int64), np.ascontiguousarray(vec[on][o])


def local_loads(lookup, n_own, sources, plane, walls=()):
    """The sources', plane waves' and cavity walls' tables restricted to the owned
    automata, with local indices (``lookup``: gid -> local index or -1)."""
    src_local = []
    for gids, w in sources:
        li = lookup(gids)
        ok = (li >= 0) & (li < n_own)
        src_local.append((li[ok], w[ok]))
    plane_local = []
    for gids, L, direction in plane:
        li = lookup(gids)
        ok = (li >= 0) & (li < n_own)
        plane_local.append((li[ok], L[ok], direction))
    wall_local = []
    for gids, vec in walls:
        li = lookup(gids)
        ok = (li >= 0) & (li < n_own)
        wall_local.append((li[ok], vec[ok]))
    return src_local, plane_local, wall_local


def source_terms(forces, src_local, plane_waves, plane_local, t, cavities=(), wall_local=()):
    """The source forces at ``t`` as (index, value) lists for
    :func:`.fused_kernels.advance_automata` and :meth:`MCASolver.compute_forces`.

    A stable sort by automaton keeps, for each automaton, the order of the sources
    (Force sources, then plane waves, then cavities), in which both add them. A few
    entries per source: the Python loop is over sources, not automata.
    """
    idx, val = [], []
    for f, (li, w) in zip(forces, src_local):
        if li.size:
            amp = f.magnitude * float(f.stf(t))
            idx.append(li)
            val.append(np.column_stack([amp * f.direction[0] * w, amp * f.direction[1] * w]))
    for pw, (li, L, direction) in zip(plane_waves, plane_local):
        if li.size:
            amp = pw.magnitude * float(pw.stf(t))
            idx.append(li)
            val.append(np.column_stack([amp * direction[0] * L, amp * direction[1] * L]))
    for cav, (li, vec) in zip(cavities, wall_local):
        if li.size:
            idx.append(li)
            val.append(cav.magnitude * float(cav.stf(t)) * vec)
    if not idx:
        return np.zeros(0, np.int64), np.zeros((0, 2))
    idx = np.concatenate(idx).astype(np.int64)
    val = np.concatenate(val)
    o = np.argsort(idx, kind="stable")
    return np.ascontiguousarray(idx[o]), np.ascontiguousarray(val[o])


def applied_source_force(forces, sources, plane_waves, plane, t, cavities=(), walls=()):
    """Total force (N/m) applied at ``t`` by each Force, then each PlaneWave, then each
    Cavity (zero but for round-off), (nsrc, 2)."""
    out = []
    for f, (gids, w) in zip(forces, sources):
        out.append(f.magnitude * float(f.stf(t)) * np.asarray(f.direction, float) * w.sum())
    for pw, (gids, L, direction) in zip(plane_waves, plane):
        out.append(pw.magnitude * float(pw.stf(t)) * L.sum() * np.asarray(direction, float))
    for cav, (gids, vec) in zip(cavities, walls):
        out.append(cav.magnitude * float(cav.stf(t)) * vec.sum(axis=0))
    return np.array(out, dtype=float).reshape(-1, 2)


def group_velocities(groups, t):
    """Velocities (ngroups, 2) of the prescribed-velocity groups at ``t`` (group 0, the
    free automata, and group 1, the fixed ones, have zero)."""
    gv = np.zeros((len(groups), 2))
    for k, grp in enumerate(groups):
        if grp is None:
            continue
        (vx, vz), ramp = grp
        f = ramp(t) if ramp is not None else 1.0
        gv[k] = (vx * f, vz * f)
    return gv
