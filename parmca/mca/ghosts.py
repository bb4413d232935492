"""Per-step ghost exchange of automaton rows between neighbouring strips or blocks.

The send lists (owned local indices within the ghost band of each neighbour) and the
receive slots (contiguous rows after the owned automata, one run per neighbour in the
order of the links: on strips the left neighbour's, then the right one's; on blocks the
up to eight neighbours', edges and corners, from the lower left to the upper right) are
fixed between two neighbour searches, so the buffers are allocated once per search and
the per-step exchange allocates nothing. A block's corner neighbours send directly (one
round, eight messages per array) rather than by way of an edge neighbour: the ghost
rows of a search are then filled in one pass, whatever the order of the links.
"""
from __future__ import annotations

import time

import numpy as np

from ..halo import comm_meter, halo_clock, neighbour_tag

_TAG_GHOSTS = 30


class GhostPlan:
    """Exchange rows of ``(n_tot, k)`` or ``(n_tot,)`` arrays with the neighbours.

    Parameters
    ----------
    comm : MPI.Comm
    links : sequence of (dx, dz, rank)
        The neighbours (:attr:`parmca.layout.StripDecomposition.links`,
        :attr:`parmca.layout.BlockDecomposition.links`).
    sends : sequence of int arrays
        Owned local rows sent to each link.
    n_own : int
        Owned rows (the ghosts follow).
    n_recv : sequence of int
        Ghost rows received from each link, stored in link order after ``n_own``.
    """

    def __init__(self, comm, links, sends, n_own, n_recv):
        self.comm = comm
        self.links = tuple(links)
        self.sends = [np.ascontiguousarray(s, dtype=np.int64) for s in sends]
        self.n_own = n_own
        starts = n_own + np.concatenate([[0], np.cumsum(n_recv, dtype=np.int64)])
        self.slots = [(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:])]
        self._buffers = {}
        self.active = len(self.links) > 0

    def _bufs(self, arr):
        key = (arr.shape[1:], arr.dtype.str)
        b = self._buffers.get(key)
        if b is None:
            tr = arr.shape[1:]
            b = [np.empty((len(s),) + tr, arr.dtype) for s in self.sends]
            self._buffers[key] = b
        return b

    def exchange(self, *arrays):
        """Copy the band rows of every array into the neighbours' ghost rows."""
        if not self.active:
            return
        c0 = time.perf_counter()
        reqs = []
        for arr in arrays:
            bufs = self._bufs(arr)
            for (dx, dz, rank), send, buf, (a, b) in zip(self.links, self.sends, bufs, self.slots):
                reqs.append(self.comm.Irecv(arr[a:b], source=rank, tag=neighbour_tag(_TAG_GHOSTS, -dx, -dz)))
                np.take(arr, send, axis=0, out=buf)
                reqs.append(self.comm.Isend(buf, dest=rank, tag=neighbour_tag(_TAG_GHOSTS, dx, dz)))
                if comm_meter.on:
                    comm_meter.sent(buf)
        comm_meter.waitall(reqs)
        halo_clock.seconds += time.perf_counter() - c0
