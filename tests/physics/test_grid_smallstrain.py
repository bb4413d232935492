"""The small-strain elastic path (``GridSpec.kinematics = "small"``) against the Lagrangian one.

References: the discrete dispersion relation of the scheme (plane waves, exact to
round-off for both paths: on the undeformed square mesh they share the linear
operator), the analytic Lamb solution (:mod:`parmca.reference`), and the Lagrangian
(``"large"``) path itself, which differs from the small-strain one only by the
geometric non-linearity: terms of the order of the strain ``v / c`` times the motion.

So the small-strain path is exactly linear (doubling the load doubles every velocity
to the bit, a power of two commutes with every operation of the update), and its
relative difference from the Lagrangian path is proportional to the amplitude: the
proof that the difference is the non-linearity, not a slip in the constant operators.

Measured (AMD EPYC VM, this version): Lamb at 20 zones per S wavelength, corrected
mass, hourglass 0, 5 lambda: normalised misfit small vs large 2.0e-11 (vx), 2.1e-11
(vz) at the unit load of the test (strains ~1e-11), against 0.019 (vx) and 0.0098
(vz) of either path against the analytic solution; the plane-wave speeds of the two
paths agree to 2e-6 with each other and with the discrete theory (P and S, lumped and
corrected); on the 48 x 30 box at strains ~1e-5 the traces differ by 1.6e-5 (lumped)
and 1.3e-5 (corrected) of their peak, twice that at twice the load.
"""
import numpy as np
import pytest

from parmca.grid import Force, GridSolver, GridSpec, serial_strip
from parmca.reference import normalised_l2_misfit
from tests.physics.test_grid_lamb import simulate
from tests.physics.test_grid_waves import measured_speed
from tests.unit.test_grid_kernels import _assert_fused_step_equals_phases


def _ricker(t, f0=60.0, t0=0.025):
    a = (np.pi * f0 * (t - t0)) ** 2
    return (1.0 - 2.0 * a) * np.exp(-a)


def _traces(kinematics, mass="lumped", magnitude=1e6, nt=300):
    """Surface traces of a small Lamb-like run with a finite absorbing box."""
    spec = GridSpec(nx=48, nz=30, dx=1.0, z0=-30.0, rho=2200.0, vp=2400.0, vs=1300.0, absorbing_width=8,
                    mass=mass, kinematics=kinematics)
    s = GridSolver(spec, serial_strip(spec), forces=[Force(x=13.0, z=0.0, width=3.0, magnitude=magnitude,
                                                           stf=_ricker)])
    dt = s.stable_dt(0.5)
    rec = [[24.0, 0.0], [36.0, 0.0], [20.0, -15.5]]
    out = np.empty((nt, len(rec), 2))
    for n in range(nt):
        s.step(dt, n * dt)
        out[n] = s.sample_velocity(rec)[0]
    return out, s


@pytest.mark.parametrize("kind", ["P", "S"])
@pytest.mark.parametrize("mass", ["lumped", "corrected"])
def test_plane_wave_speed_is_the_discrete_dispersion_relation(kind, mass):
    """The small-strain path has the Lagrangian path's dispersion relation exactly
    (the same check as tests/physics/test_grid_waves.py, to the same 2e-6)."""
    kw = dict(mass=mass, mass_blend=0.375) if mass == "corrected" else {}
    for n in (10, 20):
        c_num, c_exact, c_discrete = measured_speed(kind, n, kinematics="small", **kw)
        c_large, _, _ = measured_speed(kind, n, **kw)
        print(f"{kind} {mass} small strain, {n} zones/wavelength: speed {c_num:.4f} (large {c_large:.4f}, "
              f"discrete theory {c_discrete:.4f}, exact {c_exact:.4f})")
        assert c_num == pytest.approx(c_discrete, rel=2e-6)
        assert c_num == pytest.approx(c_large, rel=2e-6)


@pytest.mark.parametrize("mass", ["lumped", "corrected"])
def test_small_strain_is_linear_and_its_difference_from_large_is_the_nonlinearity(mass):
    a1, _ = _traces("small", mass, magnitude=1e6)
    a2, _ = _traces("small", mass, magnitude=2e6)
    assert np.abs(a1).max() > 0
    assert np.array_equal(2.0 * a1, a2)  # exactly linear
    l1, _ = _traces("large", mass, magnitude=1e6)
    l2, _ = _traces("large", mass, magnitude=2e6)
    d1 = np.abs(l1 - a1).max() / np.abs(l1).max()
    d2 = np.abs(l2 - a2).max() / np.abs(l2).max()
    print(f"{mass}: max |large - small| / max |v| = {d1:.3e} at load 1e6, {d2:.3e} at 2e6")
    # the strains are ~1e-5 here: the difference is of that order and grows with the load
    assert 0 < d1 < 1e-4
    assert d2 / d1 == pytest.approx(2.0, rel=0.1)


def test_small_strain_keeps_the_mesh_and_refuses_plasticity():
    _, s = _traces("small", nt=20)
    spec = s.spec
    assert np.array_equal(s.node_position[..., 0][1:-1], np.broadcast_to(
        (spec.x0 + np.arange(spec.nx + 1) * spec.dx)[:, None], (spec.nx + 1, spec.nz + 1)))
    with pytest.raises(ValueError, match="kinematics = 'small' is elastic only.*yield_stress"):
        GridSpec(nx=4, nz=4, dx=1.0, absorbing_width=0, yield_stress=1e6, kinematics="small")
    with pytest.raises(ValueError, match="GridSpec.kinematics = 'tiny'; allowed: large, small"):
        GridSpec(nx=4, nz=4, dx=1.0, absorbing_width=0, kinematics="tiny")


@pytest.mark.parametrize("mass", ["lumped", "corrected"])
def test_small_strain_fused_step_equals_phases_bit_for_bit(mass):
    """The fused :meth:`GridSolver.step` and the four phases (the path of a coupled run)."""
    _assert_fused_step_equals_phases(
        dict(rho=2200.0, vp=2400.0, vs=1300.0, absorbing_width=3,
             boundaries=dict(left="absorbing", right="roller", bottom="fixed", top="free"),
             viscosity_quadratic=2.0, viscosity_linear=0.1, mass=mass, kinematics="small"),
        [Force(x=1.0, z=6.0, width=5.0, direction=(0.6, -0.8), magnitude=1e6, stf=_ricker)])


@pytest.fixture(scope="module")
def lamb_runs():
    """Lamb at 20 zones per lambda, 5 lambda, corrected mass without hourglass viscosity
    (the target run of tests/physics/test_grid_lamb.py), with both kinematics."""
    return {kin: simulate(20, mass="corrected", blend=0.275, hourglass=0.0, kinematics=kin)
            for kin in ("large", "small")}


def test_lamb_small_strain_agrees_with_large_far_below_the_discretisation_error(lamb_runs):
    t, tr_l, vx, vz = lamb_runs["large"]
    _, tr_s, _, _ = lamb_runs["small"]
    for c, ref in ((0, vx), (1, vz)):
        err_l = normalised_l2_misfit(tr_l[:, c], ref)
        err_s = normalised_l2_misfit(tr_s[:, c], ref)
        diff = normalised_l2_misfit(tr_s[:, c], tr_l[:, c])
        print(f"{'xz'[c]}: misfit vs Lamb large {err_l:.5f}, small {err_s:.5f}; small vs large {diff:.2e}")
        assert err_s < 0.05  # the corrected-mass target of test_grid_lamb.py
        assert diff < 1e-3 * err_l
        assert err_s == pytest.approx(err_l, rel=1e-3)


@pytest.mark.parametrize("name, ratio", [("plane-p-grid-to-mca", 1), ("plane-s-mca-to-grid", 1),
                                         ("plane-p-grid-to-mca", 2)])
def test_matching_line_stays_invisible_with_small_strain_grid(name, ratio):
    """Coupling to automata works unchanged: the tolerances of
    tests/physics/test_coupling_plane.py, the grid (and its reference) on the small-strain
    path; with 2 sub-steps the sub-stepped edge of the grid runs the phases."""
    from tests.physics.test_coupling_plane import crossing_metrics
    refl, trans = crossing_metrics(name, "square", ratio, ("grid.kinematics=small",))
    print(f"{name}, d = dx/{ratio}, small-strain grid: R {100 * max(refl.values()):.2f}%, "
          f"T {100 * max(trans.values()):.2f}%")
    assert refl and trans
    assert max(refl.values()) < 0.01, f"reflected amplitude / incident: {refl}"
    assert max(trans.values()) < 0.02, f"transmitted pulse misfit: {trans}"
