"""Migration of automata between strips or blocks, and the ghost records of the neighbour bands.

A rank owns the automata whose centre (at the last neighbour search) lies in its box
(:func:`owned_box`): the x-range of its strip, or the x-range times the z-range of its
block. At a neighbour search the automata that have left it move to the neighbour whose
box they entered (left or right on strips; any of the eight edge and corner neighbours
on blocks) as records of :mod:`.records` (``AUT_FIELDS``), together with every pair
record that touches them; each rank then receives copies (ghost records,
``GHOST_FIELDS``) of its neighbours' automata within the ghost band around its box,
the corner neighbours' included (:func:`ghost_sends`).
"""
from __future__ import annotations

import math

import numpy as np

from ..halo import exchange_neighbour_records
from .packing import geometry, row_shift
from .records import (AUT_COLS, AUT_FIELDS, GHOST_COLS, GHOST_FIELDS, KIN_X, KIN_Z, PAIR_COLS, PR_GID_A, PR_GID_B,
                      pack, unpack)


def aut_records(arrays, idx):
    """Automaton records (len(idx), AUT_COLS) of rows ``idx`` of the named arrays."""
    return pack(AUT_FIELDS, arrays, idx) if len(idx) else np.zeros((0, AUT_COLS))


def owned_box(decomposition, spec):
    """``(x_lo, x_hi, z_lo, z_hi)`` of the centres a rank owns: ``[x_lo, x_hi) x [z_lo, z_hi)``.

    A strip owns columns ``[start, stop)``: ``x0 + start d <= x < x0 + stop d``, any z.
    A block (:class:`parmca.layout.BlockDecomposition`, rows counted from the bottom)
    owns rows ``[c, e)`` too; its z-edges lie half-way between two rows of centres (the
    edge below bottom row ``j`` is ``z1 - d/2 - (nrows - j - 1/2) s``, one formula for
    both blocks that share it, so they agree to the bit). Edges on the region's sides
    are infinite, so an automaton that leaves the region stays with its rank.
    """
    st = decomposition
    d = spec.d
    x_lo = -math.inf if st.start == 0 else spec.x0 + st.start * d
    x_hi = math.inf if st.stop == st.columns else spec.x0 + st.stop * d
    rows = getattr(st, "zbounds", None)
    if rows is None or len(rows) == 1:
        return x_lo, x_hi, -math.inf, math.inf
    sp = geometry(spec.packing, d).row_spacing
    nrows = st.rows

    def edge(j):
        return spec.z1 - 0.5 * d - (nrows - j - 0.5) * sp

    c, e = st.row_start, st.row_stop
    return x_lo, x_hi, (-math.inf if c == 0 else edge(c)), (math.inf if e == nrows else edge(e))


def directions(x, z, box):
    """Per centre, the direction ``(dx, dz)`` (each -1, 0, 1) of the box it lies in,
    seen from ``box``; ``(0, 0)`` inside it."""
    x_lo, x_hi, z_lo, z_hi = box
    dx = np.where(x < x_lo, -1, np.where(x >= x_hi, 1, 0))
    dz = np.where(z < z_lo, -1, np.where(z >= z_hi, 1, 0))
    return dx, dz


def migrate(comm, links, own, pairs, box):
    """Send the automata of ``own`` (dict of the owned arrays) whose centre left ``box``
    (:func:`owned_box`) to the neighbour whose box they entered, with every pair record
    touching them (collective between neighbours).

    Parameters
    ----------
    links : sequence of (dx, dz, rank)
        The neighbours (``decomposition.links``).

    Returns the automata this rank owns now (dict: the kept ones in their order, then
    those received, in link order) and the pair records (the old ones, then the
    received ones; deduplicated later by :func:`.neighbours.dedupe_pairs`).
    """
    x, z = own["kin"][:, KIN_X], own["kin"][:, KIN_Z]
    dx, dz = directions(x, z, box)
    stay = np.nonzero((dx == 0) & (dz == 0))[0]
    known = np.zeros(x.shape, bool)
    known[stay] = True
    pg = pairs[:, PR_GID_A:PR_GID_B + 1].astype(np.int64)
    recs, prs = [], []
    for lx, lz, _ in links:
        go = np.nonzero((dx == lx) & (dz == lz))[0]
        known[go] = True
        recs.append(aut_records(own, go).reshape(-1, AUT_COLS))
        g = own["gid"][go]
        prs.append(pairs[np.isin(pg[:, 0], g) | np.isin(pg[:, 1], g)].reshape(-1, PAIR_COLS))
    if not known.all():
        # every direction out of a box whose edge is finite has a neighbour there
        raise RuntimeError("internal: an automaton left its box towards no neighbour")
    got = exchange_neighbour_records(comm, links, recs)
    pgot = exchange_neighbour_records(comm, links, prs)
    kept = {k: v[stay] for k, v in own.items()}
    recv = np.concatenate(got) if got else np.zeros((0, AUT_COLS))
    if recv.shape[0]:
        ra = unpack(AUT_FIELDS, recv)
        rx, rz = directions(ra["kin"][:, KIN_X], ra["kin"][:, KIN_Z], box)
        if np.any((rx != 0) | (rz != 0)):
            raise RuntimeError("an automaton crossed more than one strip or block between two neighbour searches")
        kept = {k: np.concatenate([kept[k], ra[k]]) for k in kept}
    return kept, np.concatenate([pairs] + pgot)


def ghost_depth(packing: str, skin: float) -> tuple[float, float]:
    """Width of the ghost band of :func:`ghost_sends` in lattice units: (columns per row,
    averaged over two rows, rows), counted on the undisturbed lattice.

    The band is ``d (1 + 2 skin)`` wide (the solver's pair cut-off ``d (1 + skin)`` plus
    the skin the automata may move between two searches). Centres lie ``s0 + j`` columns
    from a block's x-edge (``s0`` the row's shift, :func:`.packing.row_shift`, from the
    left edge, ``1 - s0`` from the right) and ``1/2 + j`` row spacings from its z-edge,
    which lies half-way between two rows (:func:`owned_box`). A centre exactly on the
    band's edge is counted: the smallest motion takes it in and out. For the default
    skin 1/4: square 2 columns and 2 rows, hexagonal 1.5 columns and 2 rows.
    """
    band = 1.0 + 2.0 * skin
    eps = 1e-9

    def count(first, spacing=1.0):
        return math.floor((band - first * spacing) / spacing + eps) + 1 if band >= first * spacing else 0

    shifts = [row_shift(packing, k) for k in (0, 1)]
    columns = max(sum(count(s) for s in shifts) / 2.0, sum(count(1.0 - s) for s in shifts) / 2.0)
    rows = count(0.5, geometry(packing, 1.0).row_spacing)
    return float(columns), float(rows)


def ghost_sends(x, z, box, band, links):
    """Per link, the owned rows whose centre lies within ``band`` of that neighbour's
    box: within ``band`` of the shared edge (edge neighbours) or of the shared corner in
    both x and z (corner neighbours), so that every rank gets the automata of the band
    around its box."""
    x_lo, x_hi, z_lo, z_hi = box
    near_x = {-1: x < x_lo + band, 0: np.ones(x.shape, bool), 1: x >= x_hi - band}
    near_z = {-1: z < z_lo + band, 0: np.ones(z.shape, bool), 1: z >= z_hi - band}
    return [np.nonzero(near_x[dx] & near_z[dz])[0] for dx, dz, _ in links]


def exchange_ghosts(comm, links, arrays, sends):
    """Ghost records (GHOST_FIELDS) from every neighbour, in link order, for the rows
    ``sends`` of the named arrays sent to them (collective between neighbours)."""
    if not links:
        return []
    return exchange_neighbour_records(comm, links, [pack(GHOST_FIELDS, arrays, s).reshape(-1, GHOST_COLS)
                                                    for s in sends])
