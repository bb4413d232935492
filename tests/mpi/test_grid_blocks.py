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
#: shapes run in the one job of the fixture (on 6 ranks); 2 x 1 and 4 x 1 are strips
SHAPES = ["1x1", "1x2", "2x2", "3x2", "2x2<4x1"] + (["2x1", "4x1", "1x4", "2x3"] if FULL else [])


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


@pytest.mark.parametrize("shape", ["1x2", "2x2", "3x2", pytest.param("2x1", marks=full_only),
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
