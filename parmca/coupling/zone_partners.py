"""Who trades what with whom at the zones' edges (:mod:`parmca.coupling.zone`): the
pairs of ranks that share a stretch of a zone edge, from the global contact list and a
layout alone (no message). Kept apart from :mod:`.zone` for size; :mod:`.zone`
re-exports :class:`ZonePartners`."""
from __future__ import annotations

import numpy as np


def _owners(shares, column, row, last_extra: int, columns: int, rows: int) -> np.ndarray:
    """The rank of :meth:`parmca.layout.Layout.shares` that holds each (column, row):
    zone or automaton ranges ``[a, b)`` x ``[c, e)``; ``last_extra`` = 1 for grid nodes
    (the last block of a direction also owns the closing node column or row)."""
    out = np.full(len(column), -1, dtype=np.int64)
    for k, (a, b), rr, _ in shares:
        c, e = rr if rr is not None else (0, rows)
        b = b + last_extra if b == columns else b
        e = e + last_extra if e == rows else e
        out[(column >= a) & (column < b) & (row >= c) & (row < e)] = k
    return out


def _grouped(keys, values) -> dict:
    """``{key: values of that key, in their order}`` (values sorted within each key)."""
    order = np.argsort(keys, kind="stable")
    k, v = keys[order], values[order]
    cut = np.flatnonzero(np.diff(k)) + 1
    return {int(kk[0]): vv for kk, vv in zip(np.split(k, cut), np.split(v, cut)) if len(kk)}


class ZonePartners:
    """Who sends what to whom in the zone exchange, for a layout (one built for a run,
    or planned for ``parmca check --ranks N``): the pairs of ranks that share a stretch
    of a zone edge.

    A contact belongs to the rank whose automata block (strip) holds its automaton at
    the start, a node to the grid rank that owns it
    (:meth:`parmca.layout.Layout.shares`). Per step

    * the owner ``r`` of contacts sends each grid rank ``g`` the forces of its contacts
      that use a node of ``g``: :attr:`forces` ``[(r, g)]``, contact numbers ascending;
    * the grid rank ``g`` sends each contacts' rank ``r`` the velocities of its nodes
      that ``r``'s contacts use: :attr:`velocities` ``[(g, r)]``, node numbers ascending.

    A rank that appears in no pair holds nothing of a zone edge and exchanges nothing.

    Parameters
    ----------
    contacts : parmca.coupling.zone.ZoneContacts
    layout : parmca.layout.Layout
    """

    def __init__(self, contacts, layout):
        grid_ext = next(r for r in layout.regions if r.name == "grid")
        mca_ext = next(r for r in layout.regions if r.name == "mca")
        nx, nz = grid_ext.columns, int(grid_ext.items_per_column)
        self.size = layout.size
        #: the rank that owns each contact's automaton at the start
        self.contact_owner = _owners(layout.shares("mca"), contacts.column, contacts.row, 0, mca_ext.columns,
                                     int(round(mca_ext.items_per_column)))
        #: the grid rank that owns each node
        self.node_owner = _owners(layout.shares("grid"), contacts.node_column, contacts.node_row, 1, nx, nz)
        if (self.contact_owner < 0).any() or (self.node_owner < 0).any():
            raise RuntimeError("internal: a contact of the zone or one of its grid nodes has no owner")
        nc = len(contacts.gid)
        owner = np.repeat(self.contact_owner, contacts.nodes.shape[1])
        cnum = np.repeat(np.arange(nc, dtype=np.int64), contacts.nodes.shape[1])
        node = contacts.nodes.ravel()
        g = self.node_owner[node]
        size = max(1, self.size)
        # one entry per (contact, grid rank) and per (contacts' rank, node), sorted
        fpair = np.unique(np.stack([owner * size + g, cnum], axis=1), axis=0)
        vpair = np.unique(np.stack([g * size + owner, node], axis=1), axis=0)
        #: ``{(r, g): contact numbers}`` that rank r sends (forces) to grid rank g
        self.forces = {divmod(k, size): v for k, v in _grouped(fpair[:, 0], fpair[:, 1]).items()}
        #: ``{(g, r): node numbers}`` that grid rank g sends (velocities) to rank r
        self.velocities = {divmod(k, size): v for k, v in _grouped(vpair[:, 0], vpair[:, 1]).items()}

    def contacts_of(self, rank: int) -> np.ndarray:
        """The contact numbers rank ``rank`` holds, ascending."""
        return np.flatnonzero(self.contact_owner == rank)

    def nodes_of(self, rank: int) -> np.ndarray:
        """The node numbers rank ``rank`` owns, ascending."""
        return np.flatnonzero(self.node_owner == rank)

    def partners(self, rank: int) -> list:
        """The other ranks ``rank`` exchanges anything with, ascending."""
        out = set()
        for (a, b) in list(self.forces) + list(self.velocities):
            if rank in (a, b):
                out.add(b if a == rank else a)
        out.discard(rank)
        return sorted(out)

    def traffic(self, rank: int) -> tuple:
        """``(messages, bytes)`` that ``rank`` sends to other ranks per exchange of
        forces and velocities (two float64 per contact force and per node velocity;
        what it hands itself is a copy, not a message)."""
        msgs, nbytes = 0, 0
        for table in (self.forces, self.velocities):
            for (a, b), v in table.items():
                if a == rank and b != rank:
                    msgs += 1
                    nbytes += 16 * len(v)
        return msgs, nbytes

    def describe(self) -> list:
        """Lines for ``parmca check``: the zone contacts and the stretch partners of every rank."""
        held = np.bincount(self.contact_owner, minlength=self.size)
        nodes = np.bincount(self.node_owner, minlength=self.size)
        lines = [f"edge partners    {len(self.contact_owner)} zone contacts held by {len(held.nonzero()[0])} "
                 f"rank(s), their {len(self.node_owner)} grid nodes by {len(nodes.nonzero()[0])}; per rank "
                 "contacts/nodes -> partners (messages, bytes sent per step):"]
        parts = []
        for k in range(self.size):
            if not held[k] and not nodes[k]:
                continue
            m, b = self.traffic(k)
            who = ",".join(map(str, self.partners(k))) or "none"
            parts.append(f"{k}: {held[k]}/{nodes[k]} -> {who} ({m}, {b} B)")
        idle = self.size - len(parts)
        if idle:
            parts.append(f"{idle} other rank(s) hold nothing of an edge and exchange nothing")
        row = ""
        for part in parts:  # a few ranks per line, none cut
            if row and len(row) + len(part) > 90:
                lines.append(" " * 17 + row + ";")
                row = ""
            row = f"{row}; {part}" if row else part
        lines.append(" " * 17 + row)
        return lines
