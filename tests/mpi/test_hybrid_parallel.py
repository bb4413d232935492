"""The hybrid medium gives the same answer on any number of ranks and any placement.

Reference: the 1-rank run of the same case. Both solvers sum every force in a fixed
order and the matching-line contacts are evaluated by one rank in one order, so the
receiver traces and all snapshot fields must agree bit for bit; also with automata half
the grid pitch, two automaton sub-steps per grid step.
"""
import h5py
import numpy as np
import pytest

from tests.conftest import read_finished_run, run_mpi

#: lamb-hybrid with the lumped masses these tests were written for (the case file corrects
#: both; sub-steps need a lumped grid): the corrected masses' rank invariance is tested in
#: test_mca_dispersion_mass.py (automata), test_grid_parallel.py (grid) and, with this case
#: file's own settings, test_grid_blocks.py
CASE = ["lamb-hybrid", "--set", "grid.mass=lumped", "--set", "mca.mass=lumped",
        "--set", "time.duration=0.25", "--set", "grid.dx=10", "--set", "mca.d=10",
        "--set", "boundaries.absorbing_width=100", "--set", "output.snapshot_interval=0.05"]


#: automata half the pitch: two sub-steps per grid step
SUBSTEPS = ["--set", "mca.d=5", "--set", "boundaries.absorbing_width=60", "--set", "time.duration=0.15"]


def run(nranks, out, placement, extra=()):
    run_mpi(nranks, ["-m", "parmca.cli", "run", *CASE, *extra, "--set", f"layout.placement={placement}",
                     "--out", out], timeout=300)
    return read_finished_run(out / "parmca.h5")


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run(1, tmp_path_factory.mktemp("serial"), "auto")


@pytest.mark.parametrize("nranks, placement", [(2, "shared"), (2, "split"), (3, "auto"), (4, "shared"),
                                               (4, "split")])
def test_hybrid_rank_count_invariance(serial, nranks, placement, tmp_path):
    got = run(nranks, tmp_path, placement)
    assert np.abs(serial["receivers"]).max() > 0
    for key, ref in serial.items():
        assert np.array_equal(got[key], ref), f"{key} differs on {nranks} ranks ({placement})"


def test_hexagonal_receivers_rank_count_invariance(tmp_path):
    """Hexagonal automata on three strips (split placement, 4 ranks): the surface
    receivers at the strips' edges (x = 400 and 800 m) read the lattice interpolant from
    owned and ghost automata, with the same ids and weights as on one rank."""
    hexa = ["--set", "mca.packing=hex", "--set", "output.snapshot_interval=1.0"]
    ref = run(1, tmp_path / "serial", "auto", hexa)
    got = run(4, tmp_path / "split", "split", hexa)
    assert np.abs(ref["receivers"]).max() > 0
    assert np.array_equal(got["receivers"], ref["receivers"])


@pytest.fixture(scope="module")
def serial_substeps(tmp_path_factory):
    return run(1, tmp_path_factory.mktemp("serial_sub"), "auto", SUBSTEPS)


@pytest.mark.parametrize("nranks, placement", [(2, "shared"), (3, "split"), (4, "shared")])
def test_hybrid_with_substeps_rank_count_invariance(serial_substeps, nranks, placement, tmp_path):
    got = run(nranks, tmp_path, placement, SUBSTEPS)
    assert np.abs(serial_substeps["receivers"]).max() > 0
    for key, ref in serial_substeps.items():
        assert np.array_equal(got[key], ref), f"{key} differs on {nranks} ranks ({placement}, sub-steps)"


#: a horizontal matching line: automata above, grid below, a plane wave from the bottom
HORIZONTAL = ["plane-p-grid-to-mca-horizontal", "--set", "medium.x_min=-100", "--set", "medium.x_max=100",
              "--set", "medium.depth=400", "--set", "medium.matching_lines=[-200.0]", "--set", "grid.dx=10",
              "--set", "mca.d=10", "--set", "receivers=[]", "--set", "boundaries.absorbing_width=60",
              "--set", "time.duration=0.15", "--set", "output.snapshot_interval=0.05"]


def run_case(nranks, out, placement, case):
    run_mpi(nranks, ["-m", "parmca.cli", "run", *case, "--set", f"layout.placement={placement}", "--out", out],
            timeout=300)
    with h5py.File(out / "parmca.h5", "r") as f:
        assert f.attrs["finished"]
        return {f"{region}/{name}": d[...] for region in ("grid", "mca")
                for name, d in f[f"snapshots/{region}"].items()}


HORIZONTAL_SUBSTEPS = HORIZONTAL + ["--set", "mca.d=5"]


@pytest.fixture(scope="module")
def serial_horizontal(tmp_path_factory):
    return {"common": run_case(1, tmp_path_factory.mktemp("serial_h"), "auto", HORIZONTAL),
            "substeps": run_case(1, tmp_path_factory.mktemp("serial_hs"), "auto", HORIZONTAL_SUBSTEPS)}


@pytest.mark.parametrize("variant, nranks, placement", [("common", 2, "shared"), ("common", 2, "split"),
                                                        ("common", 3, "shared"), ("common", 4, "split"),
                                                        ("substeps", 2, "shared"), ("substeps", 3, "split"),
                                                        ("substeps", 4, "shared")])
def test_horizontal_line_rank_count_invariance(serial_horizontal, variant, nranks, placement, tmp_path):
    """Every rank of both regions shares the horizontal line; the reactions on each node
    are summed in one global contact order, so the fields agree bit for bit; also with
    automata half the pitch, whose two sub-steps per grid step the grid's two node rows
    at the line follow on every rank (edge columns traded at every sub-step)."""
    got = run_case(nranks, tmp_path, placement, HORIZONTAL if variant == "common" else HORIZONTAL_SUBSTEPS)
    ref_all = serial_horizontal[variant]
    assert np.abs(ref_all["grid/vz"]).max() > 0 and np.abs(ref_all["mca/vz"]).max() > 0
    for key, ref in ref_all.items():
        assert np.array_equal(got[key], ref), f"{key} differs on {nranks} ranks ({placement}, {variant})"


#: the grid's dispersion-corrected mass (its phase path exchanges F/m of the edge columns)
CORRECTED = ["--set", "grid.mass=corrected"]


@pytest.fixture(scope="module")
def serial_corrected(tmp_path_factory):
    return run(1, tmp_path_factory.mktemp("serial_corr"), "auto", CORRECTED)


@pytest.mark.parametrize("nranks, placement", [(2, "shared"), (3, "split")])
def test_hybrid_with_corrected_grid_mass_rank_count_invariance(serial_corrected, nranks, placement, tmp_path):
    got = run(nranks, tmp_path, placement, CORRECTED)
    assert np.abs(serial_corrected["receivers"]).max() > 0
    for key, ref in serial_corrected.items():
        assert np.array_equal(got[key], ref), f"{key} differs on {nranks} ranks ({placement}, corrected mass)"
