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
"""
import numpy as np
import pytest

from parmca.grid import GridSolver, GridSpec, serial_strip

RHO, VP, VS = 2000.0, 2000.0 * np.sqrt(3.0), 2000.0  # Poisson ratio 0.25
COURANT = 0.5
PERIODS = 3


def measured_speed(kind, zones_per_wavelength):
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
                    hourglass=0.1)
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
    omega_discrete = 2.0 / dt * np.arcsin(courant * np.sin(k * dx / 2))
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
