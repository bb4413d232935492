"""Energy conservation of the closed elastic box, and the cost of the damping terms.

Reference: for the linear leapfrog scheme the discrete energy
``E^n = W(sigma^n) + 1/2 sum m v^{n-1/2} . v^{n+1/2}`` is exactly conserved (e.g.
Belytschko, Liu & Moran, *Nonlinear Finite Elements*, sec. 6.2.3 energy balance);
``W = sum A (S:S/4G + P^2/2K)``.  The only departures are geometric nonlinearity (tiny
here) and the dissipative terms: hourglass viscosity and artificial viscosity.

The damping check uses the exact P eigenmode of a box with roller walls,
``v = (sin(k x) cos(k z), cos(k x) sin(k z))`` (irrotational, zero shear traction on the
walls), which has a non-zero hourglass component on the grid because it is oblique.
"""
import numpy as np
import pytest

from parmca.grid import GridSolver, GridSpec, serial_strip

RHO, VP, VS = 2500.0, 4000.0, 2300.0


def discrete_energy_history(spec, init, nsteps):
    s = GridSolver(spec, serial_strip(spec))
    init(s)
    dt = s.stable_dt(0.5)
    o = s.owned_node_slice
    m = s.node_mass[o]
    e = np.empty(nsteps)
    for n in range(nsteps):
        w = s.strain_energy()
        v_old = s.node_velocity[o].copy()
        s.step(dt, n * dt)
        e[n] = w + 0.5 * np.sum(m[..., None] * v_old * s.node_velocity[o])
    return e, s, dt


def gaussian_bump(s):
    x = s.node_position[..., 0] - 20.0
    z = s.node_position[..., 1] - 18.0
    s.node_velocity[..., 0] = 1e-3 * np.exp(-(x ** 2 + z ** 2) / (2 * 3.0 ** 2))
    s.node_velocity[..., 1] = -0.5e-3 * np.exp(-((x - 4) ** 2 + z ** 2) / (2 * 3.0 ** 2))


@pytest.mark.parametrize("walls", ["fixed", "free"])
def test_closed_box_conserves_energy(walls):
    spec = GridSpec(nx=40, nz=36, dx=1.0, rho=RHO, vp=VP, vs=VS, hourglass=0.0, absorbing_width=0,
                    boundaries={side: walls for side in ("left", "right", "bottom", "top")})
    e, s, _ = discrete_energy_history(spec, gaussian_bump, 2000)
    drift = np.max(np.abs(e / e[0] - 1.0))
    print(f"{walls} box, 2000 steps, no viscosity/hourglass: max |E/E0 - 1| = {drift:.2e}")
    assert drift < 1e-3
    if walls == "free":  # a free body: internal forces sum to zero, momentum is kept
        o = s.owned_node_slice
        scale = np.sum(s.node_mass[o] * np.abs(s.node_velocity[o]).max())
        s0 = GridSolver(spec, serial_strip(spec))
        gaussian_bump(s0)
        assert np.all(np.abs(s.momentum() - s0.momentum()) < 1e-12 * scale)

def mode_amplitude_after(periods, **kw):
    n = 40
    spec = GridSpec(nx=n, nz=n, dx=1.0, rho=RHO, vp=VP, vs=VS, absorbing_width=0,
                    boundaries={side: "roller" for side in ("left", "right", "bottom", "top")}, **kw)
    s = GridSolver(spec, serial_strip(spec))
    k = 2 * np.pi / n
    x = s.node_position[..., 0]
    z = s.node_position[..., 1]
    s.node_velocity[..., 0] = 1e-4 * np.sin(k * x) * np.cos(k * z)
    s.node_velocity[..., 1] = 1e-4 * np.cos(k * x) * np.sin(k * z)
    dt = s.stable_dt(0.5)
    period = 2 * np.pi / (VP * k * np.sqrt(2.0))
    e0 = s.kinetic_energy()
    nsteps = int(round(periods * period / dt))
    o = s.owned_node_slice
    m = s.node_mass[o]
    for i in range(nsteps):
        w = s.strain_energy()
        v_old = s.node_velocity[o].copy()
        s.step(dt, i * dt)
    e = w + 0.5 * np.sum(m[..., None] * v_old * s.node_velocity[o])
    return np.sqrt(e / e0)


def test_viscosity_and_hourglass_barely_damp_a_resolved_wave():
    """28 zones per wavelength, 10 periods: amplitude loss < 1% with the default
    hourglass (0.1) and the quadratic viscosity c0 = 2 switched on."""
    periods = 10
    ref = mode_amplitude_after(periods, hourglass=0.0)
    damped = mode_amplitude_after(periods, hourglass=0.1, viscosity_quadratic=2.0)
    linear = mode_amplitude_after(periods, hourglass=0.1, viscosity_quadratic=2.0, viscosity_linear=0.1)
    loss = 1.0 - damped / ref
    loss_lin = 1.0 - linear / ref
    print(f"amplitude loss over {periods} periods: hourglass 0.1 + c0 2: {100 * loss:.3f}%; "
          f"with linear c1 = 0.1 too: {100 * loss_lin:.2f}%")
    assert abs(ref - 1.0) < 1e-3
    assert 0.0 <= loss < 0.01
    assert loss_lin > loss  # the linear term is a real (and larger) damping: keep it off for waves
