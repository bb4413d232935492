"""Per-step ghost exchange of automaton rows between neighbouring strips.

The send lists (owned local indices within the ghost band of each neighbour) and the
receive slots (contiguous rows after the owned automata: first the left neighbour's,
then the right neighbour's) are fixed between two neighbour searches, so the buffers
are allocated once per search and the per-step exchange allocates nothing.
"""
from __future__ import annotations

import time

import numpy as np
from mpi4py import MPI

from ..halo import comm_meter, halo_clock

_TAG_TO_RIGHT = 31
_TAG_TO_LEFT = 32


class GhostPlan:
    """Exchange rows of ``(n_tot, k)`` or ``(n_tot,)`` arrays with both neighbours."""

    def __init__(self, comm, left, right, send_left, send_right, n_own, n_from_left, n_from_right):
        self.comm = comm
        self.left = left
        self.right = right
        self.send_left = np.ascontiguousarray(send_left, dtype=np.int64)
        self.send_right = np.ascontiguousarray(send_right, dtype=np.int64)
        self.n_own = n_own
        self.nl = n_from_left
        self.nr = n_from_right
        self._buffers = {}
        self.active = (left != MPI.PROC_NULL) or (right != MPI.PROC_NULL)

    def _bufs(self, arr):
        key = (arr.shape[1:], arr.dtype.str)
        b = self._buffers.get(key)
        if b is None:
            tr = arr.shape[1:]
            b = (np.empty((len(self.send_left),) + tr, arr.dtype), np.empty((len(self.send_right),) + tr, arr.dtype))
            self._buffers[key] = b
        return b

    def exchange(self, *arrays):
        """Copy the band rows of every array into the neighbours' ghost rows."""
        if not self.active:
            return
        c0 = time.perf_counter()
        reqs = []
        n0 = self.n_own
        for arr in arrays:
            bl, br = self._bufs(arr)
            if self.left != MPI.PROC_NULL:
                reqs.append(self.comm.Irecv(arr[n0:n0 + self.nl], source=self.left, tag=_TAG_TO_RIGHT))
                np.take(arr, self.send_left, axis=0, out=bl)
                reqs.append(self.comm.Isend(bl, dest=self.left, tag=_TAG_TO_LEFT))
                if comm_meter.on:
                    comm_meter.sent(bl)
            if self.right != MPI.PROC_NULL:
                reqs.append(self.comm.Irecv(arr[n0 + self.nl:n0 + self.nl + self.nr], source=self.right,
                                            tag=_TAG_TO_LEFT))
                np.take(arr, self.send_right, axis=0, out=br)
                reqs.append(self.comm.Isend(br, dest=self.right, tag=_TAG_TO_RIGHT))
                if comm_meter.on:
                    comm_meter.sent(br)
        comm_meter.waitall(reqs)
        halo_clock.seconds += time.perf_counter() - c0
