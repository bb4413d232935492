"""Plane waves crossing a matching line between the grid and the automata (the paper's test 1).

Reference: the same case with the whole medium in the region where the wave starts.
With identical materials on both sides the matching line must be invisible, so

* the *reflected* wave, the difference between the hybrid and the reference traces at
  receivers before the line, in a window around the arrival time of a reflection from
  the line, stays below 1% of the incident peak;
* the *transmitted* pulse just behind the line (25 and 50 m, a quarter wavelength or
  less, so that the two methods' own dispersion does not enter) differs from the
  reference by less than 2% (normalised L2 over the pulse window).

The cases (``plane-p-grid-to-mca``, ``plane-p-mca-to-grid``, ``plane-s-grid-to-mca``)
use 60 (P) and 35 (S) cells per wavelength at the Ricker peak frequency. The S wave
exercises shear and the rotation of the interfacial automata.

Automata smaller than the pitch take ``dx / d`` sub-steps per grid step (the default
``mca.substeps = 0``); the pure-automata reference then runs at the automata's step.

Transmitted pulses behind the line are read, in the automata, by the lattice
interpolant of :meth:`parmca.mca.MCASolver.sample_velocity`, exact for linear fields.
(The earlier kernel average read the hexagonal lattice off the receiver: at these
receivers 0.64 m = 0.13 d before it at d = 5 m, 0.13 m behind it at d = 2.5 m, a time
shift of the sampled pulse that was most of the hexagonal T: at equal size hex P showed
T 1.3-1.5% and hex S T 2.5-3.0%, in both directions, for a line whose own time shift
is 0.01 d.)

Measured (2-core Xeon VM, this version), reflected R / transmitted T at 25 and 50 m:
equal size: P, square, R 0.24%, T 0.10-0.14% (both directions); P, hex, grid to MCA
R 0.23%, T 0.10-0.12%, MCA to grid R 0.27%, T 0.08%; S, square, R 0.43%, T 1.0-1.1%
(both directions); S, hex, grid to MCA R 0.72%, T 0.60-0.66%, MCA to grid R 0.70%,
T 0.65-0.76%. Half the pitch, 2 sub-steps: P, square, grid to MCA R 0.10%, T 0.11-0.12%,
MCA to grid R 0.10%, T 0.08-0.09%; P, hex, R 0.12%, T 0.11-0.13% and R 0.12%,
T 0.06-0.07%; S, square, R 0.29%, T 0.51-0.69% and R 0.31%, T 0.47-0.63%; S, hex,
R 0.37%, T 0.38-0.59% and R 0.36%, T 0.33-0.50% (the half-pitch MCA-to-grid and S
cases by hand, 1-2 minutes each). At 50 m behind the line the half-pitch S misfits are
mostly the two methods' own dispersion: alone, the automata run ahead of the grid by
0.9 us/m (d = 5 m) and 1.4 us/m (d = 2.5 m) at 35 grid cells per S wavelength.
A third of the pitch, 3 sub-steps (P, square, by hand, 50 s): R 0.10%, T 0.13-0.15%.
With the grid's dispersion-corrected mass (``grid.mass = "corrected"``, square, equal
size): P grid to MCA R 0.22%, T 0.11-0.18%; S MCA to grid R 0.37%, T 0.93-0.96%.

In CI the crossing tests run a window of the case files (:data:`CI_X_MIN`: the wave
starts 200 m nearer the line, the run ends as much earlier), measured (AMD EPYC, this
version): equal size, P square R 0.24%, T 0.12-0.15% (both directions); P hex R 0.32%,
T 0.11-0.13% and 0.09%; S square R 0.44% and 0.43%, T 1.09-1.17%; S hex R 0.54% and
0.59%, T 0.72-0.74% and 0.77-0.84%. Half the pitch: P square R 0.10%, T 0.12-0.13% and
0.09%; P hex R 0.12%, T 0.11-0.13%; S hex R 0.29%, T 0.45-0.63%. Corrected grid mass:
P R 0.22%, T 0.19%; S R 0.37%, T 1.00%. The same bounds hold; ``PARMCA_TEST_FULL=1`` (tests/sizes.py) runs
the case files' domain.
"""
import numpy as np
import pytest

from parmca.case import load_case
from tests.physics.coupling_helpers import hybrid_and_reference, window
from tests.sizes import FULL

CASES = [
    ("plane-p-grid-to-mca", "square", 1),
    ("plane-p-grid-to-mca", "hex", 1),
    ("plane-p-mca-to-grid", "square", 1),
    ("plane-p-mca-to-grid", "hex", 1),
    ("plane-p-grid-to-mca", "square", 2),
    ("plane-p-grid-to-mca", "hex", 2),
    ("plane-p-mca-to-grid", "square", 2),
    ("plane-s-grid-to-mca", "square", 1),
    ("plane-s-mca-to-grid", "square", 1),
    ("plane-s-grid-to-mca", "hex", 1),
    ("plane-s-mca-to-grid", "hex", 1),
    ("plane-s-grid-to-mca", "hex", 2),
]


#: In CI the plane-wave cases start 200 m nearer the line (``medium.x_min = -400``) and
#: end correspondingly earlier: the receivers, their windows (which follow from
#: ``x_min``) and the 1D wave are unchanged, the cost falls by a quarter.
#: ``PARMCA_TEST_FULL=1`` runs the case files (x_min = -600).
CI_X_MIN = -400.0


def ci_window(name):
    """The CI overrides of a plane-wave case (:data:`CI_X_MIN`); none at the full size."""
    if FULL:
        return ()
    case = load_case(name)
    src = case.sources[0]
    mat = case.materials[case.medium.material]
    v = mat.vp if src.component == "normal" else mat.vs
    duration = case.time.duration - (CI_X_MIN - case.medium.x_min) / v
    return (f"medium.x_min={CI_X_MIN!r}", f"time.duration={duration!r}")


def crossing_metrics(name, packing, ratio, extra=(), windowed=True):
    """Reflected (R, before the line) and transmitted (T, 25 and 50 m behind it) misfits
    per receiver; on the CI window (:func:`ci_window`) unless not ``windowed``."""
    over = (*(ci_window(name) if windowed else ()), f"mca.packing={packing}", f"mca.d={5.0 / ratio!r}", *extra)
    (case, t, vh, _), (_, tr, vr, _) = hybrid_and_reference(name, over)
    assert np.array_equal(t, tr)
    src = case.sources[0]
    comp = 0 if src.component == "normal" else 1
    mat = case.materials[case.medium.material]
    v = mat.vp if comp == 0 else mat.vs
    x_m = case.medium.matching_lines[0]
    delay = 1.2 / src.frequency
    names, pos = case.receiver_points()
    refl, trans = {}, {}
    for k, (nm, x) in enumerate(zip(names, pos[:, 0])):
        incident = np.abs(vr[k, :, comp]).max()
        if x < x_m:
            t_refl = (2 * x_m - x - case.medium.x_min) / v + delay
            w = window(t, t_refl, 1.0 / src.frequency)
            refl[nm] = np.abs(vh[k, w, comp] - vr[k, w, comp]).max() / incident
        elif x - x_m <= 50.0:
            t_arr = (x - case.medium.x_min) / v + delay
            w = window(t, t_arr, 1.0 / src.frequency)
            trans[nm] = np.linalg.norm(vh[k, w, comp] - vr[k, w, comp]) / np.linalg.norm(vr[k, w, comp])
    return refl, trans


@pytest.mark.parametrize("name, packing, ratio", CASES)
def test_plane_wave_crosses_the_matching_line_unchanged(name, packing, ratio):
    refl, trans = crossing_metrics(name, packing, ratio)
    print(f"{name}, {packing}, size ratio {ratio}: R {100 * max(refl.values()):.2f}%, "
          f"T {100 * min(trans.values()):.2f}-{100 * max(trans.values()):.2f}%")
    assert refl and trans
    assert max(refl.values()) < 0.01, f"reflected amplitude / incident: {refl}"
    assert max(trans.values()) < 0.02, f"transmitted pulse misfit: {trans}"


@pytest.mark.parametrize("name", ["plane-p-grid-to-mca", "plane-s-mca-to-grid"])
def test_plane_wave_crosses_unchanged_with_the_corrected_grid_mass(name):
    """``grid.mass = "corrected"`` with a matching line: the contact reactions enter the
    interface nodes' ``F`` before ``a0 = F / m``, so the line stays invisible; the
    reference is the corrected grid (or the automata) alone."""
    refl, trans = crossing_metrics(name, "square", 1, ("grid.mass=corrected",))
    print(f"{name}, corrected grid mass: R {100 * max(refl.values()):.2f}%, T {100 * max(trans.values()):.2f}%")
    assert refl and trans
    assert max(refl.values()) < 0.01, f"reflected amplitude / incident: {refl}"
    assert max(trans.values()) < 0.02, f"transmitted pulse misfit: {trans}"


def test_interface_error_falls_with_automaton_size():
    """The residual reflection is discretisation error of the line: halving the automata
    (pitch / size = 2) at least halves it for the S wave in hex packing, the hardest
    configuration, and the transmitted misfit falls too. Both runs take one common step
    (``mca.substeps=1``), so that only the spatial discretisation changes (measured: R
    0.72% -> 0.35%, T 0.60-0.66% -> 0.40-0.60%). The transmitted misfit no longer halves:
    at equal size it is now mostly amplitude (0.5%), and 50 m behind the line the
    half-size automata's own dispersion enters (they run ahead of the grid by 1.4 us/m;
    the line's own time shift is 20-30 us at equal size, 0-5 us at half size).

    This test runs the case file's domain also in CI: on the CI window of the other
    crossing tests (x_min = -400 m) the equal-size R is 0.54% instead of 0.72% (its
    largest value, 200 m before the line, is the one that changes) while the half-size R
    stays 0.34%, a ratio of 0.63: "at least halves" is measured on this domain and is not
    claimed for others."""
    r1, t1 = crossing_metrics("plane-s-grid-to-mca", "hex", 1, windowed=False)
    r2, t2 = crossing_metrics("plane-s-grid-to-mca", "hex", 2, ("mca.substeps=1",), windowed=False)
    assert max(r2.values()) < 0.5 * max(r1.values())
    assert max(t2.values()) < max(t1.values())
