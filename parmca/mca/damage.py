"""Damage next to the edge of an automata region: a warning, once per edge.

The automata next to a matching line (or, later, the edge of an automata zone inside
the grid) are held to the continuum by the line's contacts, which never break
(:mod:`parmca.coupling.contacts`: linear springs with no strength). Their lattice pairs
towards the inside of the region may break right up to the line. Once they do, the
damage zone has reached the edge of the region where the continuum, which cannot
crack, takes over: the answer beyond that point depends on where the user put the
edge, and the automata region should be larger. That is worth a warning, not an
abort: the run stays well defined.

:class:`EdgeDamageWatch` holds, for each edge, the global ids of the automata next to
it and a label for the message; :meth:`EdgeDamageWatch.check` (collective) finds, in
the pairs broken since the last check, the first that touches an edge's automata and
logs from rank 0, once per edge, the time of that break and the label. The broken
pairs come from the solver's own record (:meth:`parmca.mca.MCASolver.local_broken_pairs`:
each broken pair once, on the rank that held its first end), so the time and the edge
do not depend on the number of ranks. A restarted run starts a new watch over the
restored record: an edge reached before the checkpoint is reported once more, with
the time of its first break.
"""
from __future__ import annotations

import logging

import numpy as np
from mpi4py import MPI

log = logging.getLogger("parmca")

#: "no break yet" in the step reduction
_NEVER = np.iinfo(np.int64).max


class EdgeDamageWatch:
    """Warn once per edge when a pair of the automata next to it breaks.

    Parameters
    ----------
    comm : MPI.Comm
        The run's communicator: every rank calls :meth:`check` (ranks without automata
        pass ``solver=None``).
    step_time : float
        Duration of one automaton step (s): a break logged at step ``s`` is in the state
        at ``(s + 1) * step_time``.
    """

    def __init__(self, comm, step_time: float):
        self.comm = comm
        self.step_time = float(step_time)
        self.labels = []
        self._gids = []
        #: first break step per edge (``None``: not yet); the warning went out then
        self.first_step = []
        self._seen = 0

    def add_edge(self, label: str, gids) -> None:
        """Watch the automata ``gids`` (global ids, the same on every rank) next to an
        edge described by ``label`` (e.g. "matching line z = -15 m (grid below)")."""
        self.labels.append(str(label))
        self._gids.append(np.unique(np.asarray(gids, np.int64)))
        self.first_step.append(None)

    def check(self, solver) -> list:
        """Look at the pairs broken since the last call (collective).

        Returns the labels of the edges that were reached for the first time; rank 0
        logs a warning for each.
        """
        if not self.labels:
            return []
        pending = [k for k, s in enumerate(self.first_step) if s is None]
        first = np.full(len(self.labels), _NEVER, np.int64)
        if solver is not None and pending:
            broken = solver.local_broken_pairs(self._seen)
            self._seen += broken.shape[0]
            if broken.shape[0]:
                for k in pending:
                    touch = np.isin(broken[:, 0], self._gids[k]) | np.isin(broken[:, 1], self._gids[k])
                    if touch.any():
                        first[k] = broken[touch, 2].min()
        if self.comm.Get_size() > 1:
            out = np.empty_like(first)
            self.comm.Allreduce(first, out, op=MPI.MIN)
            first = out
        reached = []
        for k in pending:
            if first[k] != _NEVER:
                self.first_step[k] = int(first[k])
                reached.append(self.labels[k])
                if self.comm.Get_rank() == 0:
                    log.warning("damage reached the automata next to the %s at t = %.6g s (a pair of the row "
                                "next to it broke): the continuum beyond cannot crack, so the automata region "
                                "should be larger to hold the damage zone", self.labels[k],
                                (first[k] + 1) * self.step_time)
        return reached


def outer_layer(ncols: int, nrows: int, side: str) -> np.ndarray:
    """Global ids (``col * nrows + row``, :func:`.packing.centres`) of the automata of one
    side's outer layer: the column (``left``, ``right``) or row (``top``, ``bottom``)."""
    cols = np.arange(ncols, dtype=np.int64)
    rows = np.arange(nrows, dtype=np.int64)
    if side in ("left", "right"):
        c = 0 if side == "left" else ncols - 1
        return c * nrows + rows
    r = 0 if side == "top" else nrows - 1
    return cols * nrows + r
