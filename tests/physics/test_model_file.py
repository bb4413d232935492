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
from mpi4py import MPI

from parmca.case import load_case
from parmca.case.schema import Case
from parmca.case.settings import build
from parmca.run import simulate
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


#: vp = V0 + G (x + 600 m): 2000 m/s at the left side to 4000 m/s at the right
V0, G = 2000.0, 2000.0 / 1200.0


def peak_time(t, v):
    """Time of the largest |v|, refined by a parabola through the three samples around it."""
    i = int(np.argmax(np.abs(v)))
    y0, y1, y2 = np.abs(v[i - 1:i + 2])
    return t[i] + 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2) * (t[1] - t[0])


def test_plane_wave_through_a_velocity_gradient_from_a_model_file(tmp_path):
    """A plane P wave crosses a pure grid whose vp grows linearly along x (bilinear
    sampling of a 10 m model at the zone centres of a 5 m grid; rho constant, vs =
    vp/sqrt(3); roller top and bottom, so the wave is one-dimensional). References, for
    a medium smooth on the scale of the pulse (v / |dv/dx| = 1300-2400 m against
    wavelengths of 200-400 m):

    * the travel time between receivers, ``int dx / vp(x) = ln(vp(x2) / vp(x1)) / G``:
      measured within 0.12-0.17% (the grid's dispersion: 0.08% in a homogeneous 3000 m/s
      medium at this pitch, more where the wave is slower; it falls 4x from 10 m to 5 m).
      Bound 0.4%; the speed of the mean of the two ends, which a model not sampled
      where the zones lie would give, is 0.6-1.9% off for the three farther receivers;
    * the amplitude of the particle velocity, ``v ~ (rho vp)^(-1/2)`` (constant energy
      flux, WKB): measured 0.17% off over the 800 m; bound 1%.
    """
    x = np.arange(-600.0, 601.0, 10.0)
    z = np.arange(-200.0, 1.0, 10.0)
    vp = np.repeat((V0 + G * (x + 600.0))[:, None], len(z), axis=1)
    np.savez(tmp_path / "gradient.npz", x=x, z=z, vp=vp, vs=vp / np.sqrt(3.0), rho=np.full_like(vp, 2500.0))
    rx = np.array([-500.0, -300.0, -100.0, 100.0, 300.0])
    case = build(Case, {
        "medium": {"x_min": -600.0, "x_max": 600.0, "depth": 200.0}, "grid": {"dx": 5.0},
        "model": {"file": str(tmp_path / "gradient.npz")},
        "boundaries": {"left": "free", "right": "absorbing", "top": "roller", "bottom": "roller",
                       "absorbing_width": 150.0},
        "sources": [{"kind": "plane_wave", "side": "left", "component": "normal", "frequency": 10.0}],
        "receivers": [{"name": f"r{k}", "x": float(v), "z": -100.0} for k, v in enumerate(rx)],
        "time": {"duration": 0.75}, "output": {"snapshot_interval": 1.0}})
    st = simulate(case, MPI.COMM_SELF)
    t, v = st.trace_time, st.trace[:, :, 0]
    arrival = np.array([peak_time(t, v[k]) for k in range(len(rx))])
    speed = V0 + G * (rx + 600.0)
    exact = np.log(speed / speed[0]) / G
    err = (arrival[1:] - arrival[0]) / exact[1:] - 1.0
    assert np.abs(err).max() < 4e-3, f"travel-time errors {err}"
    amp = np.abs(v).max(axis=1)
    ratio = (amp / amp[0]) / np.sqrt(speed[0] / speed)
    assert np.abs(ratio - 1.0).max() < 1e-2, f"amplitude / WKB {ratio}"
