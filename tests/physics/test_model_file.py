"""A heterogeneous medium from a model file (docs/models.md) is the medium it describes.

The case ``plane-p-stiff-grid-soft-mca`` (a stiff grid, x < 0, against soft automata,
x > 0, a plane P wave at normal incidence) at 10 m pitch, with its soft half given
twice: as an ``[[inclusions]]`` rectangle (the built-in case) and as a model file whose
samples lie at the cell centres (``model.interpolation = "nearest"``), with no
inclusion. References:

* the inclusion run: every zone centre, automaton centre and matching-line contact
  samples the same values, and the time step is the same, so the receiver traces must
  agree bit for bit;
* the analytic reflection coefficient of the particle velocity,
  ``R = (Z1 - Z2)/(Z1 + Z2) = 0.4595``, measured against the incident wave alone (the
  whole medium stiff, pure grid) with the tolerance of ``test_coupling_contrast.py``
  (0.02).

Measured at 10 m: R = 0.457, 0.448, 0.445 at x = -200, -100, -25 m (0.454-0.467 at the
case's 5 m). The transmission coefficient comes out 1.498 at x = 25 m (exact 1.4595,
2.7% high at this pitch); ``test_coupling_contrast.py`` checks it to 2% at 5 m on the
inclusion run, which this model run reproduces bit for bit.
"""
import numpy as np
import pytest

from parmca.case import load_case
from parmca.timestep import time_step
from tests.physics.coupling_helpers import run, window

NAME = "plane-p-stiff-grid-soft-mca"
SIZE = ("grid.dx=10", "mca.d=10")


def signed_peak(a):
    return a[np.argmax(np.abs(a))]


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    case = load_case(NAME, SIZE)
    stiff, soft = case.materials["stiff"], case.materials["soft"]
    m, h = case.medium, case.grid.dx
    x = np.arange(m.x_min + h / 2, m.x_max, h)
    z = np.arange(-m.depth + h / 2, 0.0, h)
    right = np.repeat((x > 0)[:, None], len(z), axis=1)
    path = tmp_path_factory.mktemp("model") / "stiff-soft.npz"
    np.savez(path, x=x, z=z, **{k: np.where(right, getattr(soft, k), getattr(stiff, k)) for k in ("vp", "vs", "rho")})
    return str(path)


def test_model_file_gives_the_inclusion_run_and_the_impedance_contrast(model_file):
    with_model = SIZE + (f"model.file={model_file}", "model.interpolation=nearest", "inclusions=[]")
    dt, _ = time_step(load_case(NAME, SIZE))
    assert time_step(load_case(NAME, with_model))[0] == dt
    case, t, vm, _ = run(NAME, with_model)
    _, _, vi, _ = run(NAME, SIZE)
    assert np.abs(vi).max() > 0
    assert np.array_equal(vm, vi)

    # the incident wave alone: the whole medium stiff
    _, _, v0, _ = run(NAME, SIZE + ('medium.regions=["grid"]', "medium.matching_lines=[]", "inclusions=[]"), dt)
    stiff, soft = case.materials["stiff"], case.materials["soft"]
    z1, z2 = stiff.rho * stiff.vp, soft.rho * soft.vp
    r_exact = (z1 - z2) / (z1 + z2)
    names, pos = case.receiver_points()
    delay = 1.2 / case.sources[0].frequency
    x0 = case.medium.x_min
    checked = 0
    for k, x in enumerate(pos[:, 0]):
        incident = signed_peak(v0[k, :, 0])
        if x < 0:
            w = window(t, -x0 / stiff.vp - x / stiff.vp + delay, 0.1)
            r = signed_peak(vm[k, w, 0] - v0[k, w, 0]) / incident
            assert abs(r - r_exact) < 0.02, f"x = {x}: R = {r:.4f}, exact {r_exact:.4f}"
            checked += 1
    assert checked == 3
