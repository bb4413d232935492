"""Dispersion analysis of the Wilkins grid from its own kernels: bulk waves, the
Rayleigh wave and the stability limit, lumped and corrected mass.

Reference: the continuum speeds ``c_p``, ``c_s`` and the Rayleigh speed
:func:`parmca.reference.rayleigh_speed`; the method is the usual von Neumann / Bloch
analysis (e.g. Marfurt 1984, Geophysics 49, 533; Krenk 2001, CMAME 191, 975).

Method: the element stiffness ``K_e`` (8 x 8) of one square zone is read off the
kernels (unit node velocities over a tiny ``dt`` from rest, so stress and hourglass
force are ``dt`` times the linear response; viscous hourglass off).  Then

* bulk waves: the 2x2 symbol ``K(k)`` of the infinite grid; ``omega^2`` the eigenvalues
  of ``(1 + alpha B(k)) K(k) / (rho h^2)``, ``B = 1 - (2 + cos k_x h)(2 + cos k_z h) / 9``
  the symbol of ``M_L^-1 (M_L - M_C)``, and leapfrog ``omega_n = (2/dt) asin(omega dt/2)``;
* the Rayleigh wave: a column of zones, Bloch-periodic along x with ``k_x``, free at the
  top and fixed 4 wavelengths down; its lowest mode, with the lumped mass or the
  corrected inverse ``M_L^-1 + alpha M_L^-1 (M_L - M_C) M_L^-1`` of that column.

Measured (courant 0.5, Poisson solid): bulk S waves are isotropic to 0.01% and
``alpha = (1 - C_s^2)/2 = 0.46`` removes their (k h)^2 error; P waves are anisotropic
(at 20 zones per wavelength -0.31% along the axes, -0.58% at 45 degrees, lumped), which
no scalar blend removes.  The Rayleigh wave's phase error at 20 zones per Rayleigh
wavelength is -0.246% lumped and -0.005%, +0.019%, +0.195% at alpha 0.25, 0.275, 0.46:
its optimal blend is 0.25-0.275 (the Lamb misfit's, tests/physics/test_grid_lamb.py),
and there the error falls at fourth order.  The largest ``omega dx / c_p`` over the
Brillouin zone is ``2 sqrt(1 + 2 alpha / 3)``: the stability limit of
:attr:`parmca.grid.GridSpec.courant_limit`.
"""
import numpy as np
import pytest

from parmca.grid import GridSolver, GridSpec, serial_strip
from parmca.reference import rayleigh_speed

RHO, VS = 2000.0, 1000.0
VP = VS * np.sqrt(3.0)
CR = rayleigh_speed(VP, VS)
COURANT = 0.5
ME = np.array([[4, 2, 1, 2], [2, 4, 2, 1], [1, 2, 4, 2], [2, 1, 2, 4]]) / 36.0


def element_stiffness(hourglass_stiffness=1.0):
    """``K_e`` (8 x 8, dofs (x, z) of corners n0..n3) of a unit square zone, from the kernels."""
    spec = GridSpec(nx=4, nz=2, dx=1.0, rho=RHO, vp=VP, vs=VS, hourglass=0.0, absorbing_width=0,
                    hourglass_stiffness=hourglass_stiffness,
                    boundaries={s: "free" for s in ("left", "right", "bottom", "top")})
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    ke = np.zeros((8, 8))
    eps = 1e-7
    for a, (i, k) in enumerate(corners):
        for c in range(2):
            s = GridSolver(spec, serial_strip(spec))
            s.node_velocity[s.local_node_index(i), k, c] = 1.0
            s.update_internal(eps)
            f0, f1, q2 = np.split(s.zone_force_tensor[s.owned_zone_slice][0, 0], 3)
            f = np.concatenate([f0, f1, q2 - f0, -(f1 + q2)])  # see parmca/grid/kernels.py
            ke[:, 2 * a + c] = -f / eps
    return ke


def bulk_omegas(ke, tx, tz, alpha):
    """(omega_S, omega_P) * dx of the infinite grid for wavenumbers (tx, tz) = k dx."""
    sym = np.zeros((2, 2), complex)
    offsets = [(0, 0), (1, 0), (1, 1), (0, 1)]
    for a, oa in enumerate(offsets):  # node a of the zone at the origin is the reference node
        for b, ob in enumerate(offsets):
            ph = np.exp(1j * (tx * (ob[0] - oa[0]) + tz * (ob[1] - oa[1])))
            sym += ke[2 * a:2 * a + 2, 2 * b:2 * b + 2] * ph
    bsym = 1.0 - (2.0 + np.cos(tx)) * (2.0 + np.cos(tz)) / 9.0
    w2 = np.linalg.eigvalsh(sym) * (1.0 + alpha * bsym) / RHO
    return np.sqrt(np.maximum(w2, 0.0))


def leapfrog(omega, dt):
    return 2.0 / dt * np.arcsin(omega * dt / 2.0)


def rayleigh_phase_error(ke, zones_per_wavelength, alpha, courant=COURANT):
    """Relative phase-speed error of the discrete Rayleigh mode (unit dx)."""
    theta = 2 * np.pi / zones_per_wavelength
    nz = 4 * zones_per_wavelength
    n = 2 * (nz + 1)
    kc = np.zeros((n, n), complex)
    dc = np.zeros((n, n), complex)
    ml = np.zeros(n)
    de = np.kron(RHO * (np.eye(4) / 4.0 - ME), np.eye(2))
    phase = np.array([1.0, np.exp(1j * theta), np.exp(1j * theta), 1.0])
    for k in range(nz):
        rows = [k, k, k + 1, k + 1]
        t = np.zeros((8, n), complex)
        for a in range(4):
            for c in range(2):
                t[2 * a + c, 2 * rows[a] + c] = phase[a]
        kc += t.conj().T @ ke @ t
        dc += t.conj().T @ de @ t
        for a in range(4):
            ml[2 * rows[a]:2 * rows[a] + 2] += RHO / 4.0
    keep = slice(2, n)  # bottom row fixed
    kc, dc, ml = kc[keep, keep], dc[keep, keep], ml[keep]
    w = np.diag(1.0 / ml) + alpha * (dc / ml[:, None]) / ml[None, :]
    lam, vec = np.linalg.eigh(w)
    wh = vec @ np.diag(np.sqrt(lam)) @ vec.conj().T
    omega = np.sqrt(np.linalg.eigvalsh(wh @ kc @ wh)[0])
    return leapfrog(omega, courant / VP) / theta / CR - 1.0


@pytest.fixture(scope="module")
def ke():
    return element_stiffness()


def test_bulk_waves_s_isotropic_p_not(ke):
    kh = 2 * np.pi / 20
    dt = COURANT / VP
    err = {}
    for alpha in (0.0, 0.46):
        for phi in (0.0, 22.5, 45.0):
            tx, tz = kh * np.cos(np.radians(phi)), kh * np.sin(np.radians(phi))
            w = leapfrog(bulk_omegas(ke, tx, tz, alpha), dt)
            err[alpha, phi] = (w[0] / kh / VS - 1.0, w[1] / kh / VP - 1.0)
            print(f"alpha {alpha}, {phi:4.1f} deg, 20 zones/wavelength: S {100 * err[alpha, phi][0]:+.4f}%, "
                  f"P {100 * err[alpha, phi][1]:+.4f}%")
    # along the axes the scheme is the 1D one (tests/physics/test_grid_waves.py)
    assert err[0.0, 0.0][0] == pytest.approx(2 * np.arcsin(COURANT / np.sqrt(3) * np.sin(kh / 2))
                                             / (COURANT / np.sqrt(3) * kh) - 1.0, rel=1e-6)
    assert abs(err[0.0, 45.0][0] - err[0.0, 0.0][0]) < 1e-4
    assert abs(err[0.46, 0.0][0]) < 1e-4 and abs(err[0.46, 45.0][0]) < 1e-4
    assert err[0.0, 45.0][1] < 1.5 * err[0.0, 0.0][1]  # P lags more at 45 degrees


def test_rayleigh_wave_blend_and_fourth_order(ke):
    err = {(n, a): rayleigh_phase_error(ke, n, a) for n in (10, 20, 40) for a in (0.0, 0.25, 0.275, 0.46)}
    for (n, a), e in sorted(err.items()):
        print(f"Rayleigh, {n} zones per Rayleigh wavelength, alpha {a}: phase error {100 * e:+.4f}%")
    assert err[20, 0.0] == pytest.approx(-0.00246, abs=2e-5)
    assert np.log2(err[10, 0.0] / err[20, 0.0]) == pytest.approx(2.0, abs=0.05)
    # the optimal blend lies between 0.25 and 0.275: the sign of the error changes
    assert err[20, 0.25] < 0 < err[20, 0.275]
    assert abs(err[20, 0.275]) < 0.1 * abs(err[20, 0.0])
    assert err[20, 0.46] > 0.5 * abs(err[20, 0.0])  # the body-wave blend overshoots
    assert np.log2(err[10, 0.25] / err[20, 0.25]) > 3.5


@pytest.mark.parametrize("alpha", [0.0, 0.275, 0.5, 1.0])
def test_highest_frequency_sets_the_courant_limit(ke, alpha):
    th = np.linspace(0.0, np.pi, 41)
    wmax = max(bulk_omegas(ke, a, b, alpha)[1] for a in th for b in th)
    spec = GridSpec(nx=4, nz=4, dx=1.0, absorbing_width=0, hourglass=0.0, mass="corrected", mass_blend=alpha)
    assert 2.0 / (wmax / VP) == pytest.approx(spec.courant_limit, rel=1e-9)


def test_stiff_hourglass_checkerboard_limit():
    """With hourglass_stiffness 2 and alpha 1 at vs/vp = 0.65 the checkerboard is the
    fastest mode; :attr:`GridSpec.courant_limit` knows it (0.747, not 0.775)."""
    vs = 0.65 * VP
    spec = GridSpec(nx=4, nz=2, dx=1.0, rho=RHO, vp=VP, vs=vs, hourglass=0.0, absorbing_width=0,
                    hourglass_stiffness=2.0, mass="corrected", mass_blend=1.0,
                    boundaries={s: "free" for s in ("left", "right", "bottom", "top")})
    ke = np.zeros((8, 8))
    eps = 1e-7
    for a, (i, k) in enumerate([(0, 0), (1, 0), (1, 1), (0, 1)]):
        for c in range(2):
            s = GridSolver(spec, serial_strip(spec))
            s.node_velocity[s.local_node_index(i), k, c] = 1.0
            s.update_internal(eps)
            f0, f1, q2 = np.split(s.zone_force_tensor[s.owned_zone_slice][0, 0], 3)
            ke[:, 2 * a + c] = -np.concatenate([f0, f1, q2 - f0, -(f1 + q2)]) / eps
    th = np.linspace(0.0, np.pi, 41)
    wmax = max(bulk_omegas(ke, a, b, 1.0)[1] for a in th for b in th)
    assert 2.0 / (wmax / VP) == pytest.approx(spec.courant_limit, rel=1e-6)
    assert spec.courant_limit < 0.98 / np.sqrt(1.0 + 2.0 / 3.0)
