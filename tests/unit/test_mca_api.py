"""Unit tests of the MCA API: validation, loads, boundaries, receivers, restart."""
import math

import numpy as np
import pytest

from parmca.mca import Force, MCASpec, PlaneWave
from parmca.mca.testing import make_solver
from parmca.sources import RickerSource

STF = RickerSource(f0=40.0, t0=0.03)


def small(packing="hex", **kw):
    base = dict(packing=packing, d=1.0, x0=0.0, x1=20.0, z0=-12.0, z1=0.0, rho=2000.0, vp=1732.0508, vs=1000.0)
    base.update(kw)
    return MCASpec(**base)


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_source_weights_sum_to_one_and_total_force(packing):
    f = Force(x=7.3, z=0.0, width=3.0, direction=(0.0, -1.0), magnitude=2.0, stf=STF)
    s = make_solver(small(packing), forces=(f,))
    gids, w = s._sources[0]
    assert abs(w.sum() - 1.0) < 1e-15
    s._psig[:] = 0.0  # unloaded pairs: the forces are the sources' alone
    s._ptau[:] = 0.0
    s.compute_forces(0.03)
    assert np.allclose(s.force.sum(axis=0), s.applied_source_force(0.03)[0], rtol=1e-14, atol=0)
    assert np.allclose(s.applied_source_force(0.03), [[0.0, -2.0]])


def test_point_load_on_a_centre_loads_one_automaton():
    s = make_solver(small("square"), forces=(Force(x=5.5, z=0.0, magnitude=1.0, stf=STF),))
    gids, w = s._sources[0]
    assert len(gids) == 1 and w[0] == 1.0


def test_plane_wave_total_force():
    s = make_solver(small("hex"), plane_waves=(PlaneWave("top", "normal", 1e3, STF),))
    (tot,) = s.applied_source_force(0.03)
    assert tot[0] == 0.0 and tot[1] == pytest.approx(-1e3 * 20.0)


def test_fixed_boundary_holds_layer_and_absorbing_damps():
    s = make_solver(small("square", boundaries={"bottom": "fixed"}))
    s.velocity[:] = 1.0
    s.advance_velocity(1e-4)
    bottom = s.position[:, 1] < -11
    assert np.all(s.velocity[bottom] == 0.0) and np.all(s.velocity[~bottom] == 1.0)
    free = make_solver(small("hex"))
    damp = make_solver(small("hex", boundaries={"left": "absorbing", "right": "absorbing", "bottom": "absorbing"},
                             absorbing_width=5.0))
    for s in (free, damp):
        s.velocity[:, 1] = np.random.default_rng(0).normal(0, 1e-3, s.n_own)
        dt = s.stable_dt()
        for n in range(300):
            s.step(dt, n * dt)
    assert damp.energies()["total"] < 0.5 * free.energies()["total"]


def test_prescribed_velocity_and_local_index():
    s = make_solver(small("hex"))
    g = s.set_prescribed_velocity(lambda x, z: x < 2.0, (0.5, 0.0), ramp=lambda t: 2.0)
    s.compute_forces(0.0)
    s.advance_velocity(1e-4)
    held = s.initial_position[:, 0] < 2.0
    assert np.all(s.velocity[held, 0] == 1.0)
    li = s.local_index(s.gid[[3, 7]])
    assert list(li) == [3, 7]
    assert s.local_index([10 ** 9])[0] == -1


def test_sample_velocity_interpolates_symmetrically():
    """On a centre the automaton's own velocity; midway between two centres their mean."""
    s = make_solver(small("square"))
    s.velocity[:, 0] = s.position[:, 0]
    s.velocity[:, 1] = 2.0
    vals, owned = s.sample_velocity([[3.5, -0.5], [12.0, -5.5], [7.0, -3.0]])
    assert owned.all()
    assert vals[0, 0] == pytest.approx(3.5, abs=1e-12)
    assert vals[1, 0] == pytest.approx(12.0, abs=1e-12)
    assert vals[2, 0] == pytest.approx(7.0, abs=1e-12)
    assert np.allclose(vals[:, 1], 2.0)
    h = make_solver(small("hex"))
    h.velocity[:] = np.arange(2 * h.n_own, dtype=float).reshape(-1, 2)
    x = h.initial_position
    i, j = 40, 41  # neighbours in one column, adjacent rows
    assert np.hypot(*(x[i] - x[j])) == pytest.approx(1.0)
    vals, _ = h.sample_velocity([x[i], 0.5 * (x[i] + x[j])])
    assert np.array_equal(vals[0], h.velocity[i])
    np.testing.assert_allclose(vals[1], 0.5 * (h.velocity[i] + h.velocity[j]), rtol=1e-13)


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_sample_velocity_is_exact_for_linear_fields(packing):
    """The lattice interpolant reads a linear field at the point itself, anywhere in the
    region (also within half a cell of its edges, by extrapolation from the nearest
    cell): no offset between a receiver and what it reads. (The earlier kernel average
    read the hexagonal lattice 0.13 d off the point, a 0.13 d / c time shift of every
    sampled wave.)"""
    s = make_solver(small(packing))
    x = s.initial_position
    s.velocity[:, 0] = 1.0 + 2.0 * x[:, 0] - 3.0 * x[:, 1]
    s.velocity[:, 1] = -0.5 * x[:, 0] + 0.25 * x[:, 1]
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0.0, 20.0, 200), rng.uniform(-12.0, 0.0, 200)])
    vals, owned = s.sample_velocity(pts)
    assert owned.all()
    np.testing.assert_allclose(vals[:, 0], 1.0 + 2.0 * pts[:, 0] - 3.0 * pts[:, 1], rtol=0, atol=1e-11)
    np.testing.assert_allclose(vals[:, 1], -0.5 * pts[:, 0] + 0.25 * pts[:, 1], rtol=0, atol=1e-11)


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_extra_force_enters_every_step(packing):
    """A uniform extra force f on every automaton of a free block: the pair forces cancel
    in pairs (Newton's third law), so after n steps from rest the momentum is
    ``n dt N f`` exactly up to round-off, in the fused step (steps 2..n) as in the
    phases of the first step. An extra force the fused step ignored would leave it at
    ``dt N f``."""
    s = make_solver(small(packing))
    rng = np.random.default_rng(5)
    s.velocity[:] = 0.0
    s.position[:] += rng.normal(0, 1e-4, (s.n_own, 2))  # a deformed block: pair forces act
    f = np.array([3.0e3, -1.0e3])
    extra = s.enable_extra_force()
    assert extra.shape == (s.n_own, 2)
    extra[:] = f
    dt = s.stable_dt()
    n = 12
    for k in range(n):
        s.step(dt, k * dt)
    assert s.pair_counts()["linked"] > 0 and np.abs(s._psig).max() > 0
    expect = n * dt * s.n_own * f
    assert np.allclose(s.momentum(), expect, rtol=1e-9, atol=0)


def test_restart_bit_for_bit_serial():
    f = Force(x=7.0, z=0.0, width=2.0, magnitude=1e6, stf=STF)
    a = make_solver(small("hex"), forces=(f,))
    dt = a.stable_dt()
    for n in range(40):
        a.step(dt, n * dt)
    st = a.get_state()
    b = make_solver(small("hex"), forces=(f,))
    b.set_state(st)
    for n in range(40, 80):
        a.step(dt, n * dt)
        b.step(dt, n * dt)
    assert np.array_equal(a._kin[:a.n_own], b._kin[:b.n_own])
    assert np.array_equal(a._psig[:a._npairs], b._psig[:b._npairs])


def test_snapshot_fields():
    s = make_solver(small("hex"))
    snap = s.snapshot()
    for k in ("gid", "x", "z", "vx", "vz", "omega", "mean_stress", "sigma_int", "broken_pairs"):
        assert snap[k].shape == (s.n_own,)


def test_validation_messages():
    with pytest.raises(ValueError, match="absorbing_width"):
        small(absorbing_width=0.5)
    with pytest.raises(ValueError, match="sigma_t"):
        make_solver(small(sigma_t=lambda x, z: -1.0 + 0 * x))
    with pytest.raises(ValueError, match="Poisson"):
        small(vp=1300.0)
    with pytest.raises(ValueError, match="columns"):
        from parmca.mca.testing import strip_for
        from parmca.mca import MCASolver
        MCASolver(small(), strip_for(small(x1=24.0)))


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_fused_pair_walk_is_the_reference_formulas_to_the_bit(packing):
    """:func:`kinematics_mean_strain` (the solver's fused walk) against the per-pass
    reference kernels :func:`pair_kinematics` and :func:`mean_strain` it replaces, on a
    block in random motion after a few steps: identical arrays."""
    from parmca.mca import kernels as K
    from tests.mca_oracles import mean_strain, pair_kinematics

    s = make_solver(small(packing, vp=2000.0))
    rng = np.random.default_rng(3)
    s.velocity[:] = rng.normal(0, 1e-2, s.velocity.shape)
    s.omega[:] = rng.normal(0, 1e-2, s.omega.shape)
    dt = 0.5 * s.stable_dt()
    for n in range(5):
        s.step(dt, n * dt)
    # the next step up to its pair update (which starts with the ghost exchange)
    s.compute_forces(5 * dt)
    s.advance_velocity(dt)
    s.advance_position(dt)
    s.exchange_ghosts()
    g = s.geo
    ref = {k: getattr(s, k).copy() for k in ("_pn", "_pr", "_pdr", "_pdl", "_dth", "_st5")}
    pair_kinematics(s._npairs, s._pa, s._pb, s._kin, ref["_pn"], ref["_pr"], ref["_pdr"], ref["_pdl"], g.q, dt)
    mean_strain(s.n_own, s._ptr, s._ent, s._pa, s._pb, ref["_pdr"], ref["_pr"], s._pstate, s._mat,
                  g.contact / g.area, 2.0 * g.q, s._alpha, ref["_dth"], ref["_st5"])
    K.kinematics_mean_strain(s.n_own, s._npairs, s._pend, s._pa, s._pb, s._kin, s._pn, s._pr, s._pdr, s._pdl,
                             s._pstate, s._mat, g.q, dt, g.contact / g.area, 2.0 * g.q, s._alpha, s._dth, s._st5,
                             s._uniform, s._pfirst)
    assert np.abs(ref["_pdr"]).max() > 0 and np.abs(ref["_dth"][:s.n_own]).max() > 0
    for k, v in ref.items():
        got = getattr(s, k)
        n = s.n_own if k in ("_dth", "_st5") else len(v)
        assert np.array_equal(got[:n], v[:n]), f"{k} differs"
