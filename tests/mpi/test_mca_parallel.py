"""MCA results are bit-for-bit independent of the rank count (1, 2, 4 ranks).

Reference: the 1-rank run of the same case (tests/mpi/mca_parallel_case.py). Each
automaton sums its pair contributions in neighbour-gid order and pairs across strips
are updated identically on both ranks, so positions, velocities, stresses and the set
of broken pairs must be identical, not merely close; the fracture run makes automata
migrate between strips (whole plate drifting by ~2 d) and opens a crack.
"""
import numpy as np
import pytest

FIELDS = ("gid", "x", "z", "vx", "vz", "omega", "theta", "mean_stress", "sxx", "szz", "sxz", "broken_pairs")


def _run(mpi, tmp_path, case, n):
    out = tmp_path / f"{case}-{n}.npz"
    mpi(n, ["tests/mpi/mca_parallel_case.py", case, out], timeout=240)
    return dict(np.load(out))


def _same(a, b):
    for k in FIELDS:
        assert a[k].shape == b[k].shape, k
        assert np.array_equal(a[k], b[k]), f"{k} differs: max |diff| {np.abs(a[k] - b[k]).max():.3e}"


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_elastic_wave_bit_for_bit(mpi, tmp_path, packing):
    ref = _run(mpi, tmp_path, f"wave-{packing}", 1)
    assert np.abs(ref["vz"]).max() > 0
    for n in (2, 4):
        _same(ref, _run(mpi, tmp_path, f"wave-{packing}", n))


def test_restart_bit_for_bit(mpi, tmp_path):
    ref = _run(mpi, tmp_path, "wave-hex", 2)
    _same(ref, _run(mpi, tmp_path, "restart-hex", 2))


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_fracture_crack_path_identical(mpi, tmp_path, packing):
    ref = _run(mpi, tmp_path, f"fracture-{packing}", 1)
    assert ref["nbroken"] > 40
    for n in (2, 4):
        other = _run(mpi, tmp_path, f"fracture-{packing}", n)
        assert other["migrated"] > 0, "no automaton migrated between strips"
        assert np.array_equal(ref["broken"], other["broken"]), "crack path (broken pair gids/steps) differs"
        assert ref["nbroken"] == other["nbroken"]
        _same(ref, other)
