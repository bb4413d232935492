"""The spall column breaks the same pairs at the same steps on 1, 2, 3 and 4 ranks.

Reference: the 1-rank run of ``spall-hybrid`` (tests/physics/test_mca_spall.py for its
physics), 8 automata across so that two ranks hold 4 columns each, with the matching
line at 5 m, the depth of the spall plane, so that pairs break next to the line and
straddling the strips. Every pair is counted by one rank and the counts are integers,
so ``/diagnostics/broken_pairs``, the damage field and the traces must agree bit for bit;
rank 0 warns once that damage reached the line, with the same time.
"""
import h5py
import numpy as np
import pytest

from tests.conftest import run_mpi
from tests.sizes import ci_or_full, full_only

CASE = ["spall-hybrid", "--set", "medium.x_min=-4.0", "--set", "medium.x_max=4.0",
        "--set", "medium.matching_lines=[-5.0]", "--set", "time.duration=0.022",
        "--set", "output.snapshot_interval=0.004"]


def run(nranks, out, placement, extra=()):
    proc = run_mpi(nranks, ["-m", "parmca.cli", "run", *CASE, *extra, "--set", f"layout.placement={placement}",
                            "--out", out], timeout=300)
    with h5py.File(out / "parmca.h5", "r") as f:
        assert f.attrs["finished"]
        data = {"receivers": f["receivers/velocity"][...], "broken_pairs": f["diagnostics/broken_pairs"][...]}
        for region in ("grid", "mca"):
            for name, d in f[f"snapshots/{region}"].items():
                data[f"{region}/{name}"] = d[...]
    warnings = [ln.split("WARNING: ", 1)[1] for ln in (proc.stdout + proc.stderr).splitlines()
                if "WARNING: damage reached" in ln]
    return data, warnings


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run(1, tmp_path_factory.mktemp("serial"), "auto")


#: shared: both regions cut into two strips (pairs straddling them, the line shared by
#: both ranks); split (grid and automata on different ranks) with PARMCA_TEST_FULL=1
@pytest.mark.parametrize("placement", ci_or_full(["shared"], ["shared", "split"]))
def test_spall_rank_count_invariance(serial, placement, tmp_path):
    ref, ref_warn = serial
    got, warn = run(2, tmp_path, placement)
    assert ref["broken_pairs"][-1] > 0 and ref["mca/damage"].max() > 0
    for key, value in ref.items():
        assert np.array_equal(got[key], value), f"{key} differs on 2 ranks ({placement})"
    assert len(ref_warn) == 1 and "z = -5 m" in ref_warn[0]
    assert warn == ref_warn


#: the column 16 automata wide, so that 3 and 4 ranks hold at least 4 columns each (the
#: plane pulse does not see the width: roller sides)
WIDE = ("--set", "medium.x_min=-8.0", "--set", "medium.x_max=8.0")


@full_only
def test_spall_on_three_and_four_ranks(tmp_path):
    """Issue 12's rank invariance of the spall case on 1, 2, 3 and 4 ranks: the wide
    column on 3 and 4 ranks (strips shared by both regions, and split) against its 1-rank
    run, bit for bit, the warning the same (measured: 62 broken pairs on each)."""
    ref, ref_warn = run(1, tmp_path / "1", "auto", WIDE)
    assert ref["broken_pairs"][-1] > 0
    for nranks, placement in ((3, "shared"), (4, "shared"), (3, "split"), (4, "split")):
        got, warn = run(nranks, tmp_path / f"{nranks}-{placement}", placement, WIDE)
        for key, value in ref.items():
            assert np.array_equal(got[key], value), f"{key} differs on {nranks} ranks ({placement})"
        assert warn == ref_warn
