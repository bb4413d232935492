"""Energy and momentum of a closed elastic MCA block; the stable time-step rule.

Reference: a linear conservative system integrated by leapfrog conserves
``1/2 v(n-1/2) M v(n+1/2) + W(x_n)`` exactly (up to round-off and the geometric
nonlinearity of the pairs); momentum is conserved to round-off by Newton's third law
(sigma_ij = sigma_ji, tau_ij = tau_ji) with free boundaries.
"""
import numpy as np
import pytest

from parmca.mca import MCASpec
from parmca.mca.testing import make_solver
from tests.mca_oracles import stiffness_matrix

RHO, VS = 2000.0, 1000.0


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_energy_and_momentum_conserved(packing):
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=16, z0=-16, z1=0, rho=RHO, vp=1.8 * VS, vs=VS)
    s = make_solver(spec)
    rng = np.random.default_rng(1)
    s.velocity[:] = rng.normal(0, 1e-3, (s.n_own, 2))
    s.omega[:] = rng.normal(0, 1e-3, s.n_own)
    dt = s.stable_dt(courant=0.9)
    p0 = s.momentum().copy()
    E = []
    t = 0.0
    for n in range(2000):
        s.step(dt, t)
        t += dt
        e = s.energies()
        E.append(e["total"])
        if n == 0:
            e0 = e
    E = np.array(E)
    assert e0["elastic"] == 0.0 and e0["rotational"] > 0
    assert s.energies()["elastic"] > 0.2 * E[0]     # energy really exchanged
    drift = np.abs(E - E[0]).max() / E[0]
    assert drift < 1e-3, f"energy drift {drift:.2e}"
    p1 = s.momentum()
    pscale = (s.mass * np.abs(s.velocity).sum(axis=1)).sum()
    assert np.abs(p1 - p0).max() < 1e-12 * pscale


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("ratio", [1.45, 1.8, 3.2, 6.0])
def test_stable_dt_rule_bounds_eigenvalues(packing, ratio):
    """The rule's dt is below 2/omega_max of the linearised operator (8 x 8 block)."""
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=8, z0=-8, z1=0, rho=RHO, vp=ratio * VS, vs=VS)
    Kmat, M, s = stiffness_matrix(spec)
    A = Kmat / np.sqrt(M)[:, None] / np.sqrt(M)[None, :]
    assert np.abs(A - A.T).max() < 1e-6 * np.abs(A).max()      # conservative model
    w = np.linalg.eigvalsh(0.5 * (A + A.T))
    assert w.min() > -1e-6 * w.max()                             # positive semi-definite
    dt_crit = 2.0 / np.sqrt(w.max())
    assert s.stable_dt(courant=1.0) <= dt_crit


def test_unstable_beyond_rule():
    """Control: 30% above the critical step of the rotational mode the block blows up."""
    spec = MCASpec(packing="square", d=1.0, x0=0, x1=10, z0=-10, z1=0, rho=RHO, vp=1.8 * VS, vs=VS)
    s = make_solver(spec)
    s.omega[:] = np.random.default_rng(2).normal(0, 1e-3, s.n_own)
    dt = 1.3 * 2.0 / np.sqrt(24.0 * VS ** 2)
    with pytest.raises(FloatingPointError):
        for n in range(400):
            s.step(dt, n * dt)
            if not np.isfinite(s.omega).all() or np.abs(s.omega).max() > 1e3:
                raise FloatingPointError("blew up")
