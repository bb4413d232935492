"""Receivers: particle velocity at fixed points, sampled from whichever rank owns them."""
from __future__ import annotations

import numpy as np
from mpi4py import MPI


class Receiver:
    """A set of receiver points and their traces (kept on rank 0).

    Each point belongs to exactly one rank of one region (the solvers'
    ``sample_velocity`` say which); the others contribute zeros, so the reduced value
    is the owner's value exactly, whatever the number of ranks.

    Parameters
    ----------
    names : list of str
    positions : ndarray (nrec, 2)
        (x, z) in metres.
    comm : MPI.Comm
        Communicator of the whole run.
    """

    def __init__(self, names, positions, comm):
        self.names = list(names)
        self.positions = np.asarray(positions, dtype=float).reshape(-1, 2)
        self.comm = comm
        self._buf = np.zeros((len(self.names), 3))
        self._out = np.zeros_like(self._buf)

    def sample(self, solvers) -> np.ndarray | None:
        """Velocities (nrec, 2) at the receivers: on rank 0, None elsewhere (collective)."""
        self._buf[:] = 0.0
        for solver in solvers:
            if len(self.names) == 0:
                break
            values, owned = solver.sample_velocity(self.positions)
            # a point on a matching line is sampled by the first region that owns it
            take = owned & (self._buf[:, 2] == 0.0)
            self._buf[take, :2] = values[take]
            self._buf[take, 2] = 1.0
        self.comm.Reduce(self._buf, self._out, op=MPI.SUM, root=0)
        if self.comm.Get_rank() != 0:
            return None
        count = self._out[:, 2]
        if len(self.names) and not np.all(count >= 1.0):
            missing = [self.names[k] for k in np.flatnonzero(count < 1.0)]
            raise RuntimeError(f"receivers {missing[:5]} are owned by no rank: check they lie inside the medium")
        # a point exactly on a strip or region boundary may be claimed twice: average
        return self._out[:, :2] / np.maximum(count, 1.0)[:, None]
