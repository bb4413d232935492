"""The grid on px x pz blocks gives bit for bit the answer of one rank.

Reference: the 1-rank run itself (today's strip code).  Node forces are gathered in a
fixed order and the zones next to a block edge are recomputed from the same node values
on both sides, so any difference, even in the last bit, is a decomposition bug; only
the energy, a sum over ranks, is added in another order (agrees to 1e-12).

One 6-rank job (tests/mpi/grid_blocks_case.py) runs the four variants (lumped and
corrected mass, large and small strain) of tests/mpi/grid_parallel_case.py's 48 x 30
grid on every shape, to pay the start of a job once.  ``[px, 1]`` blocks are strips,
today's code path (also in test_grid_parallel.py), so 2 x 1 and 4 x 1 run with
``PARMCA_TEST_FULL=1`` only, with 1 x 4 (the bottom absorbing strip crossing a block
edge) and 2 x 3.
"""
import shutil

import numpy as np
import pytest

from tests.conftest import run_mpi
from tests.sizes import FULL, full_only
from tests.mpi.test_restart import assert_same_output

VARIANTS = ("lumped", "corrected", "lumped-small", "corrected-small")
#: shapes run in the one job of the fixture (on 6 ranks; 1 x 3 the 3-rank case); 2 x 1 and 4 x 1 are strips
SHAPES = ["1x1", "1x2", "1x3", "2x2", "3x2", "2x2<4x1"] + (["2x1", "4x1", "1x4", "2x3"] if FULL else [])


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The results of every shape and variant, from one 6-rank job."""
    d = tmp_path_factory.mktemp("grid_blocks")
    run_mpi(6, ["tests/mpi/grid_blocks_case.py", d, ",".join(VARIANTS), ",".join(SHAPES)], timeout=900)
    return lambda shape: {v: dict(np.load(d / f"{shape.replace('<', '-from-')}_{v}.npz")) for v in VARIANTS}


def assert_same(ref, got):
    for v in VARIANTS:
        r, g = ref[v], got[v]
        assert np.abs(r["traces"]).max() > 0
        assert (g["covered"] == 1).all(), f"{v}: the blocks do not tile the grid"
        for name in ("traces", "vx", "vz", "pressure", "von_mises"):
            assert r[name].shape == g[name].shape
            assert np.array_equal(r[name], g[name]), \
                f"{v} {name}: max |diff| = {np.abs(r[name] - g[name]).max()}"
        np.testing.assert_allclose(g["energy"], r["energy"], rtol=1e-12, atol=0, err_msg=v)


@pytest.mark.parametrize("shape", ["1x2", "1x3", "2x2", "3x2", pytest.param("2x1", marks=full_only),
                                   pytest.param("4x1", marks=full_only), pytest.param("1x4", marks=full_only),
                                   pytest.param("2x3", marks=full_only)])
def test_blocks_are_bit_for_bit_one_rank(runs, shape):
    assert_same(runs("1x1"), runs(shape))


def test_state_of_strips_continues_on_blocks(runs):
    """Half-way the 4 x 1 strips hand their state to 2 x 2 blocks (what a checkpoint
    restart on another decomposition does, :func:`parmca.model._grid_share`)."""
    assert_same(runs("1x1"), runs("2x2<4x1"))


LAMB = ["lamb-grid", "--set", "time.duration=0.3", "--set", "grid.dx=10", "--set", "output.snapshot_interval=0.05"]


def test_lamb_on_blocks_writes_the_one_rank_file_and_restarts_on_strips(tmp_path):
    """``parmca run lamb-grid`` on 1 x 2 blocks writes the 1-rank output file (receivers,
    sources, the 2D hyperslabs of the snapshots and initial positions), and its
    checkpoint, read on the same 2 ranks cut into 2 x 1 strips, finishes the run with it
    too (2 ranks keep the test cheap; 2 x 2 on 4 ranks is the same code)."""
    ref, blk = tmp_path / "ref", tmp_path / "blocks"
    run_mpi(1, ["-m", "parmca.cli", "run", *LAMB, "--out", ref], timeout=300)
    run_mpi(2, ["-m", "parmca.cli", "run", *LAMB, "--set", "layout.grid_blocks=[1,2]",
                "--set", "output.checkpoint_interval=60", "--out", blk], timeout=300)
    assert_same_output(ref / "parmca.h5", blk / "parmca.h5", energy_rtol=1e-12)
    again = tmp_path / "again"
    shutil.copytree(blk, again)
    run_mpi(2, ["-m", "parmca.cli", "run", *LAMB, "--set", "layout.grid_blocks=[2,1]", "--out", again,
                "--restart", again / "checkpoint.h5"], timeout=300)
    assert_same_output(ref / "parmca.h5", again / "parmca.h5", energy_rtol=1e-12)


# -- hybrid cases: the grid on blocks meets the automata (strips) at a matching line -----
#
# Reference: the 1-rank run of the same case. Only the grid blocks along the line take
# part in the coupling, each with the stretch of node rows (vertical line) or columns
# (horizontal line) it holds; the reactions on a node are summed in the one global
# contact order, so every dataset agrees bit for bit, the energies (sums over ranks) to
# round-off. 40 x 20 zones and 40 x 20 automata, 90 steps.

#: lamb-hybrid on 800 m x 200 m at dx = d = 10 m: grid left of x = 0, automata right
HYBRID = ["lamb-hybrid", "--set", "medium.x_min=-400", "--set", "medium.x_max=400", "--set", "medium.depth=200",
          "--set", "grid.dx=10", "--set", "mca.d=10", "--set", "boundaries.absorbing_width=50",
          "--set", "time.duration=0.15", "--set", "output.snapshot_interval=0.05",
          "--set", 'receiver_lines=[{name="surface", x_start=-300.0, x_end=300.0, z_start=0.0, z_end=0.0, '
                   'count=13}]']
#: a horizontal line z = -200 m: automata above, the grid (20 x 20 zones) below
HORIZONTAL = ["plane-p-grid-to-mca-horizontal", "--set", "medium.x_min=-100", "--set", "medium.x_max=100",
              "--set", "medium.depth=400", "--set", "medium.matching_lines=[-200.0]", "--set", "grid.dx=10",
              "--set", "mca.d=10", "--set", "receivers=[]", "--set", "boundaries.absorbing_width=60",
              "--set", "time.duration=0.15", "--set", "output.snapshot_interval=0.05"]


def run_case(nranks, case, out, *extra):
    run_mpi(nranks, ["-m", "parmca.cli", "run", *case, *extra, "--out", out], timeout=300)
    return out / "parmca.h5"


@pytest.fixture(scope="module")
def hybrid_serial(tmp_path_factory):
    return run_case(1, HYBRID, tmp_path_factory.mktemp("hybrid_serial"))


def assert_moves(path, regions=("grid", "mca")):
    """The reference is not a field at rest (a comparison of zeros proves nothing)."""
    import h5py
    with h5py.File(path, "r") as f:
        for region in regions:
            assert np.abs(f[f"snapshots/{region}/vz"][...]).max() > 0, region


def test_lamb_hybrid_on_2x2_grid_blocks_writes_the_one_rank_file(hybrid_serial, tmp_path):
    """The done-means of issue 13: ``mpirun -n 4 parmca run lamb-hybrid --set
    layout.grid_blocks=[2,2]`` gives the 1-rank traces and fields. The line's node
    columns are split in z over the two blocks of the right-hand block column (ranks 2
    and 3), and the automata next to the line are on rank 0 (shared placement), so
    every stretch travels between two ranks."""
    got = run_case(4, HYBRID, tmp_path, "--set", "layout.grid_blocks=[2,2]", "--set", "layout.placement=shared")
    assert_moves(hybrid_serial)
    assert_same_output(hybrid_serial, got, energy_rtol=1e-12)


@pytest.mark.parametrize("blocks", ["1,3", pytest.param("3,2", marks=full_only)])
def test_lamb_hybrid_on_3_and_6_ranks_of_grid_blocks(hybrid_serial, tmp_path, blocks):
    """Issue 13's 3- and 6-rank hybrid runs: 1 x 3 blocks split the line's node columns
    over three ranks in z (CI, 6 CPU s); 3 x 2 blocks put the line in the right-hand block
    column of two ranks and four grid blocks take no part in it (shared placement: the
    automata strips lie on the same six ranks; ``PARMCA_TEST_FULL=1``, 80 CPU s: six
    ranks oversubscribed on two cores). Bit for bit the 1-rank file."""
    n = int(np.prod([int(b) for b in blocks.split(",")]))
    got = run_case(n, HYBRID, tmp_path, "--set", f"layout.grid_blocks=[{blocks}]", "--set", "layout.placement=shared")
    assert_same_output(hybrid_serial, got, energy_rtol=1e-12)


@pytest.mark.parametrize("strips, blocks", [("2,1", "1,2"), pytest.param("4,1", "2,2", marks=full_only)])
def test_lamb_hybrid_checkpoint_of_strips_restarts_on_blocks(hybrid_serial, tmp_path, strips, blocks):
    """A hybrid run on strips with a checkpoint at step 50, restarted from it on the
    same ranks with the grid cut into blocks: the grid state is re-cut by columns and
    rows, the automata and the line's contacts stay on their strips; the output is the
    1-rank file. In CI 2 x 1 -> 1 x 2 on 2 ranks (the automata next to the line are on
    rank 0, which also holds the bottom stretch of the line: the copy path), 4 x 1 ->
    2 x 2 with ``PARMCA_TEST_FULL=1``."""
    n = 2 if strips == "2,1" else 4
    first = tmp_path / "strips"
    run_case(n, HYBRID, first, "--set", "layout.placement=shared", "--set", f"layout.grid_blocks=[{strips}]",
             "--set", "output.checkpoint_interval=50")
    assert_same_output(hybrid_serial, first / "parmca.h5", energy_rtol=1e-12)
    again = tmp_path / "again"
    shutil.copytree(first, again)
    run_case(n, HYBRID, again, "--set", "layout.placement=shared", "--set", f"layout.grid_blocks=[{blocks}]",
             "--restart", again / "checkpoint.h5")
    assert_same_output(hybrid_serial, again / "parmca.h5", energy_rtol=1e-12)


def test_horizontal_line_on_1x2_grid_blocks_is_bit_for_bit_one_rank(tmp_path):
    """The grid below a horizontal line on 1 x 2 blocks: only the top block (rank 1)
    holds the line's node rows and couples, with both automata strips; the bottom
    block takes no part in the line."""
    ref = run_case(1, HORIZONTAL, tmp_path / "serial")
    got = run_case(2, HORIZONTAL, tmp_path / "blocks", "--set", "layout.grid_blocks=[1,2]",
                   "--set", "layout.placement=shared")
    assert_moves(ref)
    assert_same_output(ref, got, energy_rtol=1e-12)


@pytest.mark.skipif(not FULL, reason="4 ranks on a horizontal line: set PARMCA_TEST_FULL=1 (1 x 2 runs in CI)")
def test_horizontal_line_on_2x2_grid_blocks_is_bit_for_bit_one_rank(tmp_path):
    """2 x 2 blocks: the top row of blocks (ranks 1 and 3) shares the line with the
    four automata strips, each pair over the x range they share."""
    ref = run_case(1, HORIZONTAL, tmp_path / "serial")
    got = run_case(4, HORIZONTAL, tmp_path / "blocks", "--set", "layout.grid_blocks=[2,2]",
                   "--set", "layout.placement=shared")
    assert_same_output(ref, got, energy_rtol=1e-12)


#: automata half the pitch: two sub-steps per grid step, with the grid's edge at the line,
#: on a lumped grid (a corrected grid mass takes no sub-steps)
SUBSTEPS = ["--set", "mca.d=5", "--set", "grid.mass=lumped"]


@pytest.fixture(scope="module")
def substeps_serial(tmp_path_factory):
    """The 1-rank runs, made when a test first needs them (CI needs the vertical one only)."""
    runs = {}

    def get(line):
        if line not in runs:
            runs[line] = run_case(1, (HYBRID if line == "vertical" else HORIZONTAL) + SUBSTEPS,
                                  tmp_path_factory.mktemp(f"sub_{line}"))
        return runs[line]
    return get


@pytest.mark.parametrize("line, blocks", [("vertical", "1,2"), pytest.param("horizontal", "1,2", marks=full_only),
                                          pytest.param("vertical", "2,2", marks=full_only),
                                          pytest.param("horizontal", "2,2", marks=full_only)])
def test_substeps_on_grid_blocks_are_bit_for_bit_one_rank(substeps_serial, tmp_path, line, blocks):
    """Automata half the pitch (two sub-steps per grid step) on grid blocks. Vertical
    line: the sub-stepped node columns at the line cross the blocks of the block column,
    which trade the band's ghost node rows at every sub-step. Horizontal line: only the
    row of blocks at the line sub-steps its node rows, trading edge columns with its
    left and right neighbours; the blocks below keep the grid step. CI runs the vertical
    line on 1 x 2; ``PARMCA_TEST_FULL=1`` adds the horizontal line and both on 2 x 2."""
    n = 2 if blocks == "1,2" else 4
    got = run_case(n, (HYBRID if line == "vertical" else HORIZONTAL) + SUBSTEPS, tmp_path,
                   "--set", f"layout.grid_blocks=[{blocks}]", "--set", "layout.placement=shared")
    ref = substeps_serial(line)
    assert_moves(ref)
    assert_same_output(ref, got, energy_rtol=1e-12)


# -- automata on blocks at a matching line ------------------------------------------
#
# The automata next to a vertical line are split in z over their block column at the
# line (at a horizontal line: in x over their row of blocks at the line); each automata
# rank and each grid rank whose rows (columns) meet exchange contact forces and node
# velocities, and the grid rank sums the reactions in the one global contact order, so
# the 1-rank file comes out bit for bit (energies to round-off).


def assert_mca_blocks_match(case, ref, out, mca, grid):
    """``case`` with the automata on ``mca`` blocks and the grid on ``grid`` blocks (shared
    placement) writes the 1-rank file ``ref``."""
    n = int(np.prod([int(b) for b in mca.split(",")]))
    got = run_case(n, case, out, "--set", f"layout.mca_blocks=[{mca}]", "--set", f"layout.grid_blocks=[{grid}]",
                   "--set", "layout.placement=shared")
    assert_moves(ref)
    assert_same_output(ref, got, energy_rtol=1e-12)


@pytest.mark.parametrize("mca, grid", [("1,2", "2,1"), pytest.param("2,2", "2,2", marks=full_only),
                                       pytest.param("1,3", "3,1", marks=full_only)])
def test_lamb_hybrid_on_mca_blocks_is_bit_for_bit_one_rank(hybrid_serial, tmp_path, mca, grid):
    """lamb-hybrid with the automata on blocks. CI: 1 x 2 automata blocks and 2 x 1 grid
    strips on 2 ranks: the line's node columns are on rank 1, the automata next to it
    on ranks 0 (bottom rows, the pair across ranks) and 1 (top rows, the copy path).
    ``PARMCA_TEST_FULL=1``: 2 x 2 automata and grid blocks on 4 ranks (two grid stretches
    times two automata stretches, all across ranks; the automata blocks off the line take
    no part) and 1 x 3 on 3 ranks."""
    assert_mca_blocks_match(HYBRID, hybrid_serial, tmp_path, mca, grid)


@pytest.mark.skipif(not FULL, reason="hexagonal and mirrored lines on automata blocks: set PARMCA_TEST_FULL=1")
@pytest.mark.parametrize("variant, grid", [("hex", "1,4"), ("mirrored", "2,2")])
def test_lamb_hybrid_variants_on_mca_blocks_are_bit_for_bit_one_rank(tmp_path, variant, grid):
    """2 x 2 automata blocks with hexagonal automata (contacts at +-60 degrees, rows
    shifted by half a cell; the grid on 1 x 4 blocks: four node stretches against two
    automata stretches) and with the grid on the right of the line (the automata's
    right-hand block column at the line)."""
    extra = ["--set", "mca.packing=hex"] if variant == "hex" else ["--set", 'medium.regions=["mca","grid"]']
    ref = run_case(1, HYBRID + extra, tmp_path / "serial")
    got = run_case(4, HYBRID + extra, tmp_path / "blocks", "--set", "layout.mca_blocks=[2,2]", "--set",
                   f"layout.grid_blocks=[{grid}]", "--set", "layout.placement=shared")
    assert_moves(ref)
    assert_same_output(ref, got, energy_rtol=1e-12)


@pytest.mark.parametrize("first, then", [("1,2", "2,1"), pytest.param("2,1", "1,2", marks=full_only)])
def test_lamb_hybrid_checkpoint_of_mca_blocks_restarts_on_strips(hybrid_serial, tmp_path, first, then):
    """A checkpoint of the automata on 1 x 2 blocks, restarted on 2 x 1 strips (and with
    ``PARMCA_TEST_FULL=1`` the other way round): the line's contacts are numbered, every
    automata rank of the line takes its own; the output is the 1-rank file."""
    one = tmp_path / "first"
    run_case(2, HYBRID, one, "--set", "layout.placement=shared", "--set", f"layout.mca_blocks=[{first}]",
             "--set", "output.checkpoint_interval=50")
    again = tmp_path / "again"
    shutil.copytree(one, again)
    run_case(2, HYBRID, again, "--set", "layout.placement=shared", "--set", f"layout.mca_blocks=[{then}]",
             "--restart", again / "checkpoint.h5")
    assert_same_output(hybrid_serial, again / "parmca.h5", energy_rtol=1e-12)


@pytest.fixture(scope="module")
def horizontal_serial(tmp_path_factory):
    return run_case(1, HORIZONTAL, tmp_path_factory.mktemp("horizontal_serial"))


@pytest.mark.parametrize("mca, grid", [("1,2", "1,2"), pytest.param("2,2", "4,1", marks=full_only),
                                       pytest.param("2,2", "2,2", marks=full_only)])
def test_horizontal_line_on_mca_blocks_is_bit_for_bit_one_rank(horizontal_serial, tmp_path, mca, grid):
    """The automata above a horizontal line on blocks: only their bottom row of blocks
    couples. CI: 1 x 2 automata and grid blocks on 2 ranks (the automata's bottom block
    on rank 0 meets the grid's top block on rank 1; the others take no part).
    ``PARMCA_TEST_FULL=1``: 2 x 2 automata blocks (ranks 0 and 2 at the line) with 4 grid
    strips or 2 x 2 grid blocks."""
    assert_mca_blocks_match(HORIZONTAL, horizontal_serial, tmp_path, mca, grid)


@pytest.mark.skipif(not FULL, reason="sub-steps on automata blocks: set PARMCA_TEST_FULL=1")
@pytest.mark.parametrize("line", ["vertical", "horizontal"])
def test_substeps_on_mca_blocks_are_bit_for_bit_one_rank(substeps_serial, tmp_path, line):
    """Automata half the pitch (two sub-steps per grid step) on 2 x 2 automata blocks
    and 2 x 2 grid blocks: the line's exchange runs once per sub-step between the pairs."""
    got = run_case(4, (HYBRID if line == "vertical" else HORIZONTAL) + SUBSTEPS, tmp_path,
                   "--set", "layout.mca_blocks=[2,2]", "--set", "layout.grid_blocks=[2,2]",
                   "--set", "layout.placement=shared")
    assert_same_output(substeps_serial(line), got, energy_rtol=1e-12)


def test_bench_scaling_counts_the_block_halo():
    """``parmca bench scaling`` on 1 x 2 blocks of lamb-grid's 80 x 20 grid (corrected
    mass): per step each block sends the other two messages, its owned node row (81
    nodes of x, z, vx, vz: 81 x 32 B) and the F/m of that row (81 x 16 B), and nothing
    else point to point (the counts its BENCHMARKS.md figures rest on)."""
    proc = run_mpi(2, ["-m", "parmca.cli", "bench", "scaling", "--quick", "--case", "lamb-grid",
                       "--set", "layout.grid_blocks=[1,2]"], timeout=300)
    rows = {r.split("|")[1].strip(): [c.strip() for c in r.strip().strip("|").split("|")]
            for r in proc.stdout.splitlines() if r.startswith("| ")}
    for rank in ("0", "1"):
        assert rows[rank][1:3] == ["2", str(81 * 32 + 81 * 16)], rows[rank]
    assert "1 x 2 blocks" in proc.stdout
