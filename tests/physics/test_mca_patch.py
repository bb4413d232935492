"""Patch test of the many-body MCA model: a homogeneous strain gives Hooke's law.

Reference: linear isotropic elasticity in plane strain,
``sigma = lambda tr(eps) I + 2 G eps``, ``sigma_yy = lambda tr(eps)`` (out of plane);
physics.md section 3 ([derived]: exact for both packings with D = 1 - 2G/(3K) and the
mean stress solved in the same step).
"""
import numpy as np
import pytest

from parmca.mca import MCASpec
from parmca.mca.testing import make_solver
from tests.mca_oracles import hooke_plane_strain, impose_displacement

RHO, VS = 2000.0, 1000.0


def vp_for(nu):
    return VS * np.sqrt((2 - 2 * nu) / (1 - 2 * nu))


def interior(s, margin=2.5):
    x, z = s.position[:, 0], s.position[:, 1]
    sp = s.spec
    return ((x > sp.x0 + margin * sp.d) & (x < sp.x1 - margin * sp.d)
            & (z > sp.z0 + margin * sp.d) & (z < sp.z1 - margin * sp.d))


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("nu", [0.1, 0.25, 0.4])
@pytest.mark.parametrize("spin", [0.0, 3e-9])
def test_homogeneous_strain_gives_hooke(packing, nu, spin):
    spec = MCASpec(packing=packing, d=0.5, x0=0, x1=6, z0=-6, z1=0, rho=RHO, vp=vp_for(nu), vs=VS)
    s = make_solver(spec)
    eps = np.array([[4e-9, 1.5e-9], [1.5e-9, -2.5e-9]])
    W = np.array([[0.0, -spin], [spin, 0.0]])
    x = s.position.copy()
    impose_displacement(s, x @ (eps + W).T, phi=np.full(s.n_own, spin))
    s.compute_forces(0.0)
    G, K = RHO * VS ** 2, RHO * (vp_for(nu) ** 2 - 4 / 3 * VS ** 2)
    ref = hooke_plane_strain((eps[0, 0], eps[1, 1], eps[0, 1]), G, K)
    m = interior(s)
    assert m.sum() >= 40
    err = np.abs(s.stress[m] - ref).max() / np.abs(ref).max()
    # finite-strain terms are O(eps) = 1e-8 relative
    assert err < 1e-6, f"{packing} nu={nu}: max relative stress error {err:.2e}"
    # mean stress is the 3D mean stress K tr(eps)
    assert np.allclose(s.mean_stress[m], K * (eps[0, 0] + eps[1, 1]), rtol=1e-6, atol=0)
    # uniform stress: no net force or torque on interior automata
    scale = np.abs(ref).max() * spec.d
    assert np.abs(s.force[m]).max() < 1e-6 * scale
    assert np.abs(s.torque[m]).max() < 1e-6 * scale * spec.d


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_pair_only_model_fails_patch(packing):
    """Control: with D forced to 0 (pair springs only) the same strain does NOT give
    Hooke's law at nu = 0.25, so the test above is sensitive to the many-body term."""
    nu = 0.25
    spec = MCASpec(packing=packing, d=0.5, x0=0, x1=6, z0=-6, z1=0, rho=RHO, vp=vp_for(nu), vs=VS)
    s = make_solver(spec)
    s._mat[:, 2] = 0.0
    eps = np.array([[4e-9, 0.0], [0.0, 0.0]])
    impose_displacement(s, s.position.copy() @ eps.T)
    s.compute_forces(0.0)
    G, K = RHO * VS ** 2, RHO * (vp_for(nu) ** 2 - 4 / 3 * VS ** 2)
    ref = hooke_plane_strain((4e-9, 0, 0), G, K)
    m = interior(s)
    assert np.abs(s.stress[m] - ref).max() / np.abs(ref).max() > 0.1


def test_spec_rejects_poisson_ratio_out_of_range():
    with pytest.raises(ValueError, match="vp/vs"):
        MCASpec(vp=1.2, vs=1.0)
    with pytest.raises(ValueError, match="packing"):
        MCASpec(packing="triangle")
    with pytest.raises(ValueError, match="x1 - x0"):
        MCASpec(d=0.3, x0=0, x1=1.0)
    with pytest.raises(ValueError, match="boundaries"):
        MCASpec(boundaries={"top": "sticky"})
