"""Corner weights of hexagonal zones: the contacts' weights near a zone's corners fitted
so that a uniform stress loads the grid nodes there as the continuum would.

Why a fit
---------
Under a uniform stress ``sigma`` a contact pulls its grid nodes with ``S sigma n``
(``S`` its length, ``n`` its normal), shared out by its weights ``w_cj``; the void
zones beyond a matching edge would have given node ``j`` the edge integral
``sigma m_j``, ``m_j = int n N_j ds`` over the coupled edge segments at ``j`` (half a
segment's length times its normal, from the automata towards the grid, per segment).
The patch test holds at node ``j`` exactly when

    sum_c w_cj S n_c = m_j.                                                  (1)

Along the edges the two-row windows of :mod:`.row_window` (side edges) and the bilinear
weights (top and bottom edges, to the rows' misfit) satisfy (1); within two grid zones of
a corner they cannot: the windows shrink to stay inside the zone, and the rows' pattern
of slanted contacts, whose ``z`` parts cancel only over two rows, is cut by the
corner (0.2-0.3 of ``S`` off at the corner nodes at ``d = dx``).

The fit
-------
Around each corner of a zone inside the medium, the contacts whose weights reach within
:data:`CORNER_REACH` grid zones of it take new weights on their nodes and the node ring
around them (where a contact may act: :func:`allowed_nodes`), the least change that

* keeps, per contact, ``sum_j w_cj = 1`` (momentum: every contact force once on the
  grid) and ``sum_j w_cj x_j = p_c`` (a linear motion of the grid reaches the contact
  point exactly, so the automata stay exact under a uniform strain), as hard
  constraints, and
* minimises ``sum_j |sum_c w_cj S n_c - m_j|^2`` over the nodes the patch touches (the
  other contacts' shares held fixed).

The weights are used both ways (they carry the grid's motion to the contact and its
force back), so momentum and the power exchanged still hold; some come out negative (to
-0.4 at a re-entrant corner), which costs no stability: the coupling's stiffness on the
grid is ``W^T k W``, positive semi-definite whatever the signs. Corners on the free
surface keep their windows: there the rows carry the load over less than the medium's
extent (their top row ``d (1/2 - sqrt(3)/4)`` short of the surface) and leave the grid's
node a net force that no weights can move (docs/zones.md, "Hexagonal packing in
zones"). On a free vertical side the rows fell half a slanted pair short in every gap
too, and a fit there only spread the net force over more nodes; with the side's end
pairs and contacts stiffened (parmca/mca/surface.py, "The vertical free sides of the
hexagonal packing") the rows carry ``sigma_zz`` over the whole width, and the corners
where a zone's top or bottom edge meets such a side are fitted as the inner ones
(:func:`side_corners`), each stiffened contact's ``S n`` taken with ``1.5 n_z``, what it
carries under the side's uniform state (:func:`fit_directions`).
The grid's corner node is then off by 0.004-0.009 of one contact's force, 0.012-0.026
for a grid zone in hexagonal automata (0.13-0.30 before;
tests/physics/test_coupling_zone_hex_side.py); fixed and roller sides keep their
windows. Corner points of touching zones along a
horizontal stretch of their outline are no corners (two halves of a zone give the one
zone's weights). Every rank computes the same fit from the
case alone. docs/zones.md, "Hexagonal packing in zones", gives the patch test before
and after.
"""
from __future__ import annotations

import numpy as np

from ..geometry import coupled_sides, region_boundaries

#: how far from a corner, in grid zones (Chebyshev distance of any node a contact
#: weights), the contacts take fitted weights
CORNER_REACH = 4
#: the weight of the least-change term beside the patch test's misfit (both in units of
#: ``S``): small, so it only picks one fit among the exact ones
LEAST_CHANGE = 1e-8


def cell_kinds(case, grid_ext, i, k):
    """The kind of grid zones ``(i, k)`` (any integers, also beyond the grid): -1 outside
    the medium, 0 material grid, 1 automata (the region at the zone's centre,
    :meth:`parmca.case.schema.Medium.region_at`)."""
    m, dx = case.medium, case.grid.dx
    x = grid_ext.x_min + (np.asarray(i) + 0.5) * dx
    z = grid_ext.z_min + (np.asarray(k) + 0.5) * dx
    automata = m.region_at(x, z) == m.regions.index("mca")
    inside = (x > m.x_min) & (x < m.x_max) & (z > -m.depth) & (z < 0.0)
    return np.where(inside, automata.astype(np.int64), -1)


def edge_moments(case, grid_ext, i, k, rows_z=None, h=0.0):
    """``m_j`` of (1) at nodes ``(i, k)``, shape ``(n, 2)``: the integral of ``N_j n``
    over the automata's coupled boundary, ``n`` from the automata towards the grid.

    The boundary is the grid's coupled segments (automata on one side, material grid
    on the other), the horizontal ones moved to where the automata end, half a row (``h /
    2``) from the row next to them (``rows_z``: the rows' heights): the contact points of
    a top or bottom edge lie there, the misfit ``e`` off the grid line
    (:mod:`parmca.case.zone_rows`), and no weights that reproduce a linear field can
    put their load on the line itself. Moving a segment by ``e`` adds (or removes) the
    strip between the line and ``line + e``, whose boundary integral is added (its
    sides on the medium's boundary, no coupled boundary, left out; the moved segment's
    load shared between the line's node row and the next one on the grid's side, the
    nodes on the other side being void)."""
    i, k = np.asarray(i), np.asarray(k)
    dx = case.grid.dx
    half = 0.5 * dx
    out = np.zeros((len(i), 2))
    for axis, (di, dk) in ((0, (0, -1)), (0, (0, 0)), (1, (-1, 0)), (1, (0, 0))):
        # the segment from the node down (k - 1) or up (k), between the zones left
        # (i - 1) and right (i) of it; or left (i - 1) or right (i), between the zones
        # below (k - 1) and above (k)
        if axis == 0:
            a, b = cell_kinds(case, grid_ext, i - 1, k + dk), cell_kinds(case, grid_ext, i, k + dk)
        else:
            a, b = cell_kinds(case, grid_ext, i + di, k - 1), cell_kinds(case, grid_ext, i + di, k)
        coupled = (a >= 0) & (b >= 0) & (a != b)
        out[:, axis] += np.where(coupled, np.where(a == 1, half, -half), 0.0)
    if rows_z is None or not len(rows_z):
        return out
    m = case.medium
    rows_z = np.sort(np.asarray(rows_z, dtype=float))
    zj = grid_ext.z_min + k * dx
    xj = grid_ext.x_min + i * dx
    for da in (-1, 0):          # the strip's column: left or right of the node
        col = i + da
        xa = grid_ext.x_min + col * dx
        for dl in (-1, 0, 1):   # its grid line: the node's row or the ones beside
            line = k + dl
            zl = grid_ext.z_min + line * dx
            below, above = cell_kinds(case, grid_ext, col, line - 1), cell_kinds(case, grid_ext, col, line)
            coupled = (below >= 0) & (above >= 0) & (below != above)
            if not coupled.any():
                continue
            auto_below = below == 1
            # the next row inside the automata and where the automata end
            jb = np.clip(np.searchsorted(rows_z, zl) - 1, 0, len(rows_z) - 1)
            ja = np.clip(np.searchsorted(rows_z, zl, side="right"), 0, len(rows_z) - 1)
            end = np.where(auto_below, rows_z[jb] + 0.5 * h, rows_z[ja] - 0.5 * h)
            e = np.where(coupled, end - zl, 0.0)
            sign = np.where(auto_below, 1.0, -1.0)
            # the strip [xa, xa + dx] x [zl, zl + e] (oriented): top minus bottom side
            # (normal z), right minus left side (normal x). The moved segment's load
            # goes on the line's node row and the next one on the grid's side (``g``),
            # linear in z (extrapolated where the automata end short of the line), as
            # the contacts' weights put it: the nodes beyond lie in the void
            g = np.where(auto_below, 1, -1)
            t = e / (g * dx)
            out[:, 1] += sign * half * np.where(k == line, -t, np.where(k == line + g, t, 0.0))
            # the strip's sides, ``int N_j dz`` over [zl, zl + e], likewise on the line's
            # row and the next one on the grid's side
            ints = np.where(k == line, e - e * e / (2 * g * dx), np.where(k == line + g, e * e / (2 * g * dx), 0.0))
            for xs, s in ((xa, -1.0), (xa + dx, 1.0)):
                on_node = np.abs(xs - xj) < 1e-9 * dx
                free = (np.abs(xs - m.x_min) < 1e-9 * dx) | (np.abs(xs - m.x_max) < 1e-9 * dx)
                out[:, 0] += np.where(on_node & ~free, sign * s * ints, 0.0)
    return out


def load_misfit(case, grid_ext, zc) -> np.ndarray:
    """``|sum_c w_cj S n_c - m_j| / S``, the miss of (1) in units of one contact's force,
    at every node of the zones' contacts (``zc``: :class:`parmca.coupling.zone.ZoneContacts`
    of hexagonal automata)."""
    from ..mca.packing import geometry

    d = case.mca.d
    S = geometry(case.mca.packing, d).contact
    loads = np.zeros((len(zc.node_keys), 2))
    np.add.at(loads, zc.nodes.ravel(), (S * zc.weights[:, :, None] * zc.n[:, None, :]).reshape(-1, 2))
    m = edge_moments(case, grid_ext, zc.node_column, zc.node_row, np.unique(zc.z), 0.5 * np.sqrt(3.0) * d)
    return np.abs(loads - m).max(axis=1) / S


def allowed_nodes(case, grid_ext, rects, inner) -> np.ndarray:
    """Where a contact may put weight: the sub-stepped rectangles' nodes (``rects``, less
    ``inner``, :func:`parmca.coupling.zone.substep_rectangles`) that touch material grid;
    bool ``(nx + 1, nz + 1)`` over the grid's nodes."""
    nx, nz = grid_ext.columns, int(grid_ext.items_per_column)
    ok = np.zeros((nx + 1, nz + 1), bool)
    for j, (i0, i1, k0, k1) in enumerate(rects):
        box = np.zeros_like(ok)
        box[i0:i1, k0:k1] = True
        if inner is not None and inner[j] is not None:
            a, b, c, e = inner[j]
            box[a:b, c:e] = False
        ok |= box
    ii, kk = np.nonzero(ok)
    material = np.zeros(len(ii), bool)
    for di in (-1, 0):
        for dk in (-1, 0):
            material |= cell_kinds(case, grid_ext, ii + di, kk + dk) == 0
    ok[ii[~material], kk[~material]] = False
    return ok


def inner_corners(case, grid_ext) -> np.ndarray:
    """Where the side windows end inside the medium, ``(n, 2)``: the zones' corner points
    whose four grid zones all lie in the medium and are a corner of the automata's
    outline (one or three of automata, or two diagonal) or a point of a vertical edge
    where two zones meet (each zone's windows stop at its own ends). Where touching
    zones meet along a horizontal stretch their corner points are none."""
    m, dx = case.medium, case.grid.dx
    pts = np.unique(np.array([(x, z) for zn in m.zones for x in (zn.x_min, zn.x_max) for z in (zn.z_min, zn.z_max)],
                             dtype=float).reshape(-1, 2), axis=0)
    i = np.round((pts[:, 0] - grid_ext.x_min) / dx).astype(np.int64)
    k = np.round((pts[:, 1] - grid_ext.z_min) / dx).astype(np.int64)
    kinds = np.stack([cell_kinds(case, grid_ext, i + di, k + dk) for di, dk in ((-1, -1), (0, -1), (-1, 0), (0, 0))])
    inside = np.all(kinds >= 0, axis=0)
    count = np.sum(kinds == 1, axis=0)
    diagonal = (count == 2) & (kinds[0] == kinds[3])
    # a vertical stretch where two zones meet: the side windows stop at each zone's end
    vertical = (count == 2) & (kinds[0] == kinds[2])
    corner = inside & ((count == 1) | (count == 3) | diagonal | vertical)
    # a zone's edge on a free side whose end pairs and contacts are stiffened
    # (parmca/mca/surface.py): the rows carry sigma_zz over the whole width there, so
    # the fit has its target
    on = side_corners(case, kinds)
    return pts[corner | on]


def side_corners(case, kinds) -> np.ndarray:
    """Which corner points (``kinds`` of their four grid zones, lower left, lower right,
    upper left, upper right, :func:`cell_kinds`) are where a zone's top or bottom edge
    meets a free vertical side of hexagonal automata with stiffened end pairs
    (:func:`parmca.mca.surface.free_columns`, ``mca.surface_correction``)."""
    from ..mca.surface import free_columns

    if case.mca.packing != "hex" or not case.mca.surface_correction:
        return np.zeros(kinds.shape[1], bool)
    # a two-column lattice's free columns: 0 when the left side is free, 1 the right
    free = free_columns("hex", 2, region_boundaries(case, "mca"), coupled_sides(case, "mca"))
    left = (kinds[0] < 0) & (kinds[2] < 0) & (kinds[1] >= 0) & (kinds[3] >= 0) & (0 in free)
    right = (kinds[1] < 0) & (kinds[3] < 0) & (kinds[0] >= 0) & (kinds[2] >= 0) & (1 in free)
    one_each = (np.sum(kinds == 1, axis=0) == 1) & (np.sum(kinds == 0, axis=0) == 1)
    return (left | right) & one_each


def _patches(near):
    """Groups of corners whose contact sets share a contact (``near``: bool (corners,
    contacts)), merged, as arrays of contact numbers."""
    groups = [set(np.flatnonzero(row).tolist()) for row in near if row.any()]
    merged = []
    for g in groups:
        for h in [h for h in merged if h & g]:
            merged.remove(h)
            g |= h
        merged.append(g)
    return [np.array(sorted(g), dtype=np.int64) for g in merged]


def fit_directions(case, mca_ext, gid, n):
    """The contacts' ``S n`` of the corner fit (module docstring) in units of ``S``:
    ``n``, but an end contact of a hexagonal free side (:func:`parmca.mca.surface.side_slots`)
    carries ``1.5 sigma_zz n_z`` (its springs' extra, parmca/mca/surface.py), so its
    vertical part is 1.5 times ``n_z`` (the side leaves ``sigma_xx`` zero)."""
    from ..mca.surface import SIDE_ZZ_FACTOR, side_slots, slot_index

    if not case.mca.surface_correction:
        return n
    side = side_slots(case.mca.packing, int(mca_ext.columns), int(round(mca_ext.items_per_column)), gid,
                      slot_index(case.mca.packing, n), region_boundaries(case, "mca"), coupled_sides(case, "mca"))
    if not side.any():
        return n
    out = n.copy()
    out[side, 1] *= SIDE_ZZ_FACTOR
    return out


def fit_corner_weights(case, grid_ext, weights, keys, n, S, rects, inner, rows_z, h):
    """The contacts' weights with those near the inner corners fitted (module docstring).

    Parameters
    ----------
    weights, keys : (nc, w)
        Every contact's weights and global node keys ``i (nz + 1) + k`` (zero weights on
        repeated keys pad a row).
    n : (nc, 2)
        The contacts' normals.
    S : float
        The contact length.
    rects, inner
        The sub-stepped node rectangles and their whole-step insides.
    rows_z, h
        The heights of the automata's rows next to the edges, and the rows' spacing.

    Returns
    -------
    weights, keys : (nc, w')
        As given but near the corners (``w' >= w``: the widest fitted contact's node count).
    """
    corners = inner_corners(case, grid_ext)
    if not len(corners):
        return weights, keys
    dx, nz = case.grid.dx, int(grid_ext.items_per_column)
    ci, ck = keys // (nz + 1), keys % (nz + 1)
    xj, zj = grid_ext.x_min + ci * dx, grid_ext.z_min + ck * dx
    used = weights != 0.0
    reach = CORNER_REACH * dx * (1.0 + 1e-9)
    near = np.array([np.any(used & (np.maximum(np.abs(xj - cx), np.abs(zj - cz)) <= reach), axis=1)
                     for cx, cz in corners])
    ok = allowed_nodes(case, grid_ext, rects, inner)
    fitted = {}
    for patch in _patches(near):
        fitted.update(_fit_patch(case, grid_ext, weights, keys, n, S, patch, ok, rows_z, h))
    if not fitted:
        return weights, keys
    width = max(weights.shape[1], max(len(k) for k, _ in fitted.values()))
    out_w = np.zeros((len(weights), width))
    out_k = np.repeat(keys[:, :1], width, axis=1)
    out_w[:, :weights.shape[1]] = weights
    out_k[:, :keys.shape[1]] = keys
    for c, (kc, wc) in fitted.items():
        out_w[c] = 0.0
        out_k[c] = kc[0]
        out_w[c, :len(kc)] = wc
        out_k[c, :len(kc)] = kc
    return np.ascontiguousarray(out_w), np.ascontiguousarray(out_k)


def _fit_patch(case, grid_ext, weights, keys, n, S, patch, ok, rows_z, h):
    """The fitted weights of the contacts ``patch``: ``{contact: (node keys, weights)}``."""
    dx, nz = case.grid.dx, int(grid_ext.items_per_column)
    nk = nz + 1
    # each contact's candidate nodes: the allowed ones in the box one node around those
    # it weights now (these included)
    var_c, var_k = [], []
    for c in patch:
        cur = keys[c][weights[c] != 0.0]
        i, k = cur // nk, cur % nk
        bi, bk = np.meshgrid(np.arange(i.min() - 1, i.max() + 2), np.arange(k.min() - 1, k.max() + 2), indexing="ij")
        bi, bk = bi.ravel(), bk.ravel()
        inside = (bi >= 0) & (bi < ok.shape[0]) & (bk >= 0) & (bk < ok.shape[1])
        bi, bk = bi[inside], bk[inside]
        cand = np.union1d((bi * nk + bk)[ok[bi, bk]], cur)
        var_c.append(np.full(len(cand), c))
        var_k.append(cand)
    var_c, var_k = np.concatenate(var_c), np.concatenate(var_k)
    nv = len(var_c)
    # the current weights on the candidates (repeated keys summed), the contact points
    v0 = np.array([weights[c][keys[c] == key].sum() for c, key in zip(var_c, var_k)])
    xv, zv = grid_ext.x_min + (var_k // nk) * dx, grid_ext.z_min + (var_k % nk) * dx
    row = np.searchsorted(patch, var_c)
    px = np.bincount(row, v0 * xv, len(patch))
    pz = np.bincount(row, v0 * zv, len(patch))
    # the nodes of the patch and the other contacts' shares on them
    nodes = np.unique(var_k)
    others = np.ones(len(weights), bool)
    others[patch] = False
    ko, wo = keys[others].ravel(), weights[others].ravel()
    no = np.repeat(n[others], keys.shape[1], axis=0)
    pos = np.clip(np.searchsorted(nodes, ko), 0, len(nodes) - 1)
    hit = (nodes[pos] == ko) & (wo != 0.0)
    fixed = np.zeros((len(nodes), 2))
    np.add.at(fixed, pos[hit], S * wo[hit, None] * no[hit])
    target = (edge_moments(case, grid_ext, nodes // nk, nodes % nk, rows_z, h) - fixed) / S
    jn = np.searchsorted(nodes, var_k)
    A = np.zeros((2 * len(nodes), nv))
    A[2 * jn, np.arange(nv)] = n[var_c, 0]
    A[2 * jn + 1, np.arange(nv)] = n[var_c, 1]
    C = np.zeros((3 * len(patch), nv))
    C[3 * row, np.arange(nv)] = 1.0
    C[3 * row + 1, np.arange(nv)] = (xv - px[row]) / dx
    C[3 * row + 2, np.arange(nv)] = (zv - pz[row]) / dx
    e = np.zeros(3 * len(patch))
    e[0::3] = 1.0
    H = A.T @ A + LEAST_CHANGE * np.eye(nv)
    kkt = np.block([[H, C.T], [C, np.zeros((len(C), len(C)))]])
    rhs = np.concatenate([A.T @ target.ravel() + LEAST_CHANGE * v0, e])
    try:
        v = np.linalg.solve(kkt, rhs)[:nv]
    except np.linalg.LinAlgError:  # a contact's candidates that fix it twice over
        v = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:nv]
    if np.abs(C @ v - e).max() > 1e-9:
        raise RuntimeError("internal: the corner weights of a hexagonal zone lost their sum or their linear exactness")
    out = {}
    for c in patch:
        sel = var_c == c
        keep = np.abs(v[sel]) > 1e-14
        out[int(c)] = (var_k[sel][keep], v[sel][keep])
    return out
