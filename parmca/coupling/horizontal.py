"""A horizontal matching line between the Wilkins grid and the movable cellular automata.

The medium is stacked from the top down (``medium.stacking = "z"``): one region above
the line z = z_m, the other below, both over the whole x range. The interface treatment
is the one of the vertical line (:mod:`parmca.coupling.line`), turned by 90 degrees:

* every automaton of the row next to the line loses the pairs whose partner sites lie
  across it; each missing pair is replaced by a *contact*, the automaton's own half of
  the pair (stiffness ``2G/q``, contact length S, contact point at ``q n``), whose other
  end moves with the grid: the contact point's velocity is the bilinear interpolation
  of the two grid node rows next to the line (along x between node columns, across
  between the rows);
* the contact's force acts on the automaton and, through the transposed weights,
  oppositely on those nodes: momentum is exact and both sides exchange the same power;
* under a uniform strain the contacts restore exactly what the missing pairs gave, so
  the patch test holds across the line.

Square packing tiles the half-planes exactly. Hexagonal rows run parallel to the line:
the row next to it lies half a row (``sqrt(3)/4 d``) from it, so that the contact points
of its four pairs across the line lie on the line (:func:`parmca.geometry.mca_bounds`
places the lattice; :meth:`parmca.case.schema.Case.check` asks for a layer height that
allows it above the line).

Parallel layout
---------------
The automata are cut into strips along x, or into ``px x pz`` blocks, of which the row
of ``px`` blocks at the line holds the automata next to it
(:attr:`parmca.layout.HorizontalMatchingLine.mca_ranks`, ``mca_columns``); the grid is
cut into strips too, or into blocks, of which the row of ``px`` blocks at the line holds
the line's node rows (:attr:`parmca.layout.HorizontalMatchingLine.grid_ranks`); the other
blocks of either side take no part: the line is shared by every MCA rank and every grid
rank that holds a stretch of it. All ranks build the same global list of contacts, ordered along x. The
automaton's owner (MCA rank) computes its contacts; the owner of a node (grid rank)
sums the reactions of all contacts touching it in that global order, from zero, so the
result does not depend on how the line is cut. Per step, each MCA rank sends the
contact forces to the grid ranks whose node columns they touch, and each grid rank sends
the two node rows' velocities to the MCA ranks whose contacts use them, all with
non-blocking messages between the pairs of ranks that share an x range (a rank that is
on both sides copies). The step order is that of the vertical line; automata smaller
than the pitch take sub-steps with the grid's two node rows at the line
(:meth:`parmca.grid.GridSolver.subcycle_edge`), the exchange running once per sub-step.
"""
from __future__ import annotations

import numpy as np

from ..geometry import mca_bounds
from ..layout import split_columns
from ..mca.packing import centres, geometry
from . import kernels as K
from .contacts import ContactSet, NumberedContacts, lattice_directions, pairwise_exchange

_TAG_FORCE = 401
_TAG_VELOCITY = 402


def _node_owner(bounds, nx):
    """Owner index (into the group) of every global node column 0..nx of a grid cut into
    zone-column ``bounds``: node column ``c`` belongs to the strip of zone column ``c``,
    the last one (``nx``) to the last strip."""
    owner = np.empty(nx + 1, dtype=np.int64)
    for k, (a, b) in enumerate(bounds):
        owner[a:b] = k
    owner[nx] = len(bounds) - 1
    return owner


class HorizontalLineCoupling(NumberedContacts, ContactSet):
    """The coupling of one horizontal matching line (collective construction).

    Parameters
    ----------
    model : parmca.model.Model
    line : parmca.layout.HorizontalMatchingLine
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
        dx = case.grid.dx
        nx = grid_ext.columns
        nz = int(grid_ext.items_per_column)
        x0 = grid_ext.x_min
        z_line = line.z
        below = line.grid_side == "below"
        #: grid node rows next to the line: the inner one first, then the line's own
        self.node_rows = (nz - 1, nz) if below else (1, 0)
        z_inner = z_line - dx if below else z_line + dx

        # -- all contacts of the line, in global order along x (every rank) ----------
        d = case.mca.d
        geo = geometry(case.mca.packing, d)
        zb, zt = mca_bounds(case)
        gid, xa, za, _, row = centres(case.mca.packing, d, mca_ext.x_min, mca_ext.x_max, zb, zt)
        edge_row = row.max() if below else 0  # the automata row next to the line
        on_row = row == edge_row
        gid, xa, za = gid[on_row], xa[on_row], za[on_row]
        tol = 1e-9 * max(1.0, d)
        rows = []
        for g, x, z in zip(gid, xa, za):
            for n in lattice_directions(case.mca.packing):
                sx, sz = x + d * n[0], z + d * n[1]
                across = sz < z_line - tol if below else sz > z_line + tol
                if across and mca_ext.x_min - tol <= sx <= mca_ext.x_max + tol:
                    rows.append((g, x, z, n[0], n[1]))
        rows = np.array(rows, dtype=float).reshape(-1, 5)
        order = np.lexsort((rows[:, 0], rows[:, 1] + geo.q * rows[:, 3]))  # along x, then gid
        rows = rows[order]
        r_gid, r_x, r_z, r_n = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3:5]
        nc = len(rows)
        self.nc_total = nc
        gid_all = r_gid.astype(np.int64)
        n_all = np.ascontiguousarray(r_n)
        cx = r_x + geo.q * r_n[:, 0]
        cz = r_z + geo.q * r_n[:, 1]
        sx = (cx - x0) / dx
        col = np.clip(np.floor(sx).astype(np.int64), 0, nx - 1)
        xi = sx - col
        eta = (cz - z_inner) / (z_line - z_inner)
        # per contact: global node columns and row slots (0 inner, 1 line) of its 4 nodes
        self._ncol = np.stack([col, col + 1, col, col + 1], axis=1)
        self._nslot = np.tile(np.array([0, 0, 1, 1], dtype=np.int64), (nc, 1))
        w_all = np.stack([(1 - xi) * (1 - eta), xi * (1 - eta), (1 - xi) * eta, xi * eta], axis=1)

        # -- who owns what ----------------------------------------------------------
        # the automata ranks holding the row next to the line (all of the automata's ranks on
        # strips, the row of blocks at the line on blocks), left to right
        mca_group = tuple(line.mca_ranks)
        # the grid ranks holding the two node rows at the line (all of the grid's ranks on
        # strips, the row of blocks at the line on blocks), left to right
        grid_group = tuple(line.grid_ranks)
        grid_bounds = line.grid_columns or split_columns(nx, len(grid_group))
        mca_cols = line.mca_columns or split_columns(mca_ext.columns, len(mca_group))
        aut_col = np.floor((r_x - mca_ext.x_min) / d).astype(np.int64)
        c_owner = np.empty(nc, dtype=np.int64)
        for k, (a, b) in enumerate(mca_cols):
            c_owner[(aut_col >= a) & (aut_col < b)] = mca_group[k]
        n_owner = np.array(grid_group, dtype=np.int64)[_node_owner(grid_bounds, nx)]
        self.is_mca = rank in mca_group
        self.is_grid = rank in grid_group
        self._tag_f = _TAG_FORCE + 10 * index
        self._tag_v = _TAG_VELOCITY + 10 * index

        # columns each MCA rank's contacts need, and contacts each grid rank's nodes feel
        need = {r: np.unique(self._ncol[c_owner == r]) for r in mca_group}
        touch = {g: np.nonzero(np.any(n_owner[self._ncol] == g, axis=1))[0] for g in grid_group}

        # -- this rank as an MCA rank: its contacts and their node block ----------------
        mine = np.nonzero(c_owner == rank)[0] if self.is_mca else np.zeros(0, np.int64)
        self.mine = mine
        self.gid = gid_all[mine]
        self.n = np.ascontiguousarray(n_all[mine])
        self.weights = np.ascontiguousarray(w_all[mine])
        cols = need.get(rank, np.zeros(0, np.int64)) if self.is_mca else np.zeros(0, np.int64)
        self._need_cols = cols
        pos = {int(c): p for p, c in enumerate(cols)}
        self.nodes = np.array([[2 * pos[int(c)] + int(s) for c, s in zip(cc, ss)]
                               for cc, ss in zip(self._ncol[mine], self._nslot[mine])], dtype=np.int64).reshape(-1, 4)
        self._vnode = np.zeros((2 * len(cols), 2))
        mca = model.solvers.get("mca") if self.is_mca else None
        self._init_contacts(case, geo, r_x[mine], r_z[mine], nrows=int(round(mca_ext.items_per_column)),
                            ncols=int(mca_ext.columns),
                            membrane=mca is not None and mca.membrane_springs)
        # velocities in: from each grid rank, the needed columns it owns
        self._v_in = []  # (source rank, positions in cols, buffer)
        if self.is_mca:
            for g in grid_group:
                sel = np.nonzero(n_owner[cols] == g)[0]
                if len(sel):
                    self._v_in.append((g, sel, np.zeros((len(sel), 2, 2))))
        # forces out: to each grid rank, my contacts that touch its nodes (global order)
        self._f_out = []  # (dest rank, positions in mine, buffer)
        if self.is_mca:
            for g in grid_group:
                sel = np.nonzero(np.isin(mine, touch[g]))[0]
                if len(sel):
                    self._f_out.append((g, sel, np.zeros((len(sel), 2))))

        # -- this rank as a grid rank: the contacts touching its nodes --------------------
        self.grid = model.solvers.get("grid") if self.is_grid else None
        self.mca = model.solvers.get("mca") if self.is_mca else None
        self._f_in = []   # (source rank, positions in the touching list, buffer)
        self._v_out = []  # (dest rank, local node columns, buffer)
        if self.is_grid:
            t = touch[rank]
            self._touch_force = np.zeros((len(t), 2))
            lo, hi = self.grid.owned_node_columns
            local = np.where((self._ncol[t] >= lo) & (self._ncol[t] < hi),
                             2 * (self._ncol[t] - lo) + self._nslot[t], -1)
            self._touch_nodes = np.ascontiguousarray(local.astype(np.int64))
            self._touch_w = np.ascontiguousarray(w_all[t])
            self._reaction = np.zeros((2 * (hi - lo), 2))
            self._lo, self._hi = lo, hi
            self._row_idx = np.array([self.grid.local_node_row_index(r) for r in self.node_rows], dtype=np.int64)
            for r in mca_group:
                sel = np.nonzero(c_owner[t] == r)[0]
                if len(sel):
                    self._f_in.append((r, sel, np.zeros((len(sel), 2))))
                cols_r = need[r][(need[r] >= lo) & (need[r] < hi)]
                if len(cols_r):
                    lc = np.array([self.grid.local_node_index(c) for c in cols_r], dtype=np.int64)
                    self._v_out.append((r, lc, np.zeros((len(lc), 2, 2))))
        if self.is_mca:
            self.mca.interface = self
            self.mca.register_interface_slots(self.gid, self.n)

    # -- the step --------------------------------------------------------------------
    def exchange_forces(self) -> None:
        """Contact forces on the automata and their reactions on the interface nodes."""
        if self.is_mca:
            self._apply_contact_forces()
        for _, sel, buf in self._f_out:
            buf[...] = self._cforce[sel]
        pairwise_exchange(self.comm, self._f_out, self._f_in, self._tag_f)
        if self.is_grid:
            for _, sel, buf in self._f_in:
                self._touch_force[sel] = buf
            K.spread_reactions(len(self._touch_force), self._touch_force, self._touch_w, self._touch_nodes,
                               self._reaction)
            o = self.grid.owned_node_slice
            for s, r in enumerate(self._row_idx):
                self.grid.node_force[o, r] += self._reaction[s::2]

    def exchange_velocities(self) -> None:
        """Hand the new velocities of the two interface node rows to the MCA ranks."""
        if self.is_grid:
            v = self.grid.node_velocity
            for _, lc, buf in self._v_out:
                buf[...] = v[lc][:, self._row_idx]
        pairwise_exchange(self.comm, self._v_out, self._v_in, self._tag_v)
        for _, sel, buf in self._v_in:
            self._vnode[2 * sel] = buf[:, 0]
            self._vnode[2 * sel + 1] = buf[:, 1]
