"""The surface blend of the corrected mass (``MCASpec.surface_blend``, parmca/mca/inertia.py):
``alpha_s n n`` (``n`` along the row) added to the mass Laplacian of the linked in-row
pairs of a free top's top row.

References: for the energy and momentum, leapfrog with the symmetric inverse mass
``W = M^-1 + M^-1 (alpha L + alpha_s L_s) M^-1`` (``L_s`` on the x-components only)
conserves ``1/2 v(n-1/2) W^-1 v(n+1/2) + E_el`` exactly and ``L_s``'s rows sum to zero
(assembled here in numpy from the pair list); for the step, the eigenvalues of ``W K``
(``K`` read off the kernels); for the waves, the analytic Lamb solution
(parmca/reference/lamb.py) at the top row's depth, as tests/physics/test_mca_surface_load.py
compares (docs/mca-dispersion.md, section 6b).
"""
import math

import numpy as np
import pytest

from parmca.loads import Force
from parmca.mca import MCASpec
from parmca.mca.inertia import laplacian_scale
from parmca.mca.kernels import BROKEN
from parmca.mca.testing import make_solver
from parmca.sources import RickerSource
from parmca.stability import SURFACE_MASS_BLEND, mca_dt, surface_blend_factor
from tests.sizes import full_only
from tests.mca_oracles import assert_same_state, step_by_phases, stiffness_matrix

RHO, VS = 2000.0, 1000.0
VP = VS * math.sqrt(3.0)


def test_bad_surface_blend_is_refused():
    from parmca.case.schema import CaseError, MCASettings
    with pytest.raises(ValueError, match=r"surface_blend = 2.*needs mass = 'corrected'"):
        MCASpec(mass="lumped", surface_blend=2.0)
    with pytest.raises(ValueError, match=r"surface_blend = -1.*\[0, 4\]"):
        MCASpec(mass="corrected", surface_blend=-1.0)
    with pytest.raises(CaseError, match=r"mca.surface_blend = 2 needs mca.mass = 'corrected'"):
        MCASettings(surface_blend=2.0).check("mca")
    MCASettings(surface_blend=2.0, mass="corrected").check("mca")


def _laplacians(s):
    """``(alpha L, alpha_s L_s)`` of the owned automata (one rank) from the pair list."""
    n = s.n_own
    m = s.mass
    top = s._cmass._top[:n]
    L = np.zeros((n, n))
    Ls = np.zeros((n, n))
    for a, b, st in zip(s._pa[:s._npairs], s._pb[:s._npairs], s._pstate[:s._npairs]):
        if st != 1:
            continue
        mu = 0.5 * (m[a] + m[b]) * laplacian_scale(s.spec.packing)
        for mat, w in ((L, s.spec.blend), (Ls, s.spec.surface_blend if top[a] and top[b] else 0.0)):
            mat[a, a] += w * mu
            mat[b, b] += w * mu
            mat[a, b] -= w * mu
            mat[b, a] -= w * mu
    return L, Ls


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_surface_blend_conserves_its_energy_and_momentum(packing):
    """Random velocities in a free block, 2000 steps at courant 0.9: the energy with the
    scheme's own ``W^-1`` is kept to 1e-3 (the bound of the corrected mass's test), the
    first step's reported kinetic energy is ``1/2 v (M - alpha L - alpha_s L_s) v`` and
    momentum is kept to round-off."""
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=16, z0=-16, z1=0, rho=RHO, vp=1.8 * VS, vs=VS,
                   mass="corrected", surface_blend=SURFACE_MASS_BLEND[packing])
    s = make_solver(spec)
    rng = np.random.default_rng(1)
    s.velocity[:] = rng.normal(0, 1e-3, (s.n_own, 2))
    s.omega[:] = rng.normal(0, 1e-3, s.n_own)
    dt = s.stable_dt(courant=0.9)
    s.step(dt, 0.0)  # the buffers (and the top row) are set up
    L, Ls = _laplacians(s)
    assert np.count_nonzero(Ls) > 0
    M = np.diag(s.mass)
    winv = [M @ np.linalg.solve(M + L + Ls, M), M @ np.linalg.solve(M + L, M)]
    mblend = [M - L - Ls, M - L]
    p0 = s.momentum().copy()
    E = []
    for n in range(1, 2000):
        v0 = s.velocity.copy()
        s.step(dt, n * dt)
        v1 = s.velocity
        e = s.energies()
        E.append(e["elastic"] + e["rotational"] + 0.5 * sum(v0[:, c] @ winv[c] @ v1[:, c] for c in range(2)))
        if n == 1:
            assert e["kinetic"] == pytest.approx(0.5 * sum(v0[:, c] @ mblend[c] @ v1[:, c] for c in range(2)),
                                                 rel=1e-12)
    E = np.array(E)
    assert s.energies()["elastic"] > 0.2 * E[0]
    drift = np.abs(E / E[0] - 1).max()
    print(f"{packing}, alpha_s {spec.surface_blend}: max |E/E0 - 1| {drift:.2e}")
    assert drift < 1e-3
    pscale = np.abs(s.mass[:, None] * s.velocity).sum()
    assert np.abs(s.momentum() - p0).max() < 1e-12 * pscale


@pytest.mark.parametrize("packing,ratio,surface_blend", [("square", 1.8, 2.0), ("square", 5.0, 2.0),
                                                         ("square", 1.8, 4.0), ("hex", 1.8, 1.0),
                                                         ("hex", 1.8, 4.0)])
def test_stable_dt_rule_bounds_the_top_rows_eigenvalues(packing, ratio, surface_blend):
    """The rule's step (courant 1) is below ``2 / omega_max`` of ``W K`` with the surface
    blend, on a block whose top row has the in-row pairs; and for the square at
    ``alpha_s = 4`` the bulk rule alone (without :func:`surface_blend_factor`) is not."""
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=7, z0=-7, z1=0, rho=RHO, vp=ratio * VS, vs=VS,
                   mass="corrected", surface_blend=surface_blend)
    Kmat, Mvec, s = stiffness_matrix(spec)
    s.step(s.stable_dt(0.5), 0.0)
    n = s.n_own
    L, Ls = _laplacians(s)
    W = np.diag(1.0 / Mvec)
    for c, lap in ((0, L + Ls), (1, L)):
        idx = 3 * np.arange(n) + c
        W[np.ix_(idx, idx)] += (lap / s.mass[:, None]) / s.mass[None, :]
    ws = np.linalg.cholesky(W)
    wmax = math.sqrt(np.linalg.eigvalsh(ws.T @ (0.5 * (Kmat + Kmat.T)) @ ws).max())
    dt_crit = 2.0 / wmax
    dt = s.stable_dt(courant=1.0)
    bulk = mca_dt(packing, 1.0, ratio * VS, VS, 1.0, spec.blend)
    print(f"{packing} vp/vs {ratio} alpha_s {surface_blend}: rule dt {dt:.4e}, 2/omega_max {dt_crit:.4e}, "
          f"bulk rule {bulk:.4e} (factor {surface_blend_factor(packing, surface_blend):.3f})")
    assert dt <= dt_crit
    if packing == "square" and surface_blend == 4.0:
        assert bulk > dt_crit


def _wave_block(surface_blend, cut=None):
    spec = MCASpec(packing="square", d=1.0, x0=0.0, x1=40.0, z0=-20.0, z1=0.0, rho=RHO, vp=VP, vs=VS,
                   boundaries={"left": "absorbing", "right": "absorbing", "bottom": "absorbing"},
                   absorbing_width=5.0, surface_correction=True, mass="corrected", surface_blend=surface_blend)
    src = Force(x=13.5, z=0.0, width=3.0, direction=(0.3, -1.0), magnitude=1e6,
                stf=RickerSource(f0=VS / 12.0, t0=14.4 / VS))
    return make_solver(spec, forces=(src,))


def test_fused_step_with_the_surface_blend_is_the_phases():
    """:meth:`MCASolver.step` (the fused corrected passes) gives the phase API's results to
    the bit with the surface blend on: a surface load, absorbing strips on three sides,
    300 steps; and the blend acts (the top row moves otherwise than without it)."""
    a, b, c = _wave_block(2.0), _wave_block(2.0), _wave_block(0.0)
    dt = a.stable_dt(0.9)
    for k in range(300):
        a.step(dt, k * dt)
        c.step(dt, k * dt)
        step_by_phases(b, dt, k * dt)
        assert a.energies() == b.energies()
    assert_same_state(a, b)
    top = a._cmass._sidx
    assert top.size == 40
    assert not np.array_equal(a.velocity[top], c.velocity[top])


def test_broken_top_row_pairs_couple_no_surface_inertia():
    """A load on the top automaton next to x = 8, across which every pair is broken: after
    one step the automata beyond x = 8 have not moved with the surface blend on (the
    linked blend moves them at once)."""
    def right_velocity(cut):
        spec = MCASpec(packing="square", d=1.0, x0=0, x1=16, z0=-8, z1=0, rho=RHO, vp=VP, vs=VS,
                       mass="corrected", surface_blend=4.0)
        s = make_solver(spec, forces=(Force(x=7.5, z=0.0, direction=(1.0, 0.0), magnitude=1e6,
                                            stf=lambda t: 1.0),))
        x = s.position[:, 0]
        if cut:
            pa, pb = s._pa[:s._npairs], s._pb[:s._npairs]
            s._pstate[:s._npairs][(x[pa] < 8.0) != (x[pb] < 8.0)] = BROKEN
        s.step(s.stable_dt(0.9), 0.0)
        return np.abs(s.velocity[x > 8.0]).max()
    assert right_velocity(False) > 0.0
    assert right_velocity(True) == 0.0


def lamb_misfit(packing, nu, surface_blend):
    """The Lamb set-up of tests/physics/test_mca_surface_load.py (23 automata per S
    wavelength, corrected mass with each automaton's Rayleigh blend, extrapolated load):
    :func:`parmca.mca.examples.lamb_half_space_misfit`."""
    from parmca.mca.examples import lamb_half_space_misfit
    return lamb_half_space_misfit(packing, nu, surface_blend=surface_blend)


def test_square_lamb_within_five_percent_with_the_surface_blend():
    """Issue 16's target on the square packing, nu = 0.25: below 5 % at every receiver
    3-10 S wavelengths out (measured 0.026-0.038, overall 0.031; without the surface
    blend 0.041-0.101, overall 0.071: docs/mca-dispersion.md, section 6b)."""
    total, each = lamb_misfit("square", 0.25, SURFACE_MASS_BLEND["square"])
    print(f"square nu 0.25, surface blend: misfit {total:.4f}, per receiver {np.round(each, 4)}")
    assert max(each) < 0.05


@full_only
@pytest.mark.parametrize("packing,nu", [("square", 0.3), ("hex", 0.25), ("hex", 0.3)])
def test_lamb_within_five_percent_with_the_surface_blend(packing, nu):
    """The other three of issue 16's cases (docs/mca-dispersion.md, section 6b: square
    nu 0.3 0.030-0.043, hex 0.039-0.042 and 0.040-0.042)."""
    total, each = lamb_misfit(packing, nu, SURFACE_MASS_BLEND[packing])
    print(f"{packing} nu {nu}, surface blend: misfit {total:.4f}, per receiver {np.round(each, 4)}")
    assert max(each) < 0.05


def test_check_names_the_inertia_and_refuses_a_surface_blend_without_the_corrected_mass():
    """``parmca check`` says which blends the automata take and the surface blend's step
    factor; a surface blend with the lumped mass is a case error naming both keys."""
    from mpi4py import MPI

    from parmca.case import CaseError, load_case
    from parmca.check import check_report
    text = check_report(load_case("lamb-mca-square"), MPI.COMM_SELF)
    assert ("mca inertia      corrected (each automaton's Rayleigh blend of its Poisson's ratio: 0.373 over the "
            "medium's materials; surface blend 2 on a free top's top row, step x0.884)") in text
    assert "mca inertia      lumped" in check_report(load_case("lamb-mca-square", ["mca.mass=lumped",
                                                                              "mca.surface_blend=0"]), MPI.COMM_SELF)
    with pytest.raises(CaseError, match=r"mca.surface_blend = 2 needs mca.mass = 'corrected'"):
        load_case("lamb-mca-square", ["mca.mass=lumped"])
