"""An automata zone inside the grid, or a grid zone inside automata: the four edges of a
rectangle as matching lines.

Geometry
--------
With ``medium.stacking = "zones"`` the grid covers the whole medium and the automata
fill a rectangle ``[[medium.zones]]`` whose edges lie on grid lines. The grid's zones
inside the rectangle are void (:attr:`parmca.grid.GridSpec.void`: no mass, no
stiffness), so no material is counted twice; the grid nodes on the rectangle's edge
carry the mass of the grid zones outside it, and the nodes strictly inside stay at rest
and are written as NaN. Edges of the rectangle on a side of the medium are that side
(the automata take its boundary condition; on an absorbing side they continue the grid's
damping strip, :attr:`parmca.mca.MCASpec.strip`, and the grid's dashpots and plane-wave
tractions leave the zone's stretch of the side to them); the others are matching lines.

Several zones (any number of ``[[medium.zones]]``, at least one grid zone apart, or
touching: "Touching zones" and "Touching grid zones" in docs/zone-edges.md) share one packing over their bounding box whose sites
outside the zones hold no automaton (:attr:`parmca.mca.MCASpec.present`; docs/zones.md
says why one packing rather than a region per zone). An automaton's missing pairs are
the directions whose partner site lies in no zone (and inside the medium): that site
lies in material grid. For zones a grid zone apart or more that is each zone coupled as
it would be alone. One
:class:`ZoneCoupling` holds the contacts of all zones, so the exchange below is one
exchange of forces and one of velocities per step between each pair of partners,
whatever the number of zones.

Zones may span the medium: a layer across it (two matching edges), a zone with one
matching edge beside other zones (one such zone alone is the line layout and runs
through :mod:`parmca.coupling.line` or :mod:`parmca.coupling.horizontal`,
:func:`parmca.case.zones.spanning_layout`), and a body of touching rectangles from side
to side. Nothing here depends on it: where a matching edge ends on a side of the medium
its last contacts and grid node are those of any edge that meets a side (the automata
beside it take the side's condition, free with the free-surface correction, fixed,
roller, or absorbing with the grid's strip and the side's dashpots; the grid's nodes on
the side its own condition; a plane wave's side loads each region over its stretch),
and the grid beyond the edge may be cut in two (a layer across the medium), each part
coupled through its own edge (docs/zones.md, "Zones that span the medium").

Interface treatment
-------------------
The treatment of the straight lines (:mod:`.line`, :mod:`.horizontal`) applied to every
automaton of the zone, edge by edge and at the corners alike: every lattice direction of
an automaton whose partner site lies outside the rectangle but inside the medium is a
missing pair, replaced by a *contact* (the automaton's own half of the pair, stiffness
``2G/q``, contact length S, contact point ``p = x + q n``), whose other end moves with the
grid. The contact point's velocity is the bilinear interpolation of the four nodes of the
grid zone that holds the missing partner site; that zone lies outside the rectangle (its
edges are grid lines), so the four nodes are material nodes, and the contact point lies
on its edge. The contact's force acts on the automaton and, through the transposed
weights, oppositely on those four nodes.

Corners
-------
Nothing is special at a corner, which is why it needs nothing:

* a corner automaton misses pairs across two edges; each gets its contact, so all its
  lattice slots are filled (pairs or contacts), ``sum_j q S n n / A = I`` holds as in the
  interior and its response to a uniform strain is the continuum's;
* a grid node at a corner of the rectangle touches three material zones and contacts of
  both edges. Under a uniform stress the void zones would have given the edge nodes the
  boundary integral ``-int sigma n N_i ds`` over the rectangle's edge, which splits into
  the edges' segments; the contacts of an edge put the traction of Hooke's law at the
  midpoints of the segments between its nodes, and the bilinear weights of a midpoint
  are those of the (exact, linear ``N_i``) midpoint rule of that integral, so each
  segment's share, the corner's two included, is restored exactly: the patch test holds
  on both sides of every edge and at the corners;
* every contact force appears once on an automaton and once, with weights summing to
  one, on the grid: total momentum is exact, corners included (the weights of the
  corner node simply collect two edges' contacts).

The contacts stay linked; the automata's own pairs may break up to the edge.

Grid zones inside automata
--------------------------
With ``medium.regions = ["mca", "grid"]`` the roles swap: the automata's packing covers
the medium and its sites inside the rectangles are empty (:attr:`parmca.mca.MCASpec.present`),
and one grid covers the zones' bounding box, void outside the zones
(:attr:`parmca.grid.GridSpec.void`; for one zone, none), its nodes on the rectangles' edges
coupled. The edges are the same matching lines with the same contacts, seen from the other
side: every lattice direction of an automaton whose partner site lies inside a grid zone
is a missing pair, its contact point ``x + q n`` on the edge, its far end in the grid zone
that holds the partner site (inside the rectangle, so material), bilinear in its four
nodes, of which the two on the edge carry all the weight. Such zones lie away from the
automata's load layers (and their sponge, ``boundaries.mca_absorbing = "sponge"``)
(:func:`parmca.case.zones.check_case_zones`); they may touch free, fixed, roller and
absorbing sides, the side a plane wave enters through and the free surface, and lie in
the automata's absorbing strip ("Grid zones on the sides of the medium" and "Grid zones
on an absorbing side" in docs/zone-edges.md). Points on the edges belong to the grid, as for an automata zone.

Corners are now convex for the grid and concave for the automata:

* the grid's corner node is the corner of one material zone; under a uniform stress
  the material beyond the edges would have given it the boundary integral
  ``-int sigma n N_i ds`` over the two edge segments that meet there. Each edge is
  covered exactly by the faces (length ``d``) of the automata beside it, and a face's
  contact puts Hooke's traction at the face's midpoint (the contact point of the
  automaton next to the corner lies ``d/2`` from it); the bilinear weights of a midpoint
  are the exact midpoint rule of that face's integral (``N_i`` is linear along an
  edge), so the corner node gets its share from both edges' faces, as an edge node
  gets it from one edge's;
* the automaton diagonal to a grid corner (across the corner, outside both edges) keeps
  its four square-lattice pairs: its partner sites lie outside the rectangle; its two
  neighbours along the edges have one contact each, towards the zone. Every automaton's
  lattice slots are filled, so ``sum_j q S n n / A = I`` holds for all of them and the
  uniform strain gives each the continuum's stress. No automaton has two contacts, and
  no contact sits at a corner point itself;
* every contact force acts once on its automaton and oppositely, with weights summing
  to one, on the grid: total momentum is exact, as for an automata zone.

So the patch test holds at edges and corners on both sides, and momentum is kept to
round-off (tests/physics/test_coupling_zone.py).

Sides of the medium and touching zones
--------------------------------------
What the coupling does for grid zones on the free surface and on free, fixed, roller and
absorbing sides (the grid zone takes the automata's strip, ``GridSpec.strip_frame``, and
the side's dashpots on its own stretch), and for touching zones of either kind (one
body: pairs, or one grid, across the shared stretch; contacts only on the union's
outline; the re-entrant corners are the convex ones seen from the other region, and the
same two arguments, every lattice slot filled and every contact force once on each
side with weights summing to one, keep the patch test and momentum there) is written
out section by section in docs/zone-edges.md ("Grid zones on the sides of the medium",
"Grid zones on an absorbing side", "Touching zones", "Touching grid zones").

Packing
-------
Square, or hexagonal with the zones' rows placed by :mod:`parmca.case.zone_rows`.
Hexagonal rows, ``sqrt(3)/2 d`` apart, can lie half a row from a top and a bottom edge on
grid lines only if the zone's height is a whole number of rows, which a rational height
over ``d`` never is exactly; the rows share one phase (centred in a zone inside the
medium, from the surface where automata reach it) and each horizontal matching edge must
find its row within ``0.025 grid.dx`` of half a row. The contacts are those above, of
length ``d/2``: their points lie that misfit off the edge, the weights (summing to one)
extrapolate a little, so momentum stays exact and the automata's side of the patch test
holds, while the grid's nodes on the top and bottom edges are off by less than the
misfit over the pitch. On the side edges the rows alternate a quarter cell over and
short of the edge (as at the straight vertical line, :mod:`.line`, which takes the same
windows), and their contact
points (one per row and the slanted ones half a row between) repeat every two rows, a
pattern no node spacing matches: with the weights taken at the points the nodes there
get 0.27 of one contact's force under a uniform stress (``d = dx``). So a side contact's
weights are the bilinear weights averaged over ``z`` across a window of two rows
(``sqrt(3) d``) centred on its point (:mod:`.row_window`): the average of a
linear field over a centred window is its value at the point (the automata's side
stays exact), the weights still sum to one and carry the motion and the reaction alike
(momentum and the power exchanged as before), and the rows' loads, each spread evenly
over two rows, add up to an even traction, so the side edges' nodes away from the
corners pass the patch test. Near a corner the windows shrink symmetrically to stay
inside the zone's height, which alone left the nodes within two grid zones of a corner
off by 0.07 (automata zone) to 0.2 (grid zone) of one contact's force at ``d = dx``; the
weights of the contacts there are then fitted to the patch test's loads
(:mod:`.corner_fit`: the corners inside the medium off by less than the rows' misfit
over the pitch). docs/zones.md ("Hexagonal packing in zones") has the argument, the
fit rule and the measurements.

Parallel layout
---------------
Both regions may be cut in strips or ``px x pz`` blocks (``layout.grid_blocks``,
``layout.mca_blocks``; docs/decomposition.md), with one rank group per region or every
rank in both. Every rank computes the same global list of contacts from the case alone
(:func:`zone_contacts`: automata in gid order, directions in lattice order) and, from
the layout, who holds what (:class:`ZonePartners`): a contact belongs to the rank whose
strip or block holds its automaton at the start (the contacts' automata must stay there,
as at the straight lines), a grid node to the rank that owns it. Set-up sends no message.
Per step

* the owner of a contact sends its force only to the rank(s) that own its four nodes
  (one, or up to four where a contact's nodes straddle grid blocks), and
* the owner of a node sends its velocity only to the ranks whose contacts use it,

one message per pair of partners and direction, non-blocking
(:func:`.contacts.pairwise_exchange`); a rank on both sides copies what it hands
itself. A rank that holds nothing of any zone edge takes no part. Values are copied,
never summed, on the way: a grid rank puts the forces it receives at their places in the
global contact order of the contacts touching its nodes and sums the reactions on each
node in that order, from zero (:func:`.kernels.spread_reactions`), the same additions on
any number of ranks and any cut as on one rank; an automaton reads the same node
velocities. So the results are bit for bit those of one rank (only energy totals, sums
over ranks, change in the last bits).

Sub-steps
---------
By default the zone takes one common step with the grid (``mca.substeps = 1``);
automata smaller than the pitch then set the step of the whole grid. With
``mca.substeps = m > 1`` the automata take ``m`` steps of ``h = dt / m`` per grid step,
as at the straight lines (:meth:`parmca.stepper.Stepper._subcycled_step`, the exchanges
above running once per sub-step), and so do the grid nodes the contacts use: each
zone's edge nodes and the node ring outside (:func:`substep_rectangles`), with the zones
touching them (:meth:`parmca.grid.GridSolver.subcycle_rectangles`, the nodal partition of
:meth:`~parmca.grid.GridSolver.subcycle_edge` on a rectangle instead of a band; its
boundary, the next ring out, takes every zone's impulse at that zone's own sub-step, so
total momentum stays exact). Both ends of every contact then move with the same sub-step.
For grid zones inside automata the fine nodes are each zone's two node rings along its
edges (:func:`substep_rectangles` less :func:`substep_inner`), the boundary the ring
inside them, and the rest of the zone takes the whole step (docs/zones.md, "Sub-steps:
automata smaller than the pitch").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..case.zones import zone_of
from ..geometry import mca_bounds
from ..mca.packing import centres, geometry
from . import kernels as K
from .contacts import ContactSet, NumberedContacts, lattice_directions, pairwise_exchange
from .corner_fit import fit_corner_weights, fit_directions
from .row_window import row_windows
from .zone_partners import ZonePartners

_TAG_FORCE = 501
_TAG_VELOCITY = 502


def _missing_pairs(case, mca_ext):
    """The held automata of the packing and their missing pairs (see the module
    docstring): ``(gid, x, z, own, col, row, sx, sz, missing, partner_zone)``, the
    automata's global ids, centres, zone (-1: none), packing column and row (from the
    top), their lattice partner sites ``(n, slots)`` and which of them are missing pairs
    with the zone that holds the edge."""
    m = case.medium
    d = case.mca.d
    zb, zt = mca_bounds(case)
    gid, xa, za, col, krow = centres(case.mca.packing, d, mca_ext.x_min, mca_ext.x_max, zb, zt)
    # automata zones: the packing spans the zones' bounding box, the automata are its
    # sites inside a zone; grid zones: the packing is the medium's, the automata its
    # sites outside every zone
    grid_zones = m.regions[0] == "mca"
    own = zone_of(m, xa, za)
    held = own < 0 if grid_zones else own >= 0
    gid, xa, za, own, col, krow = gid[held], xa[held], za[held], own[held], col[held], krow[held]
    dirs = lattice_directions(case.mca.packing)
    tol = 1e-9 * max(1.0, d)
    sx = xa[:, None] + d * dirs[None, :, 0]
    sz = za[:, None] + d * dirs[None, :, 1]
    if grid_zones:
        # a missing pair: the partner site lies inside a grid zone (an empty site)
        partner_zone = zone_of(m, sx, sz)
        missing = partner_zone >= 0
    else:
        # a missing pair: the partner site lies in no zone (an empty site of the packing,
        # or beyond its box) but inside the medium, so in material grid; a partner site in
        # another zone that touches this one along an edge holds an automaton, its pair
        outside = zone_of(m, sx, sz) < 0
        in_medium = (sx > m.x_min - tol) & (sx < m.x_max + tol) & (sz > -m.depth - tol) & (sz < tol)
        missing = outside & in_medium
        partner_zone = np.broadcast_to(own[:, None], missing.shape)
    return gid, xa, za, own, col, krow, sx, sz, missing, partner_zone


def edge_layers(case, ext):
    """``(label, gids)`` of the automata layer next to every matching edge of every zone
    (the edges on the medium's sides are no matching lines), for the damage watch
    (:class:`parmca.mca.damage.EdgeDamageWatch`): the automata with a contact across that
    edge (a missing pair whose partner site lies beyond it; a stretch shared with a
    touching zone has none, its automata pair across it). ``ext``: the automata's region
    extent (the zones' bounding box, or the medium around grid zones)."""
    m = case.medium
    grid_zones = m.regions[0] == "mca"
    gid, xa, za, _, _, _, sx, sz, missing, partner_zone = _missing_pairs(case, ext)
    out = []
    for k, zn in enumerate(m.zones):
        mine = missing & (partner_zone == k)
        if grid_zones:  # the automaton lies beyond the edge, its partner site inside the zone
            beyond = {"left": xa[:, None] < zn.x_min, "right": xa[:, None] > zn.x_max,
                      "bottom": za[:, None] < zn.z_min, "top": za[:, None] > zn.z_max}
        else:  # the partner site lies beyond the edge
            beyond = {"left": sx < zn.x_min, "right": sx > zn.x_max, "bottom": sz < zn.z_min, "top": sz > zn.z_max}
        at = {"left": ("x", zn.x_min), "right": ("x", zn.x_max), "top": ("z", zn.z_max), "bottom": ("z", zn.z_min)}
        for side, on_medium in m.zone_sides(k).items():
            if on_medium:
                continue
            layer = np.unique(gid[(mine & beyond[side]).any(axis=1)]).astype(np.int64)
            if not len(layer):
                continue
            where, value = at[side]
            label = (f"{side} edge of grid zone {k} ({where} = {value:g} m, grid inside it)" if grid_zones
                     else f"{side} edge of automata zone {k} ({where} = {value:g} m, grid beyond it)")
            out.append((label, layer))
    return out


@dataclass(frozen=True)
class ZoneContacts:
    """Every contact of the zones' edges, in the one global order (automata in gid
    order, directions in lattice order), and the grid nodes they use.

    Attributes
    ----------
    gid : int64 (nc,)
        The contact's automaton.
    x, z : float64 (nc,)
        Its automaton's initial centre.
    n : float64 (nc, 2)
        Unit normal towards the missing partner site.
    weights : float64 (nc, 4)
        Bilinear weights of the contact point on its four grid nodes.
    nodes : int64 (nc, 4)
        Those nodes, as numbers into :attr:`node_keys`.
    zone : int64 (nc,)
        The zone of the contact: the automata zone of its automaton, or the grid zone
        of its missing partner site.
    column, row : int64 (nc,)
        The automaton's packing column and row (rows counted from the bottom, as the
        blocks' ``zbounds``): where it starts, hence which rank owns it.
    node_keys : int64 (nn,)
        The nodes used, as ``i (nz + 1) + k`` (global node column i, row k from the
        bottom), sorted.
    nz : int
        Zone rows of the grid.
    """

    gid: np.ndarray
    x: np.ndarray
    z: np.ndarray
    n: np.ndarray
    weights: np.ndarray
    nodes: np.ndarray
    zone: np.ndarray
    column: np.ndarray
    row: np.ndarray
    node_keys: np.ndarray
    nz: int

    @property
    def node_column(self) -> np.ndarray:
        return self.node_keys // (self.nz + 1)

    @property
    def node_row(self) -> np.ndarray:
        return self.node_keys % (self.nz + 1)


def zone_contacts(case, grid_ext, mca_ext) -> ZoneContacts:
    """The contacts of every zone's edges (see the module docstring), from the case and
    the extents of the grid and of the automata (the zones' bounding box) alone; every
    rank computes the same list, so no set-up message is needed."""
    m = case.medium
    dx = case.grid.dx
    nx, nz = grid_ext.columns, int(grid_ext.items_per_column)
    x0, z0 = grid_ext.x_min, grid_ext.z_min
    d = case.mca.d
    geo = geometry(case.mca.packing, d)
    nrows = int(round(mca_ext.items_per_column))
    gid, xa, za, own, col, krow, sx, sz, missing, partner_zone = _missing_pairs(case, mca_ext)
    dirs = lattice_directions(case.mca.packing)
    a, j = np.nonzero(missing)  # row-major: by automaton (gid order), then direction
    n_all = np.ascontiguousarray(dirs[j])
    px = xa[a] + geo.q * n_all[:, 0]
    pz = za[a] + geo.q * n_all[:, 1]
    # the grid zone of the missing partner site: outside the automata zone's rectangle,
    # or inside the grid zone's, so material either way
    ci = np.clip(np.floor((sx[a, j] - x0) / dx).astype(np.int64), 0, nx - 1)
    ck = np.clip(np.floor((sz[a, j] - z0) / dx).astype(np.int64), 0, nz - 1)
    xi = (px - (x0 + ci * dx)) / dx
    eta = (pz - (z0 + ck * dx)) / dx
    w_all = np.ascontiguousarray(np.stack([(1 - xi) * (1 - eta), xi * (1 - eta), (1 - xi) * eta, xi * eta],
                                          axis=1))
    keys = np.stack([ci * (nz + 1) + ck, (ci + 1) * (nz + 1) + ck, ci * (nz + 1) + ck + 1,
                     (ci + 1) * (nz + 1) + ck + 1], axis=1)
    if case.mca.packing == "hex":
        # the contacts across a side edge: the automaton and its partner site on either
        # side of a vertical edge of the zone, the site within the zone's height
        # (for grid zones the automaton beside the edge, not beyond a corner)
        zs = np.array([[zn.x_min, zn.x_max, zn.z_min, zn.z_max] for zn in m.zones])[partner_zone[a, j]]
        grid_zones = m.regions[0] == "mca"
        ax, az = (xa[a], za[a]) if grid_zones else (sx[a, j], sz[a, j])
        side = ((ax < zs[:, 0]) | (ax > zs[:, 1])) & (sz[a, j] >= zs[:, 2]) & (sz[a, j] <= zs[:, 3]) \
            & (az >= zs[:, 2]) & (az <= zs[:, 3])
        w_all, keys = _hex_side_windows(case, side, pz, zs[:, 2], zs[:, 3], ci, xi, w_all, keys, z0, dx, nz)
        w_all, keys = fit_corner_weights(case, grid_ext, w_all, keys, fit_directions(case, mca_ext, gid[a], n_all),
                                         geo.contact,
                                         substep_rectangles(case, grid_ext), substep_inner(case, grid_ext),
                                         np.unique(za[a]), 0.5 * np.sqrt(3.0) * d)
    node_keys = np.unique(keys)
    return ZoneContacts(gid=gid[a].astype(np.int64), x=xa[a], z=za[a], n=n_all, weights=w_all,
                        nodes=np.searchsorted(node_keys, keys).astype(np.int64), zone=partner_zone[a, j],
                        column=col[a].astype(np.int64), row=(nrows - 1 - krow[a]).astype(np.int64),
                        node_keys=node_keys, nz=nz)


def _hex_side_windows(case, side, pz, zone_lo, zone_hi, ci, xi, weights, keys, z0, dx, nz):
    """The weights and node keys of every contact, those across a side edge of a
    hexagonal zone (``side``) taking the two-row windows of :mod:`.row_window` in the
    node columns ``ci``, ``ci + 1`` of their grid zone, inside their zone's height
    (``zone_lo``, ``zone_hi``); the others keep their four bilinear weights, padded with
    zero weights on a repeated key."""
    c = np.flatnonzero(side)
    if not len(c):
        return weights, keys
    w, rows, cols = row_windows(case.mca.d, pz[c], zone_lo[c], zone_hi[c], xi[c], z0, dx, nz)
    width = max(4, w.shape[1])
    out_w = np.zeros((len(pz), width))
    out_k = np.repeat(keys[:, :1], width, axis=1)
    out_w[:, :4] = weights
    out_k[:, :4] = keys
    out_w[c] = 0.0
    out_k[c] = (ci[c][:, None] + cols[:, :1]) * (nz + 1) + rows[:, :1]
    out_w[c, :w.shape[1]] = w
    out_k[c, :w.shape[1]] = (ci[c][:, None] + cols) * (nz + 1) + rows
    return np.ascontiguousarray(out_w), np.ascontiguousarray(out_k)


def substep_rectangles(case, grid_ext) -> list:
    """The grid nodes that take the automata's sub-steps (``mca.substeps > 1``), as global
    node rectangles ``(i0, i1, k0, k1)`` (columns ``i0 <= i < i1``, rows ``k0 <= k < k1``
    from the bottom), one per zone: its edge nodes and the node ring just outside, which
    hold every contact's four nodes (:meth:`parmca.grid.GridSolver.subcycle_rectangles`
    adds the zones touching them and the boundary ring beyond). The nodes strictly
    inside the rectangle lie in the hole and stay at rest.

    Grid zones inside automata (``medium.regions = ["mca", "grid"]``): the zone's own
    nodes, of which :func:`substep_inner` leaves the inside to the whole step, so that
    the fine nodes are the edge nodes and the ring just inside, again every contact's
    four nodes."""
    dx = case.grid.dx
    nx, nz = grid_ext.columns, int(grid_ext.items_per_column)
    grid_zones = case.medium.regions[0] == "mca"
    out = []
    for zn in case.medium.zones:
        i0, i1 = (int(round((x - grid_ext.x_min) / dx)) for x in (zn.x_min, zn.x_max))
        k0, k1 = (int(round((z - grid_ext.z_min) / dx)) for z in (zn.z_min, zn.z_max))
        if grid_zones:
            out.append((i0, i1 + 1, k0, k1 + 1))
        else:
            out.append((max(i0 - 1, 0), min(i1 + 2, nx + 1), max(k0 - 1, 0), min(k1 + 2, nz + 1)))
    return out


def substep_inner(case, grid_ext):
    """For grid zones inside automata, the nodes of each zone that take the whole step
    (one rectangle ``(i0, i1, k0, k1)`` per zone, as :func:`substep_rectangles`, or
    ``None`` where the zone is too small to have any): all but the two node rings along
    its edges (the edge nodes, which the contacts move, and the ring next to them inside,
    the other two nodes of each contact's cell). ``None`` for automata zones (their
    rectangles' insides lie in the hole). Edges on the medium's sides are ringed too
    (their nodes sub-stepped need not be: time, nothing else)."""
    if case.medium.regions[0] != "mca":
        return None
    out = []
    for i0, i1, k0, k1 in substep_rectangles(case, grid_ext):
        # rings two nodes wide on each side: nodes i0, i0 + 1 and i1 - 2, i1 - 1 (i1 exclusive)
        a, b, c, e = i0 + 2, i1 - 2, k0 + 2, k1 - 2
        out.append((a, b, c, e) if b > a and e > c else None)
    return out


class ZoneCoupling(NumberedContacts, ContactSet):
    """The coupling of the automata zones to the grid around them, or of the grid zones
    to the automata around them (construction needs no message): the contacts of every
    zone's edges as one set, in the automata's gid order (column-major over the
    automata's packing: the zones' bounding box, or the medium around grid zones).

    Parameters
    ----------
    model : parmca.model.Model
    """

    def __init__(self, model):
        case = model.case
        self.comm = model.comm
        self.zones = case.medium.zones
        rank = self.comm.Get_rank()
        grid_ext = next(r for r in model.layout.regions if r.name == "grid")
        mca_ext = next(r for r in model.layout.regions if r.name == "mca")
        geo = geometry(case.mca.packing, case.mca.d)
        zc = zone_contacts(case, grid_ext, mca_ext)
        plan = ZonePartners(zc, model.layout)  # set-up only: not kept
        self.nc_total = len(zc.gid)
        #: the zone of each of this coupling's contacts (all ranks' contacts, global order)
        self.contact_zone = zc.zone
        #: the grid nodes the contacts use, as ``i (nz + 1) + k``, sorted
        self.node_keys = zc.node_keys
        #: the grid nodes that take the sub-steps (:func:`substep_rectangles`)
        self.substep_rects = substep_rectangles(case, grid_ext)
        #: the nodes of those that take the whole step (grid zones; :func:`substep_inner`)
        self.substep_inner = substep_inner(case, grid_ext)
        inside = np.zeros(len(zc.node_keys), bool)
        for j, (i0, i1, k0, k1) in enumerate(self.substep_rects):
            inside |= ((zc.node_column >= i0) & (zc.node_column < i1) & (zc.node_row >= k0) & (zc.node_row < k1))
            box = self.substep_inner[j] if self.substep_inner is not None else None
            if box is not None:
                a, b, c, e = box
                inside &= ~((zc.node_column >= a) & (zc.node_column < b) & (zc.node_row >= c) & (zc.node_row < e))
        if not inside.all():
            raise RuntimeError("internal: a contact of the zone uses a grid node outside the sub-stepped rectangles")

        # -- what this rank holds: checked against the solvers (the plan is the layout's)
        self.grid = model.solvers.get("grid")
        self.mca = model.solvers.get("mca")
        mine = plan.contacts_of(rank)
        own_nodes = plan.nodes_of(rank)
        held = (np.flatnonzero(self.mca.local_index(zc.gid) >= 0) if self.mca is not None
                else np.zeros(0, np.int64))
        if not np.array_equal(held, mine):
            raise RuntimeError(f"internal: rank {rank} holds {len(held)} automata of the zone's contacts, "
                               f"the layout gives it {len(mine)}")
        if self.grid is not None:
            (lo, hi), (rlo, rhi) = self.grid.owned_node_columns, self.grid.owned_node_rows
            ni, nk = zc.node_column, zc.node_row
            owned = np.flatnonzero((ni >= lo) & (ni < hi) & (nk >= rlo) & (nk < rhi))
        else:
            owned = np.zeros(0, np.int64)
        if not np.array_equal(owned, own_nodes):
            raise RuntimeError(f"internal: rank {rank} owns {len(owned)} grid nodes of the zone's contacts, "
                               f"the layout gives it {len(own_nodes)}")

        # -- this rank's contacts (the ContactSet's arrays), on its own node block --------
        self.mine = mine
        self.gid = zc.gid[mine]
        self.n = np.ascontiguousarray(zc.n[mine])
        self.weights = np.ascontiguousarray(zc.weights[mine])
        need = np.unique(zc.nodes[mine])
        self.nodes = np.ascontiguousarray(np.searchsorted(need, zc.nodes[mine]).astype(np.int64))
        self._vnode = np.zeros((len(need), 2))
        nrows = int(round(mca_ext.items_per_column))
        self._init_contacts(case, geo, zc.x[mine], zc.z[mine], row_from_top=nrows - 1 - zc.row[mine], nrows=nrows,
                            membrane=self.mca is not None and self.mca.membrane_springs,
                            ncols=int(mca_ext.columns))
        # (rank, positions, buffer) lists of pairwise_exchange
        self._f_out = [(g, np.searchsorted(mine, c), np.zeros((len(c), 2)))
                       for (r, g), c in sorted(plan.forces.items()) if r == rank]
        self._v_in = [(g, np.searchsorted(need, nd), np.zeros((len(nd), 2)))
                      for (g, r), nd in sorted(plan.velocities.items()) if r == rank]

        # -- this rank's nodes: where they are, and the reactions they feel --------------------
        self._own_nodes = own_nodes
        self._f_in, self._v_out = [], []
        if self.grid is not None and len(own_nodes):
            li = np.array([self.grid.local_node_index(int(i)) for i in zc.node_column[own_nodes]], dtype=np.int64)
            lk = (zc.node_row[own_nodes] - self.grid.owned_node_rows[0] + self.grid.local_first_row).astype(np.int64)
            if np.any(self.grid.hole_nodes[li, lk]):
                raise RuntimeError("internal: a contact of the zone uses a grid node inside the hole")
            self._node_li, self._node_lk = li, lk
            local = np.full(len(zc.node_keys), -1, dtype=np.int64)
            local[own_nodes] = np.arange(len(own_nodes))
            # the contacts that touch this rank's nodes, in the global contact order: the
            # reactions are summed in that order whichever ranks send them
            touch = np.flatnonzero(np.any(local[zc.nodes] >= 0, axis=1))
            self._touch_force = np.zeros((len(touch), 2))
            self._touch_w = np.ascontiguousarray(zc.weights[touch])
            self._touch_nodes = np.ascontiguousarray(local[zc.nodes[touch]])
            self._reaction = np.zeros((len(own_nodes), 2))
            self._f_in = [(r, np.searchsorted(touch, c), np.zeros((len(c), 2)))
                          for (r, g), c in sorted(plan.forces.items()) if g == rank]
            self._v_out = [(r, np.searchsorted(own_nodes, nd), np.zeros((len(nd), 2)))
                           for (g, r), nd in sorted(plan.velocities.items()) if g == rank]
            if sum(len(p) for _, p, _ in self._f_in) != len(touch):
                raise RuntimeError("internal: the zone's force partners miss contacts on this rank's nodes")
        if self.mca is not None:
            self.mca.interface = self
            # the contacts fill these lattice slots: no free-surface correction there
            self.mca.register_interface_slots(self.gid, self.n)

    # -- the step --------------------------------------------------------------------
    def exchange_forces(self) -> None:
        """Contact forces on the automata and their reactions on the grid nodes: each
        contact's force goes to the grid ranks of its four nodes only."""
        if self.mca is not None:
            self._apply_contact_forces()
        for _, pos, buf in self._f_out:
            np.take(self._cforce, pos, axis=0, out=buf)
        pairwise_exchange(self.comm, self._f_out, self._f_in, _TAG_FORCE)
        if self._f_in:
            for _, pos, buf in self._f_in:
                self._touch_force[pos] = buf
            K.spread_reactions(len(self._touch_force), self._touch_force, self._touch_w, self._touch_nodes,
                               self._reaction)
            self.grid.node_force[self._node_li, self._node_lk] += self._reaction

    def exchange_velocities(self) -> None:
        """Hand the grid nodes' new velocities to the ranks whose contacts use them."""
        if self._v_out:
            v = self.grid.node_velocity[self._node_li, self._node_lk]
            for _, pos, buf in self._v_out:
                buf[...] = v[pos]
        pairwise_exchange(self.comm, self._v_out, self._v_in, _TAG_VELOCITY)
        for _, pos, buf in self._v_in:
            self._vnode[pos] = buf
