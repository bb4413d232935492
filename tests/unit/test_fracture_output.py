"""Fracture output: ``/diagnostics/broken_pairs`` and ``/snapshots/mca/damage``.

Checked against the solver's own record of every broken pair (gid_a, gid_b, step of the
break, :meth:`parmca.mca.MCASolver.broken_pairs`), which is kept independently of the
counts written to the file; and the lattice-pair count of the damage field against the
pairs the initial neighbour search links.
"""
import h5py
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.mca.records import LINKED
from parmca.mca.surface import lattice_pairs
from parmca.model import Model
from parmca.run import run_case, simulate

#: the spall column, small: it breaks at about t = 17 ms
SPALL = ("time.duration=0.022", "output.snapshot_interval=0.002", "output.receiver_interval=0.0005")


@pytest.fixture(scope="module")
def spall_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("spall")
    assert run_case("spall-hybrid", list(SPALL), MPI.COMM_WORLD, out=out) == 0
    return out / "parmca.h5"


def test_broken_pairs_on_the_receiver_time_axis_count_the_solver_record(spall_file):
    case = load_case("spall-hybrid", list(SPALL))
    st = simulate(case, MPI.COMM_WORLD)
    record = st.model.solvers["mca"].broken_pairs()
    assert record.shape[0] > 0
    with h5py.File(spall_file, "r") as f:
        d = f["/diagnostics/broken_pairs"]
        assert d.attrs["units"] == "1" and "broken" in d.attrs["description"] and d.dtype == np.int64
        counts = d[...]
        t = f["/receivers/time"][...]
        assert counts.shape == t.shape
    # a pair broken in the step from t_s to t_(s+1) is broken at the samples t >= t_(s+1)
    steps = np.rint(t / st.model.dt).astype(np.int64) * st.model.substeps
    expected = (record[:, 2][None, :] < steps[:, None]).sum(axis=1)
    np.testing.assert_array_equal(counts, expected)
    np.testing.assert_array_equal(st.broken_pairs, expected)
    assert counts[0] == 0 and counts[-1] == record.shape[0]


def test_damage_is_the_share_of_broken_lattice_pairs(spall_file):
    case = load_case("spall-hybrid", list(SPALL))
    m = simulate(case, MPI.COMM_WORLD).model.solvers["mca"]
    record = m.broken_pairs()
    with h5py.File(spall_file, "r") as f:
        dmg = f["/snapshots/mca/damage"]
        assert dmg.attrs["units"] == "1"
        damage, broken = dmg[-1], f["/snapshots/mca/broken"][-1]
    na = damage.size
    per = np.bincount(record[:, 0], minlength=na) + np.bincount(record[:, 1], minlength=na)
    np.testing.assert_array_equal(broken, per)
    lattice = lattice_pairs(case.mca.packing, m.ncols, m.nrows, np.arange(na))
    np.testing.assert_array_equal(damage, per / lattice)
    assert 0 < damage.max() <= 1.0


@pytest.mark.parametrize("case_name, overrides", [
    ("spall-mca", ()), ("spall-mca", ("mca.packing=hex",)), ("spall-hybrid", ()),
    ("fracture-notched-plate", ())])
def test_lattice_pairs_are_the_pairs_the_initial_search_links(case_name, overrides):
    """Bulk 4 (square) or 6 (hex); fewer at the free surface, the sides and the matching
    line, whose slots hold contacts, not pairs."""
    model = Model(load_case(case_name, list(overrides)), MPI.COMM_WORLD)
    m = model.solvers["mca"]
    n = m._npairs
    linked = m._pstate[:n] == LINKED
    ends = np.concatenate([m._gid[m._pa[:n]][linked], m._gid[m._pb[:n]][linked]])
    count = np.bincount(ends, minlength=m.n_global)
    np.testing.assert_array_equal(count, lattice_pairs(m.spec.packing, m.ncols, m.nrows, np.arange(m.n_global)))
    assert count.max() == (4 if m.spec.packing == "square" else 6)

