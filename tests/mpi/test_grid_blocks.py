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
import numpy as np
import pytest

from tests.conftest import run_cli_jobs, run_mpi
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
#: automata half the pitch: two sub-steps per grid step, with the grid's edge at the line,
#: on a lumped grid (a corrected grid mass takes no sub-steps)
SUBSTEPS = ["--set", "mca.d=5", "--set", "grid.mass=lumped"]
SHARED = ["--set", "layout.placement=shared"]


def blocks(region, shape):
    return ["--set", f"layout.{region}_blocks=[{shape}]"]


def ranks_of(shape):
    return int(np.prod([int(b) for b in shape.split(",")]))


def planned_runs():
    """Every ``parmca run`` of the tests below: ``(name, ranks, arguments, first)``, where a
    run with ``first`` restarts from the checkpoint of a copy of that earlier run's folder.
    The ``PARMCA_TEST_FULL=1`` shapes are planned only then."""
    runs = [("hybrid", 1, HYBRID, None), ("horizontal", 1, HORIZONTAL, None),
            ("substeps-vertical", 1, HYBRID + SUBSTEPS, None), ("lamb", 1, LAMB, None),
            ("lamb-1,2", 2, LAMB + blocks("grid", "1,2") + ["--set", "output.checkpoint_interval=60"], None),
            ("lamb-1,2-2,1", 2, LAMB + blocks("grid", "2,1"), "lamb-1,2"),
            ("grid-2,2", 4, HYBRID + blocks("grid", "2,2") + SHARED, None)]
    for shape in ["1,3", "3,2"]:
        runs.append((f"grid-{shape}", ranks_of(shape), HYBRID + blocks("grid", shape) + SHARED, None))
    for strips, shape in [("2,1", "1,2")] + ([("4,1", "2,2")] if FULL else []):
        n = ranks_of(strips)
        runs += [(f"strips-{strips}", n, HYBRID + SHARED + blocks("grid", strips)
                  + ["--set", "output.checkpoint_interval=50"], None),
                 (f"strips-{strips}-{shape}", n, HYBRID + SHARED + blocks("grid", shape), f"strips-{strips}")]
    for shape in ["1,2", "2,2"]:
        runs.append((f"horizontal-grid-{shape}", ranks_of(shape), HORIZONTAL + blocks("grid", shape) + SHARED, None))
    for line, shape in [("vertical", "1,2")] + ([("horizontal", "1,2"), ("vertical", "2,2"),
                                                 ("horizontal", "2,2")] if FULL else []):
        case = (HYBRID if line == "vertical" else HORIZONTAL) + SUBSTEPS
        runs.append((f"substeps-{line}-grid-{shape}", ranks_of(shape), case + blocks("grid", shape) + SHARED, None))
    mca_shapes = [("hybrid", "1,2", "2,1"), ("horizontal", "1,2", "1,2")]
    if FULL:
        mca_shapes += [("hybrid", "2,2", "2,2"), ("hybrid", "1,3", "3,1"), ("horizontal", "2,2", "4,1"),
                       ("horizontal", "2,2", "2,2")]
    for case, mca, grid in mca_shapes:
        runs.append((f"{case}-mca-{mca}-grid-{grid}", ranks_of(mca),
                     (HYBRID if case == "hybrid" else HORIZONTAL) + blocks("mca", mca) + blocks("grid", grid) + SHARED,
                     None))
    for first, then in [("1,2", "2,1")] + ([("2,1", "1,2")] if FULL else []):
        runs += [(f"mca-{first}", 2, HYBRID + SHARED + blocks("mca", first)
                  + ["--set", "output.checkpoint_interval=50"], None),
                 (f"mca-{first}-{then}", 2, HYBRID + SHARED + blocks("mca", then), f"mca-{first}")]
    if FULL:
        hex_ = ["--set", "mca.packing=hex"]
        mirrored = ["--set", 'medium.regions=["mca","grid"]']
        runs += [("hex", 1, HYBRID + hex_, None), ("mirrored", 1, HYBRID + mirrored, None),
                 ("hex-blocks", 4, HYBRID + hex_ + blocks("mca", "2,2") + blocks("grid", "1,4") + SHARED, None),
                 ("mirrored-blocks", 4, HYBRID + mirrored + blocks("mca", "2,2") + blocks("grid", "2,2") + SHARED,
                  None),
                 ("substeps-horizontal", 1, HORIZONTAL + SUBSTEPS, None)]
        for line in ("vertical", "horizontal"):
            case = (HYBRID if line == "vertical" else HORIZONTAL) + SUBSTEPS
            runs.append((f"substeps-{line}-mca-2,2", 4, case + blocks("mca", "2,2") + blocks("grid", "2,2") + SHARED,
                         None))
    return runs


@pytest.fixture(scope="module")
def output(tmp_path_factory):
    """``output(name)``: the ``parmca.h5`` of that planned run, all made by one job per rank
    count (:func:`tests.conftest.run_cli_jobs`; 5 jobs where there were 17)."""
    d = tmp_path_factory.mktemp("grid_blocks_hybrid")
    run_cli_jobs(d, planned_runs())
    return lambda name: d / name / "parmca.h5"


def test_lamb_on_blocks_writes_the_one_rank_file_and_restarts_on_strips(output):
    """``parmca run lamb-grid`` on 1 x 2 blocks writes the 1-rank output file (receivers,
    sources, the 2D hyperslabs of the snapshots and initial positions), and its
    checkpoint, read on the same 2 ranks cut into 2 x 1 strips, finishes the run with it
    too (2 ranks keep the test cheap; 2 x 2 on 4 ranks is the same code)."""
    assert_same_output(output("lamb"), output("lamb-1,2"), energy_rtol=1e-12)
    assert_same_output(output("lamb"), output("lamb-1,2-2,1"), energy_rtol=1e-12)


def assert_moves(path, regions=("grid", "mca")):
    """The reference is not a field at rest (a comparison of zeros proves nothing)."""
    import h5py
    with h5py.File(path, "r") as f:
        for region in regions:
            assert np.abs(f[f"snapshots/{region}/vz"][...]).max() > 0, region


def test_lamb_hybrid_on_2x2_grid_blocks_writes_the_one_rank_file(output):
    """The done-means of issue 13: ``mpirun -n 4 parmca run lamb-hybrid --set
    layout.grid_blocks=[2,2]`` gives the 1-rank traces and fields. The line's node
    columns are split in z over the two blocks of the right-hand block column (ranks 2
    and 3), and the automata next to the line are on rank 0 (shared placement), so
    every stretch travels between two ranks."""
    assert_moves(output("hybrid"))
    assert_same_output(output("hybrid"), output("grid-2,2"), energy_rtol=1e-12)


@pytest.mark.parametrize("shape", ["1,3", "3,2"])
def test_lamb_hybrid_on_3_and_6_ranks_of_grid_blocks(output, shape):
    """Issue 13's 3- and 6-rank hybrid runs: 1 x 3 blocks split the line's node columns
    over three ranks in z; 3 x 2 blocks put the line in the right-hand block column of
    two ranks and four grid blocks take no part in it (shared placement: the automata
    strips lie on the same six ranks; the 6-rank job, oversubscribed on two cores, some
    9 CPU s). Bit for bit the 1-rank file."""
    assert_same_output(output("hybrid"), output(f"grid-{shape}"), energy_rtol=1e-12)


@pytest.mark.parametrize("strips, shape", [("2,1", "1,2"), pytest.param("4,1", "2,2", marks=full_only)])
def test_lamb_hybrid_checkpoint_of_strips_restarts_on_blocks(output, strips, shape):
    """A hybrid run on strips with a checkpoint at step 50, restarted from it on the
    same ranks with the grid cut into blocks: the grid state is re-cut by columns and
    rows, the automata and the line's contacts stay on their strips; the output is the
    1-rank file. In CI 2 x 1 -> 1 x 2 on 2 ranks (the automata next to the line are on
    rank 0, which also holds the bottom stretch of the line: the copy path), 4 x 1 ->
    2 x 2 with ``PARMCA_TEST_FULL=1``."""
    assert_same_output(output("hybrid"), output(f"strips-{strips}"), energy_rtol=1e-12)
    assert_same_output(output("hybrid"), output(f"strips-{strips}-{shape}"), energy_rtol=1e-12)


@pytest.mark.parametrize("shape", ["1,2", "2,2"])
def test_horizontal_line_on_grid_blocks_is_bit_for_bit_one_rank(output, shape):
    """The grid below a horizontal line on 1 x 2 blocks: only the top block (rank 1)
    holds the line's node rows and couples, with both automata strips; the bottom
    block takes no part in the line. On 2 x 2 blocks the top row
    of blocks (ranks 1 and 3) shares the line with the four automata strips, each pair
    over the x range they share."""
    assert_moves(output("horizontal"))
    assert_same_output(output("horizontal"), output(f"horizontal-grid-{shape}"), energy_rtol=1e-12)


@pytest.mark.parametrize("line, shape", [("vertical", "1,2"), pytest.param("horizontal", "1,2", marks=full_only),
                                         pytest.param("vertical", "2,2", marks=full_only),
                                         pytest.param("horizontal", "2,2", marks=full_only)])
def test_substeps_on_grid_blocks_are_bit_for_bit_one_rank(output, line, shape):
    """Automata half the pitch (two sub-steps per grid step) on grid blocks. Vertical
    line: the sub-stepped node columns at the line cross the blocks of the block column,
    which trade the band's ghost node rows at every sub-step. Horizontal line: only the
    row of blocks at the line sub-steps its node rows, trading edge columns with its
    left and right neighbours; the blocks below keep the grid step. CI runs the vertical
    line on 1 x 2; ``PARMCA_TEST_FULL=1`` adds the horizontal line and both on 2 x 2."""
    ref = output(f"substeps-{line}")
    assert_moves(ref)
    assert_same_output(ref, output(f"substeps-{line}-grid-{shape}"), energy_rtol=1e-12)


# -- automata on blocks at a matching line ------------------------------------------
#
# The automata next to a vertical line are split in z over their block column at the
# line (at a horizontal line: in x over their row of blocks at the line); each automata
# rank and each grid rank whose rows (columns) meet exchange contact forces and node
# velocities, and the grid rank sums the reactions in the one global contact order, so
# the 1-rank file comes out bit for bit (energies to round-off).


@pytest.mark.parametrize("mca, grid", [("1,2", "2,1"), pytest.param("2,2", "2,2", marks=full_only),
                                       pytest.param("1,3", "3,1", marks=full_only)])
def test_lamb_hybrid_on_mca_blocks_is_bit_for_bit_one_rank(output, mca, grid):
    """lamb-hybrid with the automata on blocks. CI: 1 x 2 automata blocks and 2 x 1 grid
    strips on 2 ranks: the line's node columns are on rank 1, the automata next to it
    on ranks 0 (bottom rows, the pair across ranks) and 1 (top rows, the copy path).
    ``PARMCA_TEST_FULL=1``: 2 x 2 automata and grid blocks on 4 ranks (two grid stretches
    times two automata stretches, all across ranks; the automata blocks off the line take
    no part) and 1 x 3 on 3 ranks."""
    assert_moves(output("hybrid"))
    assert_same_output(output("hybrid"), output(f"hybrid-mca-{mca}-grid-{grid}"), energy_rtol=1e-12)


@pytest.mark.skipif(not FULL, reason="hexagonal and mirrored lines on automata blocks: set PARMCA_TEST_FULL=1")
@pytest.mark.parametrize("variant", ["hex", "mirrored"])
def test_lamb_hybrid_variants_on_mca_blocks_are_bit_for_bit_one_rank(output, variant):
    """2 x 2 automata blocks with hexagonal automata (contacts at +-60 degrees, rows
    shifted by half a cell; the grid on 1 x 4 blocks: four node stretches against two
    automata stretches) and with the grid on the right of the line (the automata's
    right-hand block column at the line)."""
    assert_moves(output(variant))
    assert_same_output(output(variant), output(f"{variant}-blocks"), energy_rtol=1e-12)


@pytest.mark.parametrize("first, then", [("1,2", "2,1"), pytest.param("2,1", "1,2", marks=full_only)])
def test_lamb_hybrid_checkpoint_of_mca_blocks_restarts_on_strips(output, first, then):
    """A checkpoint of the automata on 1 x 2 blocks, restarted on 2 x 1 strips (and with
    ``PARMCA_TEST_FULL=1`` the other way round): the line's contacts are numbered, every
    automata rank of the line takes its own; the output is the 1-rank file."""
    assert_same_output(output("hybrid"), output(f"mca-{first}-{then}"), energy_rtol=1e-12)


@pytest.mark.parametrize("mca, grid", [("1,2", "1,2"), pytest.param("2,2", "4,1", marks=full_only),
                                       pytest.param("2,2", "2,2", marks=full_only)])
def test_horizontal_line_on_mca_blocks_is_bit_for_bit_one_rank(output, mca, grid):
    """The automata above a horizontal line on blocks: only their bottom row of blocks
    couples. CI: 1 x 2 automata and grid blocks on 2 ranks (the automata's bottom block
    on rank 0 meets the grid's top block on rank 1; the others take no part).
    ``PARMCA_TEST_FULL=1``: 2 x 2 automata blocks (ranks 0 and 2 at the line) with 4 grid
    strips or 2 x 2 grid blocks."""
    assert_moves(output("horizontal"))
    assert_same_output(output("horizontal"), output(f"horizontal-mca-{mca}-grid-{grid}"), energy_rtol=1e-12)


@pytest.mark.skipif(not FULL, reason="sub-steps on automata blocks: set PARMCA_TEST_FULL=1")
@pytest.mark.parametrize("line", ["vertical", "horizontal"])
def test_substeps_on_mca_blocks_are_bit_for_bit_one_rank(output, line):
    """Automata half the pitch (two sub-steps per grid step) on 2 x 2 automata blocks
    and 2 x 2 grid blocks: the line's exchange runs once per sub-step between the pairs."""
    assert_same_output(output(f"substeps-{line}"), output(f"substeps-{line}-mca-2,2"), energy_rtol=1e-12)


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
