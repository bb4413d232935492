"""An automata zone inside the grid: the four edges of a rectangle as matching lines.

Geometry
--------
With ``medium.stacking = "zones"`` the grid covers the whole medium and the automata
fill a rectangle ``[[medium.zones]]`` whose edges lie on grid lines. The grid's zones
inside the rectangle are void (:attr:`parmca.grid.GridSpec.void`: no mass, no
stiffness), so no material is counted twice; the grid nodes on the rectangle's edge
carry the mass of the grid zones outside it, and the nodes strictly inside stay at rest
and are written as NaN. Edges of the rectangle on a side of the medium are that side
(the automata take its boundary condition); the others are matching lines.

Several zones (any number of ``[[medium.zones]]``, at least one grid zone apart) share
one packing over their bounding box whose sites outside the zones hold no automaton
(:attr:`parmca.mca.MCASpec.present`; docs/zones.md says why one packing rather than a
region per zone). Each zone is coupled as it would be alone: an automaton's missing
pairs are the directions whose partner site lies outside its own zone, and since zones
are a grid zone apart or more that site lies in material grid. One
:class:`ZoneCoupling` holds the contacts of all zones, so the exchange below is one
gather of forces and one of velocities per step whatever their number.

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

Parallel layout
---------------
Every rank builds the same global list of contacts (automata in gid order, directions in
lattice order) and of the grid nodes they use. Per step the owners of the contacts'
automata hand their contact forces to every rank, and the owners of the nodes their
velocities (``Allgatherv``: each value is copied, never summed, so no rounding depends on
the ranks). A grid rank sums the reactions on its nodes in the global contact order, from
zero; the result is the same on any number of ranks. This exchanges the whole edge with
every rank, which is cheap on a workstation (a few kB per step) and does not scale to a
cluster: the exchange of each stretch between its two owners is the work of the block
decomposition (docs/decomposition.md).

The zone takes one common step with the grid (``mca.substeps = 1``, checked by
:meth:`parmca.case.schema.Case.check`); automata smaller than the pitch then set the step.
"""
from __future__ import annotations

import numpy as np

from ..case.zones import bounding_box, zone_of
from ..geometry import mca_bounds
from ..mca.packing import centres, geometry
from . import kernels as K
from .contacts import ContactSet, NumberedContacts, lattice_directions


def edge_layers(case, ext):
    """``(label, gids)`` of the automata layer next to every matching edge of every zone
    (the edges on the medium's sides are no matching lines), for the damage watch
    (:class:`parmca.mca.damage.EdgeDamageWatch`). ``ext``: the automata's region extent
    (the zones' bounding box); square packing, rows counted from its top."""
    m = case.medium
    d = case.mca.d
    nrows = int(ext.items_per_column)
    _, _, _, z_top = bounding_box(m)
    out = []
    for k, zn in enumerate(m.zones):
        c0, c1 = int(round((zn.x_min - ext.x_min) / d)), int(round((zn.x_max - ext.x_min) / d))
        r0, r1 = int(round((z_top - zn.z_max) / d)), int(round((z_top - zn.z_min) / d))
        cols, rows = np.arange(c0, c1, dtype=np.int64), np.arange(r0, r1, dtype=np.int64)
        layer = {"left": c0 * nrows + rows, "right": (c1 - 1) * nrows + rows, "top": cols * nrows + r0,
                 "bottom": cols * nrows + r1 - 1}
        at = {"left": ("x", zn.x_min), "right": ("x", zn.x_max), "top": ("z", zn.z_max), "bottom": ("z", zn.z_min)}
        for side, on_medium in m.zone_sides(k).items():
            if not on_medium:
                where, value = at[side]
                out.append((f"{side} edge of automata zone {k} ({where} = {value:g} m, grid beyond it)",
                            layer[side]))
    return out


class ZoneCoupling(NumberedContacts, ContactSet):
    """The coupling of the automata zones to the grid around them (collective
    construction over the run's ranks): the contacts of every zone's edges as one set,
    in the automata's gid order (column-major over the zones' bounding box).

    Parameters
    ----------
    model : parmca.model.Model
    """

    def __init__(self, model):
        case = model.case
        m = case.medium
        self.comm = model.comm
        self.zones = m.zones
        rank = self.comm.Get_rank()
        grid_ext = next(r for r in model.layout.regions if r.name == "grid")
        mca_ext = next(r for r in model.layout.regions if r.name == "mca")
        dx = case.grid.dx
        nx, nz = grid_ext.columns, int(grid_ext.items_per_column)
        x0, z0 = grid_ext.x_min, grid_ext.z_min
        d = case.mca.d
        geo = geometry(case.mca.packing, d)

        # -- every contact of the zone, in global order (every rank) --------------------
        zb, zt = mca_bounds(case)
        gid, xa, za, _, _ = centres(case.mca.packing, d, mca_ext.x_min, mca_ext.x_max, zb, zt)
        # the packing spans the zones' bounding box: the automata are its sites inside a zone
        own = zone_of(m, xa, za)
        held = own >= 0
        gid, xa, za, own = gid[held], xa[held], za[held], own[held]
        dirs = lattice_directions(case.mca.packing)
        tol = 1e-9 * max(1.0, d)
        sx = xa[:, None] + d * dirs[None, :, 0]
        sz = za[:, None] + d * dirs[None, :, 1]
        # a missing pair: the partner site lies outside the automaton's own zone (and so,
        # zones being a grid zone apart or more, in material grid)
        bx0, bx1, bz0, bz1 = (np.array([getattr(zn, key) for zn in m.zones])[own][:, None]
                              for key in ("x_min", "x_max", "z_min", "z_max"))
        outside = ~((sx > bx0 - tol) & (sx < bx1 + tol) & (sz > bz0 - tol) & (sz < bz1 + tol))
        in_medium = (sx > m.x_min - tol) & (sx < m.x_max + tol) & (sz > -m.depth - tol) & (sz < tol)
        a, j = np.nonzero(outside & in_medium)  # row-major: by automaton (gid order), then direction
        self.nc_total = nc = len(a)
        gid_all = gid[a].astype(np.int64)
        #: the zone of each of this coupling's contacts (all ranks' contacts, global order)
        self.contact_zone = own[a]
        n_all = np.ascontiguousarray(dirs[j])
        px = xa[a] + geo.q * n_all[:, 0]
        pz = za[a] + geo.q * n_all[:, 1]
        # the grid zone of the missing partner site: outside the rectangle, so material
        ci = np.clip(np.floor((sx[a, j] - x0) / dx).astype(np.int64), 0, nx - 1)
        ck = np.clip(np.floor((sz[a, j] - z0) / dx).astype(np.int64), 0, nz - 1)
        xi = (px - (x0 + ci * dx)) / dx
        eta = (pz - (z0 + ck * dx)) / dx
        w_all = np.ascontiguousarray(np.stack([(1 - xi) * (1 - eta), xi * (1 - eta), (1 - xi) * eta, xi * eta],
                                              axis=1))
        keys = np.stack([ci * (nz + 1) + ck, (ci + 1) * (nz + 1) + ck, ci * (nz + 1) + ck + 1,
                         (ci + 1) * (nz + 1) + ck + 1], axis=1)
        #: the grid nodes the contacts use, as ``i (nz + 1) + k``, sorted
        self.node_keys = np.unique(keys)
        nodes_all = np.searchsorted(self.node_keys, keys).astype(np.int64)
        node_i, node_k = np.divmod(self.node_keys, nz + 1)
        nn = len(self.node_keys)

        # -- who holds what: contacts by their automaton's owner, nodes by their grid owner --
        self.grid = model.solvers.get("grid")
        self.mca = model.solvers.get("mca")
        if self.mca is not None:
            mine = np.nonzero(self.mca.local_index(gid_all) >= 0)[0]
        else:
            mine = np.zeros(0, np.int64)
        if self.grid is not None:
            (lo, hi), (rlo, rhi) = self.grid.owned_node_columns, self.grid.owned_node_rows
            own_nodes = np.nonzero((node_i >= lo) & (node_i < hi) & (node_k >= rlo) & (node_k < rhi))[0]
        else:
            own_nodes = np.zeros(0, np.int64)
        contacts_of = self.comm.allgather(mine)
        nodes_of = self.comm.allgather(own_nodes)
        self._c_counts = np.array([2 * len(c) for c in contacts_of], dtype=np.int64)
        self._n_counts = np.array([2 * len(c) for c in nodes_of], dtype=np.int64)
        self._c_order = np.concatenate(contacts_of).astype(np.int64)
        self._n_order = np.concatenate(nodes_of).astype(np.int64)
        if len(self._c_order) != nc or len(np.unique(self._c_order)) != nc:
            raise RuntimeError(f"internal: the zone's {nc} contacts are held {len(self._c_order)} times over "
                               f"the ranks ({len(np.unique(self._c_order))} distinct)")
        if len(self._n_order) != nn or len(np.unique(self._n_order)) != nn:
            raise RuntimeError(f"internal: the zone's {nn} grid nodes are owned {len(self._n_order)} times")

        # -- this rank's contacts (the ContactSet's arrays) ---------------------------------
        self.mine = mine
        self.gid = gid_all[mine]
        self.n = np.ascontiguousarray(n_all[mine])
        self.weights = np.ascontiguousarray(w_all[mine])
        self.nodes = np.ascontiguousarray(nodes_all[mine])
        self._vnode = np.zeros((nn, 2))
        self._init_contacts(case, geo, xa[a][mine], za[a][mine])
        self._f_recv = np.zeros((nc, 2))
        self._v_recv = np.zeros((nn, 2))

        # -- this rank's nodes: where they are, and the reactions they feel --------------------
        self._own_nodes = own_nodes
        if self.grid is not None:
            li = np.array([self.grid.local_node_index(i) for i in node_i[own_nodes]], dtype=np.int64)
            lk = (node_k[own_nodes] - self.grid.owned_node_rows[0] + self.grid.local_first_row).astype(np.int64)
            if np.any(self.grid.hole_nodes[li, lk]):
                raise RuntimeError("internal: a contact of the zone uses a grid node inside the hole")
            self._node_li, self._node_lk = li, lk
            local = np.full(nn, -1, dtype=np.int64)
            local[own_nodes] = np.arange(len(own_nodes))
            touch = np.nonzero(np.any(local[nodes_all] >= 0, axis=1))[0]
            # where each touching contact's force lands in the gathered buffer (rank order)
            received_at = np.empty(nc, dtype=np.int64)
            received_at[self._c_order] = np.arange(nc)
            self._touch_recv = received_at[touch]
            self._touch_force = np.zeros((len(touch), 2))
            self._touch_w = np.ascontiguousarray(w_all[touch])
            self._touch_nodes = np.ascontiguousarray(local[nodes_all[touch]])
            self._reaction = np.zeros((len(own_nodes), 2))
            self._v_send = np.zeros((len(own_nodes), 2))
        else:
            self._v_send = np.zeros((0, 2))
        if self.mca is not None:
            self.mca.interface = self
            # the contacts fill these lattice slots: no free-surface correction there
            self.mca.register_interface_slots(self.gid, self.n)
        self._f_send = np.zeros((len(mine), 2))

    # -- the step --------------------------------------------------------------------
    def exchange_forces(self) -> None:
        """Contact forces on the automata and their reactions on the grid nodes."""
        if self.mca is not None:
            self._apply_contact_forces()
            self._f_send[...] = self._cforce
        self.comm.Allgatherv(self._f_send, [self._f_recv, self._c_counts])
        if self.grid is not None and len(self._own_nodes):
            np.take(self._f_recv, self._touch_recv, axis=0, out=self._touch_force)
            K.spread_reactions(len(self._touch_force), self._touch_force, self._touch_w, self._touch_nodes,
                               self._reaction)
            self.grid.node_force[self._node_li, self._node_lk] += self._reaction

    def exchange_velocities(self) -> None:
        """Hand the grid nodes' new velocities to the automata."""
        if self.grid is not None and len(self._own_nodes):
            self._v_send[...] = self.grid.node_velocity[self._node_li, self._node_lk]
        self.comm.Allgatherv(self._v_send, [self._v_recv, self._n_counts])
        self._vnode[self._n_order] = self._v_recv
