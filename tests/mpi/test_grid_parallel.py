"""The grid solver gives bit-for-bit the same answer on 1, 2 and 4 ranks.

Reference: the 1-rank run itself.  Node forces are gathered in a fixed order, ghost
zones are recomputed identically and no reduction enters the time loop, so any
difference, even in the last bit, is a decomposition bug (cf. SOFI2D and Devito, which
also give identical seismograms on 1 and 2 ranks).
"""
import numpy as np
import pytest

from tests.conftest import run_mpi


VARIANTS = ["lumped", "corrected", "lumped-small", "corrected-small", "lumped-small-single",
            "corrected-small-single"]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """1, 2 and 4-rank results of the lumped and the corrected mass (which exchanges
    ``F/m`` of the edge node columns as well), with the Lagrangian and the small-strain
    kinematics, and the small-strain ones with single-precision storage
    (``GridSpec.precision = "single"``: the kernels widen every loaded value to float64
    and round once per store, in the same order on any decomposition, and the halo
    carries the float32 columns unchanged). One job per rank count runs every variant:
    the jobs' start costs far more than the grid's steps."""
    out = {}
    for n in (1, 2, 4):
        d = tmp_path_factory.mktemp(f"grid_parallel_{n}")
        run_mpi(n, ["tests/mpi/grid_parallel_case.py", d, ",".join(VARIANTS)], timeout=240)
        for v in VARIANTS:
            out[v, n] = dict(np.load(d / f"{v}.npz"))
    return out


@pytest.mark.parametrize("nranks", [2, 4])
@pytest.mark.parametrize("variant", VARIANTS)
def test_traces_and_fields_bit_for_bit(results, variant, nranks):
    ref, got = results[variant, 1], results[variant, nranks]
    assert np.abs(ref["traces"]).max() > 0
    for name in ("traces", "vx", "vz", "pressure"):
        assert ref[name].shape == got[name].shape
        assert np.array_equal(ref[name], got[name]), \
            f"{name}: max |diff| = {np.abs(ref[name] - got[name]).max()}"
    if "single" in variant:
        # the state was float32: the snapshot values are float32 numbers widened for output
        assert np.array_equal(ref["vx"].astype(np.float32).astype(np.float64), ref["vx"])
