"""Plane P and S wave speeds of the Wilkins grid and their convergence.

References: the continuum speeds ``c_p = sqrt((K + 4G/3)/rho)`` and
``c_s = sqrt(G/rho)``; and the discrete dispersion relation of the (1D-reduced)
staggered leapfrog scheme, ``omega = (2/dt) asin(C sin(k h / 2))`` with
``C = c dt / h`` (e.g. Strikwerda, *Finite Difference Schemes*, ch. 2; Virieux 1986),
whose phase-speed error ``~ (k h)^2 (1 - C^2) / 24`` is second order.

Method: a standing plane wave ``v = A sin(k z)`` (two counter-propagating plane waves
of one wavelength ``lambda = N dx``) is set up and left to oscillate.  For a pure
discrete mode the velocity samples satisfy ``v_{n+1} + v_{n-1} = 2 cos(omega dt) v_n``
exactly, so ``omega`` and the phase speed ``omega / k`` follow from a least-squares fit
of that recurrence to the whole record.  P waves: ``v_z(z)`` between rollers, an
exactly 1D problem.  S waves: ``v_x(z)`` between fixed top and bottom, in a grid wide
enough that the disturbance from the free side edges (running at ``c_p``) does not reach
the central column within the record.

Corrected mass (``mass = "corrected"``, blend ``alpha``): along the axes the mass symbol
is ``1 - alpha B`` inverted to first order, ``B = (2/3) sin^2(k h / 2)``, so
``omega = (2/dt) asin(C sin(k h / 2) sqrt(1 + alpha B))`` and ``alpha = (1 - C^2)/2``
cancels the ``(k h)^2`` term (Krenk 2001, CMAME 191, 975): fourth order.  Measured
(2-core Xeon, courant 0.5): P with alpha = 0.375, error 0.060%, 0.0038% at 10, 20 zones
per wavelength (order 3.98, lumped: 1.24%, 0.31%); S with alpha = 0.458, 0.075%,
0.0048% (order 3.97, lumped 1.51%, 0.38%).
"""
import numpy as np
import pytest

from parmca.grid import GridSolver, GridSpec, serial_strip

RHO, VP, VS = 2000.0, 2000.0 * np.sqrt(3.0), 2000.0  # Poisson ratio 0.25
COURANT = 0.5
PERIODS = 3


def measured_speed(kind, zones_per_wavelength, **spec_kw):
    n = zones_per_wavelength
    dx = 1.0
    lam = n * dx
    if kind == "P":
        nx = 4
        bnd = dict(left="roller", right="roller", bottom="roller", top="roller")
        comp, speed = 1, VP
    else:
        # free side edges: their disturbance travels ~ VP * PERIODS * lam / VS inwards
        nx = 2 * int(np.ceil(VP / VS * PERIODS * n + 2 * n))
        bnd = dict(left="free", right="free", bottom="fixed", top="fixed")
        comp, speed = 0, VS
    spec = GridSpec(nx=nx, nz=n, dx=dx, rho=RHO, vp=VP, vs=VS, boundaries=bnd, absorbing_width=0,
                    hourglass=0.1, **spec_kw)
    s = GridSolver(spec, serial_strip(spec))
    k = 2 * np.pi / lam
    z = s.node_position[..., 1] - spec.z0
    s.node_velocity[..., comp] = 1e-6 * np.sin(k * z)
    dt = s.stable_dt(COURANT)
    nsteps = int(np.ceil(PERIODS * lam / speed / dt))
    li = s.local_node_index(nx // 2)
    rec = np.empty(nsteps)
    for i in range(nsteps):
        s.step(dt, i * dt)
        rec[i] = s.node_velocity[li, n // 4, comp]
    mid = rec[1:-1]
    cos_wdt = np.dot(mid, rec[2:] + rec[:-2]) / (2.0 * np.dot(mid, mid))
    omega = np.arccos(cos_wdt) / dt
    courant = speed * dt / dx
    b = 2.0 / 3.0 * np.sin(k * dx / 2) ** 2
    omega_discrete = 2.0 / dt * np.arcsin(courant * np.sin(k * dx / 2) * np.sqrt(1.0 + spec.blend * b))
    return omega / k, speed, omega_discrete / k


@pytest.mark.parametrize("kind", ["P", "S"])
def test_plane_wave_speed_and_second_order_convergence(kind):
    errors = {}
    for n in (10, 20, 40):
        c_num, c_exact, c_discrete = measured_speed(kind, n)
        errors[n] = abs(c_num / c_exact - 1.0)
        print(f"{kind}: {n} zones/wavelength: speed {c_num:.3f} m/s vs {c_exact:.3f}, "
              f"error {100 * errors[n]:.3f}% (discrete theory {100 * abs(c_discrete / c_exact - 1):.3f}%)")
        # the scheme is exactly the expected one: measured = discrete dispersion relation
        assert c_num == pytest.approx(c_discrete, rel=2e-6)
    assert errors[20] < 0.005
    orders = [np.log2(errors[10] / errors[20]), np.log2(errors[20] / errors[40])]
    print(f"{kind}: observed orders {orders[0]:.2f}, {orders[1]:.2f}")
    assert 1.7 < orders[0] < 2.3 and 1.85 < orders[1] < 2.15


@pytest.mark.parametrize("kind", ["P", "S"])
def test_corrected_mass_plane_wave_speed_converges_at_fourth_order(kind):
    """With the blend ``(1 - C^2) / 2`` of the wave's own Courant number the phase error
    falls like ``(k h)^4``."""
    courant = COURANT * (1.0 if kind == "P" else VS / VP)
    blend = (1.0 - courant ** 2) / 2.0
    errors = {}
    for n in (5, 10, 20):
        c_num, c_exact, c_discrete = measured_speed(kind, n, mass="corrected", mass_blend=blend)
        errors[n] = abs(c_num / c_exact - 1.0)
        print(f"{kind} corrected (blend {blend:.3f}): {n} zones/wavelength: error {100 * errors[n]:.4f}% "
              f"(discrete theory {100 * abs(c_discrete / c_exact - 1):.4f}%)")
        assert c_num == pytest.approx(c_discrete, rel=2e-6)
    assert errors[20] < 1e-4
    orders = [np.log2(errors[5] / errors[10]), np.log2(errors[10] / errors[20])]
    print(f"{kind} corrected: observed orders {orders[0]:.2f}, {orders[1]:.2f}")
    assert 3.6 < orders[0] < 4.4 and 3.7 < orders[1] < 4.3


def growth_at(courant_factor, mass, blend, boundaries, hourglass, nsteps=1500):
    """max |v| after ``nsteps`` / initially, random start, ``dt = courant_factor * limit * dx / vp``."""
    spec = GridSpec(nx=24, nz=20, dx=1.0, rho=RHO, vp=VP, vs=VS, boundaries=boundaries, absorbing_width=4,
                    hourglass=hourglass, mass=mass, mass_blend=blend)
    s = GridSolver(spec, serial_strip(spec))
    rng = np.random.default_rng(7)
    s.node_velocity[...] = rng.normal(0.0, 1e-6, s.node_velocity.shape)
    v0 = np.abs(s.node_velocity).max()
    dt = courant_factor * spec.courant_limit / VP
    for n in range(nsteps):
        s.step(dt, n * dt)
        if not np.abs(s.node_velocity).max() < 1e3 * v0:
            return np.inf
    return np.abs(s.node_velocity).max() / v0


@pytest.mark.parametrize("blend", [0.275, 1.0])
@pytest.mark.parametrize("walls", ["free", "fixed", "absorbing"])
def test_corrected_mass_stability_limit(blend, walls):
    """:attr:`GridSpec.courant_limit` ``= 1 / sqrt(1 + 2 alpha / 3)`` is the limit: a
    random field stays bounded at 0.98 of it and blows up at 1.05."""
    bnd = {side: walls for side in ("left", "right", "bottom", "top")}
    bnd["top"] = "free"
    for hourglass in (0.0, 0.1):
        spec = GridSpec(nx=4, nz=4, dx=1.0, absorbing_width=0, mass="corrected", mass_blend=blend,
                        hourglass=hourglass)
        assert spec.courant_limit == pytest.approx(1.0 / np.sqrt(1.0 + 2.0 * blend / 3.0))
        assert growth_at(0.98, "corrected", blend, bnd, hourglass) < 10.0
        assert growth_at(1.05, "corrected", blend, bnd, hourglass) == np.inf
    with pytest.raises(ValueError, match="stability limit"):
        GridSolver(spec, serial_strip(spec)).stable_dt(1.0)
