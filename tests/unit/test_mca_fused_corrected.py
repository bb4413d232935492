"""The fused corrected-mass step's neighbour list (parmca/mca/inertia.py).

Reference: the phase API of :class:`parmca.mca.MCASolver` (compute_forces,
advance_velocity, advance_position, update_internal), whose results the fused step must
give to the bit, and the pair states it reads.
"""
import numpy as np
import pytest

from parmca.loads import Force
from parmca.mca import MCASpec
from parmca.mca.kernels import BROKEN, LINKED
from parmca.mca.testing import make_solver
from parmca.sources import RickerSource
from tests.mca_oracles import assert_same_state, step_by_phases


def _layered(kind):
    """A corrected hex block with two densities (the pairs' masses differ across the
    layer: the non-uniform branch of the fused step), absorbing sides, a fixed bottom,
    a prescribed group, a surface load and an extra force."""
    rho = (lambda x, z: np.where(z < -6.0, 2600.0, 2000.0)) if kind == "layered" else 2000.0
    spec = MCASpec(packing="hex", d=1.0, x0=0.0, x1=24.0, z0=-12.0, z1=0.0, rho=rho, vp=1732.0508, vs=1000.0,
                   boundaries={"left": "absorbing", "right": "absorbing", "bottom": "fixed"},
                   absorbing_width=4.0, mass="corrected")
    src = Force(x=9.25, z=0.0, width=3.0, direction=(0.3, -1.0), magnitude=1e6,
                stf=RickerSource(f0=1000.0 / 8.0, t0=0.012))
    s = make_solver(spec, forces=(src,))
    s.set_prescribed_velocity(lambda x, z: (x > 16.0) & (x < 19.0) & (z > -2.0), (0.0, -1e-3))
    ex = s.enable_extra_force()
    ex[:, 0] = 1e3 * np.sin(s.position[:, 0])
    return s


@pytest.mark.parametrize("kind", ["layered", "uniform"])
def test_fused_corrected_step_is_the_phases_with_masses_groups_and_broken_pairs(kind):
    """MCASolver.step (the fused corrected step over the linked-neighbour list) gives
    the phases' results to the bit, also when pairs break between fused steps through the
    phase path (the list must drop the broken pairs: a step through the phases is what
    follows any change of the pair states in a run)."""
    a, b = _layered(kind), _layered(kind)
    assert a._cmass is not None and a._cmass._buffers(a)[5] == (kind == "uniform")
    dt = a.stable_dt(0.9)
    for k in range(120):
        if k == 60:
            # break the pairs across x = 12 in both, then one step through the phases
            for s in (a, b):
                x = s.position[:, 0]
                pa, pb = s._pa[:s._npairs], s._pb[:s._npairs]
                s._pstate[:s._npairs][(x[pa] < 12.0) != (x[pb] < 12.0)] = BROKEN
                s._sums_valid = False
        a.step(dt, k * dt)
        step_by_phases(b, dt, k * dt)
        assert a.energies() == b.energies()
    assert np.abs(a.velocity).max() > 0
    assert_same_state(a, b)
    # the fused step's list holds exactly the linked pairs' neighbours, in CSR order
    lptr, lnb = a._cmass._links(a)
    want = []
    for i in range(a.n_own):
        c = a._ent[a._ptr[i]:a._ptr[i + 1]]
        p = np.where(c >= 0, c, -c - 1)
        o = np.where(c >= 0, a._pb[p], a._pa[p])
        want.append(o[a._pstate[p] == LINKED])
        assert np.array_equal(lnb[lptr[i]:lptr[i + 1]], want[-1])
    assert sum(w.size for w in want) < a._ent.size  # some pairs are broken


@pytest.mark.parametrize("mass", ["lumped", "corrected"])
@pytest.mark.parametrize("packing", ["square", "hex"])
def test_fused_step_in_an_absorbing_strip_is_the_phases(packing, mass):
    """With an absorbing strip (:attr:`MCASpec.strip`, the grid's Cerjan factors) the
    fused step damps the velocities in its pass and the elastic walk the pair stresses
    before its sums: the results to the bit of the phases with the pair stresses
    multiplied after an undamped walk and the forces summed afresh from them at every
    step (what the solver did before the factors went into the kernels)."""
    def strip(x, z):
        return np.where(x < 6.0, 1.0 - 0.02 * (6.0 - x) / 6.0, 1.0)

    def solver():
        spec = MCASpec(packing=packing, d=1.0, x0=0.0, x1=24.0, z0=-12.0, z1=0.0, rho=2000.0, vp=1732.0508,
                       vs=1000.0, boundaries={"left": "absorbing", "bottom": "fixed"}, absorbing_width=6.0,
                       strip=strip, mass=mass)
        src = Force(x=4.25, z=0.0, width=3.0, direction=(0.3, -1.0), magnitude=1e6,
                    stf=RickerSource(f0=1000.0 / 8.0, t0=0.012))
        return make_solver(spec, forces=(src,))

    a, b = solver(), solver()
    assert a._strip_auts is not None and a._strip_auts[0].size > 0
    p, f = b._strip_pairs
    dt = a.stable_dt(0.9)
    for k in range(80):
        a.step(dt, k * dt)
        b._sums_valid = False
        b.compute_forces(k * dt)
        b.advance_velocity(dt)
        b.advance_position(dt)
        # the reference multiplies the stored pair stresses after an undamped walk
        b._strip_pfac = np.ones(0)
        b.update_internal(dt)
        b._psig[p] *= f
        b._ptau[p] *= f
        assert a.energies() == b.energies()
    assert np.abs(a.velocity).max() > 0
    for x, y in ((a._kin, b._kin), (a._st5, b._st5), (a._psig, b._psig), (a._ptau, b._ptau)):
        assert np.array_equal(x[:a.n_own], y[:b.n_own])
