"""Migration of automata between strips, and the ghost records of the neighbour bands.

A rank owns the automata whose x (at the last neighbour search) lies in its strip's
x-range. At a neighbour search the automata that have left it move to the neighbouring
strip as records of :mod:`.records` (``AUT_FIELDS``), together with every pair record
that touches them; each rank then receives copies (ghost records, ``GHOST_FIELDS``) of
its neighbours' automata within the ghost band.
"""
from __future__ import annotations

import numpy as np

from ..halo import exchange_records
from .records import AUT_COLS, AUT_FIELDS, GHOST_COLS, GHOST_FIELDS, KIN_X, PAIR_COLS, PR_GID_A, PR_GID_B, pack, unpack


def aut_records(arrays, idx):
    """Automaton records (len(idx), AUT_COLS) of rows ``idx`` of the named arrays."""
    return pack(AUT_FIELDS, arrays, idx) if len(idx) else np.zeros((0, AUT_COLS))


def migrate(comm, left, right, own, pairs, x_lo, x_hi):
    """Send the automata of ``own`` (dict of the owned arrays) whose x left
    ``[x_lo, x_hi)`` to the neighbouring strip, with every pair record touching them
    (collective between neighbours).

    Returns the automata this rank owns now (dict: the kept ones in their order, then
    those received from the left and from the right) and the pair records (the old ones,
    then the received ones; deduplicated later by :func:`.neighbours.dedupe_pairs`).
    """
    x = own["kin"][:, KIN_X]
    go_l = np.nonzero(x < x_lo)[0]
    go_r = np.nonzero(x >= x_hi)[0]
    stay = np.nonzero((x >= x_lo) & (x < x_hi))[0]
    rec_l, rec_r = aut_records(own, go_l), aut_records(own, go_r)
    pg = pairs[:, PR_GID_A:PR_GID_B + 1].astype(np.int64)
    gl, gr = own["gid"][go_l], own["gid"][go_r]
    pl = pairs[np.isin(pg[:, 0], gl) | np.isin(pg[:, 1], gl)]
    pr_ = pairs[np.isin(pg[:, 0], gr) | np.isin(pg[:, 1], gr)]
    in_l, in_r = exchange_records(comm, left, right, rec_l.reshape(-1, AUT_COLS), rec_r.reshape(-1, AUT_COLS))
    pin_l, pin_r = exchange_records(comm, left, right, pl.reshape(-1, PAIR_COLS), pr_.reshape(-1, PAIR_COLS))
    kept = {k: v[stay] for k, v in own.items()}
    recv = np.concatenate([in_l, in_r])
    if recv.shape[0]:
        ra = unpack(AUT_FIELDS, recv)
        if np.any((ra["kin"][:, KIN_X] < x_lo) | (ra["kin"][:, KIN_X] >= x_hi)):
            raise RuntimeError("an automaton crossed more than one strip between two neighbour searches")
        kept = {k: np.concatenate([kept[k], ra[k]]) for k in kept}
    return kept, np.concatenate([pairs, pin_l, pin_r])


def exchange_ghosts(comm, left, right, arrays, send_l, send_r, multi):
    """Ghost records (GHOST_FIELDS) from the left and the right neighbour, for the rows
    ``send_l``, ``send_r`` of the named arrays sent to them (collective between
    neighbours; ``multi`` False: a single strip, nothing to exchange)."""
    if not multi:
        return np.zeros((0, GHOST_COLS)), np.zeros((0, GHOST_COLS))
    return exchange_records(comm, left, right, pack(GHOST_FIELDS, arrays, send_l), pack(GHOST_FIELDS, arrays, send_r))
