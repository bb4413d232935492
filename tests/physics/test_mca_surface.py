"""Free-surface correction of the MCA model (``MCASpec(surface_correction=True)``).

Reference: plane-strain linear elasticity. A uniform strain that leaves the top
surface traction-free, ``eps = e (x x - kappa z z)`` with ``kappa = lambda/(lambda+2G)``,
has the uniform stress ``sigma_xx = 4 G (lambda + G)/(lambda + 2G) e``,
``sigma_zz = sigma_xz = 0``, ``sigma_yy = lambda tr eps``, ``sigma_mean = K tr eps``. With
the correction (parmca/mca/surface.py) the top-row automata report exactly this
averaged stress and mean stress on both packings; without it they do not (control).
The correction leaves the bulk untouched (patch test with the flag on) and keeps the
model conservative (energy test with the flag on, plus a symmetric stiffness).
"""
import numpy as np
import pytest

from parmca.mca import MCASpec
from parmca.mca.records import LINKED
from parmca.mca.surface import neighbour_site
from parmca.mca.testing import make_solver
from tests.mca_oracles import hooke_plane_strain, impose_displacement, stiffness_matrix

RHO, VS = 2000.0, 1000.0


def vp_for(nu):
    return VS * np.sqrt((2 - 2 * nu) / (1 - 2 * nu))


def free_face_state(packing, nu, corr, face="top", forces=True, **strength):
    """The block of 12 x 12 automata (``strength``: further :class:`MCASpec` settings)
    under the uniform strain that leaves its ``face`` (``"top"`` or the vertical
    ``"side"``s) unloaded, after one kinematic update and, if ``forces``, the forces: the
    solver, the continuum stress (xx, zz, xz, yy), the mean stress and the automata of
    that face away from the faces the strain loads."""
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=12, z0=-12, z1=0, rho=RHO, vp=vp_for(nu), vs=VS,
                   surface_correction=corr, **strength)
    s = make_solver(spec)
    G, K = RHO * VS ** 2, RHO * (vp_for(nu) ** 2 - 4 / 3 * VS ** 2)
    lam = K - 2 * G / 3
    e = 3e-9
    kap = lam / (lam + 2 * G)
    eps = np.diag([e, -kap * e]) if face == "top" else np.diag([-kap * e, e])
    impose_displacement(s, s.position.copy() @ eps.T)
    if forces:
        s.compute_forces(0.0)
    ref = hooke_plane_strain((eps[0, 0], eps[1, 1], 0.0), G, K)
    col = s.gid // s.nrows
    row = s.gid % s.nrows
    if face == "top":
        sel = (row == 0) & (col >= 2) & (col <= s.ncols - 3)
    else:
        sel = ((col == 0) | (col == s.ncols - 1)) & (row >= 2) & (row <= s.nrows - 3)
    return s, ref, K * np.trace(eps), sel


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("nu", [0.1, 0.25, 0.4])
def test_traction_free_state_top_row_stress(packing, nu):
    s, ref, mean, top = free_face_state(packing, nu, True)
    assert top.sum() >= 8
    assert abs(ref[1]) < 1e-9 * abs(ref[0])
    err = np.abs(s.stress[top] - ref).max() / np.abs(ref).max()
    assert err < 1e-6, f"{packing} nu={nu}: top-row stress error {err:.2e}"
    assert np.allclose(s.mean_stress[top], mean, rtol=1e-6, atol=0)
    # the state is an equilibrium of the top row: no net force
    assert np.abs(s.force[top]).max() < 1e-6 * np.abs(ref).max()


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("strength", ["plastic", "breakable"])
def test_strength_criteria_read_the_traction_free_stress(packing, strength):
    """The averaged stress the strength criteria read (the stress update's, before the
    next forces), for automata that can yield or break (far below their strength): the
    continuum's traction-free stress in the top row, as in the elastic test above (the
    hexagonal rows' in-plane share included: the rows keep their membrane springs; with
    plain springs there, as before, ``sigma_xx`` came out 5/6 of it)."""
    kw = dict(yield_stress=1e30) if strength == "plastic" else dict(sigma_c=1e30, sigma_t=1e29)
    s, ref, _, top = free_face_state(packing, 0.25, True, forces=False, **kw)
    assert s._plastic or s._fracture
    err = np.abs(s.stress[top] - ref).max() / np.abs(ref).max()
    assert err < 1e-6, f"{packing}, {strength}: top-row stress error {err:.2e}"


def criterion(sig, ratio):
    """The Drucker-Prager value ``0.5 (a+1) sigma_int + 1.5 (a-1) sigma_mean`` of the
    continuum stress (xx, zz, xz, yy), ``a = sigma_c / sigma_t`` (parmca/mca/pair_kernels.py)."""
    sxx, szz, sxz, syy = sig
    m = (sxx + szz + syy) / 3.0
    sint = np.sqrt(1.5 * ((sxx - m) ** 2 + (szz - m) ** 2 + (syy - m) ** 2 + 2.0 * sxz ** 2))
    return 0.5 * (ratio + 1.0) * sint + 1.5 * (ratio - 1.0) * m


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("nu", [0.1, 0.25, 0.4])
def test_traction_free_state_side_columns_stress(packing, nu):
    """The free vertical sides under the uniform strain that leaves them unloaded, ``eps = e
    (z z - kappa x x)``: the side columns' automata (away from the top and bottom rows)
    report the continuum's stress and feel no net force. On the hexagonal packing every
    other row's end automaton lacks half its slots and needs ``alpha = 2``; capped at 1.2,
    as before 2026-12-25, it was pulled out by 0.02 of one contact's force and its averaged
    stress was off by 0.4 of ``sigma_zz`` (parmca/mca/surface.py)."""
    s, ref, mean, side = free_face_state(packing, nu, True, face="side")
    assert side.sum() >= 12 and abs(ref[0]) < 1e-9 * abs(ref[1])
    err = np.abs(s.stress[side] - ref).max() / np.abs(ref).max()
    assert err < 1e-6, f"{packing} nu={nu}: side-column stress error {err:.2e}"
    assert np.allclose(s.mean_stress[side], mean, rtol=1e-6, atol=0)
    # an equilibrium: no net force (scale: one contact's force, sigma S)
    assert np.abs(s.force[side]).max() < 1e-6 * np.abs(ref).max() * s.geo.contact


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("nu", [0.1, 0.25, 0.4])
@pytest.mark.parametrize("face", ["top", "side"])
def test_surface_rows_break_at_the_continuum_strength(packing, nu, face):
    """Breakable automata under the uniform tension that leaves the top (a side) unloaded
    break their pairs where the continuum's stress reaches the strength: none at 0.99 of
    that strain, all at 1.01, the pairs at the free face as the bulk. (At the hexagonal
    free sides, with ``alpha`` capped at 1.2 as before 2026-12-25: 12 of 25 unbroken at
    1.01, 8 broken at 0.99 for nu = 0.4.)

    The criterion reads each pair's stress (its normal and shear) and the averaged
    stress of its two automata. Along a hexagonal surface row the pairs carry, besides
    their own stress, the in-plane force of the row's missing slots (a spring stiffer
    by the membrane factor, parmca/mca/surface.py), and the criterion must read their
    own share only. Before, with strength criteria the rows kept plain springs while the
    averaged stress still divided by the stiffened rows' share: the top row reported
    ``sigma_xx`` 5/6 of the continuum's and ``sigma_yy`` 5/3 of it at nu = 1/4, its
    pairs broke at 0.99 of the strength, and under impact-mca's Rayleigh wave the
    surface's peak criterion came out 16% above the grid's (docs/zones.md)."""
    G, K = RHO * VS ** 2, RHO * (vp_for(nu) ** 2 - 4 / 3 * VS ** 2)
    lam = K - 2 * G / 3
    ratio = 10.0
    sigma_c = 5.0e4
    kap = lam / (lam + 2 * G)
    # the tension along the face that leaves it unloaded
    unit = np.diag([1.0, -kap]) if face == "top" else np.diag([-kap, 1.0])
    e_crit = sigma_c / criterion(hooke_plane_strain((unit[0, 0], unit[1, 1], 0.0), G, K), ratio)
    for factor, broken in ((0.99, False), (1.01, True)):
        spec = MCASpec(packing=packing, d=1.0, x0=0, x1=12, z0=-12, z1=0, rho=RHO, vp=vp_for(nu), vs=VS,
                       surface_correction=True, sigma_c=sigma_c, sigma_t=sigma_c / ratio)
        s = make_solver(spec)
        impose_displacement(s, s.position.copy() @ (factor * e_crit * unit).T)
        n = s._npairs
        col = s._gid[:s.n_tot] // s.nrows
        row = s._gid[:s.n_tot] % s.nrows
        ca, cb, ra, rb = col[s._pa[:n]], col[s._pb[:n]], row[s._pa[:n]], row[s._pb[:n]]
        if face == "side":  # the same with rows and columns swapped
            ca, cb, ra, rb, nside = ra, rb, ca, cb, s.nrows
        else:
            nside = s.ncols
        # away from the faces across the tension, which it loads
        inner = (np.minimum(ca, cb) >= 2) & (np.maximum(ca, cb) <= nside - 3)
        top = inner & (np.minimum(ra, rb) == 0)
        assert top.sum() >= 6 and (inner & ~top).sum() > 100
        got = s._pstate[:n][inner] != LINKED
        assert (got == broken).all(), (f"{packing} nu={nu} at {factor} of the strength: "
                                       f"{got.sum()} of {inner.sum()} pairs broken, "
                                       f"{(s._pstate[:n][top] != LINKED).sum()} of {top.sum()} at the {face}")


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_uncorrected_top_row_is_off(packing):
    """Control: the plain pair sums miss the traction-free stress of the top row."""
    s, ref, mean, top = free_face_state(packing, 0.1, False)
    err = np.abs(s.stress[top] - ref).max() / np.abs(ref).max()
    assert err > 0.05


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_missing_slots_match_initial_pairs(packing):
    """The lattice slots of surface.py are the initial linked pairs."""
    s = make_solver(MCASpec(packing=packing, d=1.0, x0=0, x1=7, z0=-7, z1=0, rho=RHO, vp=vp_for(0.25), vs=VS))
    linked = np.zeros(s.n_own, int)
    for i in range(s.n_own):
        for e in range(s._ptr[i], s._ptr[i + 1]):
            c = s._ent[e]
            linked[i] += s._pstate[c if c >= 0 else -c - 1] == 1
    col, row = s.gid // s.nrows, s.gid % s.nrows
    cnt = np.zeros(s.n_own, int)
    for sl in range(s.geo.coordination):
        c2, r2 = neighbour_site(packing, col, row, np.full(col.size, sl))
        cnt += (c2 >= 0) & (c2 < s.ncols) & (r2 >= 0) & (r2 < s.nrows)
    assert np.array_equal(cnt, linked)


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_patch_with_correction(packing):
    spec = MCASpec(packing=packing, d=0.5, x0=0, x1=6, z0=-6, z1=0, rho=RHO, vp=vp_for(0.3), vs=VS,
                   surface_correction=True)
    s = make_solver(spec)
    eps = np.array([[4e-9, 1.5e-9], [1.5e-9, -2.5e-9]])
    impose_displacement(s, s.position.copy() @ eps.T)
    s.compute_forces(0.0)
    G, K = RHO * VS ** 2, RHO * (vp_for(0.3) ** 2 - 4 / 3 * VS ** 2)
    ref = hooke_plane_strain((eps[0, 0], eps[1, 1], eps[0, 1]), G, K)
    x, z = s.position[:, 0], s.position[:, 1]
    m = (x > 1.25) & (x < 4.75) & (z > -4.75) & (z < -1.25)
    assert np.abs(s.stress[m] - ref).max() / np.abs(ref).max() < 1e-6
    assert s._sidx.size > 0


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("breakable", [False, True])
def test_energy_conserved_with_correction(packing, breakable):
    """Also on the strength criteria's path (breakable, strong enough not to break),
    whose hexagonal surface rows keep the stiffer membrane springs."""
    strength = dict(sigma_c=1e30, sigma_t=1e29) if breakable else {}
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=16, z0=-16, z1=0, rho=RHO, vp=1.8 * VS, vs=VS,
                   surface_correction=True, **strength)
    s = make_solver(spec)
    rng = np.random.default_rng(1)
    s.velocity[:] = rng.normal(0, 1e-3, (s.n_own, 2))
    s.omega[:] = rng.normal(0, 1e-3, s.n_own)
    dt = s.stable_dt(courant=0.9)
    E = []
    for n in range(2000):
        s.step(dt, n * dt)
        E.append(s.energies()["total"])
    E = np.array(E)
    assert s.energies()["elastic"] > 0.2 * E[0]
    assert np.abs(E - E[0]).max() / E[0] < 1e-3


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("ratio", [1.45, 3.2, 6.0])
def test_correction_conservative_and_within_dt_rule(packing, ratio):
    spec = MCASpec(packing=packing, d=1.0, x0=0, x1=8, z0=-8, z1=0, rho=RHO, vp=ratio * VS, vs=VS,
                   surface_correction=True)
    Kmat, M, s = stiffness_matrix(spec)
    A = Kmat / np.sqrt(M)[:, None] / np.sqrt(M)[None, :]
    assert np.abs(A - A.T).max() < 1e-6 * np.abs(A).max()
    w = np.linalg.eigvalsh(0.5 * (A + A.T))
    assert w.min() > -1e-6 * w.max()
    assert s.stable_dt(courant=1.0) <= 2.0 / np.sqrt(w.max())


def cut_force(s, c, axis=0):
    """Force along ``axis`` that the automata beyond the line ``x = c`` (``axis`` 0) or
    ``z = c`` (1) exert on those before it, summed over the pairs that cross it (tension
    positive)."""
    n = s._npairs
    a, b = s._pa[:n], s._pb[:n]
    p = np.concatenate([s.position[:, axis], s._kin[s.n_own:, axis]])
    cross = (p[a] < c) != (p[b] < c)
    sign = np.where(p[a] < c, 1.0, -1.0)  # force on the end before the line: +pair force on a
    nx, nz = s._pn[:n, 0], s._pn[:n, 1]
    f = s._psig[:n] * nx - s._ptau[:n] * nz if axis == 0 else s._psig[:n] * nz + s._ptau[:n] * nx
    return float((sign * s.geo.contact * f)[cross].sum())


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("nu", [0.1, 0.25, 0.4])
def test_side_columns_carry_the_full_vertical_force(packing, nu):
    """The force through a horizontal cut between two rows of a block with free vertical
    sides, in the state that leaves the sides unloaded, is ``sigma_zz`` times the block's
    width: on the hexagonal packing the end pairs of each gap, stiffer by ``f_n`` and
    ``f_t`` (parmca/mca/surface.py, "The vertical free sides of the hexagonal packing"),
    carry the quarter automaton that each side's ``2N - 1`` slanted pairs miss (before
    2026-12-25, with the side's volumetric and stress terms but plain end pairs, the
    width less ``d/2``: 0.958 of the force at 12 automata). Control at nu = 1/4 without
    the correction: 0.957 (the same quarter automata and the uncorrected volumetric
    term of the ends)."""
    s, ref, mean, side = free_face_state(packing, nu, True, face="side")
    width = s.spec.x1 - s.spec.x0
    zc = s.spec.z1 - 3.2 * s.geo.row_spacing  # between two rows, away from the top and bottom
    got = cut_force(s, zc, axis=1) / (ref[1] * width)
    assert abs(got - 1.0) < 1e-6, f"{packing} nu={nu}: {got:.12f}"
    if nu == 0.25 and packing == "hex":
        s, ref, mean, side = free_face_state(packing, nu, False, face="side")
        got = cut_force(s, zc, axis=1) / (ref[1] * width)
        assert got < 1.0 - 0.4 * s.spec.d / width, f"uncorrected hex: {got:.12f}"


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("nu", [0.1, 0.25, 0.4])
def test_surface_rows_carry_the_membrane_force(packing, nu):
    """The force through a vertical cut of a free layer in the traction-free state is
    sigma_xx times the layer's thickness (rows x row spacing): with the correction the
    two free rows carry a full row's in-plane force each. The tolerance is the
    round-off of the strain increments (3e-9 strains on unit lengths).

    Controls at nu = 1/4, without the correction: the hexagonal packing lacks exactly
    1/6 of a row at each free face (the in-plane force of its two missing slots; its
    volumetric factor is 1 there, so that is all); the square packing's plain
    volumetric sum overcounts (theta = e_xx + e_zz/2) and its free rows are too stiff.
    """
    s, ref, mean, top = free_face_state(packing, nu, True)
    thickness = s.nrows * s.geo.row_spacing
    xc = 0.5 * (s.spec.x0 + s.spec.x1) + 0.1
    got = cut_force(s, xc) / (ref[0] * thickness)
    assert abs(got - 1.0) < 1e-6, f"{packing} nu={nu}: {got:.12f}"
    if nu == 0.25:
        s, ref, mean, top = free_face_state(packing, nu, False)
        got = cut_force(s, xc) / (ref[0] * thickness)
        if packing == "hex":
            deficit = 2 * s.geo.row_spacing / 6.0 / thickness
            assert abs(got - (1.0 - deficit)) < 1e-6, f"uncorrected hex: {got:.12f}"
        else:
            assert got > 1.0 + 1e-3, f"uncorrected square: {got:.12f}"
