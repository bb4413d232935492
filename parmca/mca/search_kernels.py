"""Neighbour-search kernels: the cell-list search of new pairs, the merging and
deduplication of sorted pair keys, and the CSR of each owned automaton's pairs.

Pairs are keyed ``gid_a * n_global + gid_b`` (gid_a < gid_b) and kept sorted by key;
see :mod:`.kernels` for the CSR convention.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def cell_search(x, z, gid, n_own, rc, out_i, out_j, fill):
    """Cell-list search of all pairs closer than ``rc`` with at least one owned end.

    Returns the number of pairs; when ``fill`` writes local indices (lower gid first)
    into ``out_i, out_j`` (call once to count, once to fill).
    """
    n = x.shape[0]
    if n == 0:
        return 0
    xmin = x[0]
    xmax = x[0]
    zmin = z[0]
    zmax = z[0]
    for i in range(n):
        xmin = min(xmin, x[i])
        xmax = max(xmax, x[i])
        zmin = min(zmin, z[i])
        zmax = max(zmax, z[i])
    ncx = int((xmax - xmin) / rc) + 1
    ncz = int((zmax - zmin) / rc) + 1
    head = np.full(ncx * ncz, -1, np.int64)
    nxt = np.empty(n, np.int64)
    cx = np.empty(n, np.int64)
    cz = np.empty(n, np.int64)
    for i in range(n):
        ix = int((x[i] - xmin) / rc)
        iz = int((z[i] - zmin) / rc)
        cx[i] = ix
        cz[i] = iz
        c = ix * ncz + iz
        nxt[i] = head[c]
        head[c] = i
    rc2 = rc * rc
    cnt = 0
    for i in range(n):
        for jx in range(max(cx[i] - 1, 0), min(cx[i] + 2, ncx)):
            for jz in range(max(cz[i] - 1, 0), min(cz[i] + 2, ncz)):
                j = head[jx * ncz + jz]
                while j >= 0:
                    if gid[j] > gid[i] and (i < n_own or j < n_own):
                        dx = x[j] - x[i]
                        dz = z[j] - z[i]
                        if dx * dx + dz * dz < rc2:
                            if fill:
                                out_i[cnt] = i
                                out_j[cnt] = j
                            cnt += 1
                    j = nxt[j]
    return cnt


@njit(cache=True)
def strictly_increasing(a):
    """True when ``a[k] < a[k+1]`` for all k (a sorted, duplicate-free key list)."""
    for k in range(a.shape[0] - 1):
        if a[k] >= a[k + 1]:
            return False
    return True


@njit(cache=True)
def first_of_sorted(key, order, out):
    """``out[k]`` = 1 where ``key[order[k]]`` differs from the previous one (sorted by a
    STABLE argsort, so the kept entry is the first occurrence: np.unique's return_index)."""
    n = order.shape[0]
    for k in range(n):
        out[k] = 1 if k == 0 or key[order[k]] != key[order[k - 1]] else 0


@njit(cache=True)
def in_sorted(sorted_keys, queries, out):
    """``out[k]`` = 1 where ``queries[k]`` occurs in ``sorted_keys`` (binary search)."""
    n = sorted_keys.shape[0]
    for k in range(queries.shape[0]):
        q = queries[k]
        lo = 0
        hi = n
        while lo < hi:
            mid = (lo + hi) >> 1
            if sorted_keys[mid] < q:
                lo = mid + 1
            else:
                hi = mid
        out[k] = 1 if lo < n and sorted_keys[lo] == q else 0


@njit(cache=True)
def merge_order(key_a, key_b, order):
    """Order of the union of two sorted key lists (a first on ties, like a stable sort
    of their concatenation): ``order[k]`` indexes the concatenation ``[a, b]``."""
    na = key_a.shape[0]
    nb = key_b.shape[0]
    i = 0
    j = 0
    k = 0
    while i < na and j < nb:
        if key_b[j] < key_a[i]:
            order[k] = na + j
            j += 1
        else:
            order[k] = i
            i += 1
        k += 1
    while i < na:
        order[k] = i
        i += 1
        k += 1
    while j < nb:
        order[k] = na + j
        j += 1
        k += 1


@njit(cache=True)
def build_csr(npairs, n_own, la, lb, ptr, ent):
    """CSR of the owned automata's pair entries sorted by the neighbour's gid, for pairs
    sorted by (gid_a, gid_b) with gid_a < gid_b: an automaton first sees the pairs of
    which it is the b-end (neighbour gids below its own, in increasing gid_a order),
    then those of which it is the a-end (increasing gid_b). Same result as a lexsort on
    (owner, neighbour gid)."""
    nb = np.zeros(n_own, np.int64)
    cnt = np.zeros(n_own, np.int64)
    for p in range(npairs):
        if la[p] < n_own:
            cnt[la[p]] += 1
        if lb[p] < n_own:
            cnt[lb[p]] += 1
            nb[lb[p]] += 1
    ptr[0] = 0
    for i in range(n_own):
        ptr[i + 1] = ptr[i] + cnt[i]
    pos_b = np.empty(n_own, np.int64)
    pos_a = np.empty(n_own, np.int64)
    for i in range(n_own):
        pos_b[i] = ptr[i]
        pos_a[i] = ptr[i] + nb[i]
    for p in range(npairs):
        b = lb[p]
        if b < n_own:
            ent[pos_b[b]] = -p - 1
            pos_b[b] += 1
        a = la[p]
        if a < n_own:
            ent[pos_a[a]] = p
            pos_a[a] += 1
