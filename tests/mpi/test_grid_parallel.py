"""The grid solver gives bit-for-bit the same answer on 1, 2 and 4 ranks.

Reference: the 1-rank run itself.  Node forces are gathered in a fixed order, ghost
zones are recomputed identically and no reduction enters the time loop, so any
difference, even in the last bit, is a decomposition bug (cf. SOFI2D and Devito, which
also give identical seismograms on 1 and 2 ranks).
"""
import numpy as np
import pytest

from tests.conftest import run_mpi


@pytest.fixture(scope="module", params=["lumped", "corrected", "lumped-small", "corrected-small",
                                        "lumped-small-single", "corrected-small-single"])
def results(request, tmp_path_factory):
    """1, 2 and 4-rank results of the lumped and the corrected mass (which exchanges
    ``F/m`` of the edge node columns as well), with the Lagrangian and the small-strain
    kinematics, and the small-strain ones with single-precision storage
    (``GridSpec.precision = "single"``: the kernels widen every loaded value to float64
    and round once per store, in the same order on any decomposition, and the halo
    carries the float32 columns unchanged)."""
    mass = request.param
    d = tmp_path_factory.mktemp(f"grid_parallel_{mass}")
    out = {}
    for n in (1, 2, 4):
        f = d / f"case_{n}.npz"
        run_mpi(n, ["tests/mpi/grid_parallel_case.py", f, mass], timeout=240)
        out[n] = dict(np.load(f))
    out["variant"] = mass
    return out


@pytest.mark.parametrize("nranks", [2, 4])
def test_traces_and_fields_bit_for_bit(results, nranks):
    ref = results[1]
    assert np.abs(ref["traces"]).max() > 0
    for name in ("traces", "vx", "vz", "pressure"):
        assert ref[name].shape == results[nranks][name].shape
        assert np.array_equal(ref[name], results[nranks][name]), \
            f"{name}: max |diff| = {np.abs(ref[name] - results[nranks][name]).max()}"
    if "single" in results["variant"]:
        # the state was float32: the snapshot values are float32 numbers widened for output
        assert np.array_equal(ref["vx"].astype(np.float32).astype(np.float64), ref["vx"])
