"""Non-blocking exchange of ghost layers between neighbouring ranks of a region.

Regions are split into strips along x (see :mod:`parmca.layout`), so a rank talks
to at most two neighbours of the same region; the grid may be cut into blocks,
whose ghost layers :class:`BlockExchange` fills from up to eight neighbours. Two kinds
of exchange are needed for strips:

* fixed-size strips (grid node and zone columns): :class:`StripExchange` posts
  ``Irecv``/``Isend`` pairs on contiguous buffers and lets the caller overlap work
  with the transfer between :meth:`StripExchange.start` and :meth:`StripExchange.finish`;
* variable-size records (ghost and migrating automata): :func:`exchange_records`
  first trades the counts, then the payloads; :func:`exchange_neighbour_records` does
  the same with any list of neighbours (the up to eight of a block of automata).

Arrays are laid out with x as the leading axis, so a strip of columns is contiguous
and is sent without packing.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from mpi4py import MPI

# Tags keep the two directions apart when left and right neighbour are the same rank
# (a periodic pair of two ranks), which would otherwise match the wrong messages.
_TAG_TO_RIGHT = 11
_TAG_TO_LEFT = 12
_TAG_UP = 13
_TAG_DOWN = 14


class HaloClock:
    """Wall time this rank spends in halo exchanges (posting, packing and waiting), for
    ``parmca bench hybrid``; the grid's and the automata's exchanges both add to
    :data:`halo_clock`."""

    def __init__(self):
        self.seconds = 0.0

    def reset(self) -> None:
        self.seconds = 0.0


#: the process's halo clock (one per rank)
halo_clock = HaloClock()


class CommMeter:
    """Point-to-point messages and bytes this rank sends, and the time it waits for
    messages to complete, counted only while :attr:`on` (``parmca bench scaling``,
    :mod:`parmca.bench.scaling`); off, the exchanges pay one attribute test per message.

    Waiting is the time spent in ``Waitall`` (and blocking receives) of the halo
    exchanges (``wait["halo"]``, a part of :data:`halo_clock`) and of the matching lines
    (``wait["coupling"]``, a part of the stepper's coupling timer). Collectives (the
    automata's neighbour-search test, receiver reductions) are not counted.
    """

    def __init__(self):
        self.on = False
        self.reset()

    def reset(self) -> None:
        self.messages = 0
        self.bytes = 0
        self.wait = {"halo": 0.0, "coupling": 0.0}

    def sent(self, buf) -> None:
        """Count one message of ``buf`` (call only when :attr:`on`)."""
        self.messages += 1
        self.bytes += np.asarray(buf).nbytes

    def waitall(self, requests, kind: str = "halo") -> None:
        """``MPI.Request.Waitall(requests)``, timed into ``wait[kind]`` while :attr:`on`."""
        if not self.on:
            MPI.Request.Waitall(requests)
            return
        t = MPI.Wtime()
        MPI.Request.Waitall(requests)
        self.wait[kind] += MPI.Wtime() - t


#: the process's communication meter (one per rank)
comm_meter = CommMeter()


@dataclass
class _Pending:
    requests: list
    recv_left: list
    recv_right: list
    dst_left: list
    dst_right: list


class StripExchange:
    """Exchange ``width`` leading-axis slices of several arrays with both neighbours.

    Parameters
    ----------
    comm : MPI.Comm
        Communicator of the region's ranks.
    left, right : int
        Neighbour ranks in ``comm`` (``MPI.PROC_NULL`` at a physical edge).

    Notes
    -----
    For an array ``a`` with ``g`` ghost slices on each side and ``n`` owned slices,
    the owned slices are ``a[g:g+n]``. :meth:`start` sends ``a[g:2g]`` to the left and
    ``a[n:n+g]`` to the right and receives into ``a[:g]`` and ``a[n+g:]``. With
    ``accumulate=True`` the ghost slices are sent instead and *added* to the owned
    slices of the neighbour (used for nodal forces assembled on shared nodes).
    """

    def __init__(self, comm: MPI.Comm, left: int, right: int):
        self.comm = comm
        self.left = left
        self.right = right
        self._pending: _Pending | None = None
        self._accumulate = False

    def start(self, arrays, ghost: int, accumulate: bool = False) -> None:
        """Post the sends and receives; the caller may compute while they travel."""
        if self._pending is not None:
            raise RuntimeError("StripExchange.start called twice without finish")
        c0 = time.perf_counter()
        reqs, rl, rr, dl, dr = [], [], [], [], []
        for a in arrays:
            n = a.shape[0] - 2 * ghost
            if accumulate:
                send_l, send_r = a[:ghost], a[n + ghost:]
                dst_l, dst_r = a[ghost:2 * ghost], a[n:n + ghost]
            else:
                send_l, send_r = a[ghost:2 * ghost], a[n:n + ghost]
                dst_l, dst_r = a[:ghost], a[n + ghost:]
            buf_l = np.empty_like(dst_l)
            buf_r = np.empty_like(dst_r)
            if self.left != MPI.PROC_NULL:
                reqs.append(self.comm.Irecv(buf_l, source=self.left, tag=_TAG_TO_RIGHT))
                reqs.append(self.comm.Isend(np.ascontiguousarray(send_l), dest=self.left, tag=_TAG_TO_LEFT))
                if comm_meter.on:
                    comm_meter.sent(send_l)
            if self.right != MPI.PROC_NULL:
                reqs.append(self.comm.Irecv(buf_r, source=self.right, tag=_TAG_TO_LEFT))
                reqs.append(self.comm.Isend(np.ascontiguousarray(send_r), dest=self.right, tag=_TAG_TO_RIGHT))
                if comm_meter.on:
                    comm_meter.sent(send_r)
            rl.append(buf_l)
            rr.append(buf_r)
            dl.append(dst_l)
            dr.append(dst_r)
        self._pending = _Pending(reqs, rl, rr, dl, dr)
        self._accumulate = accumulate
        halo_clock.seconds += time.perf_counter() - c0

    def finish(self) -> None:
        """Wait for the transfers and place (or add) what arrived."""
        p = self._pending
        if p is None:
            return
        c0 = time.perf_counter()
        comm_meter.waitall(p.requests)
        have_l = self.left != MPI.PROC_NULL
        have_r = self.right != MPI.PROC_NULL
        for buf_l, buf_r, dst_l, dst_r in zip(p.recv_left, p.recv_right, p.dst_left, p.dst_right):
            if self._accumulate:
                if have_l:
                    dst_l += buf_l
                if have_r:
                    dst_r += buf_r
            else:
                if have_l:
                    dst_l[...] = buf_l
                if have_r:
                    dst_r[...] = buf_r
        self._pending = None
        halo_clock.seconds += time.perf_counter() - c0

    def exchange(self, arrays, ghost: int, accumulate: bool = False) -> None:
        """Blocking form of :meth:`start` + :meth:`finish`."""
        self.start(arrays, ghost, accumulate)
        self.finish()


def exchange_records(comm: MPI.Comm, left: int, right: int, to_left: np.ndarray,
                     to_right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Send variable-length record arrays to both neighbours and receive theirs.

    Parameters
    ----------
    to_left, to_right : ndarray
        Arrays of shape ``(n, ...)`` with the same trailing shape and dtype; ``n`` may
        be zero.

    Returns
    -------
    from_left, from_right : ndarray
        What the left and right neighbours sent (empty at a physical edge).
    """
    trailing = to_left.shape[1:]
    dtype = to_left.dtype
    counts_send = np.array([to_left.shape[0], to_right.shape[0]], dtype=np.int64)
    cnt_from_left = np.zeros(1, np.int64)
    cnt_from_right = np.zeros(1, np.int64)
    reqs = []
    if left != MPI.PROC_NULL:
        reqs.append(comm.Irecv(cnt_from_left, source=left, tag=_TAG_TO_RIGHT))
        reqs.append(comm.Isend(counts_send[0:1], dest=left, tag=_TAG_TO_LEFT))
        if comm_meter.on:
            comm_meter.sent(counts_send[0:1])
    if right != MPI.PROC_NULL:
        reqs.append(comm.Irecv(cnt_from_right, source=right, tag=_TAG_TO_LEFT))
        reqs.append(comm.Isend(counts_send[1:2], dest=right, tag=_TAG_TO_RIGHT))
        if comm_meter.on:
            comm_meter.sent(counts_send[1:2])
    comm_meter.waitall(reqs)
    from_left = np.empty((int(cnt_from_left[0]),) + trailing, dtype)
    from_right = np.empty((int(cnt_from_right[0]),) + trailing, dtype)
    reqs = []
    if left != MPI.PROC_NULL:
        reqs.append(comm.Irecv(from_left, source=left, tag=_TAG_TO_RIGHT))
        reqs.append(comm.Isend(np.ascontiguousarray(to_left), dest=left, tag=_TAG_TO_LEFT))
        if comm_meter.on:
            comm_meter.sent(to_left)
    if right != MPI.PROC_NULL:
        reqs.append(comm.Irecv(from_right, source=right, tag=_TAG_TO_LEFT))
        reqs.append(comm.Isend(np.ascontiguousarray(to_right), dest=right, tag=_TAG_TO_RIGHT))
        if comm_meter.on:
            comm_meter.sent(to_right)
    comm_meter.waitall(reqs)
    return from_left, from_right


def neighbour_tag(base: int, dx: int, dz: int) -> int:
    """Tag of a message travelling by ``(dx, dz)`` (each -1, 0 or 1) from one block to its
    neighbour: the receiver from the neighbour at ``(dx, dz)`` expects
    ``neighbour_tag(base, -dx, -dz)``. Directions keep apart messages of several kinds
    between the same two ranks."""
    return base + (dx + 1) * 3 + (dz + 1)


#: tag bases of :func:`exchange_neighbour_records` (counts, then payloads)
_TAG_RECORDS = 70


def exchange_neighbour_records(comm: MPI.Comm, links, sends) -> list:
    """Send variable-length record arrays to several neighbours and receive theirs.

    Parameters
    ----------
    comm : MPI.Comm
    links : sequence of (dx, dz, rank)
        The neighbours, each by its direction (``dx, dz`` in -1, 0, 1) and its rank in
        ``comm`` (never ``MPI.PROC_NULL``); each rank must list the other with the
        opposite direction (a Cartesian communicator does).
    sends : sequence of ndarray
        One array per link, shapes ``(n_k, ...)`` with the same trailing shape and dtype
        (``n_k`` may be zero).

    Returns
    -------
    list of ndarray
        What each neighbour sent, in the order of ``links``.

    On a strip, ``links = [(-1, 0, left), (1, 0, right)]`` sends the messages of
    :func:`exchange_records` (one count and one payload each way per neighbour).
    """
    if len(links) == 0:
        return []
    trailing = sends[0].shape[1:]
    dtype = sends[0].dtype
    counts = [np.array([s.shape[0]], np.int64) for s in sends]
    got = [np.zeros(1, np.int64) for _ in links]
    reqs = []
    for (dx, dz, rank), c, g in zip(links, counts, got):
        reqs.append(comm.Irecv(g, source=rank, tag=neighbour_tag(_TAG_RECORDS, -dx, -dz)))
        reqs.append(comm.Isend(c, dest=rank, tag=neighbour_tag(_TAG_RECORDS, dx, dz)))
        if comm_meter.on:
            comm_meter.sent(c)
    comm_meter.waitall(reqs)
    out = [np.empty((int(g[0]),) + trailing, dtype) for g in got]
    reqs = []
    for (dx, dz, rank), s, r in zip(links, sends, out):
        reqs.append(comm.Irecv(r, source=rank, tag=neighbour_tag(_TAG_RECORDS, -dx, -dz)))
        reqs.append(comm.Isend(np.ascontiguousarray(s), dest=rank, tag=neighbour_tag(_TAG_RECORDS, dx, dz)))
        if comm_meter.on:
            comm_meter.sent(s)
    comm_meter.waitall(reqs)
    return out


class BlockExchange:
    """Fill one ghost layer of several arrays from the neighbours of a 2D block.

    Parameters
    ----------
    comm : MPI.Comm
        Communicator of the region's ranks.
    left, right, below, above : int
        Neighbour ranks in ``comm`` (``MPI.PROC_NULL`` at a physical edge).

    Notes
    -----
    Arrays have columns on the leading axis (one ghost column each side, as for
    :class:`StripExchange`) and rows on the last axis. Which rows travel is given per
    array once, by :meth:`register`: the grid's node rows go both ways, its zone rows
    only upwards (a block holds a ghost zone row below it, none above), and the
    corrected mass's ``F/m`` rows sit one index higher behind a zero padding row.

    The exchange runs in two phases: first the rows, over the owned columns only
    (posted by :meth:`start`, so the caller can compute while they travel), then, in
    :meth:`finish`, the columns over all rows, the ghost rows just received included.
    The corner ghost, which the grid's stencil needs (the corner zone of a block's
    ghost column and ghost row has the diagonal neighbour's node as one of its four
    corners, and its corner forces act on the block's corner node), thus arrives by
    way of the left or right neighbour, with no diagonal message: four neighbours and
    two rounds instead of eight neighbours and one (the same bytes, bit for bit the
    same values).
    """

    def __init__(self, comm: MPI.Comm, left: int, right: int, below: int, above: int):
        self.comm = comm
        self.below = below
        self.above = above
        self._columns = StripExchange(comm, left, right)
        self._rows = []
        self._pending = None

    def register(self, array: np.ndarray, send_down=None, recv_down=None, send_up=None, recv_up=None) -> None:
        """Declare which last-axis indices of ``array`` travel: ``send_down`` goes to the
        neighbour below, whose ``recv_up`` it fills; ``send_up`` to the one above, into
        its ``recv_down`` (None: nothing that way)."""
        self._rows = [r for r in self._rows if r[0] is not array] + [(array, send_down, recv_down, send_up, recv_up)]

    def _layout(self, a):
        for r in self._rows:
            if r[0] is a:
                return r[1:]
        raise KeyError("BlockExchange: array not registered (call register first)")

    def start(self, arrays, ghost: int, accumulate: bool = False) -> None:
        """Post the row messages of the owned columns of ``arrays`` (``ghost`` must be 1)."""
        if ghost != 1 or accumulate:
            raise ValueError("BlockExchange fills one ghost layer by copying (ghost=1, accumulate=False)")
        if self._pending is not None:
            raise RuntimeError("BlockExchange.start called twice without finish")
        c0 = time.perf_counter()
        reqs, places = [], []
        for a in arrays:
            send_down, recv_down, send_up, recv_up = self._layout(a)
            inner = a[1:-1]
            if self.below != MPI.PROC_NULL:
                if recv_down is not None:
                    buf = np.empty_like(inner[..., recv_down])
                    reqs.append(self.comm.Irecv(buf, source=self.below, tag=_TAG_UP))
                    places.append((inner, recv_down, buf))
                if send_down is not None:
                    reqs.append(self.comm.Isend(np.ascontiguousarray(inner[..., send_down]), dest=self.below,
                                                tag=_TAG_DOWN))
                    if comm_meter.on:
                        comm_meter.sent(inner[..., send_down])
            if self.above != MPI.PROC_NULL:
                if recv_up is not None:
                    buf = np.empty_like(inner[..., recv_up])
                    reqs.append(self.comm.Irecv(buf, source=self.above, tag=_TAG_DOWN))
                    places.append((inner, recv_up, buf))
                if send_up is not None:
                    reqs.append(self.comm.Isend(np.ascontiguousarray(inner[..., send_up]), dest=self.above,
                                                tag=_TAG_UP))
                    if comm_meter.on:
                        comm_meter.sent(inner[..., send_up])
        self._pending = (tuple(arrays), reqs, places)
        halo_clock.seconds += time.perf_counter() - c0

    def finish(self) -> None:
        """Wait for the rows, place them, then exchange the whole columns (corners included)."""
        if self._pending is None:
            return
        arrays, reqs, places = self._pending
        c0 = time.perf_counter()
        comm_meter.waitall(reqs)
        for inner, k, buf in places:
            inner[..., k] = buf
        self._pending = None
        halo_clock.seconds += time.perf_counter() - c0
        self._columns.exchange(arrays, 1)

    def exchange(self, arrays, ghost: int, accumulate: bool = False) -> None:
        """Blocking form of :meth:`start` + :meth:`finish`."""
        self.start(arrays, ghost, accumulate)
        self.finish()
