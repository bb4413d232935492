"""The hybrid medium gives the same answer on any number of ranks and any placement.

Reference: the 1-rank run of the same case. Both solvers sum every force in a fixed
order and the matching-line contacts are evaluated by one rank in one order, so the
receiver traces and all snapshot fields must agree bit for bit; also with automata half
the grid pitch, two automaton sub-steps per grid step.

One job per rank count (tests/mpi/cli_runs.py) runs all the ``parmca run`` command lines
of that rank count one after the other: a job's start costs some 2 CPU seconds per
rank, more than most of these small runs.
"""
import json

import h5py
import numpy as np
import pytest

from tests.conftest import read_finished_run, run_mpi

#: lamb-hybrid with the lumped masses these tests were written for (the case file corrects
#: both; sub-steps need a lumped grid): the corrected masses' rank invariance is tested in
#: test_mca_parallel.py (automata), test_grid_parallel.py (grid) and, with this case
#: file's own settings, test_grid_blocks.py
CASE = ["lamb-hybrid", "--set", "grid.mass=lumped", "--set", "mca.mass=lumped",
        "--set", "time.duration=0.25", "--set", "grid.dx=10", "--set", "mca.d=10",
        "--set", "boundaries.absorbing_width=100", "--set", "output.snapshot_interval=0.05"]


#: automata half the pitch: two sub-steps per grid step
SUBSTEPS = ["--set", "mca.d=5", "--set", "boundaries.absorbing_width=60", "--set", "time.duration=0.15"]


HEXAGONAL = ["--set", "mca.packing=hex", "--set", "output.snapshot_interval=1.0"]

HORIZONTAL = ["plane-p-grid-to-mca-horizontal", "--set", "medium.x_min=-100", "--set", "medium.x_max=100",
              "--set", "medium.depth=400", "--set", "medium.matching_lines=[-200.0]", "--set", "grid.dx=10",
              "--set", "mca.d=10", "--set", "receivers=[]", "--set", "boundaries.absorbing_width=60",
              "--set", "time.duration=0.15", "--set", "output.snapshot_interval=0.05"]
HORIZONTAL_SUBSTEPS = HORIZONTAL + ["--set", "mca.d=5"]

CORRECTED = ["--set", "grid.mass=corrected"]

#: the case of each variant (``parmca run`` arguments)
VARIANTS = {"lamb": CASE, "hex": CASE + HEXAGONAL, "substeps": CASE + SUBSTEPS, "corrected": CASE + CORRECTED,
            "horizontal": HORIZONTAL, "horizontal-substeps": HORIZONTAL_SUBSTEPS}
#: (variant, ranks, placement) of every run; the 1-rank ones are the references
RUNS = [("lamb", 1, "auto"), ("lamb", 2, "shared"), ("lamb", 2, "split"), ("lamb", 3, "auto"),
        ("lamb", 4, "shared"), ("lamb", 4, "split"),
        ("hex", 1, "auto"), ("hex", 4, "split"),
        ("substeps", 1, "auto"), ("substeps", 2, "shared"), ("substeps", 3, "split"), ("substeps", 4, "shared"),
        ("horizontal", 1, "auto"), ("horizontal", 2, "shared"), ("horizontal", 2, "split"),
        ("horizontal", 3, "shared"), ("horizontal", 4, "split"),
        ("horizontal-substeps", 1, "auto"), ("horizontal-substeps", 2, "shared"),
        ("horizontal-substeps", 3, "split"), ("horizontal-substeps", 4, "shared"),
        ("corrected", 1, "auto"), ("corrected", 2, "shared"), ("corrected", 3, "split")]


@pytest.fixture(scope="module")
def output(tmp_path_factory):
    """``output(variant, ranks, placement)``: the ``parmca.h5`` of that run."""
    d = tmp_path_factory.mktemp("hybrid_parallel")
    for n in sorted({n for _, n, _ in RUNS}):
        argvs = [["run", *VARIANTS[v], "--set", f"layout.placement={p}", "--out", str(d / f"{v}-{m}-{p}")]
                 for v, m, p in RUNS if m == n]
        (d / f"runs-{n}.json").write_text(json.dumps(argvs))
        run_mpi(n, ["tests/mpi/cli_runs.py", d / f"runs-{n}.json"], timeout=900)
    return lambda variant, n, placement: d / f"{variant}-{n}-{placement}" / "parmca.h5"


def snapshot_fields(path):
    with h5py.File(path, "r") as f:
        assert f.attrs["finished"]
        return {f"{region}/{name}": d[...] for region in ("grid", "mca")
                for name, d in f[f"snapshots/{region}"].items()}


@pytest.mark.parametrize("nranks, placement", [(2, "shared"), (2, "split"), (3, "auto"), (4, "shared"),
                                               (4, "split")])
def test_hybrid_rank_count_invariance(output, nranks, placement):
    serial, got = read_finished_run(output("lamb", 1, "auto")), read_finished_run(output("lamb", nranks, placement))
    assert np.abs(serial["receivers"]).max() > 0
    for key, ref in serial.items():
        assert np.array_equal(got[key], ref), f"{key} differs on {nranks} ranks ({placement})"


def test_hexagonal_receivers_rank_count_invariance(output):
    """Hexagonal automata on three strips (split placement, 4 ranks): the surface
    receivers at the strips' edges (x = 400 and 800 m) read the lattice interpolant from
    owned and ghost automata, with the same ids and weights as on one rank."""
    ref, got = read_finished_run(output("hex", 1, "auto")), read_finished_run(output("hex", 4, "split"))
    assert np.abs(ref["receivers"]).max() > 0
    assert np.array_equal(got["receivers"], ref["receivers"])


@pytest.mark.parametrize("nranks, placement", [(2, "shared"), (3, "split"), (4, "shared")])
def test_hybrid_with_substeps_rank_count_invariance(output, nranks, placement):
    serial = read_finished_run(output("substeps", 1, "auto"))
    got = read_finished_run(output("substeps", nranks, placement))
    assert np.abs(serial["receivers"]).max() > 0
    for key, ref in serial.items():
        assert np.array_equal(got[key], ref), f"{key} differs on {nranks} ranks ({placement}, sub-steps)"


@pytest.mark.parametrize("variant, nranks, placement", [("common", 2, "shared"), ("common", 2, "split"),
                                                        ("common", 3, "shared"), ("common", 4, "split"),
                                                        ("substeps", 2, "shared"), ("substeps", 3, "split"),
                                                        ("substeps", 4, "shared")])
def test_horizontal_line_rank_count_invariance(output, variant, nranks, placement):
    """Every rank of both regions shares the horizontal line; the reactions on each node
    are summed in one global contact order, so the fields agree bit for bit; also with
    automata half the pitch, whose two sub-steps per grid step the grid's two node rows
    at the line follow on every rank (edge columns traded at every sub-step)."""
    name = "horizontal" if variant == "common" else "horizontal-substeps"
    ref_all, got = snapshot_fields(output(name, 1, "auto")), snapshot_fields(output(name, nranks, placement))
    assert np.abs(ref_all["grid/vz"]).max() > 0 and np.abs(ref_all["mca/vz"]).max() > 0
    for key, ref in ref_all.items():
        assert np.array_equal(got[key], ref), f"{key} differs on {nranks} ranks ({placement}, {variant})"


@pytest.mark.parametrize("nranks, placement", [(2, "shared"), (3, "split")])
def test_hybrid_with_corrected_grid_mass_rank_count_invariance(output, nranks, placement):
    serial = read_finished_run(output("corrected", 1, "auto"))
    got = read_finished_run(output("corrected", nranks, placement))
    assert np.abs(serial["receivers"]).max() > 0
    for key, ref in serial.items():
        assert np.array_equal(got[key], ref), f"{key} differs on {nranks} ranks ({placement}, corrected mass)"
