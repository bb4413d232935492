"""Receivers: particle velocity at fixed points, sampled from whichever rank owns them."""
from __future__ import annotations

import numpy as np
from mpi4py import MPI


class Receiver:
    """A set of receiver points and their traces (kept on rank 0).

    Each point belongs to exactly one rank of one region (the solvers'
    ``sample_velocity`` say which); the others contribute zeros, so the reduced value
    is the owner's value exactly, whatever the number of ranks.

    A sample is taken in two halves: :meth:`local`, this rank's values (no message), and
    :meth:`reduce`, which sums any number of local samples, with other values of the
    step (the sources' forces), to rank 0 in one reduction. :meth:`sample` is both for
    one sample.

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
        # a copy, read-only: the regions keep their answer for these points (a new set
        # of points is a new array)
        self.positions = np.array(positions, dtype=float).reshape(-1, 2)
        self.positions.flags.writeable = False
        self.comm = comm

    def local(self, regions) -> np.ndarray:
        """This rank's part of a sample (NOT collective): ``(nrec, 3)``, the velocity of
        the points this rank owns and 1 in the last column, zeros elsewhere."""
        buf = np.zeros((len(self.names), 3))
        if len(self.names) == 0:
            return buf
        for region in regions:
            idx, values = region.owned_samples(self.positions)
            # a point on a matching line is sampled by the first region that owns it
            free = buf[idx, 2] == 0.0
            take = idx[free]
            buf[take, :2] = values[free]
            buf[take, 2] = 1.0
        return buf

    def reduce(self, locals_, extra=None):
        """Sum the local samples ``locals_`` (a list of :meth:`local` arrays) and ``extra``
        (any float64 array, or None) over the ranks to rank 0, in one reduction
        (collective). Returns ``(velocities, extra_sum)`` on rank 0, ``velocities`` a list
        of ``(nrec, 2)`` (one per local sample), and ``(None, None)`` elsewhere.

        The values are summed with zeros from the ranks that do not own a point, so
        packing several samples into one buffer changes no bit of any of them.
        """
        parts = [np.asarray(b, dtype=float).ravel() for b in locals_]
        if extra is not None:
            parts.append(np.asarray(extra, dtype=float).ravel())
        send = np.concatenate(parts) if parts else np.zeros(0)
        out = np.zeros_like(send)
        self.comm.Reduce(send, out, op=MPI.SUM, root=0)
        if self.comm.Get_rank() != 0:
            return None, None
        n = 3 * len(self.names)
        velocities = [self._velocity(out[k * n:(k + 1) * n].reshape(-1, 3)) for k in range(len(locals_))]
        rest = out[len(locals_) * n:]
        return velocities, (rest.reshape(np.shape(extra)) if extra is not None else None)

    def _velocity(self, summed: np.ndarray) -> np.ndarray:
        count = summed[:, 2]
        if len(self.names) and not np.all(count >= 1.0):
            missing = [self.names[k] for k in np.flatnonzero(count < 1.0)]
            raise RuntimeError(f"receivers {missing[:5]} are owned by no rank: check they lie inside the medium")
        # a point exactly on a strip or region boundary may be claimed twice: average
        return summed[:, :2] / np.maximum(count, 1.0)[:, None]

    def sample(self, regions) -> np.ndarray | None:
        """Velocities (nrec, 2) at the receivers: on rank 0, None elsewhere (collective)."""
        velocities, _ = self.reduce([self.local(regions)])
        return velocities[0] if velocities is not None else None
