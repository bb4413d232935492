"""An automata zone inside the grid gives the same answer on any number of ranks.

Reference: the 1-rank run of the same case (``inclusion-plane-p`` at 10 m). The zone's
contacts are evaluated by the owner of their automaton, copied (never summed) between
ranks, and every grid node sums the reactions in the global contact order, so the
receiver traces and all snapshot fields (NaN inside the grid's hole) agree bit for bit,
with the strips of both regions cutting through the zone (2 and 3 ranks shared) or one
rank group per region (split).
"""
import h5py
import numpy as np
import pytest

from tests.conftest import run_mpi

CASE = ["inclusion-plane-p", "--set", "grid.dx=10", "--set", "mca.d=10", "--set", "time.duration=0.3",
        "--set", "output.snapshot_interval=0.1"]


def run(nranks, out, placement):
    run_mpi(nranks, ["-m", "parmca.cli", "run", *CASE, "--set", f"layout.placement={placement}", "--out", out],
            timeout=300)
    with h5py.File(out / "parmca.h5", "r") as f:
        assert f.attrs["finished"]
        data = {"receivers": f["receivers/velocity"][...], "force": f["sources/force"][...]}
        for region in ("grid", "mca"):
            for name, d in f[f"snapshots/{region}"].items():
                data[f"{region}/{name}"] = d[...]
    return data


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run(1, tmp_path_factory.mktemp("serial"), "auto")


def test_hole_is_written_as_nan(serial):
    """The grid's nodes inside the zone and its void zones are NaN in the snapshots; the
    nodes on the zone's edge are not."""
    vx = serial["grid/vx"]
    # nodes: x = -400 + 10 i, z = -1000 + 10 k; the zone is x in [-100, 100], z in [-600, -400]
    inside = vx[:, 31:50, 41:60]
    assert np.isnan(inside).all()
    assert np.isfinite(vx[:, 30, 40:61]).all() and np.isfinite(vx[:, 50, 40:61]).all()
    assert np.isfinite(vx[:, 30:51, 40]).all() and np.isfinite(vx[:, 30:51, 60]).all()
    assert np.isnan(serial["grid/pressure"][:, 30:50, 40:60]).all()
    assert np.isfinite(np.delete(serial["grid/pressure"][-1], np.s_[30:50], axis=0)).all()


@pytest.mark.parametrize("nranks, placement", [(2, "shared"), (2, "split"), (3, "shared")])
def test_zone_rank_count_invariance(serial, nranks, placement, tmp_path):
    got = run(nranks, tmp_path, placement)
    assert np.abs(serial["receivers"]).max() > 0
    for key, ref in serial.items():
        assert np.array_equal(got[key], ref, equal_nan=True), f"{key} differs on {nranks} ranks ({placement})"
