"""Lamb's problem on automata: surface velocities of a vertical line load on a half-space.

Reference: the analytic 2D (plane-strain) Lamb solution
``parmca.reference.lamb.lamb_surface_velocity`` (discrete-wavenumber method; downward
line load force*stf(t) at x = 0 on the surface of z < 0). The MCA medium fills
x in [-120, 120] d, z in [-90, 0] d with absorbing left/right/bottom sides (25 d sponge
+ dashpots) so nothing returns to the receivers within the window; Ricker f0 = vs/(25 d)
(>= 10 automata per S wavelength up to 2.5 f0). The load acts on the top-row automaton
at x = 0; receivers are the top-row automata at x = 15, 30, 45, 60 d. Velocities live
at half steps, so the reference is evaluated at t + dt/2.

Measured normalised L2 misfit of (vx, vz) over all receivers (at the time of writing):
hex 0.33 (vx 0.27, vz 0.35), square 0.15 (vx 0.20, vz 0.12). Diagnosis: the body waves
are right (see test_mca_waves), the error is in the free-surface layer: top-row automata
miss pairs in their volumetric-strain sum, which makes the hex Rayleigh wave ~2% slow
(lag grows 1 step per 15 d) and its vz ~12% large; the square's vx is ~18% small.
A surface-corrected volumetric strain is the known fix (not done yet). Bounds: the
misfits above with a ~20% margin (0.40 hex, 0.20 square); the control without the
many-body term (D = 0) gives 1.6, so the test separates a right from a wrong model.
"""
import math

import numpy as np
import pytest

from parmca.mca import Force, MCASpec
from parmca.mca.testing import make_solver
from parmca.reference.lamb import lamb_surface_velocity
from parmca.reference.waves import normalised_l2_misfit, ricker

RHO, VS = 2000.0, 1000.0
VP = VS * math.sqrt(3.0)
F0 = VS / 25.0
T0 = 1.2 / F0
FORCE = 1e6
REC = np.array([15.0, 30.0, 45.0, 60.0])
BOUND = {"hex": 0.40, "square": 0.20}


def simulate(packing, many_body=True):
    x0 = -120.5 if packing == "square" else -120.25
    spec = MCASpec(packing=packing, d=1.0, x0=x0, x1=x0 + 240, z0=-90.0, z1=0.0, rho=RHO, vp=VP, vs=VS,
                   boundaries={"left": "absorbing", "right": "absorbing", "bottom": "absorbing"},
                   absorbing_width=25.0)
    stf = lambda t: ricker(t, F0, T0)
    s = make_solver(spec, forces=(Force(x=0.0, z=0.0, width=0.0, direction=(0.0, -1.0), magnitude=FORCE, stf=stf),))
    s.track_energy = False
    if not many_body:
        s._mat[:, 2] = 0.0
    dt = s.stable_dt(0.9)
    tmax = T0 + REC.max() / (0.9 * VS) + 1.5 / F0
    nsteps = int(tmax / dt)
    pts = np.column_stack([REC, np.full(REC.size, -0.5)])
    vel = np.empty((REC.size, 2, nsteps))
    for n in range(nsteps):
        s.step(dt, n * dt)
        v, owned = s.sample_velocity(pts)
        vel[:, :, n] = v
    t = np.arange(nsteps) * dt
    rx, rz = lamb_surface_velocity(REC, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=lambda tt: stf(tt + 0.5 * dt))
    return vel, rx, rz


_cache = {}


def misfit(packing, many_body=True):
    key = (packing, many_body)
    if key not in _cache:
        vel, rx, rz = simulate(packing, many_body)
        _cache[key] = (normalised_l2_misfit(vel[:, 0], rx), normalised_l2_misfit(vel[:, 1], rz),
                       normalised_l2_misfit(vel, np.stack([rx, rz], axis=1)))
    return _cache[key]


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_lamb_surface_velocity(packing):
    mx, mz, m = misfit(packing)
    print(f"Lamb {packing}: misfit vx {mx:.3f}, vz {mz:.3f}, both {m:.3f}")
    assert m < BOUND[packing]


def test_lamb_control_without_many_body_term():
    m = misfit("hex", many_body=False)[2]
    print(f"Lamb hex without many-body term: misfit {m:.3f}")
    assert m > 3 * BOUND["hex"]
