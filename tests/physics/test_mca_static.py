"""Uniaxial stress of an MCA block recovers Young's modulus and Poisson ratio.

Reference: plane-strain uniaxial stress sigma_xx = s, sigma_zz = 0 gives
``eps_xx = s (1 - nu^2)/E``, ``eps_zz = -s nu (1 + nu)/E``. The static problem is solved
directly with the solver's linearised stiffness (K u = f), the left column held in x,
one automaton held in z, a uniform traction on the right column; strains are fitted to
the displacements of the central part of the block.

Two readings are checked:

* constitutive (2% on E and nu): the interior strains together with the interior
  averaged stresses (sigma_zz is not exactly 0 there, the free surfaces carry a layer of
  automata with missing pairs);
* apparent block values from the applied traction (2% on E, 0.01 absolute on nu). The
  surface layer of the plain model (``surface_correction=False``) makes the apparent nu
  of a 14 x 14 hex block 0.0915 / 0.294 for nu = 0.1 / 0.3 (0.0949 / 0.2966 at 22 x 22:
  it is a surface effect, decaying like 1/size); the square block gives 0.0983 / 0.2983.
  With the free-surface correction (the default) both packings give 0.0979 / 0.296-0.2965
  and E within 0.2-0.9%.
"""
import numpy as np
import pytest

from parmca.mca import MCASpec
from tests.mca_oracles import stiffness_matrix

RHO, VS = 2000.0, 1000.0


@pytest.mark.parametrize("surface_correction", [True, False])
@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("nu", [0.1, 0.3])
def test_uniaxial_stress_recovers_E_nu(packing, nu, surface_correction):
    vp = VS * np.sqrt((2 - 2 * nu) / (1 - 2 * nu))
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=14, z0=-14, z1=0, rho=RHO, vp=vp, vs=VS,
                   surface_correction=surface_correction)
    Kmat, M, s = stiffness_matrix(spec)
    n = s.n_own
    x0 = s.position.copy()
    col = np.floor((x0[:, 0] - spec.x0) / spec.d).astype(int)
    traction = 1.0e3
    f = np.zeros((n, 3))
    right = col == spec.ncols - 1
    height = spec.nrows * s.geo.row_spacing
    f[right, 0] = traction * height / right.sum()
    fixed = np.zeros((n, 3), bool)
    fixed[col == 0, 0] = True
    fixed[np.argmin(np.abs(x0[:, 1] - x0[:, 1].mean()) + 10 * (col != 0)), 1] = True
    free = ~fixed.ravel()
    u = np.zeros(3 * n)
    # The square lattice has a zero-energy mode of alternating spins (neighbours turning
    # oppositely at no strain) that these supports do not hold; with no applied torque its
    # amplitude is arbitrary and moves no centre, so take the minimum-norm solution.
    Kf = Kmat[np.ix_(free, free)]
    u[free] = np.linalg.lstsq(Kf, f.ravel()[free], rcond=1e-9)[0]
    assert np.allclose(Kf @ u[free], f.ravel()[free], rtol=0, atol=1e-6 * np.abs(f).max())
    u = u.reshape(n, 3)
    sel = (np.abs(x0[:, 0] - 7) < 3) & (np.abs(x0[:, 1] + 7) < 3)
    X = np.column_stack([x0[sel], np.ones(sel.sum())])
    cx = np.linalg.lstsq(X, u[sel, 0], rcond=None)[0]
    cz = np.linalg.lstsq(X, u[sel, 1], rcond=None)[0]
    exx, ezz = cx[0], cz[1]
    E_plane = traction / exx
    nu_plane = -ezz / exx
    nu_m = nu_plane / (1 + nu_plane)
    E_m = E_plane * (1 - nu_m ** 2)
    E = 2 * RHO * VS ** 2 * (1 + nu)
    assert abs(E_m / E - 1) < 0.02, f"apparent E {E_m:.4g} vs {E:.4g}"
    assert abs(nu_m - nu) < 0.01, f"apparent nu {nu_m:.4f} vs {nu}"
    # constitutive reading: plane-strain compliance from interior stress and strain
    s.velocity[:] = u[:, 0:2] / 1e-6
    s.omega[:] = u[:, 2] / 1e-6
    s.advance_position(1e-6)
    s.update_internal(1e-6)
    s.compute_forces(0.0)
    sxx, szz = s.stress[sel, 0].mean(), s.stress[sel, 1].mean()
    # exx = (sxx - nu' szz)/E', ezz = (szz - nu' sxx)/E'
    A = np.array([[sxx, -szz], [szz, -sxx]])
    inv_E, nu_over_E = np.linalg.solve(A, [exx, ezz])
    nu_p = nu_over_E / inv_E
    nu_c = nu_p / (1 + nu_p)
    E_c = (1 - nu_c ** 2) / inv_E
    assert abs(E_c / E - 1) < 0.02, f"constitutive E {E_c:.4g} vs {E:.4g}"
    assert abs(nu_c / nu - 1) < 0.02, f"constitutive nu {nu_c:.4f} vs {nu}"
