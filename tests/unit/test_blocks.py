"""Block decompositions: the halo volumes, the shape-aware choice, the case keys and their errors."""
import math

import numpy as np
import pytest

from parmca.blocks import block_items, choose_blocks, factor_pairs, halo_items, split_range
from parmca.case import CaseError, load_case
from parmca.check import check_report
from parmca.layout import Layout, LayoutError, RegionExtent


def ring_count(nx, nz, px, pz):
    """Worst-rank halo, counted cell by cell on a map of owners (independent of halo_items)."""
    owner = np.empty((nx, nz), np.int32)
    for ix, (a, b) in enumerate(split_range(nx, px)):
        for iz, (c, d) in enumerate(split_range(nz, pz)):
            owner[a:b, c:d] = ix * pz + iz
    worst = 0
    for ix, (a, b) in enumerate(split_range(nx, px)):
        for iz, (c, d) in enumerate(split_range(nz, pz)):
            ring = owner[max(a - 1, 0):b + 1, max(c - 1, 0):d + 1]
            worst = max(worst, int(np.count_nonzero(ring != ix * pz + iz)))
    return worst


def test_halo_items_counts_the_ring_around_each_block():
    for nx, nz, px, pz in [(12, 9, 3, 2), (10, 10, 1, 5), (7, 13, 7, 1), (20, 8, 4, 4)]:
        assert halo_items(nx, nz, px, pz).max() == ring_count(nx, nz, px, pz)
        assert block_items(nx, nz, px, pz).sum() == nx * nz


@pytest.mark.parametrize("ranks", [4, 16, 64, 1024])
def test_choice_for_4000_x_2000_is_within_10_percent_of_the_best(ranks):
    nx, nz = 4000, 2000
    px, pz = choose_blocks(nx, nz, ranks)
    assert px * pz == ranks
    chosen = int(halo_items(nx, nz, px, pz).max())
    # the best over every factorisation, counted independently of the chooser's counter
    best = min(ring_count(nx, nz, a, b) for a, b in factor_pairs(ranks))
    assert chosen <= 1.10 * best
    # and against the continuous optimum: a square block of the same area has the
    # perimeter 4 sqrt(A) (+ 4 corners once it has neighbours all round)
    area = nx * nz / ranks
    neighbours = 4 if ranks >= 16 else 2  # 2 x 2: every block is a corner block
    bound = neighbours * math.sqrt(area) + (4 if ranks >= 16 else 1)
    assert chosen <= 1.10 * bound
    # strips keep a full column height each side: blocks win once there are interior blocks
    if ranks >= 16:
        assert chosen < 0.8 * halo_items(nx, nz, ranks, 1).max()


def test_the_choice_follows_the_shape_and_the_minimum_block():
    assert choose_blocks(4000, 2000, 8) == (4, 2)
    assert choose_blocks(2000, 4000, 8) == (2, 4)
    assert choose_blocks(100, 100, 4, min_items=4) == (2, 2)
    # a thin region stays in strips: 8 rows cannot take 2 blocks of 5 rows
    assert choose_blocks(1000, 8, 4, min_items=5) == (4, 1)
    with pytest.raises(ValueError, match="cannot cut 10 x 10 items"):
        choose_blocks(10, 10, 7, min_items=4)


def grid(nx=48, nz=30):
    return [RegionExtent("grid", nx, nz, 0.0, float(nx), z_min=-float(nz), z_max=0.0)]


def test_forced_blocks_and_their_shares():
    lay = Layout(None, grid(), size=6, block_settings={"grid": (3, 2)})
    assert lay.blocks == {"grid": (3, 2)}
    shares = lay.shares("grid")
    cover = np.zeros((48, 30), int)
    for _, (a, b), (c, d), _ in shares:
        cover[a:b, c:d] += 1
    assert (cover == 1).all()
    assert [k for k, *_ in shares] == list(range(6))
    text = lay.describe()
    assert "3 x 2 blocks" in text and "rank 5: columns 32-47, rows 15-29" in text and "halo per rank" in text
    assert Layout(None, grid(), size=6, block_settings={"grid": (0, 0)}).blocks["grid"] == (3, 2)
    # many ranks: the first and last listed, the halo as a range (the text is an HDF5 attribute)
    big = Layout(None, grid(4000, 2000), size=1024, block_settings={"grid": (0, 0)}).describe()
    assert "64 x 16 blocks" in big and "rank 1023: columns 3937-3999, rows 1875-1999" in big
    assert "... (1006 more ranks)" in big and "items over 1024 ranks" in big and len(big) < 4000
    assert "rank 500: columns" in Layout(None, grid(4000, 2000), size=1024,
                                         block_settings={"grid": (0, 0)}).describe(every_rank=True)
    # [ranks, 1] is the strip decomposition, and so is leaving the key out
    assert Layout(None, grid(), size=6, block_settings={"grid": (6, 1)}).describe() == \
        Layout(None, grid(), size=6).describe()


@pytest.mark.parametrize("blocks, match", [
    ((4, 2), r"layout.grid_blocks = \[4, 2\] makes 8 blocks but the grid region has 6 rank\(s\)"),
    ((3, 2), r"layout.grid_blocks = \[3, 2\]: the grid region has 48 x 7 items, so blocks would hold fewer than 4"),
    ((2, 3, 1), r"layout.grid_blocks = \[2, 3, 1\]: give two integers"),
])
def test_bad_blocks_name_the_key(blocks, match):
    with pytest.raises(LayoutError, match=match):
        Layout(None, grid(nz=7), size=6, block_settings={"grid": blocks})


def test_automata_blocks_are_built_in_every_stacking():
    """Automata blocks are built alone, at matching lines and as zones inside the grid
    (``nested``, the zone coupling trading each stretch between its owners)."""
    hybrid = [RegionExtent("grid", 40, 20, -1.0, 0.0), RegionExtent("mca", 40, 20, 0.0, 1.0)]
    pure = Layout(None, [RegionExtent("mca", 40, 20, 0.0, 1.0)], size=4, block_settings={"mca": (2, 2)})
    assert pure.blocks["mca"] == (2, 2)
    assert Layout(None, [RegionExtent("mca", 40, 20, 0.0, 1.0)], size=4,
                  block_settings={"mca": (0, 0)}).blocks["mca"] == (2, 2)
    assert Layout(None, hybrid, "shared", size=4, block_settings={"mca": (2, 2)}).blocks["mca"] == (2, 2)
    zoned = [RegionExtent("grid", 40, 20, -1.0, 1.0), RegionExtent("mca", 20, 10, -0.5, 0.5)]
    assert Layout(None, zoned, "shared", size=4, block_settings={"mca": (2, 2)}, nested=True).blocks["mca"] == (2, 2)
    assert Layout(None, zoned, "shared", size=4, block_settings={"mca": (0, 0)}, nested=True).blocks["mca"] == (2, 2)
    # strips stay allowed everywhere; grid blocks in hybrid cases, also with automaton
    # sub-steps (2 per grid step here)
    Layout(None, zoned, "shared", size=4, block_settings={"grid": (2, 2), "mca": (4, 1)}, nested=True)
    Layout(None, hybrid, "shared", size=4, block_settings={"grid": (4, 1), "mca": (4, 1)})
    fine = [hybrid[0], RegionExtent("mca", 80, 40, 0.0, 1.0, substeps=2)]
    assert Layout(None, fine, "shared", size=4, block_settings={"grid": (2, 2)}).blocks["grid"] == (2, 2)
    assert Layout(None, hybrid, "shared", size=4, block_settings={"grid": (0, 0)}).blocks["grid"] == (2, 2)


def test_hybrid_mca_blocks_find_the_ranks_along_the_line():
    """Automata on blocks at a vertical line: their block column at the line, its
    automaton rows tiling 0..nrows; at a horizontal line their row of blocks at the
    line, its columns tiling the automata."""
    hybrid = [RegionExtent("grid", 40, 20, -1.0, 0.0), RegionExtent("mca", 40, 20, 0.0, 1.0)]
    lay = Layout(None, hybrid, "shared", size=6, block_settings={"grid": (2, 3), "mca": (3, 2)})
    line, = lay.matching_lines
    # the automata right of the line: their left block column (ix = 0), ranks 0 and 1
    assert line.mca_ranks == (0, 1) and line.mca_rank == 0 and line.mca_rows == ((0, 10), (10, 20))
    assert line.grid_ranks == (3, 4, 5)
    assert "<-> mca ranks 0 (automaton rows 0-9), 1 (automaton rows 10-19)" in lay.describe()
    mirrored = [RegionExtent("mca", 40, 20, -1.0, 0.0), RegionExtent("grid", 40, 20, 0.0, 1.0)]
    right = Layout(None, mirrored, "shared", size=6, block_settings={"mca": (2, 3)}).matching_lines[0]
    assert right.mca_ranks == (3, 4, 5) and right.mca_rows == ((0, 6), (6, 13), (13, 20))
    strips = Layout(None, hybrid, "shared", size=4).matching_lines[0]
    assert strips.mca_ranks == (0,) and strips.mca_rows == ((0, 20),)
    stacked = [RegionExtent("mca", 40, 20, -1.0, 1.0, z_min=-1.0, z_max=0.0),
               RegionExtent("grid", 40, 20, -1.0, 1.0, z_min=-2.0, z_max=-1.0)]
    h, = Layout(None, stacked, "shared", size=4, block_settings={"mca": (2, 2)}).matching_lines
    # the automata above the line: their bottom row of blocks (iz = 0)
    assert h.mca_ranks == (0, 2) and h.mca_columns == ((0, 20), (20, 40)) and h.grid_ranks == (0, 1, 2, 3)
    on_top = [RegionExtent("grid", 40, 20, -1.0, 1.0, z_min=-1.0, z_max=0.0),
              RegionExtent("mca", 40, 20, -1.0, 1.0, z_min=-2.0, z_max=-1.0)]
    h, = Layout(None, on_top, "shared", size=4, block_settings={"mca": (2, 2)}).matching_lines
    assert h.mca_ranks == (1, 3)  # the top row of blocks


def test_hybrid_grid_blocks_find_the_ranks_along_the_line():
    """A vertical line: the block column at the line, its node rows tiling 0..nz; a
    horizontal line: the row of blocks at the line, its columns tiling the grid."""
    hybrid = [RegionExtent("grid", 40, 20, -1.0, 0.0), RegionExtent("mca", 40, 20, 0.0, 1.0)]
    lay = Layout(None, hybrid, "shared", size=4, block_settings={"grid": (2, 2)})
    line, = lay.matching_lines
    assert line.grid_side == "left" and line.grid_ranks == (2, 3) and line.grid_rows == ((0, 10), (10, 21))
    assert line.mca_rank == 0 and "grid ranks 2 (node rows 0-9), 3 (node rows 10-20) <-> mca rank 0" in lay.describe()
    mirrored = [RegionExtent("mca", 40, 20, -1.0, 0.0), RegionExtent("grid", 40, 20, 0.0, 1.0)]
    right = Layout(None, mirrored, "shared", size=6, block_settings={"grid": (2, 3)}).matching_lines[0]
    assert right.grid_side == "right" and right.grid_ranks == (0, 1, 2) and right.mca_rank == 5
    assert right.grid_rows == ((0, 6), (6, 13), (13, 21))
    # strips: the one rank at the line, every row
    strips = Layout(None, hybrid, "shared", size=4).matching_lines[0]
    assert strips.grid_ranks == (3,) and strips.grid_rank == 3 and strips.grid_rows == ((0, 21),)
    stacked = [RegionExtent("mca", 40, 20, -1.0, 1.0, z_min=-1.0, z_max=0.0),
               RegionExtent("grid", 40, 20, -1.0, 1.0, z_min=-2.0, z_max=-1.0)]
    h, = Layout(None, stacked, "shared", size=4, block_settings={"grid": (2, 2)}).matching_lines
    # the grid below the line: its top row of blocks (iz = 1)
    assert h.grid_side == "below" and h.grid_ranks == (1, 3) and h.grid_columns == ((0, 20), (20, 40))
    on_top = [RegionExtent("grid", 40, 20, -1.0, 1.0, z_min=-1.0, z_max=0.0),
              RegionExtent("mca", 40, 20, -1.0, 1.0, z_min=-2.0, z_max=-1.0)]
    h, = Layout(None, on_top, "shared", size=4, block_settings={"grid": (2, 2)}).matching_lines
    assert h.grid_side == "above" and h.grid_ranks == (0, 2)  # the bottom row of blocks


def test_case_keys_and_check_printout():
    case = load_case("lamb-grid", ["layout.grid_blocks=[2, 2]"])
    assert case.layout.grid_blocks == (2, 2)
    text = check_report(case, None, ranks=4)
    assert "2 x 2 blocks" in text and "rank 3: columns 240-479, rows 80-159" in text
    with pytest.raises(CaseError, match=r"layout.grid_blocks = \[2\]: give two integers"):
        load_case("lamb-grid", ["layout.grid_blocks=[2]"])
    with pytest.raises(CaseError, match=r"layout.grid_blocks = \[0, 3\]"):
        load_case("lamb-grid", ["layout.grid_blocks=[0, 3]"])


def test_hybrid_check_printout():
    case = load_case("lamb-hybrid", ["layout.grid_blocks=[2, 2]", "layout.placement=shared"])
    text = check_report(case, None, ranks=4)
    assert "grid: 520 columns x 440 rows in 2 x 2 blocks" in text
    assert "matching line x = 0 m: grid on the left, grid ranks 2 (node rows 0-219), 3 (node rows 220-440) " \
           "<-> mca rank 0" in text
    fine = check_report(load_case("lamb-hybrid", ["layout.grid_blocks=[2, 2]", "mca.d=1.25", "grid.mass=lumped"]), None, ranks=4)
    assert "sub-steps        2 automaton steps" in fine and "2 x 2 blocks" in fine


def test_check_prints_the_automata_blocks():
    """``parmca check`` (Layout.describe) lists the automata's blocks, every rank's columns
    and rows and its halo, as for the grid."""
    lay = Layout(None, [RegionExtent("mca", 30, 20, 0.0, 30.0)], size=4, block_settings={"mca": (2, 2)})
    text = lay.describe(every_rank=True)
    assert "mca: 30 columns x 20 rows in 2 x 2 blocks (columns x rows)" in text
    assert "rank 1: columns 0-14, rows 10-19 (150 items)" in text
    assert "mca halo per rank: 0: 26, 1: 26, 2: 26, 3: 26 items" in text
    # with the hexagonal ghost band (1.5 columns, 2 rows): 10 x 1.5 + 15 x 2 + 1.5 x 2
    hexa = Layout(None, [RegionExtent("mca", 30, 20, 0.0, 30.0, halo_depth=(1.5, 2.0))], size=4,
                  block_settings={"mca": (2, 2)}).describe(every_rank=True)
    assert "mca halo per rank: 0: 48, 1: 48, 2: 48, 3: 48 items (the band of 1.5 columns and 2 rows" in hexa


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_automata_boxes_tile_the_region_and_hold_their_rows(packing):
    """The boxes of 3 x 4 automata blocks (:func:`parmca.mca.migration.owned_box`) share
    their edges to the bit, and every initial centre lies in the box of the block of its
    column and row, and in no other."""
    from types import SimpleNamespace

    from parmca.mca.migration import owned_box
    from parmca.mca.packing import centres, n_rows

    spec = SimpleNamespace(packing=packing, d=2.0, x0=-10.0, x1=20.0, z0=-37.0, z1=0.0)
    ncols, nrows = 15, n_rows(packing, spec.d, spec.z0, spec.z1)
    xb, zb = split_range(ncols, 3), split_range(nrows, 4)
    boxes = {}
    for ix, (a, b) in enumerate(xb):
        for iz, (c, e) in enumerate(zb):
            blk = SimpleNamespace(start=a, stop=b, columns=ncols, rows=nrows, zbounds=zb, row_start=c, row_stop=e)
            boxes[ix, iz] = owned_box(blk, spec)
    for (ix, iz), (x_lo, x_hi, z_lo, z_hi) in boxes.items():
        if ix + 1 < 3:
            assert x_hi == boxes[ix + 1, iz][0]
        if iz + 1 < 4:
            assert z_hi == boxes[ix, iz + 1][2]
    _, x, z, col, row = centres(packing, spec.d, spec.x0, spec.x1, spec.z0, spec.z1)
    up = nrows - 1 - row  # rows counted from the bottom, as the blocks count them
    for (ix, iz), (x_lo, x_hi, z_lo, z_hi) in boxes.items():
        inside = (x >= x_lo) & (x < x_hi) & (z >= z_lo) & (z < z_hi)
        mine = (col >= xb[ix][0]) & (col < xb[ix][1]) & (up >= zb[iz][0]) & (up < zb[iz][1])
        assert np.array_equal(inside, mine)
