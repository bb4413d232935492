"""The dispersion-corrected mass of the automata (``MCASpec.mass = "corrected"``,
parmca/mca/inertia.py) in the solver.

References: the Bloch analysis of parmca/mca/dispersion.py (itself checked against the
lumped solver in tests/physics/test_mca_dispersion.py) for the phase speeds; for the
energy, leapfrog with the symmetric inverse mass ``W = M^-1 + alpha M^-1 L M^-1``
conserves ``1/2 v(n-1/2) W^-1 v(n+1/2) + E_el`` exactly, ``W^-1 = M (M + alpha L)^-1 M``
assembled here in numpy from the pair list; momentum by the zero row sums of ``L``; the
stable step from the eigenvalues of ``W K`` (``K`` the stiffness read off the kernels).
"""
import math

import numpy as np
import pytest
from scipy.optimize import curve_fit

from parmca.mca import MCASpec, dispersion as Dp
from parmca.mca.inertia import DEFAULT_MASS_BLEND, laplacian_scale
from parmca.mca.kernels import BROKEN
from parmca.loads import Force
from parmca.mca.testing import make_solver
from parmca.sources import RickerSource
from tests.mca_oracles import assert_same_state, impose_displacement, step_by_phases, stiffness_matrix

RHO, VS = 2000.0, 1000.0
VP = VS * math.sqrt(3.0)


def test_bad_mass_settings_are_refused():
    with pytest.raises(ValueError, match=r"MCASpec.mass = 'consistent'.*'lumped', 'corrected'"):
        MCASpec(mass="consistent")
    with pytest.raises(ValueError, match=r"MCASpec.mass_blend = 1.5.*\[0, 1\]"):
        MCASpec(mass="corrected", mass_blend=1.5)
    assert MCASpec(mass="lumped", mass_blend=0.5).blend == 0.0
    # the default: the packing's Rayleigh blend at the material's Poisson's ratio
    assert MCASpec(packing="square", mass="corrected").blend == pytest.approx(0.3732, abs=1e-4)  # nu 0.25
    assert MCASpec(packing="hex", mass="corrected", vp=1870.83, vs=1000.0).blend == pytest.approx(0.5204, abs=1e-4)
    assert MCASpec(packing="square", mass="corrected", vp=lambda x, z: 0 * x + 3000.0).blend == \
        DEFAULT_MASS_BLEND["square"]


def test_each_material_takes_its_own_rayleigh_blend():
    """Two materials (nu 0.25 above z = -8, 0.35 below): each automaton's blend is its
    material's (:func:`parmca.stability.rayleigh_blend`), the pair terms use the mean of
    ``alpha m`` of the two ends (symmetric: momentum stays exact), and the step takes the
    larger blend."""
    from parmca.mca.inertia import automaton_blends
    from parmca.stability import mca_dt, poisson_ratio, rayleigh_blend
    vp2 = VS * math.sqrt((2 - 2 * 0.35) / (1 - 2 * 0.35))
    spec = MCASpec(packing="hex", d=1.0, x0=0, x1=16, z0=-16, z1=0, rho=RHO, vs=VS, mass="corrected",
                   vp=lambda x, z: np.where(z > -8.0, VP, vp2))
    s = make_solver(spec)
    z = s.position[:, 1]
    alpha = automaton_blends(spec, s._mat[:s.n_own])
    assert poisson_ratio(VP, VS) == pytest.approx(0.25)
    assert np.allclose(alpha[z > -8.0], rayleigh_blend("hex", 0.25)) and np.allclose(alpha[z < -8.0],
                                                                                      rayleigh_blend("hex", 0.35))
    assert rayleigh_blend("hex", 0.25) > rayleigh_blend("hex", 0.35) + 0.05
    vp_all = np.where(z > -8.0, VP, vp2)
    assert s.stable_dt(0.9) == pytest.approx(mca_dt("hex", 1.0, vp_all, np.full(z.size, VS), 0.9,
                                                    rayleigh_blend("hex", 0.25)), rel=1e-12)
    rng = np.random.default_rng(3)
    s.velocity[:] = rng.normal(0, 1e-3, (s.n_own, 2))
    p0 = s.momentum().copy()
    dt = s.stable_dt(0.9)
    for n in range(200):
        s.step(dt, n * dt)
    pscale = np.abs(s.mass[:, None] * s.velocity).sum()
    assert np.abs(s.momentum() - p0).max() < 1e-12 * pscale


def measured_phase_error(packing, mode, angle_deg, blend, ppw=20, courant=0.9, periods=2.0, radius=8.0):
    """Standing plane wave in the solver, as tests/physics/test_mca_waves.py measures it."""
    c = VP if mode == "P" else VS
    lam = float(ppw)
    T = lam / c
    half = math.ceil(VP * periods * T + radius + 3)
    spec = MCASpec(packing=packing, d=1.0, x0=-half, x1=half, z0=-half, z1=half, rho=RHO, vp=VP, vs=VS,
                   mass="corrected", mass_blend=blend)
    s = make_solver(spec)
    s.track_energy = False
    a = math.radians(angle_deg)
    kv = 2 * math.pi / lam * np.array([math.cos(a), math.sin(a)])
    e = kv / np.linalg.norm(kv) if mode == "P" else np.array([-kv[1], kv[0]]) / np.linalg.norm(kv)
    X0 = s.position.copy()
    ph = X0 @ kv
    U = 1e-6
    spin = -0.5 * U * np.sin(ph) * (e[1] * kv[0] - e[0] * kv[1])
    impose_displacement(s, U * np.cos(ph)[:, None] * e[None, :], spin)
    sel = np.hypot(X0[:, 0], X0[:, 1]) < radius
    w = np.cos(ph[sel])
    dt = s.stable_dt(courant)
    n = int(periods * T / dt) + 1
    amp = np.empty(n + 1)
    amp[0] = ((s.position[sel] - X0[sel]) @ e * w).sum() / (w * w).sum()
    for k in range(n):
        s.step(dt, k * dt)
        amp[k + 1] = ((s.position[sel] - X0[sel]) @ e * w).sum() / (w * w).sum()
    tt = np.arange(n + 1) * dt
    f = lambda t, A, B, C, om: A * np.cos(om * t) + B * np.sin(om * t) + C  # noqa: E731
    p, _ = curve_fit(f, tt, amp / U, p0=[1.0, 0.0, 0.0, np.linalg.norm(kv) * c])
    return p[3] / np.linalg.norm(kv) / c - 1.0, np.abs(f(tt, *p) - amp / U).max()


@pytest.mark.parametrize("packing,mode,angle,blend", [("square", "P", 0, 0.36), ("square", "S", 30, 1.0),
                                                      ("hex", "S", 30, 0.535), ("hex", "P", 0, 1.0)])
def test_plane_wave_speed_is_the_analysis(packing, mode, angle, blend):
    meas, resid = measured_phase_error(packing, mode, angle, blend)
    assert resid < 0.02
    cb = Dp.coupling_blocks(packing, VP, VS, courant=0.9)
    pred = Dp.body_phase_errors(cb, 20, angle, blend)[1 if mode == "P" else 0]
    lumped = Dp.body_phase_errors(cb, 20, angle)[1 if mode == "P" else 0]
    print(f"{packing} {mode} {angle} deg, blend {blend}: measured {100 * meas:+.5f}%, predicted {100 * pred:+.5f}% "
          f"(lumped {100 * lumped:+.5f}%)")
    assert abs(meas - lumped) > 2e-3  # the correction acts
    assert abs(meas - pred) < 2e-5


def _mass_laplacian(s):
    n = s.n_own
    m = s.mass
    L = np.zeros((n, n))
    for a, b, st in zip(s._pa[:s._npairs], s._pb[:s._npairs], s._pstate[:s._npairs]):
        if st != 1:
            continue
        mu = 0.5 * (m[a] + m[b]) * laplacian_scale(s.spec.packing)
        L[a, a] += mu
        L[b, b] += mu
        L[a, b] -= mu
        L[b, a] -= mu
    return L


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_corrected_mass_conserves_its_energy_and_momentum(packing):
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=16, z0=-16, z1=0, rho=RHO, vp=1.8 * VS, vs=VS,
                   mass="corrected")
    s = make_solver(spec)
    rng = np.random.default_rng(1)
    s.velocity[:] = rng.normal(0, 1e-3, (s.n_own, 2))
    s.omega[:] = rng.normal(0, 1e-3, s.n_own)
    alpha = spec.blend
    L = _mass_laplacian(s)
    M = np.diag(s.mass)
    winv = M @ np.linalg.solve(M + alpha * L, M)
    mblend = M - alpha * L
    dt = s.stable_dt(courant=0.9)
    p0 = s.momentum().copy()
    E, E_rep, E_lumped = [], [], []
    for n in range(2000):
        v0 = s.velocity.copy()
        s.step(dt, n * dt)
        v1 = s.velocity
        e = s.energies()
        rest = e["elastic"] + e["rotational"]
        E.append(rest + 0.5 * sum(v0[:, c] @ winv @ v1[:, c] for c in range(2)))
        E_lumped.append(rest + 0.5 * np.sum(s.mass[:, None] * v0 * v1))
        E_rep.append(e["total"])
        if n == 0:
            assert e["kinetic"] == pytest.approx(0.5 * sum(v0[:, c] @ mblend @ v1[:, c] for c in range(2)),
                                                 rel=1e-12)
    E, E_rep, E_lumped = (np.array(x) for x in (E, E_rep, E_lumped))
    assert s.energies()["elastic"] > 0.2 * E[0]  # energy really exchanged
    drift = np.abs(E / E[0] - 1).max()
    drift_rep = np.abs(E_rep / E_rep[0] - 1).max()
    drift_lumped = np.abs(E_lumped / E_lumped[0] - 1).max()
    print(f"{packing}, alpha {alpha}: max |E/E0 - 1| {drift:.2e} (W^-1), {drift_rep:.2e} (energies(), M - alpha L), "
          f"{drift_lumped:.2e} (lumped M)")
    assert drift < 1e-3
    # energies() reports the first-order kinetic energy 1/2 v (M - alpha L) v (as the
    # grid does with its corrected mass): for this white-noise field, whose energy sits
    # near the zone edge where alpha B(k) ~ 0.5-0.7, it is off by 12-18% (measured), still
    # closer than the lumped form; for resolved waves the difference is O(alpha^2 (k d)^4)
    assert drift_rep < drift_lumped
    pscale = np.abs(s.mass[:, None] * v1).sum()
    assert np.abs(s.momentum() - p0).max() < 1e-12 * pscale


@pytest.mark.parametrize("packing,ratio,blend", [("square", 1.8, 0.36), ("square", 1.8, 1.0), ("square", 5.0, 1.0),
                                                 ("hex", 1.8, 0.535), ("hex", 5.0, 1.0)])
def test_stable_dt_rule_bounds_corrected_eigenvalues(packing, ratio, blend):
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=7, z0=-7, z1=0, rho=RHO, vp=ratio * VS, vs=VS,
                   mass="corrected", mass_blend=blend)
    Kmat, Mvec, s = stiffness_matrix(spec)
    n = s.n_own
    L = _mass_laplacian(s)
    W = np.diag(1.0 / Mvec)
    for c in range(2):
        idx = 3 * np.arange(n) + c
        W[np.ix_(idx, idx)] += blend * (L / s.mass[:, None]) / s.mass[None, :]
    ws = np.linalg.cholesky(W)
    A = ws.T @ (0.5 * (Kmat + Kmat.T)) @ ws
    wmax = math.sqrt(np.linalg.eigvalsh(A).max())
    dt_crit = 2.0 / wmax
    dt = s.stable_dt(courant=1.0)
    print(f"{packing} vp/vs {ratio} blend {blend}: rule dt {dt:.4e}, 2/omega_max {dt_crit:.4e}")
    assert dt <= dt_crit


def test_broken_pairs_couple_no_inertia():
    """A load on the top automaton at x = 7.25, next to x = 8 across which the pairs are
    broken: after one step (before any pair force has changed) the automata beyond
    x = 8 have not moved, as with the lumped mass; with the pairs linked the corrected
    mass moves the loaded automaton's neighbour across the line at once."""
    def right_velocity(cut, mass):
        spec = MCASpec(packing="hex", d=1.0, x0=0, x1=16, z0=-8, z1=0, rho=RHO, vp=VP, vs=VS, mass=mass)
        src = Force(x=7.25, z=0.0, direction=(1.0, -1.0), magnitude=1e6, stf=lambda t: 1.0)
        s = make_solver(spec, forces=(src,))
        x = s.position[:, 0]
        if cut:
            pa, pb = s._pa[:s._npairs], s._pb[:s._npairs]
            across = (x[pa] < 8.0) != (x[pb] < 8.0)
            s._pstate[:s._npairs][across] = BROKEN
        dt = s.stable_dt(0.9)
        s.step(dt, 0.0)
        return np.abs(s.velocity[x > 8.0]).max()
    assert right_velocity(False, "corrected") > 0.0
    assert right_velocity(True, "corrected") == 0.0
    assert right_velocity(True, "lumped") == 0.0


# Rank invariance with the corrected mass (waves on 1, 2, 4 ranks, restart, fracture with
# migration): tests/mpi/test_mca_parallel.py, in the same jobs as the lumped cases.


@pytest.mark.parametrize("name, packing, ratio", [("plane-p-grid-to-mca", "square", 1),
                                                  ("plane-s-mca-to-grid", "hex", 1),
                                                  ("plane-s-grid-to-mca", "hex", 2)])
def test_plane_wave_crosses_the_matching_line_with_the_corrected_mass(name, packing, ratio):
    """The paper's test 1 (tests/physics/test_coupling_plane.py) with ``mca.mass =
    "corrected"``: the contacts' reactions enter the interfacial automata's ``F`` before
    ``a0 = F / m``, so the line stays invisible (R < 1%, T < 2%); the reference is the
    same case with the whole medium in the source's region (the corrected automata
    alone for MCA to grid), at 2 sub-steps for the half size."""
    from tests.physics.test_coupling_plane import crossing_metrics
    refl, trans = crossing_metrics(name, packing, ratio, ("mca.mass=corrected",))
    print(f"{name}, {packing}, size ratio {ratio}, corrected mass: R {100 * max(refl.values()):.2f}%, "
          f"T {100 * max(trans.values()):.2f}%")
    assert refl and trans
    assert max(refl.values()) < 0.01, f"reflected amplitude / incident: {refl}"
    assert max(trans.values()) < 0.02, f"transmitted pulse misfit: {trans}"


def test_fused_corrected_step_is_the_phases():
    """:meth:`MCASolver.step` with the corrected mass (two passes around the exchange of
    ``a0``) gives the phase API's results (compute_forces, advance_velocity,
    advance_position, update_internal, which couplings use) to the bit: a surface load,
    absorbing sponges on three sides, 300 steps."""
    def make():
        spec = MCASpec(packing="hex", d=1.0, x0=0.0, x1=40.0, z0=-20.0, z1=0.0, rho=RHO, vp=VP, vs=VS,
                       boundaries={"left": "absorbing", "right": "absorbing", "bottom": "absorbing"},
                       absorbing_width=5.0, surface_correction=True, mass="corrected")
        src = Force(x=13.25, z=0.0, width=3.0, direction=(0.3, -1.0), magnitude=1e6,
                    stf=RickerSource(f0=VS / 12.0, t0=14.4 / VS))
        return make_solver(spec, forces=(src,))
    a, b = make(), make()
    dt = a.stable_dt(0.9)
    for k in range(300):
        a.step(dt, k * dt)
        step_by_phases(b, dt, k * dt)
        assert a.energies() == b.energies()
    assert np.abs(a.velocity).max() > 0
    assert_same_state(a, b)


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_patch_test_stays_exact(packing):
    """A homogeneous strain (tests/physics/test_mca_patch.py) gives no net force on
    interior automata; the correction maps their zero accelerations to zero, so they
    stay at rest (the edge automata, loaded by the free sides, move, and so do their
    neighbours through the correction; 3.5 d in, nothing)."""
    spec = MCASpec(packing=packing, d=0.5, x0=0, x1=6, z0=-6, z1=0, rho=RHO, vp=VP, vs=VS, mass="corrected")
    s = make_solver(spec)
    eps = np.array([[4e-9, 1.5e-9], [1.5e-9, -2.5e-9]])
    impose_displacement(s, s.position @ eps.T)
    dt = s.stable_dt(0.9)
    s.compute_forces(0.0)
    s.advance_velocity(dt)
    x, z = s.position[:, 0], s.position[:, 1]
    m = (x > 1.75) & (x < 4.25) & (z > -4.25) & (z < -1.75)
    assert m.sum() >= 16
    vscale = RHO * VS ** 2 * 4e-9 * spec.d * dt / s.mass[0]  # a unit-stress-scale force's velocity
    assert np.abs(s.velocity).max() > 1e-3 * vscale  # the edges do move
    # the forces' residual of the patch test is < 1e-6 of the scale (finite strain and
    # rounding, test_mca_patch.py); the correction adds at most alpha (4/3) 2 |a0| of
    # the neighbours', so 1 + 8 alpha/3 < 3 times that
    assert np.abs(s.velocity[m]).max() < 3e-6 * vscale
