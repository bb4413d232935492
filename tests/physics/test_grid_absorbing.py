"""Reflection from the absorbing boundary (Lysmer-Kuhlemeyer dashpots + Cerjan strip).

References: Lysmer & Kuhlemeyer (1969), J. Eng. Mech. Div. ASCE 95, 859 (dashpots
exact at normal incidence); Cerjan et al. (1985), Geophysics 50, 705 (damping strip).
The measure is the largest difference between a trace and the trace of a much larger
grid (no reflection within the window), relative to the largest incident amplitude.

Measured (20 zones per P wavelength, 20-zone strip, a = 0.015, dashpots centred in
time, strip damping velocities and stresses): normal incidence 0.24% (dashpots alone
0.67%); 45 degrees 1.1% (printed; P and converted S included).
"""
import numpy as np
import pytest

from parmca.grid import Force, GridSolver, GridSpec, PlaneWave, serial_strip
from parmca.reference import ricker

RHO, VP, VS = 2000.0, 2000.0, 2000.0 / np.sqrt(3.0)
F0 = 100.0  # lambda_p = 20 m = 20 zones
T0 = 1.5 / F0


def stf(t):
    return ricker(t, F0, T0)


def column_trace(nz, depth, nt):
    """Plane P pulse from the top of a 1D column (rollers left/right), receiver at ``depth``."""
    spec = GridSpec(nx=4, nz=nz, dx=1.0, z0=-float(nz), rho=RHO, vp=VP, vs=VS, absorbing_width=20,
                    boundaries=dict(left="roller", right="roller", bottom="absorbing", top="free"))
    s = GridSolver(spec, serial_strip(spec), plane_waves=[PlaneWave("top", "normal", 1e5, stf)])
    dt = s.stable_dt(0.5)
    tr = np.empty(nt)
    for n in range(nt):
        s.step(dt, n * dt)
        tr[n] = s.sample_velocity([[2.0, -depth]])[0][0, 1]
    return tr, dt


def test_normal_incidence_reflection_below_two_percent():
    nz, depth = 80, 30.0
    dt = 0.5 / VP
    # incident pulse passes the receiver, reflection from the strip (60 m down) comes back
    nt = int((depth + 2 * (nz - depth)) / VP / dt + 3 * T0 / dt)
    trace, _ = column_trace(nz, depth, nt)
    ref, _ = column_trace(nz + 400, depth, nt)
    refl = np.abs(trace - ref).max() / np.abs(ref).max()
    print(f"normal incidence: reflection {100 * refl:.3f}%")
    # sanity: the reference saw the whole incident pulse and the speed is right
    t_peak = (np.argmax(np.abs(ref)) + 0.5) * dt
    assert t_peak == pytest.approx(T0 + depth / VP, abs=0.1 / F0)
    assert refl < 0.02


def point_source_traces(pad, nt):
    """Line load at 30 zones above the bottom strip; receiver 80 zones away at the same height."""
    nx, nz, w = 220 + 2 * pad, 100 + 2 * pad, 20
    x0, z0 = -float(pad), -float(pad)
    spec = GridSpec(nx=nx, nz=nz, dx=1.0, x0=x0, z0=z0, rho=RHO, vp=VP, vs=VS, absorbing_width=w,
                    boundaries=dict(left="absorbing", right="absorbing", bottom="absorbing", top="absorbing"))
    src = Force(x=70.0, z=50.0, width=0.0, direction=(0.0, -1.0), magnitude=1e5, stf=stf)
    s = GridSolver(spec, serial_strip(spec), forces=[src])
    dt = s.stable_dt(0.5)
    rec = np.array([[150.0, 50.0]])
    tr = np.empty((nt, 2))
    for n in range(nt):
        s.step(dt, n * dt)
        tr[n] = s.sample_velocity(rec)[0][0]
    return tr


def test_oblique_incidence_reflection_is_recorded():
    """45 degrees: mirror point midway, 40 m below source and receiver (the strip's middle)."""
    dt = 0.5 / VP
    path = 2 * np.hypot(40.0, 40.0)
    nt = int((path / VS + 3 * T0) / dt)  # until the reflected S has passed
    trace = point_source_traces(0, nt)
    ref = point_source_traces(200, nt)
    refl = np.abs(trace - ref).max() / np.abs(ref).max()
    print(f"45 degrees (P and S): reflection {100 * refl:.2f}% of the direct wave")
    assert refl < 0.10
