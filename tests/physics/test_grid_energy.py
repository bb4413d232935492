"""Energy conservation of the closed elastic box, and the cost of the damping terms.

Reference: for the linear leapfrog scheme the discrete energy
``E^n = W(sigma^n) + 1/2 sum m v^{n-1/2} . v^{n+1/2}`` is exactly conserved (e.g.
Belytschko, Liu & Moran, *Nonlinear Finite Elements*, sec. 6.2.3 energy balance);
``W = sum A (S:S/4G + P^2/2K)``.  The only departures are geometric nonlinearity (tiny
here) and the dissipative terms: hourglass viscosity and artificial viscosity.

With the corrected mass the step is ``v^{n+1/2} = v^{n-1/2} + dt W F`` with the
symmetric ``W = M_L^-1 + alpha M_L^-1 (M_L - M_C) M_L^-1`` (restricted to the free
components), so the conserved energy has ``W^-1 = M_L (M_L + alpha (M_L - M_C))^-1 M_L``
in place of the lumped ``M_L``; the test assembles it in numpy.

The damping check uses the exact P eigenmode of a box with roller walls,
``v = (sin(k x) cos(k z), cos(k x) sin(k z))`` (irrotational, zero shear traction on the
walls), which has a non-zero hourglass component on the grid because it is oblique.
"""
import numpy as np
import pytest

from parmca.grid import GridSolver, GridSpec, serial_strip
from tests.unit.test_grid_kernels import assembled_mass_difference

RHO, VP, VS = 2500.0, 4000.0, 2300.0


def discrete_energy_history(spec, init, nsteps):
    s = GridSolver(spec, serial_strip(spec))
    init(s)
    dt = s.stable_dt(0.5)
    o = s.owned_node_slice
    m = s.node_mass[o]
    e = np.empty(nsteps)
    for n in range(nsteps):
        w = s.energies()["strain"]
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

def effective_mass(spec, s):
    """Per component, ``W^-1`` on the free components (constrained ones kept at 0) of
    the corrected mass, from an independently assembled ``M_L - M_C``."""
    d = assembled_mass_difference(spec)
    ml = s.node_mass[s.owned_node_slice].reshape(-1)
    free = s._cmask[s.owned_node_slice][:, None, :] * s._rmask.T[None, :, :]  # (nx+1, nk, 2) 0/1
    out = []
    for c in range(2):
        f = free[..., c].reshape(-1) > 0
        w = np.zeros_like(d)
        sub = np.ix_(f, f)
        w[sub] = ml[f][:, None] * np.linalg.solve(np.diag(ml[f]) + spec.blend * d[sub], np.diag(ml[f]))
        out.append(w)
    return out


@pytest.mark.parametrize("walls", ["fixed", "free"])
def test_corrected_mass_conserves_its_energy_and_momentum(walls):
    spec = GridSpec(nx=40, nz=36, dx=1.0, rho=RHO, vp=VP, vs=VS, hourglass=0.0, absorbing_width=0,
                    mass="corrected", boundaries={side: walls for side in ("left", "right", "bottom", "top")})
    s = GridSolver(spec, serial_strip(spec))
    gaussian_bump(s)
    weff = effective_mass(spec, s)
    d = assembled_mass_difference(spec)
    mblend = np.diag(s.node_mass[s.owned_node_slice].reshape(-1)) - spec.blend * d
    o = s.owned_node_slice
    dt = s.stable_dt(0.5)
    nsteps = 2000
    e, e_lumped, e_blend = np.empty(nsteps), np.empty(nsteps), np.empty(nsteps)
    m = s.node_mass[o]
    p0 = s.momentum()
    for n in range(nsteps):
        w = s.energies()["strain"]
        v_old = s.node_velocity[o].reshape(-1, 2).copy()
        s.step(dt, n * dt)
        v_new = s.node_velocity[o].reshape(-1, 2)
        e[n] = w + 0.5 * sum(v_old[:, c] @ weff[c] @ v_new[:, c] for c in range(2))
        e_lumped[n] = w + 0.5 * np.sum(m.reshape(-1, 1) * v_old * v_new)
        e_blend[n] = w + 0.5 * sum(v_old[:, c] @ mblend @ v_new[:, c] for c in range(2))
    drift = np.max(np.abs(e / e[0] - 1.0))
    drift_lumped = np.max(np.abs(e_lumped / e_lumped[0] - 1.0))
    drift_blend = np.max(np.abs(e_blend / e_blend[0] - 1.0))
    print(f"corrected mass, {walls} box, 2000 steps: max |E/E0 - 1| = {drift:.2e} "
          f"(with the lumped kinetic energy: {drift_lumped:.2e}; "
          f"with the blended mass M_L - alpha (M_L - M_C) of GridSolver.energies: {drift_blend:.2e})")
    assert drift < 1e-3
    assert drift_blend < 0.2 * drift_lumped
    v = s.node_velocity[o].reshape(-1, 2)
    assert s.energies()["kinetic"] == pytest.approx(0.5 * sum(v[:, c] @ mblend @ v[:, c] for c in range(2)), rel=1e-12)
    if walls == "free":  # rows of M_L - M_C sum to zero: sum m_L v is kept
        scale = np.sum(m * np.abs(s.node_velocity[o]).max())
        assert np.all(np.abs(s.momentum() - p0) < 1e-12 * scale)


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
    e0 = s.energies()["kinetic"]
    nsteps = int(round(periods * period / dt))
    o = s.owned_node_slice
    m = s.node_mass[o]
    for i in range(nsteps):
        w = s.energies()["strain"]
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
