"""MCA results are bit-for-bit independent of the rank count (1, 2, 4 ranks).

Reference: the 1-rank run of the same case (tests/mpi/mca_parallel_case.py). Each
automaton sums its pair contributions in neighbour-gid order and pairs across strips
are updated identically on both ranks, so positions, velocities, stresses and the set
of broken pairs must be identical, not merely close; the fracture run makes automata
migrate between strips (whole plate drifting by ~2 d) and opens a crack. The same with
the dispersion-corrected mass (``mca.mass = "corrected"``, docs/mca-dispersion.md),
which exchanges the ghosts' ``a0`` as well, and with its surface blend
(``mca.surface_blend``: the top row's in-row pairs; the fracture run's crack breaks them).

One job per rank count runs every case one after the other (a job's start costs as
much as a small case): 1, 2 and 4 ranks, and the restart halves on 2.
"""
import numpy as np
import pytest

from tests.conftest import run_mpi

FIELDS = ("gid", "x", "z", "vx", "vz", "omega", "theta", "mean_stress", "sxx", "szz", "sxz", "broken_pairs")

CASES = ["wave-hex", "wave-square", "fracture-hex", "fracture-square", "wave-hex-corrected",
         "wave-square-corrected", "fracture-hex-corrected", "wave-square-surface", "fracture-square-surface"]
#: the cases of the restart tests, on 2 ranks only
RESTARTS = ["restart-hex", "restart-hex-corrected", "restart-square-surface"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """``runs(case, n)``: the gathered result of ``case`` on ``n`` ranks."""
    out = {}
    for n in (1, 2, 4):
        d = tmp_path_factory.mktemp(f"mca_parallel_{n}")
        cases = CASES + (RESTARTS if n == 2 else [])
        run_mpi(n, ["tests/mpi/mca_parallel_case.py", ",".join(cases), d], timeout=600)
        out.update({(c, n): dict(np.load(d / f"{c}.npz")) for c in cases})
    return lambda case, n: out[case, n]


def _same(a, b):
    for k in FIELDS:
        assert a[k].shape == b[k].shape, k
        assert np.array_equal(a[k], b[k]), f"{k} differs: max |diff| {np.abs(a[k] - b[k]).max():.3e}"


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_elastic_wave_bit_for_bit(runs, packing):
    ref = runs(f"wave-{packing}", 1)
    assert np.abs(ref["vz"]).max() > 0
    for n in (2, 4):
        _same(ref, runs(f"wave-{packing}", n))


def test_restart_bit_for_bit(runs):
    _same(runs("wave-hex", 2), runs("restart-hex", 2))


def _same_crack(runs, case):
    """The crack of ``case`` (a fracture run) on 2 and 4 ranks is the 1-rank one, with
    automata migrating between strips; returns the 1-rank result."""
    ref = runs(case, 1)
    assert ref["nbroken"] > 40
    for n in (2, 4):
        other = runs(case, n)
        assert other["migrated"] > 0, "no automaton migrated between strips"
        assert np.array_equal(ref["broken"], other["broken"]), "crack path (broken pair gids/steps) differs"
        assert ref["nbroken"] == other["nbroken"]
        _same(ref, other)
    return ref


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_fracture_crack_path_identical(runs, packing):
    _same_crack(runs, f"fracture-{packing}")


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_corrected_wave_bit_for_bit_on_1_2_4_ranks(runs, packing):
    ref = runs(f"wave-{packing}-corrected", 1)
    assert not np.array_equal(ref["vz"], runs(f"wave-{packing}", 1)["vz"])  # the option acts
    for n in (2, 4):
        _same(ref, runs(f"wave-{packing}-corrected", n))


def test_corrected_restart_bit_for_bit(runs):
    _same(runs("wave-hex-corrected", 2), runs("restart-hex-corrected", 2))


def test_corrected_fracture_crack_and_migration_bit_for_bit(runs):
    ref = _same_crack(runs, "fracture-hex-corrected")
    print(f"broken pairs: corrected {ref['nbroken']}, lumped {runs('fracture-hex', 1)['nbroken']}")


def test_surface_blend_bit_for_bit_on_1_2_4_ranks_restart_and_crack(runs):
    """The corrected mass with the square packing's surface blend: the wave, the restart
    and the crack (which reaches the top row, so top-row pairs break while automata
    migrate) are the same on 1, 2 and 4 ranks."""
    ref = runs("wave-square-surface", 1)
    assert not np.array_equal(ref["vx"], runs("wave-square-corrected", 1)["vx"])  # the option acts
    for n in (2, 4):
        _same(ref, runs("wave-square-surface", n))
    _same(runs("wave-square-surface", 2), runs("restart-square-surface", 2))
    frac = _same_crack(runs, "fracture-square-surface")
    # the crack reaches the top: pairs between two automata of the top row break
    # (notched_plate_case: 20 rows, gid = column * 20 + row, row 0 the top)
    top = (frac["broken"][:, 0] % 20 == 0) & (frac["broken"][:, 1] % 20 == 0)
    assert top.any()
