"""Kernel checks of the Wilkins scheme: patch tests with exact answers.

References: Wilkins (1964), "Calculation of elastic-plastic flow", Methods Comput.
Phys. 3 (strain rate, Jaumann update, contour-integral forces); Flanagan & Belytschko
(1981), IJNME 17, 679 (hourglass base vectors orthogonal to linear fields).
"""
import numpy as np
import pytest

from parmca.grid import Force, GridSolver, GridSpec, serial_strip

RHO, VP, VS = 2000.0, 3000.0, 1600.0
G = RHO * VS ** 2
KB = RHO * (VP ** 2 - 4.0 / 3.0 * VS ** 2)


def make(nx=6, nz=5, **kw):
    kw.setdefault("boundaries", dict(left="free", right="free", bottom="free", top="free"))
    spec = GridSpec(nx=nx, nz=nz, dx=2.0, x0=-5.0, z0=-4.0, rho=RHO, vp=VP, vs=VS, **kw)
    return GridSolver(spec, serial_strip(spec))


def set_midpoint_field(s, grad, dt, centre=(0.0, 0.0)):
    """Velocities with v = grad (x_half - c) exactly on the half-step geometry x + dt/2 v."""
    x = s.node_position - np.asarray(centre)
    m = np.linalg.inv(np.eye(2) - 0.5 * dt * grad) @ grad
    s.node_velocity[:] = np.einsum("ij,...j->...i", m, x)


def test_translation_gives_no_stress_and_no_force():
    s = make()
    s.node_velocity[..., 0] = 3.0
    s.node_velocity[..., 1] = -1.5
    dt = s.stable_dt()
    s.advance_position(dt)
    s.update_internal(dt)
    assert np.all(s.zone_state == 0.0)
    assert np.all(s.zone_force_tensor[s.owned_zone_slice] == 0.0)
    s.compute_forces(0.0)
    assert np.all(s.node_force[s.owned_node_slice] == 0.0)


def test_rigid_rotation_gives_no_stress():
    s = make()
    omega = 50.0
    dt = 1e-4
    w = np.array([[0.0, -omega], [omega, 0.0]])
    for _ in range(20):
        set_midpoint_field(s, w, dt)
        s.advance_position(dt)
        s.update_internal(dt)
    zs = s.zone_state[s.owned_zone_slice]
    scale = G * omega * dt
    assert np.max(np.abs(zs)) < 1e-9 * scale
    assert np.max(np.abs(s.zone_force_tensor[s.owned_zone_slice][..., 4:])) < 1e-9 * RHO * VP * 2.0 * omega


def test_jaumann_rotates_a_prestress_with_the_body():
    """A deviator S0 = s diag(1, -1) rotated by theta becomes s (cos 2t, -cos 2t, sin 2t)."""
    s = make()
    stress = 1e6
    s.zone_state[..., 0] = stress
    s.zone_state[..., 1] = -stress
    omega, dt, n = 10.0, 1e-4, 300
    w = np.array([[0.0, -omega], [omega, 0.0]])
    for _ in range(n):
        set_midpoint_field(s, w, dt)
        s.advance_position(dt)
        s.update_internal(dt)
    theta = omega * dt * n
    zs = s.zone_state[s.owned_zone_slice]
    expect = stress * np.array([np.cos(2 * theta), -np.cos(2 * theta), np.sin(2 * theta)])
    np.testing.assert_allclose(zs[..., :3].reshape(-1, 3), np.broadcast_to(expect, (zs[..., 0].size, 3)),
                               atol=2e-3 * stress)


def test_uniform_strain_rate_gives_hooke_stress_and_balanced_interior_forces():
    s = make()
    dt = 1e-6
    d = np.array([[2e-3, 0.7e-3], [0.7e-3, -1.1e-3]])  # symmetric velocity gradient (1/s)
    set_midpoint_field(s, d, dt)
    s.advance_position(dt)
    s.update_internal(dt)
    tr = np.trace(d)
    expect = np.array([2 * G * (d[0, 0] - tr / 3), 2 * G * (d[1, 1] - tr / 3), 2 * G * d[0, 1], -KB * tr]) * dt
    zs = s.zone_state[s.owned_zone_slice].reshape(-1, 4)
    np.testing.assert_allclose(zs, np.broadcast_to(expect, zs.shape), rtol=1e-9, atol=1e-12 * np.abs(expect).max())
    # interior nodes of a uniformly stressed patch feel no net force; hourglass is zero
    s.node_velocity[:] = 0.0
    s.compute_forces(0.0)
    f = s.node_force[s.owned_node_slice]
    scale = np.abs(expect).max() * 2.0
    assert np.max(np.abs(f[1:-1, 1:-1])) < 1e-8 * scale
    # edge nodes carry the traction: left edge x-force = -(-sigma_xx) * dz
    sxx = expect[0] - expect[3]
    np.testing.assert_allclose(f[0, 1:-1, 0], sxx * 2.0, rtol=1e-6)


def test_hourglass_mode_is_damped_and_linear_fields_are_not():
    s = make(nx=8, nz=8, hourglass=0.1)
    ii, kk = np.meshgrid(np.arange(s.node_velocity.shape[0]), np.arange(9), indexing="ij")
    s.node_velocity[..., 0] = (-1.0) ** (ii + kk)  # checkerboard = hourglass mode
    dt = s.stable_dt()
    e0 = s.energies()["kinetic"]
    for n in range(20):
        s.step(dt, n * dt)
    assert s.energies()["kinetic"] < 0.2 * e0
    # no hourglass stiffness -> without the control the mode persists
    s2 = make(nx=8, nz=8, hourglass=0.0, hourglass_stiffness=0.0)
    s2.node_velocity[..., 0] = (-1.0) ** (ii + kk)
    for n in range(20):
        s2.step(dt, n * dt)
    assert s2.energies()["kinetic"] > 0.9 * e0


def _ricker50(t):
    a = (np.pi * 50 * (t - 0.03)) ** 2
    return (1 - 2 * a) * np.exp(-a)


def _assert_fused_step_equals_phases(spec_kw, forces):
    """60 fused steps against the four phases of the same spec: equal to the bit
    (``spec_kw`` may also replace the material)."""
    spec = GridSpec(**(dict(nx=12, nz=10, dx=1.0, rho=RHO, vp=VP, vs=VS, z0=-4.0) | spec_kw))
    a = GridSolver(spec, serial_strip(spec), forces=forces)
    b = GridSolver(spec, serial_strip(spec), forces=forces)
    dt = a.stable_dt()
    for n in range(60):
        t = n * dt
        a.step(dt, t)
        b.compute_forces(t)
        b.advance_velocity(dt)
        b.advance_position(dt)
        b.update_internal(dt)
    assert np.abs(a.node_velocity).max() > 0
    assert np.array_equal(a.node_velocity, b.node_velocity)
    assert np.array_equal(a.node_position, b.node_position)
    assert np.array_equal(a.zone_state, b.zone_state)


def test_fused_step_equals_phases_bit_for_bit():
    _assert_fused_step_equals_phases(
        dict(boundaries=dict(left="absorbing", right="roller", bottom="absorbing", top="free"),
             absorbing_width=3, viscosity_quadratic=2.0, viscosity_linear=0.1),
        [Force(x=1.0, z=6.0, width=5.0, direction=(0.6, -0.8), magnitude=1e6, stf=_ricker50)])


@pytest.mark.parametrize("mass", ["lumped", "corrected"])
def test_restart_continues_bit_for_bit(mass):
    def stf(t):
        return np.sin(300 * t) ** 2 if t < np.pi / 300 else 0.0

    spec = GridSpec(nx=10, nz=8, dx=1.0, rho=RHO, vp=VP, vs=VS, absorbing_width=3, mass=mass)
    forces = [Force(x=5.0, z=8.0, magnitude=1e5, stf=stf)]
    a = GridSolver(spec, serial_strip(spec), forces=forces)
    dt = a.stable_dt()
    for n in range(30):
        a.step(dt, n * dt)
    state = {k: v.copy() for k, v in a.get_state().items()}
    b = GridSolver(spec, serial_strip(spec), forces=forces)
    b.set_state(state)
    for n in range(30, 60):
        a.step(dt, n * dt)
        b.step(dt, n * dt)
    assert np.array_equal(a.node_velocity[a.owned_node_slice], b.node_velocity[b.owned_node_slice])
    assert np.array_equal(a.zone_state[a.owned_zone_slice], b.zone_state[b.owned_zone_slice])


# -- dispersion-corrected mass --------------------------------------------------------
def assembled_mass_difference(spec):
    """``M_L - M_C`` (per component) assembled in numpy from the bilinear element mass
    ``m_z/36 [[4,2,1,2],[2,4,2,1],[1,2,4,2],[2,1,2,4]]`` and lumped ``m_z/4``; nodes
    numbered ``i (nz+1) + k``."""
    nx, nz = spec.nx, spec.nz
    nk = nz + 1
    me = np.array([[4, 2, 1, 2], [2, 4, 2, 1], [1, 2, 4, 2], [2, 1, 2, 4]]) / 36.0
    d = np.zeros(((nx + 1) * nk, (nx + 1) * nk))
    for j in range(nx):
        for k in range(nz):
            mz = spec.rho[j, k] * spec.dx ** 2
            nodes = [j * nk + k, (j + 1) * nk + k, (j + 1) * nk + k + 1, j * nk + k + 1]
            d[np.ix_(nodes, nodes)] += mz * (np.eye(4) / 4.0 - me)
    return d


def test_corrected_mass_is_the_neumann_term_of_the_blended_mass():
    """One corrected step from rest is ``v = dt (M_L^-1 + alpha M_L^-1 (M_L - M_C) M_L^-1) F``,
    with ``M_L - M_C`` assembled independently; its columns sum to zero (momentum)."""
    rng = np.random.default_rng(3)
    rho = rng.uniform(1500.0, 2500.0, (7, 5))
    spec = GridSpec(nx=7, nz=5, dx=2.0, rho=rho, vp=VP, vs=VS, mass="corrected", mass_blend=0.4,
                    boundaries=dict(left="free", right="free", bottom="free", top="free"))
    s = GridSolver(spec, serial_strip(spec))
    d = assembled_mass_difference(spec)
    assert np.abs(d.sum(axis=0)).max() < 1e-9 * np.abs(d).max()
    # a random stress state gives random node forces
    o, z = s.owned_node_slice, s.owned_zone_slice
    s.zone_state[z] = rng.normal(0.0, 1e5, s.zone_state[z].shape)
    s.update_internal(0.0)  # corner forces from the state (dt = 0: state unchanged)
    s.compute_forces(0.0)
    f = s.node_force[o].reshape(-1, 2)
    m = s.node_mass[o].reshape(-1)
    dt = 1e-4
    s.advance_velocity(dt)
    a0 = f / m[:, None]
    expected = dt * (a0 + 0.4 * (d @ a0) / m[:, None])
    got = s.node_velocity[o].reshape(-1, 2)
    assert np.allclose(got, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    # momentum: sum m v = dt sum F to round-off
    assert np.allclose((m[:, None] * got).sum(axis=0), dt * f.sum(axis=0), atol=1e-12 * dt * np.abs(f).sum())


def test_corrected_fused_step_equals_phases_bit_for_bit():
    _assert_fused_step_equals_phases(
        dict(boundaries=dict(left="absorbing", right="roller", bottom="fixed", top="free"),
             absorbing_width=3, viscosity_quadratic=2.0, viscosity_linear=0.1, mass="corrected"),
        [Force(x=1.0, z=6.0, width=5.0, direction=(0.6, -0.8), magnitude=1e6, stf=_ricker50),
         Force(x=11.0, z=2.0, direction=(1.0, 0.0), magnitude=1e6, stf=_ricker50)])




def test_side_forces_split_the_node_forces():
    """The boundary of a sub-stepped edge takes its west/east (south/north) zones'
    forces at different times: the two one-sided parts must add up to the node force
    (:func:`parmca.grid.kernels.side_forces` against :func:`node_forces`, round-off)."""
    from parmca.grid import kernels as K
    s = make(nx=7, nz=6)
    rng = np.random.default_rng(3)
    s.node_velocity[:] = rng.normal(size=s.node_velocity.shape)
    dt = s.stable_dt()
    s.advance_position(dt)
    s.update_internal(dt)
    s.compute_forces(0.0)
    i0, i1 = s.owned_node_slice.start, s.owned_node_slice.stop
    nz = s.nz
    full = s.node_force[i0:i1]
    parts = np.zeros((4, i1 - i0, nz + 1, 2))
    for side in range(4):
        K.side_forces(s._Z, i0, i1, 0, nz + 1, nz, side, parts[side])
    scale = np.abs(full).max()
    assert scale > 0
    np.testing.assert_allclose(parts[0] + parts[1], full, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(parts[2] + parts[3], full, rtol=0, atol=1e-13 * scale)
    assert np.abs(parts[0]).max() > 0.1 * scale and np.abs(parts[2]).max() > 0.1 * scale


@pytest.mark.parametrize("variant", [dict(yield_stress=2e5), dict(kinematics="small", mass="corrected")])
def test_stored_material_rows_give_the_bits_of_the_gathered_material(variant):
    """The zone loops read the material of a rank's most common zone columns from stored
    rows (``solver.material_columns``) and gather the others: both give the same bits.

    10 distinct zone columns (and a layered profile), more than the 8 stored, so both
    paths run; a run with every column gathered is the reference.
    """
    from parmca.grid.solver import MATERIAL_COLUMNS

    nx, nz = 12, 6
    col = np.arange(nx) % 10
    rho = RHO + 50.0 * col[:, None] + 20.0 * np.arange(nz)[None, :]
    kw = dict(variant)
    if "yield_stress" in kw:  # plastic below the top rows, elastic (Y = inf) above
        kw["yield_stress"] = np.where(np.arange(nz)[None, :] < 4, kw["yield_stress"], np.inf) * np.ones((nx, 1))
    runs = []
    for gathered in (False, True):
        spec = GridSpec(nx=nx, nz=nz, dx=1.0, x0=0.0, z0=-6.0, rho=rho, vp=VP, vs=VS, absorbing_width=2,
                        boundaries=dict(left="absorbing", right="absorbing", bottom="absorbing", top="free"), **kw)
        s = GridSolver(spec, serial_strip(spec), forces=[Force(x=5.0, z=0.0, width=2.0, direction=(0.0, -1.0),
                                                               magnitude=1e7, stf=lambda t: 1.0)])
        stored = s._zcol > 0
        assert 0 < stored.sum() and not stored.all() and len(s._mcols) == 1 + MATERIAL_COLUMNS
        tab = s._stab if s.small_strain else s._mtab
        for j in np.flatnonzero(stored):
            assert np.array_equal(s._mcols[s._zcol[j]], tab[s._zidx[j]].T)
        if gathered:
            s._zcol[:] = 0
        dt = s.stable_dt()
        for n in range(30):
            s.step(dt, n * dt)
        runs.append((s._P.copy(), s._Z.copy()))
    if "yield_stress" in kw:  # the radial return acted: von Mises stress at Y in a plastic zone
        Z = runs[0][1][1:-1, :, :4]
        sxx, szz, sxz = Z[:, 0], Z[:, 1], Z[:, 2]
        vm = np.sqrt(1.5 * (sxx ** 2 + szz ** 2 + (sxx + szz) ** 2 + 2.0 * sxz ** 2))
        assert 0.99 * 2e5 < vm.max() <= 2e5 * (1.0 + 1e-12)
    assert np.abs(runs[0][0][:, 2:]).max() > 0.0
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


def test_one_material_index_type_for_any_medium():
    """A homogeneous grid and one of 300 materials index their material table with the
    same type (uint16): each zone kernel is then compiled once, not once per type
    (tests/README.md: a fifth of the test session's numba warm-up)."""
    nx, nz = 20, 15
    types = []
    for rho in (RHO, RHO + np.arange(nx * nz, dtype=float).reshape(nx, nz)):
        spec = GridSpec(nx=nx, nz=nz, dx=1.0, x0=0.0, z0=-15.0, rho=rho, vp=VP, vs=VS, absorbing_width=0)
        s = GridSolver(spec, serial_strip(spec))
        types.append((len(s._mtab), s._zidx.dtype))
    assert types[0][0] == 1 and types[1][0] == nx * nz
    assert types[0][1] == types[1][1] == np.uint16
