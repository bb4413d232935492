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
Bounds: the misfits above with a ~20% margin (0.40 hex, 0.20 square); the control
without the many-body term (D = 0) gives 1.6, so the test separates a right from a
wrong model.

Receiver depth: an automaton's velocity is that of its centre, d/2 below the surface,
where the Rayleigh wave's vx is ~19% smaller than on the surface (eigenfunction at
k z = 2 pi 0.5/23 for nu = 1/4) and vz ~3% larger. Against the reference AT the
receivers' depth (``lamb_velocity(x, -d/2)``, test below) the misfits are hex 0.35
(vx 0.37, vz 0.34; still 2% slow, vx 18-26% large), square 0.093 (vx 0.080,
vz 0.097); most of the square's apparent surface error was this comparison. Bounds
0.42 / 0.115 (~20% margin).

Free-surface correction (``MCASpec(surface_correction=True)``, parmca/mca/surface.py):
exact for a uniform traction-free state (tests/physics/test_mca_surface.py) but it
does NOT improve this case: hex unchanged (its factor is exactly 1 at nu = 1/4),
square 0.177 against the surface reference and 0.148 at depth (the softer top-row
volumetric term makes the Rayleigh wave 0.6% slow instead of 0.3%). The remaining hex
error is not in the volumetric strain: the top row lacks the energy of its two
missing half pairs (1/6 of the cell's energy in the traction-free state), a surface
layer with full mass and too little stiffness, i.e. a slow Rayleigh wave. So the
default stays off and these bounds are for the default model.
"""
import math

import numpy as np
import pytest

from parmca.mca import Force, MCASpec
from parmca.mca.testing import make_solver
from parmca.reference.lamb import lamb_surface_velocity, lamb_velocity
from parmca.reference.waves import normalised_l2_misfit, ricker

RHO, VS = 2000.0, 1000.0
VP = VS * math.sqrt(3.0)
F0 = VS / 25.0
T0 = 1.2 / F0
FORCE = 1e6
REC = np.array([15.0, 30.0, 45.0, 60.0])
BOUND = {"hex": 0.40, "square": 0.20}
BOUND_DEPTH = {"hex": 0.42, "square": 0.115}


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
    dx, dz = lamb_velocity(REC, -0.5, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=lambda tt: stf(tt + 0.5 * dt))
    return vel, rx, rz, dx, dz


_cache = {}


def misfit(packing, many_body=True):
    key = (packing, many_body)
    if key not in _cache:
        vel, rx, rz, dx, dz = simulate(packing, many_body)
        _cache[key] = (normalised_l2_misfit(vel[:, 0], rx), normalised_l2_misfit(vel[:, 1], rz),
                       normalised_l2_misfit(vel, np.stack([rx, rz], axis=1)),
                       normalised_l2_misfit(vel, np.stack([dx, dz], axis=1)))
    return _cache[key]


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_lamb_surface_velocity(packing):
    mx, mz, m, _ = misfit(packing)
    print(f"Lamb {packing}: misfit vx {mx:.3f}, vz {mz:.3f}, both {m:.3f}")
    assert m < BOUND[packing]


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_lamb_velocity_at_receiver_depth(packing):
    m = misfit(packing)[3]
    print(f"Lamb {packing}: misfit against the reference at the receivers' depth d/2: {m:.3f}")
    assert m < BOUND_DEPTH[packing]


def test_lamb_control_without_many_body_term():
    m = misfit("hex", many_body=False)[2]
    print(f"Lamb hex without many-body term: misfit {m:.3f}")
    assert m > 3 * BOUND["hex"]
