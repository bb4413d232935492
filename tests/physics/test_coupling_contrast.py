"""Media of strongly different stiffness: a stiff continuum against soft automata.

A plane P wave at normal incidence meets the matching line, which is also the boundary
between the two materials (impedances Z1 = 10.8 MPa s/m, Z2 = 4.0 MPa s/m). References:

* the analytic reflection and transmission coefficients of the particle velocity,
  ``R = (Z1 - Z2)/(Z1 + Z2) = 0.4595`` and ``T = 2 Z1/(Z1 + Z2) = 1.4595``;
* the pure-grid solution of the same heterogeneous medium (the soft half made a
  grid inclusion).

Measured: R 0.454-0.467 (pure grid 0.458-0.471), T 1.458 (pure grid 1.458); hybrid and
pure grid differ by 0.4% of the incident amplitude in the reflected window and 0.2-0.3%
(L2) in the transmitted pulse.
"""
import numpy as np

from parmca.case import load_case
from parmca.timestep import time_step
from tests.physics.coupling_helpers import hybrid_and_reference, run, window

NAME = "plane-p-stiff-grid-soft-mca"


def signed_peak(a):
    return a[np.argmax(np.abs(a))]


def test_reflection_and_transmission_at_a_stiff_soft_matching_line():
    (case, t, vh, _), (_, _, vg, _) = hybrid_and_reference(NAME, region="grid")
    dt, _ = time_step(load_case(NAME))
    # the incident wave alone: the whole medium stiff
    _, _, v0, _ = run(NAME, ('medium.regions=["grid"]', "medium.matching_lines=[]", "inclusions=[]"), dt)
    stiff, soft = case.materials["stiff"], case.materials["soft"]
    z1, z2 = stiff.rho * stiff.vp, soft.rho * soft.vp
    r_exact, t_exact = (z1 - z2) / (z1 + z2), 2 * z1 / (z1 + z2)
    names, pos = case.receiver_points()
    delay = 1.2 / case.sources[0].frequency
    x0 = case.medium.x_min
    checked = 0
    for k, x in enumerate(pos[:, 0]):
        incident = signed_peak(v0[k, :, 0])
        if x < 0:
            w = window(t, -x0 / stiff.vp - x / stiff.vp + delay, 0.1)
            r_hyb = signed_peak(vh[k, w, 0] - v0[k, w, 0]) / incident
            assert abs(r_hyb - r_exact) < 0.02, f"x = {x}: R = {r_hyb:.4f}, exact {r_exact:.4f}"
            assert np.abs(vh[k, w, 0] - vg[k, w, 0]).max() < 0.01 * abs(incident)
            checked += 1
        elif x <= 50:
            w = window(t, -x0 / stiff.vp + x / soft.vp + delay, 0.1)
            t_hyb = signed_peak(vh[k, w, 0]) / incident
            assert abs(t_hyb - t_exact) < 0.02 * t_exact, f"x = {x}: T = {t_hyb:.4f}, exact {t_exact:.4f}"
            misfit = np.linalg.norm(vh[k, w, 0] - vg[k, w, 0]) / np.linalg.norm(vg[k, w, 0])
            assert misfit < 0.02
            checked += 1
    assert checked == 5
