"""P and S wave speeds of the MCA packings at 20 automata per wavelength.

Reference: continuum plane-strain speeds ``c_p = sqrt((K + 4G/3)/rho)``,
``c_s = sqrt(G/rho)`` (physics.md section 5). Method: a standing plane wave
``u = U e cos(k . x)`` (e = k-hat for P, perpendicular for S; automaton rotation set to
the material spin for S) is imposed on a block large enough that the disturbance from
its free edges does not reach the central disc during two periods; the mode amplitude
(projection of the central displacements on cos(k . x)) is fitted with
``A cos(w t) + B sin(w t) + C`` and the phase speed is ``w / |k|``. This includes the
time discretisation (leapfrog at courant 0.9). Directions: 0 and 90 degrees (lattice
directions: x is a row direction for both packings) and 30 degrees (hex: between two
row directions; square: off-axis); 45 degrees is added for the square's diagonal.
"""
import functools
import math

import numpy as np
import pytest
from scipy.optimize import curve_fit

from parmca.mca import MCASpec
from parmca.mca.testing import make_solver
from tests.mca_oracles import impose_displacement

RHO, VS = 2000.0, 1000.0
VP = VS * math.sqrt(3.0)   # nu = 0.25
PPW = 20                   # automata per wavelength
PERIODS = 2.0
R_MEAS = 8.0               # radius of the measuring disc (in d)


@functools.lru_cache(maxsize=None)
def measured_speed(packing, mode, angle_deg):
    c = VP if mode == "P" else VS
    lam = PPW * 1.0
    T = lam / c
    half = math.ceil(VP * PERIODS * T + R_MEAS + 3)
    spec = MCASpec(packing=packing, d=1.0, x0=-half, x1=half, z0=-half, z1=half, rho=RHO, vp=VP, vs=VS)
    s = make_solver(spec)
    s.track_energy = False
    a = math.radians(angle_deg)
    kv = 2 * math.pi / lam * np.array([math.cos(a), math.sin(a)])
    e = kv / np.linalg.norm(kv) if mode == "P" else np.array([-kv[1], kv[0]]) / np.linalg.norm(kv)
    X0 = s.position.copy()
    ph = X0 @ kv
    U = 1e-6
    u = U * np.cos(ph)[:, None] * e[None, :]
    spin = -0.5 * U * np.sin(ph) * (e[1] * kv[0] - e[0] * kv[1])
    impose_displacement(s, u, spin)
    sel = np.hypot(X0[:, 0], X0[:, 1]) < R_MEAS
    w = np.cos(ph[sel])
    dt = s.stable_dt(0.9)
    nsteps = int(PERIODS * T / dt) + 1
    amp = np.empty(nsteps + 1)
    tt = np.arange(nsteps + 1) * dt
    amp[0] = ((s.position[sel] - X0[sel]) @ e * w).sum() / (w * w).sum()
    for n in range(nsteps):
        s.step(dt, n * dt)
        amp[n + 1] = ((s.position[sel] - X0[sel]) @ e * w).sum() / (w * w).sum()
    w0 = np.linalg.norm(kv) * c
    f = lambda t, A, B, C, om: A * np.cos(om * t) + B * np.sin(om * t) + C
    p, _ = curve_fit(f, tt, amp / U, p0=[1.0, 0.0, 0.0, w0])
    resid = np.abs(f(tt, *p) - amp / U).max()
    return p[3] / np.linalg.norm(kv), resid


CASES = [(pk, m, a) for pk in ("square", "hex") for m in ("P", "S") for a in (0, 30, 90)] + \
        [("square", m, 45) for m in ("P", "S")]


@pytest.mark.parametrize("packing,mode,angle", CASES)
def test_phase_speed_within_one_percent(packing, mode, angle):
    c, resid = measured_speed(packing, mode, angle)
    ref = VP if mode == "P" else VS
    err = c / ref - 1
    print(f"{packing} {mode} {angle:3d} deg: c = {c:.2f} m/s ({100 * err:+.3f}%), fit residual {resid:.1e}")
    assert resid < 0.02, "the central motion is not a single standing mode"
    assert abs(err) < 0.01


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_anisotropy_small(packing):
    """Report the anisotropy (max/min - 1 over the directions); hex is isotropic to
    second order in k d, so its anisotropy must be below the square's bound too."""
    angles = (0, 30, 90) + ((45,) if packing == "square" else ())
    for mode in ("P", "S"):
        cs = [measured_speed(packing, mode, a)[0] for a in angles]
        an = max(cs) / min(cs) - 1
        print(f"{packing} {mode}: anisotropy {100 * an:.3f}%")
        assert an < 0.01
