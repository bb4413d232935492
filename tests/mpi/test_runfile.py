"""Parallel HDF5 output: collective writes with empty ranks, provenance, completion flags."""
import h5py
import numpy as np
import pytest

from tests.conftest import run_mpi


@pytest.mark.parametrize("nranks", [1, 2, 4])
def test_collective_writes_with_empty_ranks(nranks, tmp_path):
    """Reference: the values each owning rank wrote (h5py issue 965 hangs the naive way)."""
    path = tmp_path / "t.h5"
    run_mpi(nranks, ["tests/mpi/runfile_case.py", path], timeout=120)
    with h5py.File(path, "r") as f:
        assert f.attrs["finished"] and f.attrs["last_valid_step"] == 5
        assert f.attrs["mpi_size"] == nranks
        assert [n.decode() for n in f["receivers/name"][:]] == ["a", "bb"]
        assert np.array_equal(f["receivers/velocity"][...], np.full((2, 5, 2), 3.0))
        assert np.array_equal(f["snapshots/grid/vx"][1], np.full((6, 3), 2.0))
        assert np.array_equal(f["snapshots/mca/x"][1], np.arange(10) * 10.0)
        assert f["receivers/velocity"].attrs["units"] == "m/s"
        for key in ("git_revision", "case_toml", "library_versions", "start_time", "end_time", "command_line"):
            assert key in f.attrs
