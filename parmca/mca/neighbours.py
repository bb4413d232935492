"""Neighbour search and pair lists of the automata held by one rank.

Pairs are kept as records (:mod:`.records`, ``PAIR_COLS`` columns, keyed
``gid_a * n_global + gid_b`` with ``gid_a < gid_b``) sorted by key. After each
migration the solver rebuilds its local list from them: :func:`dedupe_pairs` (a pair
held by two ranks arrives twice), :func:`keep_pairs` (pairs touching an owned automaton;
unlinked ones within the search radius), :func:`new_pairs` (cell-list search of pairs
not yet in the list) and :func:`merge_pairs`. Every step is ordered by key, so the list
is the same whatever the rank count.
"""
from __future__ import annotations

import numpy as np

from . import kernels as K
from .records import KIN_X, KIN_Z, LINKED, PR_GID_A, PR_GID_B, PR_STATE


def gid_lookup(gid):
    """A function ``lookup(g)`` -> local index of each gid in ``gid`` (-1 if absent).

    Owned gids are sorted; with contiguous strips so is the whole local list (owned,
    then the left and the right ghosts), and a contiguous gid range is looked up by
    offset instead of by binary search.
    """
    if K.strictly_increasing(gid):
        order = np.arange(gid.size, dtype=np.int64)
        sorted_gid = gid
    else:
        order = np.argsort(gid, kind="stable")
        sorted_gid = gid[order]

    dense = len(sorted_gid) > 0 and sorted_gid[-1] - sorted_gid[0] == len(sorted_gid) - 1
    g0 = int(sorted_gid[0]) if len(sorted_gid) else 0

    def lookup(g, order=order, sorted_gid=sorted_gid, dense=dense, g0=g0):
        if len(sorted_gid) == 0:  # a block that holds no automaton (all moved away)
            return np.full(np.shape(g), -1, np.int64)
        if dense:  # a contiguous gid range: direct offset
            pos = g - g0
            ok = (pos >= 0) & (pos < len(sorted_gid))
            return np.where(ok, order[np.where(ok, pos, 0)], -1)
        pos = np.searchsorted(sorted_gid, g)
        pos = np.minimum(pos, max(len(sorted_gid) - 1, 0))
        ok = (len(sorted_gid) > 0) & (sorted_gid[pos] == g) if len(sorted_gid) else np.zeros(g.shape, bool)
        return np.where(ok, order[pos], -1)

    return lookup


def dedupe_pairs(pairs, n_global):
    """Pair records sorted by key, first occurrence of each key kept, and their gids
    (npairs, 2) and keys. The list of the last search is already sorted and unique;
    only migration appends records (the fast path skips the copies)."""
    pg = pairs[:, PR_GID_A:PR_GID_B + 1].astype(np.int64)
    key = pg[:, 0] * n_global + pg[:, 1]
    if not K.strictly_increasing(key):
        o = np.argsort(key, kind="stable")
        first = np.empty(o.size, np.int8)
        K.first_of_sorted(key, o, first)
        o = o[first.view(bool)]
        pairs, pg, key = pairs[o], pg[o], key[o]
    return pairs, pg, key


def keep_pairs(pairs, pg, key, lookup, n_own, kin, r_cut, search):
    """The pairs touching an owned automaton, with the local indices of their ends;
    with ``search``, unlinked pairs whose ends are ``r_cut`` or more apart are dropped.
    Returns ``pairs, la, lb, key``."""
    la = lookup(pg[:, 0])
    lb = lookup(pg[:, 1])
    touch = ((la >= 0) & (la < n_own)) | ((lb >= 0) & (lb < n_own))
    if not touch.all():
        pairs, la, lb, key = pairs[touch], la[touch], lb[touch], key[touch]
    if np.any((la < 0) | (lb < 0)):
        raise RuntimeError("a pair partner is neither owned nor a ghost: ghost band too narrow for this motion")
    if search and len(la):
        xa, xb = kin[la, KIN_X:KIN_Z + 1], kin[lb, KIN_X:KIN_Z + 1]
        dist = np.hypot(*(xb - xa).T)
        keep = (pairs[:, PR_STATE] == LINKED) | (dist < r_cut)
        if not keep.all():
            pairs, la, lb, key = pairs[keep], la[keep], lb[keep], key[keep]
    return pairs, la, lb, key


def new_pairs(kin, gid, n_own, n_global, r_cut, key, d, initial):
    """Pairs closer than ``r_cut`` with an owned end that are not in the sorted ``key``
    list: their records (sorted by key; at the initial search, pairs at the lattice
    distance ``d`` are LINKED, all others unlinked contacts), local ends and keys.
    Returns None when there is none."""
    xs = np.ascontiguousarray(kin[:, KIN_X])
    zs = np.ascontiguousarray(kin[:, KIN_Z])
    dummy = np.zeros(0, np.int64)
    cnt = K.cell_search(xs, zs, gid, n_own, r_cut, dummy, dummy, False)
    ci = np.empty(cnt, np.int64)
    cj = np.empty(cnt, np.int64)
    K.cell_search(xs, zs, gid, n_own, r_cut, ci, cj, True)
    ckey = gid[ci] * n_global + gid[cj]
    old = np.empty(cnt, np.int8)
    K.in_sorted(key, ckey, old)
    new = old == 0
    ci, cj, ckey = ci[new], cj[new], ckey[new]
    if ci.size == 0:
        return None
    o = np.argsort(ckey, kind="stable")
    ci, cj, ckey = ci[o], cj[o], ckey[o]
    dx = kin[cj, KIN_X] - kin[ci, KIN_X]
    dz = kin[cj, KIN_Z] - kin[ci, KIN_Z]
    r = np.hypot(dx, dz)
    state = np.zeros(ci.size)
    if initial:
        state[r < d * (1 + 1e-6)] = LINKED
    rec = np.column_stack([gid[ci].astype(float), gid[cj].astype(float), dx / np.where(r > 0, r, 1),
                           dz / np.where(r > 0, r, 1), r, np.zeros(ci.size), np.zeros(ci.size), state])
    return rec, ci, cj, ckey


def merge_pairs(pairs, la, lb, key, new):
    """The union of two key-sorted pair lists (``new`` from :func:`new_pairs`), sorted by key."""
    rec, ci, cj, ckey = new
    merged = np.empty(key.size + ckey.size, np.int64)
    K.merge_order(key, ckey, merged)
    pairs = np.concatenate([pairs, rec])[merged]
    la = np.concatenate([la, ci])[merged]
    lb = np.concatenate([lb, cj])[merged]
    key = np.concatenate([key, ckey])[merged]
    return pairs, la, lb, key
