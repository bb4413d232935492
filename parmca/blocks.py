"""The shape of a region's ``px x pz`` block decomposition: halo volumes and the choice.

A region of ``nx x nz`` items (grid zones, automaton columns x rows) on ``P`` ranks is
cut into ``px`` ranges of columns times ``pz`` ranges of rows, each range split evenly
(sizes differ by at most one, as :func:`split_range`). A block exchanges with its
neighbours one layer of items around it, the *halo*: ``2 (w + h) + 4`` items for an
interior block of ``w x h`` items, fewer at the region's edges. With strips
(``pz = 1``) the halo stays ``2 nz`` whatever ``P``, while the work per rank falls as
``1 / P``; blocks keep the halo near the perimeter of a square of the same area,
``4 sqrt(nx nz / P)`` (docs/decomposition.md).

:func:`choose_blocks` picks, among the factorisations ``P = px pz`` whose blocks hold at
least ``min_items`` columns and rows, the one whose worst rank has the smallest halo,
as ``MPI_Dims_create`` does for a square domain but weighted by the region's shape
(a wide region gets more blocks along x). Ties go to the larger ``px`` (fewer cuts
across z, and strips where they are as good). This module needs neither MPI nor numba,
so ``parmca check`` can plan decompositions for any rank count.
"""
from __future__ import annotations

import numpy as np


class BlockError(ValueError):
    """A ``px x pz`` block decomposition that cannot be realised for this region."""


def split_range(n: int, parts: int) -> tuple:
    """Split ``n`` items into ``parts`` contiguous ``[start, stop)`` ranges whose sizes
    differ by at most 1 (the larger ones last)."""
    edges = [(n * k) // parts for k in range(parts + 1)]
    return tuple((edges[k], edges[k + 1]) for k in range(parts))


def factor_pairs(p: int) -> list:
    """All ``(px, pz)`` with ``px * pz == p``, ``px`` decreasing (strips first)."""
    if p < 1:
        raise BlockError(f"a decomposition needs at least one rank, got {p}")
    return [(p // d, d) for d in range(1, p + 1) if p % d == 0]


def block_sizes(nx: int, nz: int, px: int, pz: int):
    """Widths (px,) and heights (pz,) of the blocks, in items."""
    w = np.array([b - a for a, b in split_range(nx, px)])
    h = np.array([b - a for a, b in split_range(nz, pz)])
    return w, h


def halo_items(nx: int, nz: int, px: int, pz: int, depth=(1.0, 1.0)) -> np.ndarray:
    """Items in the ring around each block that lie inside the region, (px, pz).

    That is what a block receives per exchange: its edge neighbours' facing columns or
    rows and, where it has them, the corner items of its diagonal neighbours. ``depth``
    is the ring's width in (columns, rows): one item for the grid, the ghost band for the
    automata (:func:`parmca.mca.migration.ghost_depth`, on average over the rows).
    """
    w, h = block_sizes(nx, nz, px, pz)
    dx, dz = depth
    has_l = np.arange(px) > 0
    has_r = np.arange(px) < px - 1
    has_b = np.arange(pz) > 0
    has_t = np.arange(pz) < pz - 1
    sides = (dx * (has_l.astype(int) + has_r)[:, None] * h[None, :]
             + dz * (has_b.astype(int) + has_t)[None, :] * w[:, None])
    corners = ((has_l[:, None] & has_b[None, :]).astype(int) + (has_l[:, None] & has_t[None, :])
               + (has_r[:, None] & has_b[None, :]) + (has_r[:, None] & has_t[None, :]))
    return sides + dx * dz * corners


def block_items(nx: int, nz: int, px: int, pz: int) -> np.ndarray:
    """Items owned by each block, (px, pz)."""
    w, h = block_sizes(nx, nz, px, pz)
    return w[:, None] * h[None, :]


def check_blocks(name: str, key: str, nx: int, nz: int, blocks, ranks: int, min_items: int) -> tuple:
    """Validate a forced ``[px, pz]`` for a region; returns it as a tuple of ints.

    Raises
    ------
    BlockError
        Naming ``key`` when ``blocks`` is not two positive integers, when ``px * pz``
        differs from the region's rank count, or when a block would hold fewer than
        ``min_items`` columns or rows.
    """
    try:
        px, pz = (int(b) for b in blocks)
    except (TypeError, ValueError):
        raise BlockError(f"{key} = {blocks!r}: give two positive integers [px, pz]") from None
    if px < 1 or pz < 1:
        raise BlockError(f"{key} = [{px}, {pz}]: both must be >= 1")
    if px * pz != ranks:
        raise BlockError(f"{key} = [{px}, {pz}] makes {px * pz} blocks but the {name} region has {ranks} rank(s); "
                         f"px * pz must equal it (factorisations: "
                         f"{', '.join(f'[{a}, {b}]' for a, b in factor_pairs(ranks))})")
    if nx < px * min_items or nz < pz * min_items:
        raise BlockError(f"{key} = [{px}, {pz}]: the {name} region has {nx} x {nz} items, so blocks would hold "
                         f"fewer than {min_items} columns or rows (need nx >= {min_items} px and nz >= "
                         f"{min_items} pz)")
    return px, pz


def choose_blocks(nx: int, nz: int, ranks: int, min_items: int = 1) -> tuple:
    """The ``(px, pz)`` with the smallest worst-rank halo for ``nx x nz`` items.

    Only factorisations whose blocks hold at least ``min_items`` columns and rows are
    considered; among equal halos the one with the smaller largest block, then the
    larger ``px``.

    Raises
    ------
    BlockError
        When no factorisation of ``ranks`` gives blocks that large.
    """
    best, best_key = None, None
    for px, pz in factor_pairs(ranks):
        if nx < px * min_items or nz < pz * min_items:
            continue
        key = (int(halo_items(nx, nz, px, pz).max()), int(block_items(nx, nz, px, pz).max()), -px)
        if best_key is None or key < best_key:
            best, best_key = (px, pz), key
    if best is None:
        raise BlockError(f"{ranks} ranks cannot cut {nx} x {nz} items into blocks of at least {min_items} "
                         f"columns and rows; run on fewer ranks or refine the region")
    return best
