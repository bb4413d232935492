"""A vertical matching line between the Wilkins grid and the movable cellular automata.

Interface treatment
-------------------
The grid ends at the line x = x_m and the automata begin there, so no material is
counted twice (for square packing the cells tile the half-plane exactly; hexagonal
rows alternate a quarter cell over and short of the line, the same on average, and
their contacts' weights are averaged over two rows, below).
Every automaton of the column next to the line loses, compared with the interior, the
pairs whose partner sites lie across the line. Each such missing pair is replaced by a
*contact*: the automaton's own half of the pair (stiffness ``2G/q``, contact length S,
normal n towards the missing site, contact point at ``q n`` from the centre), whose
other end moves with the grid: the contact-point velocity is the bilinear interpolation
(extrapolation by a quarter cell for hexagonal rows) of the velocities of the two node
columns next to the line; for hexagonal rows averaged in ``z`` over a window of two rows
centred on the point (:mod:`.row_window`: the rows' contact points repeat every two rows,
which no node spacing matches, and spread over that window their loads add up to the
continuum's traction on every node). The contact's force acts on the automaton and,
opposite, on those grid nodes through the transposed weights, which conserves momentum
exactly and exchanges the same power on both sides.

Because each contact restores exactly the term the missing pair contributed to
``sum_j q S n n / A = I`` and its response is ``k dr + D K dtheta``, a uniform strain
across the line gives the same stresses on both sides (the MCA patch test holds for the
interfacial automata) and the traction of Hooke's law on the grid boundary; this is
what makes the line invisible to waves. The contacts stay linked (the matching line
itself does not break).

Step order (the paper's five steps, in one leapfrog with a common time step):

1. grid stresses -> node forces; MCA pair forces (at t_n);
2. :meth:`exchange_forces`: contact forces on the automata; their reactions sent to
   the grid rank and added to the interface node forces (paper steps 2 and 5);
3. both regions advance velocities to t_{n+1/2};
4. :meth:`exchange_velocities`: the two interface node columns' velocities sent to the
   MCA rank (paper step 3);
5. positions to t_{n+1}; grid stresses; MCA pair increments, with the contacts'
   increments entering the interfacial automata's volumetric strain
   (:meth:`on_mean_strain`, paper step 4).

With automata smaller than the grid pitch (``dx = m d``) the contacts of the column
next to the line fall between nodes and are interpolated along the grid edge (the
paper's Fig. 1a). The automata then take ``mca.substeps`` (default ``m``) steps per
grid step, and so do the two interface node columns and the zones touching them
(:meth:`parmca.grid.GridSolver.subcycle_edge`), so that both ends of every contact move
with the same sub-step; steps 1-5 above run once per sub-step for them
(:meth:`parmca.stepper.Stepper._subcycled_step`).

Only the ranks that hold a piece of the line take part: the owner of the automata next
to the line and the owners of the two grid node columns next to it, one rank on strips,
the ``pz`` blocks of the block column at the line on ``px x pz`` blocks
(:attr:`parmca.layout.MatchingLine.grid_ranks`), each holding a stretch of node rows.
The automata's rank spreads every contact's reaction onto the whole node block in the
contacts' one order (so each node's sum does not depend on the cut) and sends each grid
rank the rows it owns; each grid rank sends back the velocities of its rows: ``2 (d -
c)`` force and velocity vectors per grid rank and step (``2 (nz+1)`` in all), with
non-blocking messages.

With the automata on ``px x pz`` blocks (``layout.mca_blocks``) their column next to the
line is split in z over their block column at the line
(:attr:`parmca.layout.MatchingLine.mca_ranks`, each holding a stretch of automaton rows
and the contacts of its automata). Then every automata rank and every grid rank whose
rows meet trade, as on a horizontal line (:mod:`.horizontal`), the forces of the
automata rank's contacts that touch the grid rank's node rows and the velocities of the
node rows the automata rank's contacts use; the grid rank sums the reactions on its
nodes in the global contact order, from zero (the same additions as the single automata
rank's spread), so the result stays that of one rank. Only the ranks that hold
automata or node rows of the line take part.
"""
from __future__ import annotations

import numpy as np

from ..halo import comm_meter
from ..mca.packing import centres, geometry
from . import kernels as K
from .contacts import ContactSet, NumberedContacts, lattice_directions, pairwise_exchange
from .row_window import row_windows

_TAG_FORCE = 301
_TAG_VELOCITY = 302


class MatchingLineCoupling(NumberedContacts, ContactSet):
    """The coupling of one matching line (collective construction over the run's ranks).

    Parameters
    ----------
    model : parmca.model.Model
    line : parmca.layout.MatchingLine
    index : int
        Number of the line (message tags).
    """

    def __init__(self, model, line, index: int = 0):
        case = model.case
        self.comm = model.comm
        self.line = line
        self.index = index
        rank = self.comm.Get_rank()
        grid_ext = next(r for r in model.layout.regions if r.name == "grid")
        mca_ext = next(r for r in model.layout.regions if r.name == "mca")
        self.nx = grid_ext.columns
        self.nz = int(grid_ext.items_per_column)
        #: (grid rank, first node row, stop) of every stretch of the line, from the bottom up
        self.stretches = tuple((int(g), int(c), int(e)) for g, (c, e) in
                               zip(line.grid_ranks, line.grid_rows)) or ((line.grid_rank, 0, self.nz + 1),)
        self.is_grid = any(g == rank for g, _, _ in self.stretches)
        dx = case.grid.dx
        z0 = -case.medium.depth
        left = line.grid_side == "left"
        #: global node columns next to the line (inner one first, then the line's own)
        self.node_columns = (self.nx - 1, self.nx) if left else (1, 0)
        x_line = line.x
        x_inner = x_line - dx if left else x_line + dx
        self.block = (2, self.nz + 1)
        nn = 2 * (self.nz + 1)

        # -- the contacts, in one global order (every rank computes them)
        d = case.mca.d
        geo = geometry(case.mca.packing, d)
        ncols = mca_ext.columns
        nrows = int(round(mca_ext.items_per_column))
        col = 0 if left else ncols - 1
        gid, xa, za, _, krow = centres(case.mca.packing, d, mca_ext.x_min, mca_ext.x_max, z0, 0.0, col, col + 1)
        tol = 1e-9 * max(1.0, d)
        rows = []
        for g, x, z, k in zip(gid, xa, za, krow):
            for n in lattice_directions(case.mca.packing):
                sx, sz = x + d * n[0], z + d * n[1]
                across = sx < x_line - tol if left else sx > x_line + tol
                if across and z0 - tol <= sz <= tol:
                    rows.append((g, x, z, n[0], n[1], nrows - 1 - k))
        rows = np.array(rows, dtype=float).reshape(-1, 6)
        r_gid, r_x, r_z, r_n = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3:5]
        #: the automaton row of every contact, counted from the bottom (as the blocks')
        r_row = rows[:, 5].astype(np.int64)
        self.nc_total = len(rows)
        gid_all = r_gid.astype(np.int64)
        n_all = np.ascontiguousarray(r_n)
        cx = r_x + geo.q * r_n[:, 0]
        cz = r_z + geo.q * r_n[:, 1]
        # bilinear weights on the node block: column 0 = inner, 1 = on the line
        xi = (cx - x_inner) / (x_line - x_inner)
        sz = np.clip((cz - z0) / dx, 0.0, self.nz)
        kz = np.clip(np.floor(sz).astype(np.int64), 0, self.nz - 1)
        eta = sz - kz
        w_all = np.ascontiguousarray(np.stack([(1 - xi) * (1 - eta), xi * (1 - eta), (1 - xi) * eta, xi * eta],
                                              axis=1))
        # per contact: the global node row and the column (0 inner, 1 on the line) of its 4 nodes
        n_row = np.stack([kz, kz, kz + 1, kz + 1], axis=1).astype(np.int64)
        n_col = np.tile(np.array([0, 1, 0, 1], dtype=np.int64), (len(rows), 1))
        if case.mca.packing == "hex" and len(rows):
            # the rows' contact points repeat every two rows: weights averaged over a
            # window of two rows (:mod:`.row_window`), inside the line's height
            w_all, n_row, n_col = row_windows(d, cz, np.full(len(cz), z0), np.zeros(len(cz)), xi, z0, dx, self.nz)

        #: the automata ranks of the line, from the bottom up, with their automaton rows
        self.mca_ranks = tuple(int(r) for r in line.mca_ranks) or (int(line.mca_rank),)
        mca_rows = tuple(line.mca_rows) or ((0, nrows),)
        #: the automata next to the line are cut in z over several ranks (blocks)
        self.pairwise = len(self.mca_ranks) > 1
        self.is_mca = rank in self.mca_ranks
        if self.pairwise:
            c_owner = np.empty(len(rows), dtype=np.int64)
            for r, (c, e) in zip(self.mca_ranks, mca_rows):
                c_owner[(r_row >= c) & (r_row < e)] = r
            mine = np.nonzero(c_owner == rank)[0]
        else:
            # one automata rank: every rank keeps all contacts, only that rank uses them
            mine = np.arange(len(rows))
        #: this rank's contacts, numbers into the global list (restarts)
        self.mine = mine
        self.gid = gid_all[mine]
        self.n = np.ascontiguousarray(n_all[mine])
        self.weights = np.ascontiguousarray(w_all[mine])
        self.grid = model.solvers.get("grid") if self.is_grid else None
        self.mca = model.solvers.get("mca") if self.is_mca else None
        self._init_contacts(case, geo, r_x[mine], r_z[mine], row_from_top=nrows - 1 - r_row[mine], nrows=nrows,
                            membrane=self.mca is not None and self.mca.membrane_springs)
        nz1 = self.nz + 1
        if self.pairwise:
            self._init_pairwise(c_owner, n_row, n_col, w_all)
        else:
            self.nodes = (n_col * nz1 + n_row).astype(np.int64)
            self._reaction = np.zeros((nn, 2))
            self._vnode = np.zeros((nn, 2))
            # per stretch: the rows of both node columns in the (2 (nz+1), 2) node block
            self._block_rows = [np.concatenate([np.arange(c, e), nz1 + np.arange(c, e)])
                                for _, c, e in self.stretches]
            if self.is_mca:
                # forces out and velocities in, one buffer per grid rank of the line
                self._f_out = [(g, rows, np.zeros((len(rows), 2))) for (g, _, _), rows in
                               zip(self.stretches, self._block_rows)]
                self._v_in = [(g, rows, np.zeros((len(rows), 2))) for (g, _, _), rows in
                              zip(self.stretches, self._block_rows)]
        if self.is_grid:
            c, e = next((c, e) for g, c, e in self.stretches if g == rank)
            self._grid_cols = [self.grid.local_node_index(col) for col in self.node_columns]
            self._grid_rows = slice(self.grid.local_node_row_index(c), self.grid.local_node_row_index(e - 1) + 1)
            self._f_in = np.zeros((2 * (e - c), 2))
            self._v_out = np.zeros((2 * (e - c), 2))
            self._stretch_rows = e - c
        if self.is_mca:
            self.mca.interface = self
            # the contacts fill these lattice slots: no free-surface correction there
            self.mca.register_interface_slots(self.gid, self.n)

    def _init_pairwise(self, c_owner, n_row, n_col, w_all) -> None:
        """Buffers of the line when the automata next to it lie on several ranks (blocks
        of the automata): every pair of an automata rank and a grid rank whose rows meet
        exchanges what concerns them, the contact forces touching the grid rank's node
        rows and the velocities of the node rows the automata rank's contacts use. The
        grid rank sums the reactions on its nodes in the global contact order."""
        rank = self.comm.Get_rank()
        mine = self.mine
        need = {r: np.unique(n_row[c_owner == r]) for r in self.mca_ranks}
        touch = {g: np.nonzero(np.any((n_row >= c) & (n_row < e), axis=1))[0] for g, c, e in self.stretches}
        self._pv_in, self._pf_out, self._pf_in, self._pv_out = [], [], [], []
        if self.is_mca:
            rows = need[rank]
            m = len(rows)
            pos = np.searchsorted(rows, n_row[mine])
            # the node block of this rank: the needed rows of the inner column, then of the line's
            self.nodes = np.ascontiguousarray((n_col[mine] * m + pos).astype(np.int64))
            self._vnode = np.zeros((2 * m, 2))
            self._m = m
            for g, c, e in self.stretches:
                sel = np.nonzero((rows >= c) & (rows < e))[0]
                if len(sel):
                    self._pv_in.append((g, sel, np.zeros((len(sel), 2, 2))))
                selc = np.nonzero(np.isin(mine, touch[g]))[0]
                if len(selc):
                    self._pf_out.append((g, selc, np.zeros((len(selc), 2))))
        else:
            self.nodes = np.zeros((0, 4), dtype=np.int64)
            self._vnode = np.zeros((0, 2))
        if self.is_grid:
            g, c, e = next(s for s in self.stretches if s[0] == rank)
            t = touch[rank]
            n = e - c
            inside = (n_row[t] >= c) & (n_row[t] < e)
            self._touch_nodes = np.ascontiguousarray(np.where(inside, n_col[t] * n + (n_row[t] - c), -1)
                                                     .astype(np.int64))
            self._touch_w = np.ascontiguousarray(w_all[t])
            self._touch_force = np.zeros((len(t), 2))
            for r in self.mca_ranks:
                sel = np.nonzero(c_owner[t] == r)[0]
                if len(sel):
                    self._pf_in.append((r, sel, np.zeros((len(sel), 2))))
                rr = need[r][(need[r] >= c) & (need[r] < e)]
                if len(rr):
                    lr = np.array([self.grid.local_node_row_index(int(x)) for x in rr], dtype=np.int64)
                    self._pv_out.append((r, lr, np.zeros((len(rr), 2, 2))))

    # -- the step --------------------------------------------------------------------
    def exchange_forces(self) -> None:
        """Contact forces on the automata and their reactions on the interface nodes."""
        if self.pairwise:
            self._exchange_forces_pairwise()
            return
        reqs = []
        rank = self.comm.Get_rank()
        tag_f, tag_v = _TAG_FORCE + 10 * self.index, _TAG_VELOCITY + 10 * self.index
        if self.is_mca:
            self._apply_contact_forces()
            K.spread_reactions(self.nc, self._cforce, self.weights, self.nodes, self._reaction)
            for g, rows, buf in self._f_out:
                buf[...] = self._reaction[rows]
                if g != rank:
                    reqs.append(self.comm.Isend(buf, dest=g, tag=tag_f))
                    if comm_meter.on:
                        comm_meter.sent(buf)
            # the velocities of the next exchange may arrive while this rank works
            self._req_v = [self.comm.Irecv(buf, source=g, tag=tag_v) for g, _, buf in self._v_in if g != rank]
        if self.is_grid:
            if self.is_mca:
                self._f_in[...] = next(buf for g, _, buf in self._f_out if g == rank)
            else:
                comm_meter.waitall([self.comm.Irecv(self._f_in, source=self.line.mca_rank, tag=tag_f)], "coupling")
            self._add_reactions()
        comm_meter.waitall(reqs, "coupling")

    def _add_reactions(self) -> None:
        n = self._stretch_rows
        for b, c in enumerate(self._grid_cols):
            self.grid.node_force[c, self._grid_rows] += self._f_in[b * n:(b + 1) * n]

    def _exchange_forces_pairwise(self) -> None:
        if self.is_mca:
            self._apply_contact_forces()
        for _, sel, buf in self._pf_out:
            buf[...] = self._cforce[sel]
        pairwise_exchange(self.comm, self._pf_out, self._pf_in, _TAG_FORCE + 10 * self.index)
        if self.is_grid:
            for _, sel, buf in self._pf_in:
                self._touch_force[sel] = buf
            K.spread_reactions(len(self._touch_force), self._touch_force, self._touch_w, self._touch_nodes,
                               self._f_in)
            self._add_reactions()

    def exchange_velocities(self) -> None:
        """Hand the new interface node velocities to the MCA side."""
        if self.pairwise:
            if self.is_grid:
                v = self.grid.node_velocity
                for _, lr, buf in self._pv_out:
                    for b, c in enumerate(self._grid_cols):
                        buf[:, b] = v[c, lr]
            pairwise_exchange(self.comm, self._pv_out, self._pv_in, _TAG_VELOCITY + 10 * self.index)
            m = getattr(self, "_m", 0)
            for _, sel, buf in self._pv_in:
                self._vnode[sel] = buf[:, 0]
                self._vnode[m + sel] = buf[:, 1]
            return
        rank = self.comm.Get_rank()
        if self.is_grid:
            v = self.grid.node_velocity
            n = self._stretch_rows
            for b, c in enumerate(self._grid_cols):
                self._v_out[b * n:(b + 1) * n] = v[c, self._grid_rows]
            if not self.is_mca:
                if comm_meter.on:
                    comm_meter.sent(self._v_out)
                comm_meter.waitall([self.comm.Isend(self._v_out, dest=self.line.mca_rank,
                                                    tag=_TAG_VELOCITY + 10 * self.index)], "coupling")
        if self.is_mca:
            comm_meter.waitall(self._req_v, "coupling")
            for g, rows, buf in self._v_in:
                self._vnode[rows] = self._v_out if g == rank else buf

    # -- restart and diagnostics ---------------------------------------------------------
    @staticmethod
    def redistribute_state(states: list) -> dict:
        """This rank's state from the :meth:`get_state` of every rank of another run: the
        contacts of every old automata rank together, by number (a state written before
        the contacts were numbered is the one automata rank's, all contacts in order)."""
        held = [s if "contacts" in s else dict(s, contacts=np.arange(len(s["sig"]))) for s in states if s]
        return NumberedContacts.redistribute_state(held)
