"""The automata on px x pz blocks give bit for bit the answer of one rank.

Reference: the 1-rank run itself. Every automaton sums its pair contributions in the
order of its neighbours' gids and every pair is held, with identical copies, by the
ranks of its two ends, whatever the decomposition (parmca/mca/solver.py, "Parallel
layout"), so any difference, even in the last bit, is a decomposition bug; only the
energy, a sum over ranks, is added in another order (agrees to 1e-12).

One 6-rank job (tests/mpi/mca_blocks_case.py) runs the small cases side by side on
every shape: a Ricker wave in a 30 x 20 block (hexagonal and square packing, lumped and
corrected mass) on 2 x 1, 1 x 2, 2 x 2, 3 x 2 and on 3 ranks (1 x 3, 3 x 1), and a plate that tears along a notch
while drifting diagonally on 2 x 2, so that automata migrate across the block edges and
one crosses the block corner (from the upper right block to the lower left one at one
neighbour search). With ``PARMCA_TEST_FULL=1`` the job adds the tear on 3 x 2 and the
tear handed half-way from 4 x 1 strips to 2 x 2 blocks.

``parmca run`` of the notched plate (1 m automata) on 2 x 2 blocks writes the 1-rank
output file (fields at gids, broken pairs, damage) and its checkpoint restarts on one
rank with it too; the plate sinking out of the upper of 1 x 2 blocks leaves its rank
with no automaton, which writes, checkpoints and restarts as well.
"""
import shutil

import h5py
import numpy as np
import pytest

from tests.conftest import run_mpi
from tests.sizes import FULL, full_only
from tests.mpi.test_restart import assert_same_output

FIELDS = ("gid", "x", "z", "vx", "vz", "omega", "theta", "mean_stress", "sxx", "szz", "sxz", "syy",
          "broken_pairs", "damage", "traces", "owners", "broken", "nbroken", "linked")

PHASES = ["wave-hex:1x1,wave-square:1x1,tear-hex:1x1,wave-hex-corrected:1x1", "wave-hex:2x1,wave-hex:1x2",
          "wave-hex:2x2", "wave-square:2x2", "tear-hex:2x2", "wave-hex-corrected:2x2", "wave-hex:3x2",
          "wave-square:3x2", "wave-hex:1x3,wave-square:3x1"]
FULL_PHASES = ["tear-hex:3x2", "tear-hex:2x2<4x1"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The results of every case and shape, from one job."""
    d = tmp_path_factory.mktemp("mca_blocks")
    phases = PHASES + (FULL_PHASES if FULL else [])
    run_mpi(6, ["tests/mpi/mca_blocks_case.py", d, ";".join(phases)], timeout=600)
    return lambda case, shape: dict(np.load(d / f"{case}_{shape.replace('<', '-from-')}.npz"))


def assert_same(ref, got, handed_over=False):
    # the neighbour searches (a global decision) at the same steps; a solver that took
    # over a state half-way counts its own from its set-up on
    for k in FIELDS + (() if handed_over else ("searches",)):
        assert ref[k].shape == got[k].shape, k
        assert np.array_equal(ref[k], got[k]), f"{k}: max |diff| = {np.abs(ref[k] - got[k]).max()}"
    np.testing.assert_allclose(got["energy"], ref["energy"], rtol=1e-12, atol=0)


@pytest.mark.parametrize("case, shape", [
    ("wave-hex", "2x1"), ("wave-hex", "1x2"), ("wave-hex", "2x2"), ("wave-square", "2x2"),
    ("wave-hex-corrected", "2x2"), ("wave-hex", "3x2"), ("wave-square", "3x2"), ("wave-hex", "1x3"),
    ("wave-square", "3x1")])
def test_wave_on_blocks_is_bit_for_bit_one_rank(runs, case, shape):
    ref, got = runs(case, "1x1"), runs(case, shape)
    assert np.abs(ref["traces"]).max() > 0.01, "the wave did not reach the receivers"
    # every receiver sampled by exactly one block
    assert (got["owners"] == 1).all()
    assert_same(ref, got)


@pytest.mark.parametrize("shape", ["2x2", pytest.param("3x2", marks=full_only),
                                   pytest.param("2x2<4x1", marks=full_only)])
def test_tear_across_a_block_corner_is_bit_for_bit_one_rank(runs, shape):
    """The crack (broken pairs: gids and steps), the damage field and every automaton's
    state are those of one rank, with automata migrating across block edges and one
    across the block corner in the middle of the plate."""
    ref, got = runs("tear-hex", "1x1"), runs("tear-hex", shape)
    assert ref["nbroken"] > 40 and ref["damage"].max() > 0
    assert got["migrated"] > 20, "too few automata changed rank"
    if shape == "2x2":
        assert got["corner"] > 0, "no automaton crossed the block corner"
    assert_same(ref, got, handed_over="<" in shape)


FRACTURE = ["fracture-notched-plate", "--set", "mca.d=1", "--set", "time.duration=0.15"]


def test_fracture_on_blocks_writes_the_one_rank_file_and_restarts_on_one_rank(tmp_path):
    """``parmca run`` on 2 x 2 automata blocks writes the 1-rank output file (snapshots of
    the automata at their gids, broken-pair counts, damage), and its checkpoint (each
    block's records) restarts on one rank and finishes the run with that file too."""
    ref, blk = tmp_path / "ref", tmp_path / "blocks"
    run_mpi(1, ["-m", "parmca.cli", "run", *FRACTURE, "--out", ref], timeout=300)
    run_mpi(4, ["-m", "parmca.cli", "run", *FRACTURE, "--set", "layout.mca_blocks=[2,2]",
                "--set", "output.checkpoint_interval=200", "--out", blk], timeout=300)
    with h5py.File(ref / "parmca.h5", "r") as f:
        broken = f["diagnostics/broken_pairs"][...]
        assert broken[-1] > 40
    with h5py.File(blk / "parmca.h5", "r") as f:
        assert "in 2 x 2 blocks" in f.attrs["layout"]
    with h5py.File(blk / "checkpoint.h5", "r") as f:
        step = int(f.attrs["step"])
        assert 0 < step and int(f.attrs["mpi_size"]) == 4
    assert_run_and_restart_on_one_rank_match(FRACTURE, ref, blk, tmp_path)


def assert_run_and_restart_on_one_rank_match(case, ref, blk, tmp_path):
    """The blocks' file ``blk`` is the 1-rank file ``ref``, and so is the run continued on
    one rank from the blocks' checkpoint."""
    assert_same_output(ref / "parmca.h5", blk / "parmca.h5", energy_rtol=1e-12)
    again = tmp_path / "again"
    shutil.copytree(blk, again)
    run_mpi(1, ["-m", "parmca.cli", "run", *case, "--out", again, "--restart", again / "checkpoint.h5"],
            timeout=300)
    assert_same_output(ref / "parmca.h5", again / "parmca.h5", energy_rtol=1e-12)


#: the notched plate held by a layer as thick as the plate, moving down at 80 m/s: it
#: sinks 12 m in 0.15 s, so the upper of 1 x 2 blocks is empty from about step 420 on
SINKING = FRACTURE + ["--set", 'loads=[{kind="velocity", side="top", thickness=25.0, velocity=[0.0, -80.0]}]']


def test_a_block_left_by_every_automaton_writes_and_restarts(tmp_path):
    """The automata leave the upper of 1 x 2 blocks: its rank samples no receiver,
    writes empty selections of the snapshots and a checkpoint with no records (step
    440), and the run and its restart on one rank give the 1-rank file. The receivers
    follow the material (the rank of the heaviest stencil automaton samples them), so
    the lower block samples the points the material left behind."""
    ref, blk = tmp_path / "ref", tmp_path / "blocks"
    run_mpi(1, ["-m", "parmca.cli", "run", *SINKING, "--out", ref], timeout=300)
    run_mpi(2, ["-m", "parmca.cli", "run", *SINKING, "--set", "layout.mca_blocks=[1,2]",
                "--set", "output.checkpoint_interval=440", "--out", blk], timeout=300)
    with h5py.File(blk / "checkpoint.h5", "r") as f:
        assert int(f.attrs["step"]) == 440
        assert f["rank_1/mca/aut"].shape[0] == 0 and f["rank_0/mca/aut"].shape[0] > 0
    assert_run_and_restart_on_one_rank_match(SINKING, ref, blk, tmp_path)


@full_only
def test_lamb_mca_on_blocks_restarts_on_strips(tmp_path):
    """lamb-mca-hex (30 x 23 automata, corrected mass) on 3 x 2 blocks, its checkpoint
    continued on 2 x 2 blocks and on 4 x 1 strips: the 1-rank output file each time."""
    lamb = ["lamb-mca-hex", "--set", "medium.x_min=-60", "--set", "medium.x_max=60", "--set", "medium.depth=80",
            "--set", "mca.d=4", "--set", "boundaries.absorbing_width=16", "--set", "receiver_lines.0.x_start=-50",
            "--set", "receiver_lines.0.x_end=50", "--set", "sources.0.frequency=60", "--set", "time.duration=0.05",
            "--set", "output.snapshot_interval=0.01"]
    ref, blk = tmp_path / "ref", tmp_path / "blocks"
    run_mpi(1, ["-m", "parmca.cli", "run", *lamb, "--out", ref], timeout=300)
    run_mpi(6, ["-m", "parmca.cli", "run", *lamb, "--set", "layout.mca_blocks=[3,2]",
                "--set", "output.checkpoint_interval=40", "--out", blk], timeout=600)
    assert_same_output(ref / "parmca.h5", blk / "parmca.h5", energy_rtol=1e-12)
    for name, extra in (("blocks22", ["--set", "layout.mca_blocks=[2,2]"]), ("strips", [])):
        again = tmp_path / name
        shutil.copytree(blk, again)
        run_mpi(4, ["-m", "parmca.cli", "run", *lamb, *extra, "--out", again, "--restart",
                    again / "checkpoint.h5"], timeout=600)
        assert_same_output(ref / "parmca.h5", again / "parmca.h5", energy_rtol=1e-12)
