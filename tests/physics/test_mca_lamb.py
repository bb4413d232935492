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

The bounds above are for the plain model (``MCASpec`` default). Free-surface
correction (``MCASpec(surface_correction=True)``, parmca/mca/surface.py, the default of
case files): exact for the uniform traction-free states (tests/physics/test_mca_surface.py),
and it makes the Rayleigh wave's phase error second order in ``d``, which the plain
model's is not on either packing (convergence test below; vz lag growth per metre
from 30 to 60 m):

=========  ============================  ============================
packing    corrected, d = 1 -> 1/2       plain, d = 1 -> 1/2
=========  ============================  ============================
hex        8.70 -> 2.10 us/m (4.2x)      17.6 -> 7.21 us/m (2.4x)
square     5.79 -> 1.29 us/m (4.5x)      2.50 -> -0.59 us/m (sign change)
=========  ============================  ============================

In CI the study runs d = 2 -> 1 (``PARMCA_TEST_FULL=1``, tests/sizes.py: 1 -> 1/2, above):
corrected hex 34.1 -> 8.70 us/m (3.9x), square 27.6 -> 5.79 (4.8x); plain hex
48.0 -> 17.6 (2.7x), square 22.3 -> 2.50 (on its way to the sign change, so the square's
plain control runs at d = 1 -> 1/2 in CI too).

The plain hexagonal surface row lacks the in-plane force of its two missing slots
(1/6 of a row: full mass, too little stiffness, slow); the plain square row counts
half the vertical strain in its volumetric sum and is too stiff (fast), which at
25 automata per wavelength happens to cancel most of its (slow) dispersion: hence its
smaller misfit at this one size.
"""
import math

import numpy as np
import pytest

from parmca.mca import Force, MCASpec
from parmca.mca.testing import make_solver
from parmca.reference.lamb import lamb_surface_velocity, lamb_velocity
from parmca.reference.waves import normalised_l2_misfit, ricker
from tests.sizes import ci_or_full

RHO, VS = 2000.0, 1000.0
VP = VS * math.sqrt(3.0)
F0 = VS / 25.0
T0 = 1.2 / F0
FORCE = 1e6
REC = np.array([15.0, 30.0, 45.0, 60.0])
BOUND = {"hex": 0.40, "square": 0.20}
BOUND_DEPTH = {"hex": 0.42, "square": 0.115}


def simulate(packing, many_body=True, d=1.0, surface_correction=False):
    # a top-row centre on the load at x = 0
    x0 = -120.0 - (0.5 if packing == "square" else 0.25) * d
    spec = MCASpec(packing=packing, d=d, x0=x0, x1=x0 + 240, z0=-90.0, z1=0.0, rho=RHO, vp=VP, vs=VS,
                   boundaries={"left": "absorbing", "right": "absorbing", "bottom": "absorbing"},
                   absorbing_width=25.0, surface_correction=surface_correction)
    stf = lambda t: ricker(t, F0, T0)
    s = make_solver(spec, forces=(Force(x=0.0, z=0.0, width=0.0, direction=(0.0, -1.0), magnitude=FORCE, stf=stf),))
    s.track_energy = False
    if not many_body:
        s._mat[:, 2] = 0.0
    dt = s.stable_dt(0.9)
    tmax = T0 + REC.max() / (0.9 * VS) + 1.5 / F0
    nsteps = int(tmax / dt)
    pts = np.column_stack([REC, np.full(REC.size, -0.5 * d)])
    vel = np.empty((REC.size, 2, nsteps))
    for n in range(nsteps):
        s.step(dt, n * dt)
        v, owned = s.sample_velocity(pts)
        vel[:, :, n] = v
    t = np.arange(nsteps) * dt
    rx, rz = lamb_surface_velocity(REC, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=lambda tt: stf(tt + 0.5 * dt))
    dx, dz = lamb_velocity(REC, -0.5 * d, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=lambda tt: stf(tt + 0.5 * dt))
    return vel, rx, rz, dx, dz


_cache = {}


def misfit(packing, many_body=True, d=1.0, surface_correction=False):
    key = (packing, many_body, d, surface_correction)
    if key not in _cache:
        vel, rx, rz, dx, dz = simulate(packing, many_body, d, surface_correction)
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


def lag(a, b, dt):
    """Time (s) by which trace a lags trace b: peak of their cross-correlation, refined
    by a parabola through the three samples around it."""
    c = np.correlate(a, b, "full")
    k = int(np.argmax(c))
    y0, y1, y2 = c[k - 1], c[k], c[k + 1]
    return (k - (len(b) - 1) + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)) * dt


_slopes = {}


def rayleigh_slowness_error(packing, d, surface_correction):
    """Growth of the vz lag behind the reference (at the receivers' depth) from the
    receiver at 30 m to the one at 60 m, per metre (s/m): the phase-speed error of the
    Rayleigh pulse, free of the constant offsets the load's representation gives."""
    key = (packing, d, surface_correction)
    if key not in _slopes:
        vel, rx, rz, dx, dz = simulate(packing, True, d, surface_correction)
        dt = (T0 + REC.max() / (0.9 * VS) + 1.5 / F0) / vel.shape[2]
        lags = [lag(vel[k, 1], dz[k], dt) for k in (1, 3)]
        _slopes[key] = (lags[1] - lags[0]) / (REC[3] - REC[1])
    return _slopes[key]


#: the two automaton sizes of the convergence study: 12.5 and 25 per S wavelength at f0
#: in CI, 25 and 50 with ``PARMCA_TEST_FULL=1`` (tests/sizes.py)
CONVERGENCE_SIZES = ci_or_full((2.0, 1.0), (1.0, 0.5))


@pytest.mark.parametrize("packing", ["hex", "square"])
def test_lamb_converges_at_second_order_with_the_surface_correction(packing):
    """Convergence study of the Rayleigh wave's phase speed: the same half-space, load
    and receivers with two automaton sizes a factor 2 apart (:data:`CONVERGENCE_SIZES`).
    Second order gives a ratio of 4 between the two errors, first order 2; the bound 3
    separates them. With the free-surface correction (parmca/mca/surface.py) both
    packings converge at second order (figures in the module docstring). Controls, the
    plain model: the hexagonal surface rows lack 1/6 of a row's in-plane force (first
    order, slow: ratio below 3); the square ones count only half the vertical strain in
    their volumetric sum and are too stiff (first order, fast: its error changes sign
    between d = 1 and 1/2; from 2 to 1 it only falls on its way through zero, so that
    control runs at d = 1 and 1/2 also in CI).
    """
    big, small = CONVERGENCE_SIZES
    e1 = rayleigh_slowness_error(packing, big, True)
    e2 = rayleigh_slowness_error(packing, small, True)
    print(f"Lamb {packing}: Rayleigh lag per metre (us/m) corrected {1e6 * e1:.3f} -> {1e6 * e2:.3f}")
    assert e1 > 0 and e2 > 0
    assert e1 / e2 > 3.0
    # the square's plain control needs the full sizes (its sign change lies between d = 1
    # and 1/2); the plain square runs are cheap enough to keep them in CI
    big, small = (1.0, 0.5) if packing == "square" else (big, small)
    p1 = rayleigh_slowness_error(packing, big, False)
    p2 = rayleigh_slowness_error(packing, small, False)
    print(f"Lamb {packing}: plain {1e6 * p1:.3f} -> {1e6 * p2:.3f}")
    if packing == "hex":
        assert 0 < p1 / p2 < 3.0
    else:
        assert p2 < 0 < p1
