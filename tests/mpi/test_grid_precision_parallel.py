"""Single-precision storage (``GridSpec.precision = "single"``) keeps the grid's
bit-for-bit rank invariance: 1, 2 and 4 ranks give the same float32 state.

Reference: the 1-rank run itself (as in tests/mpi/test_grid_parallel.py).  The kernels
widen every loaded value to float64 and round once per store, in the same fixed order
on any decomposition, and the halo carries the float32 columns unchanged, so any
difference is a decomposition bug.
"""
import numpy as np
import pytest

from tests.conftest import run_mpi


@pytest.fixture(scope="module", params=["lumped-small-single", "corrected-small-single"])
def results(request, tmp_path_factory):
    """1, 2 and 4-rank results of tests/mpi/grid_parallel_case.py in single precision."""
    d = tmp_path_factory.mktemp(f"grid_precision_{request.param}")
    out = {}
    for n in (1, 2, 4):
        f = d / f"case_{n}.npz"
        run_mpi(n, ["tests/mpi/grid_parallel_case.py", f, request.param], timeout=240)
        out[n] = dict(np.load(f))
    return out


@pytest.mark.parametrize("nranks", [2, 4])
def test_single_precision_traces_and_fields_bit_for_bit(results, nranks):
    ref = results[1]
    assert np.abs(ref["traces"]).max() > 0
    for name in ("traces", "vx", "vz", "pressure"):
        assert ref[name].shape == results[nranks][name].shape
        assert np.array_equal(ref[name], results[nranks][name]), \
            f"{name}: max |diff| = {np.abs(ref[name] - results[nranks][name]).max()}"
    # the state was float32: the snapshot values are float32 numbers widened for output
    assert np.array_equal(ref["vx"].astype(np.float32).astype(np.float64), ref["vx"])
