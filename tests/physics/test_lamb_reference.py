"""Tests of the analytic reference solutions in :mod:`parmca.reference`.

The dynamic solution of Lamb's plane-strain problem (discrete-wavenumber
method) is checked against an independent Cagniard-de Hoop evaluation written
here, the Flamant static solution, the Rayleigh-pole amplitudes, causality,
the Rayleigh speed, the Navier equations and free-surface conditions (finite
differences), symmetry and scaling.  Each test names its reference.

Material throughout: rho = 2000 kg/m^3, vs = 2000 m/s, vp = sqrt(3) vs
(Poisson's ratio 0.25); Ricker source of peak frequency 10 Hz, so the S
wavelength is 200 m.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import hilbert
from scipy.special import dawsn

from parmca.reference import (
    head_wave_time,
    lamb_arrival_times,
    lamb_surface_velocity,
    lamb_velocity,
    lame_from_velocities,
    normalised_l2_misfit,
    poisson_ratio,
    rayleigh_eigenfunction,
    rayleigh_line_load_amplitudes,
    rayleigh_speed,
    ricker,
    sin2_pulse,
    wave_speeds,
)

RHO = 2000.0
VS = 2000.0
VP = VS * math.sqrt(3.0)
MU = RHO * VS**2
NU = 0.25
F0 = 10.0
T0 = 1.5 / F0
WAVELENGTH = VS / F0
DT = 0.0025
FORCE = 1.0e6  # N/m


def _ricker_derivative(s):
    b = (math.pi * F0) ** 2
    u = s - T0
    return 2.0 * b * u * (2.0 * b * u * u - 3.0) * np.exp(-b * u * u)


def _ricker_derivative_hilbert(s):
    """Hilbert transform (H[cos] = sin) of d/dt Ricker, via Dawson's function.

    Ricker = -g''/(2b) with g = exp(-b s^2), and H[exp(-u^2)] = (2/sqrt(pi)) D(u).
    """
    b = (math.pi * F0) ** 2
    u = math.sqrt(b) * (s - T0)
    d = dawsn(u)
    return -math.sqrt(b / math.pi) * (4.0 * u * u - 4.0 + (12.0 * u - 8.0 * u**3) * d)


# ---------------------------------------------------------------------------
# Independent Cagniard-de Hoop surface Green's functions (Lamb 1904; Miklowitz
# 1978, ch. 7).  Impulsive downward line load at x = 0, receiver at x > 0 on
# the surface, slowness T = t/x; sp = 1/vp, ss = 1/vs, c = ss^2 - 2T^2.
#   sp < T < ss: g_z = ss^2 A c^2 / (pi mu x |R|^2),
#                g_x = 2 ss^2 T A B c / (pi mu x |R|^2),
#                |R|^2 = c^4 + 16 T^4 A^2 B^2, A = sqrt(T^2-sp^2), B = sqrt(ss^2-T^2)
#   T > ss:      g_z = ss^2 A / (pi mu x (c^2 - 4 T^2 A B')), B' = sqrt(T^2 - ss^2)
#                (principal value at the Rayleigh pole), g_x = 0 except for
#                the Rayleigh delta c_x delta(t - x/c_R).
# ---------------------------------------------------------------------------


def _cagniard_gz(tau, x):
    sp2, ss2 = 1.0 / VP**2, 1.0 / VS**2
    T = tau / x
    a = np.sqrt(np.maximum(T * T - sp2, 0.0))
    b_in = np.sqrt(np.maximum(ss2 - T * T, 0.0))
    b_out = np.sqrt(np.maximum(T * T - ss2, 0.0))
    c = ss2 - 2.0 * T * T
    out = np.zeros_like(T)
    between = (T > math.sqrt(sp2)) & (T < math.sqrt(ss2))
    after = T >= math.sqrt(ss2)
    with np.errstate(all="ignore"):
        out = np.where(
            between, ss2 * a * c * c / (math.pi * MU * x * (c**4 + 16.0 * T**4 * a * a * b_in * b_in)), out
        )
        out = np.where(after, ss2 * a / (math.pi * MU * x * (c * c - 4.0 * T * T * a * b_out)), out)
    return out


def _cagniard_gx(tau, x):
    sp2, ss2 = 1.0 / VP**2, 1.0 / VS**2
    T = tau / x
    a = np.sqrt(np.maximum(T * T - sp2, 0.0))
    b = np.sqrt(np.maximum(ss2 - T * T, 0.0))
    c = ss2 - 2.0 * T * T
    between = (T > math.sqrt(sp2)) & (T < math.sqrt(ss2))
    with np.errstate(all="ignore"):
        g = 2.0 * ss2 * T * a * b * c / (math.pi * MU * x * (c**4 + 16.0 * T**4 * a * a * b * b))
    return np.where(between, g, 0.0)


def _cagniard_ricker_velocity(x, t, n_s=3001):
    """Surface (vx, vz) for FORCE * ricker by quadrature of g * F'.

    The principal-value part of g_z, c_z / (tau - tau_R), is convolved
    analytically (Hilbert transform of F' via Dawson's function); the rest
    is smooth and integrated with the trapezoidal rule over the support
    [0, 2 t0] of F'.
    """
    c_z, c_x = rayleigh_line_load_amplitudes(RHO, VP, VS)
    tau_r = x / rayleigh_speed(VP, VS)
    s = np.linspace(0.0, 2.0 * T0, n_s)
    ds = s[1] - s[0]
    w = np.full(n_s, ds)
    w[[0, -1]] *= 0.5
    f_prime = _ricker_derivative(s)
    vx = np.empty_like(t)
    vz = np.empty_like(t)
    for start in range(0, t.size, 128):
        tt = t[start : start + 128, None]
        tau = tt - s[None, :]
        near = np.abs(tau - tau_r) < 1e-9 * tau_r
        with np.errstate(all="ignore"):
            g_reg = np.where(near, 0.0, _cagniard_gz(tau, x) - c_z / (tau - tau_r))
        vz[start : start + 128] = (g_reg * f_prime) @ w
        vx[start : start + 128] = (_cagniard_gx(tau, x) * f_prime) @ w
    vz += math.pi * c_z * _ricker_derivative_hilbert(t - tau_r)
    vx += c_x * _ricker_derivative(t - tau_r)
    return FORCE * vx, FORCE * vz


# ---------------------------------------------------------------------------
# shared discrete-wavenumber run: receivers at 1, 10, 20, 30 wavelengths and
# at -10, -30 wavelengths
# ---------------------------------------------------------------------------

OFFSETS = WAVELENGTH * np.array([1.0, 10.0, 20.0, 30.0, -10.0, -30.0])


@pytest.fixture(scope="module")
def surface_run():
    t = np.arange(0.0, 3.6, DT)
    vx, vz = lamb_surface_velocity(
        OFFSETS, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=lambda s: ricker(s, F0, T0)
    )
    return t, vx, vz


# ---------------------------------------------------------------------------
# elementary formulas
# ---------------------------------------------------------------------------


def test_rayleigh_speed_at_poisson_quarter():
    """Rayleigh (1885): at nu = 0.25, c_R/c_s = sqrt(2 - 2/sqrt(3)) = 0.919402."""
    ratio = rayleigh_speed(VP, VS) / VS
    assert ratio == pytest.approx(math.sqrt(2.0 - 2.0 / math.sqrt(3.0)), rel=1e-12)
    assert round(ratio, 4) == 0.9194


def test_rayleigh_speed_incompressible_limit():
    """Achenbach (1973) sec. 5.11: for nu -> 1/2 the Rayleigh cubic is
    xi^3 - 8 xi^2 + 24 xi - 16 = 0, root xi = 0.912622, c_R/c_s = 0.955313."""
    ratio = rayleigh_speed(1e6 * VS, VS) / VS
    assert ratio == pytest.approx(0.9553, abs=1e-4)


@pytest.mark.parametrize("nu", np.linspace(0.1, 0.45, 8))
def test_rayleigh_speed_approximations(nu):
    """Viktorov (1967): c_R/c_s ~ (0.87 + 1.12 nu)/(1 + nu), within 0.5 %;
    Bergmann (1948) / Achenbach: (0.862 + 1.14 nu)/(1 + nu), within 0.7 %
    (its error is 0.66 % at nu = 0.1, 0.2 % at nu = 0.25)."""
    vp, vs = wave_speeds(RHO, vs=VS, nu=nu)
    ratio = rayleigh_speed(vp, vs) / vs
    assert ratio == pytest.approx((0.87 + 1.12 * nu) / (1.0 + nu), rel=5e-3)
    assert ratio == pytest.approx((0.862 + 1.14 * nu) / (1.0 + nu), rel=7e-3)
    # Rayleigh equation itself
    xi = ratio**2
    g = (vs / vp) ** 2
    assert (2.0 - xi) ** 2 == pytest.approx(4.0 * math.sqrt(1.0 - g * xi) * math.sqrt(1.0 - xi), rel=1e-10)


def test_wave_speeds_and_moduli():
    """Textbook isotropic elasticity (Achenbach 1973, ch. 2): c_p = sqrt((K + 4G/3)/rho),
    c_s = sqrt(G/rho), E = 2G(1 + nu) = 3K(1 - 2nu)."""
    G = MU
    K = 2.0 * G * (1.0 + NU) / (3.0 * (1.0 - 2.0 * NU))
    E = 2.0 * G * (1.0 + NU)
    expected = (VP, VS)
    for kwargs in (
        dict(K=K, G=G), dict(E=E, nu=NU), dict(E=E, G=G), dict(K=K, nu=NU),
        dict(G=G, nu=NU), dict(K=K, E=E),
    ):
        assert wave_speeds(RHO, **kwargs) == pytest.approx(expected, rel=1e-12), kwargs
    assert wave_speeds(RHO, VP, VS) == pytest.approx(expected)
    assert wave_speeds(RHO, vs=VS, nu=NU) == pytest.approx(expected, rel=1e-12)
    assert wave_speeds(RHO, vp=VP, nu=NU) == pytest.approx(expected, rel=1e-12)
    lam, mu = lame_from_velocities(RHO, VP, VS)
    assert mu == pytest.approx(MU) and lam == pytest.approx(MU)  # nu = 1/4: lam = mu
    assert poisson_ratio(VP, VS) == pytest.approx(NU)
    with pytest.raises(ValueError):
        wave_speeds(RHO, K=K)
    with pytest.raises(ValueError):
        wave_speeds(RHO, vp=VS, vs=VP)
    with pytest.raises(ValueError):
        wave_speeds(RHO, vp=VP, K=K)


def test_wavelets():
    """Ricker (1953): peak 1 at t0, zeros at t0 +- 1/(sqrt(2) pi f0), minima
    -2 exp(-3/2) at t0 +- sqrt(3/2)/(pi f0), zero mean; sin^2 pulse has area duration/2."""
    assert ricker(T0, F0, T0) == pytest.approx(1.0)
    zero = 1.0 / (math.sqrt(2.0) * math.pi * F0)
    assert ricker(T0 + zero, F0, T0) == pytest.approx(0.0, abs=1e-14)
    assert ricker(T0 - math.sqrt(1.5) / (math.pi * F0), F0, T0) == pytest.approx(-2.0 * math.exp(-1.5))
    s = np.linspace(0.0, 2.0 * T0, 20001)
    assert abs(np.trapezoid(ricker(s, F0, T0), s)) < 1e-8
    assert ricker(0.0, F0, T0) < 1e-9
    d = 0.3
    s = np.linspace(-0.1, 0.5, 60001)
    pulse = sin2_pulse(s, d)
    assert np.trapezoid(pulse, s) == pytest.approx(d / 2.0, rel=1e-6)
    assert pulse[s < 0].max() == 0.0 and pulse[s > d].max() == 0.0
    assert sin2_pulse(d / 2.0, d) == pytest.approx(1.0)


def test_normalised_l2_misfit():
    """Definition: ||a - b||_2 / ||b||_2 over all elements."""
    ref = np.array([[3.0, 0.0], [0.0, 4.0]])
    assert normalised_l2_misfit(ref, ref) == 0.0
    assert normalised_l2_misfit(ref * 1.01, ref) == pytest.approx(0.01)
    assert normalised_l2_misfit(np.zeros(2), [3.0, 4.0]) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        normalised_l2_misfit([1.0], [0.0])


def test_arrival_times_and_head_wave():
    """Ray geometry (Aki & Richards 2002, sec. 6.3): the von Schmidt (S head) wave of a
    surface load reaches (x, z) at |x|/vp + |z| sqrt(1/vs^2 - 1/vp^2); on the surface it
    coincides with P; on the critical ray |x| = |z| vs/sqrt(vp^2 - vs^2) with direct S."""
    times = lamb_arrival_times(-1000.0, VP, VS)
    assert times["P"] == pytest.approx(1000.0 / VP)
    assert times["S"] == pytest.approx(1000.0 / VS)
    assert times["R"] == pytest.approx(1000.0 / rayleigh_speed(VP, VS))
    assert times["head"] == times["P"]
    arr = lamb_arrival_times(np.array([100.0, -200.0]), VP, VS)
    assert arr["R"].shape == (2,)
    assert head_wave_time(1000.0, 0.0, VP, VS) == pytest.approx(1000.0 / VP)
    z = -500.0
    x_crit = abs(z) * VS / math.sqrt(VP**2 - VS**2)
    assert head_wave_time(x_crit, z, VP, VS) == pytest.approx(math.hypot(x_crit, z) / VS)
    x = 3.0 * x_crit
    assert math.hypot(x, z) / VP < head_wave_time(x, z, VP, VS) < math.hypot(x, z) / VS
    assert np.isnan(head_wave_time(0.5 * x_crit, z, VP, VS, mask=True))


def test_rayleigh_pole_amplitudes_satisfy_flamant():
    """Flamant (1892) / Johnson, Contact Mechanics (1985) eq. 2.19b: the static
    surface displacement of a line load is u_x = -(1 - 2 nu) F sign(x) / (4 mu).
    In the Cagniard solution of the step load it is reached after S as the
    integral of g_x between P and S plus the Rayleigh jump c_x."""
    x = 1000.0
    _, c_x = rayleigh_line_load_amplitudes(RHO, VP, VS)
    body = quad(lambda tau: float(_cagniard_gx(np.array([tau]), x)[0]), x / VP, x / VS, limit=400)[0]
    assert body + c_x == pytest.approx(-(1.0 - 2.0 * NU) / (4.0 * MU), rel=1e-4)


@pytest.mark.parametrize("vp, vs, rho", [(VP, VS, RHO), (3240.37, 1732.05, 2500.0), (5000.0, 1000.0, 3000.0)])
def test_rayleigh_eigenfunction_is_the_cagniard_pole(vp, vs, rho):
    """The Rayleigh mode (:func:`parmca.reference.rayleigh_eigenfunction`), normalised to
    unit mass per unit length, is traction free at the surface, and by modal
    superposition a surface line load excites it with the Cagniard-de Hoop pole
    amplitudes: the residue of ``|u_z(0)|^2 / (c_R^2 k^2 - omega^2)`` at ``k = omega/c_R``
    gives ``u_z^R = |u_z(0)|^2 / (2 c_R^2 k) H[F]``, hence ``|u_z(0)|^2 / k = 2 pi c_R^2 |c_z|``
    and ``|u_x(0) u_z(0)| / k = 2 c_R^2 |c_x|`` (equal to 1e-15 when written)."""
    k = 0.0123
    z = np.linspace(-60.0 / k, 0.0, 200001)
    ux, uz = rayleigh_eigenfunction(vp, vs, rho, k, z)
    assert np.trapezoid(rho * (np.abs(ux) ** 2 + np.abs(uz) ** 2), z) == pytest.approx(1.0, rel=1e-7)
    mu, lam = rho * vs ** 2, rho * vp ** 2 - 2 * rho * vs ** 2
    h = 1e-4 / k
    (uxh, ux0), (uzh, uz0) = rayleigh_eigenfunction(vp, vs, rho, k, np.array([-h, 0.0]))
    dux, duz = (ux0 - uxh) / h, (uz0 - uzh) / h  # one-sided: errors O(k h) = 1e-4 of k |u|
    # each traction against the size of its terms
    assert abs(mu * (dux + 1j * k * uz0)) < 1e-3 * mu * k * abs(uz0)
    assert abs(lam * (1j * k * ux0 + duz) + 2 * mu * duz) < 1e-3 * (lam + 2 * mu) * k * abs(uz0)
    c = rayleigh_speed(vp, vs)
    c_z, c_x = rayleigh_line_load_amplitudes(rho, vp, vs)
    assert abs(uz0) ** 2 / k == pytest.approx(2 * math.pi * c * c * abs(c_z), rel=1e-12)
    assert abs(ux0 * uz0) / k == pytest.approx(2 * c * c * abs(c_x), rel=1e-12)


# ---------------------------------------------------------------------------
# Lamb's problem, discrete-wavenumber solution
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("index", [0, 1, 3])
def test_surface_velocity_matches_cagniard(surface_run, index):
    """Lamb (1904); Cagniard-de Hoop form of Miklowitz (1978) ch. 7, coded
    independently above and convolved numerically with the Ricker source:
    normalised L2 misfit below 1e-3 at 1, 10 and 30 S wavelengths (measured
    about 1e-6)."""
    t, vx, vz = surface_run
    x = OFFSETS[index]
    vx_ref, vz_ref = _cagniard_ricker_velocity(x, t)
    assert normalised_l2_misfit(vz[index], vz_ref) < 1e-3
    assert normalised_l2_misfit(vx[index], vx_ref) < 1e-3


def test_surface_velocity_matches_cagniard_sin2_array_source():
    """Lamb (1904) / Miklowitz (1978): horizontal surface velocity for a
    sin^2 pulse given as samples, g_x * F' plus the Rayleigh delta term.
    Both traces are low-passed with the same Gaussian filter (the solution is
    band-limited to f_max, the pulse is not); misfit below 1e-4."""
    duration = 0.12
    x = 1500.0
    t = np.arange(0.0, 1.4, 0.001)
    stf = sin2_pulse(t, duration)
    vx, _ = lamb_surface_velocity(x, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=stf, f_max=150.0)
    _, c_x = rayleigh_line_load_amplitudes(RHO, VP, VS)

    def f_prime(s):
        return np.where((s >= 0) & (s <= duration), math.pi / duration * np.sin(2.0 * math.pi * s / duration), 0.0)

    tau = np.linspace(x / VP, x / VS, 4001)
    w = np.full(tau.size, tau[1] - tau[0])
    w[[0, -1]] *= 0.5
    g = _cagniard_gx(tau, x)
    ref = (f_prime(t[:, None] - tau[None, :]) * g[None, :]) @ w
    ref += c_x * f_prime(t - x / rayleigh_speed(VP, VS))
    # vx vanishes after the Rayleigh pulse (t > 0.94 s), so filtering is clean
    assert np.abs(ref[t > 1.0]).max() == 0.0

    def low_pass(trace):
        n = 4 * trace.size
        spec = np.fft.rfft(trace, n) * np.exp(-((np.fft.rfftfreq(n, 0.001) / 50.0) ** 2))
        return np.fft.irfft(spec, n)[: trace.size]

    assert normalised_l2_misfit(low_pass(vx), low_pass(FORCE * ref)) < 1e-4


def test_nothing_arrives_before_p(surface_run):
    """Causality (Lamb 1904): at each surface receiver the motion before
    |x|/vp + t0 - 1.2/f0 (P time plus the onset of the Ricker) is below
    1e-3 of the trace peak."""
    t, vx, vz = surface_run
    for i, x in enumerate(OFFSETS):
        early = t < abs(x) / VP + T0 - 1.2 / F0
        assert early.any()
        for trace in (vx[i], vz[i]):
            assert np.abs(trace[early]).max() < 1e-3 * np.abs(trace).max()


def _envelope_peak_time(trace, t):
    env = np.abs(hilbert(trace))
    i = int(np.argmax(env))
    y0, y1, y2 = env[i - 1 : i + 2]
    return t[i] + 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2) * (t[1] - t[0])


def test_rayleigh_pulse_moves_at_rayleigh_speed(surface_run):
    """Rayleigh (1885): the surface pulse between 10, 20 and 30 wavelengths
    (peak of the Hilbert envelope of vz and vx) travels at c_R within 0.5 %."""
    t, vx, vz = surface_run
    c_r = rayleigh_speed(VP, VS)
    for trace in (vz, vx):
        peaks = [_envelope_peak_time(trace[i], t) for i in (1, 2, 3)]
        for (i, j) in ((0, 1), (1, 2)):
            dx = OFFSETS[j + 1] - OFFSETS[i + 1]
            assert dx / (peaks[j] - peaks[i]) == pytest.approx(c_r, rel=5e-3)


def test_rayleigh_wave_does_not_spread_body_waves_do(surface_run):
    """2D surface waves have no geometric spreading (Achenbach 1973, sec. 7.3):
    Rayleigh peaks at 10 and 20 wavelengths agree within 2 %, while the P
    arrival on the surface decays (below 0.6 of its value from 10 to 20 wavelengths)."""
    t, vx, vz = surface_run
    c_r = rayleigh_speed(VP, VS)

    def window_peak(trace, t_arrival):
        return np.abs(trace[np.abs(t - t_arrival - T0) < 0.8 / F0]).max()

    for trace in (vz, vx):
        r10 = window_peak(trace[1], OFFSETS[1] / c_r)
        r20 = window_peak(trace[2], OFFSETS[2] / c_r)
        assert r20 == pytest.approx(r10, rel=2e-2)
        p10 = window_peak(trace[1], OFFSETS[1] / VP)
        p20 = window_peak(trace[2], OFFSETS[2] / VP)
        assert p20 < 0.6 * p10


def test_far_field_rayleigh_wave_equals_pole_residue(surface_run):
    """Residue of the Rayleigh pole (Lamb 1904; Achenbach 1973 sec. 7.3): far
    from the load the surface Rayleigh wave is u_x = c_x F(t - x/c_R),
    u_z = pi c_z H[F](t - x/c_R).  At 30 wavelengths, where the body waves of
    vx have ended, the Rayleigh window of vx matches within 1e-4 and vz
    (body tail ~ 1/x) within 1e-3; at 20 wavelengths within 1e-3."""
    t, vx, vz = surface_run
    c_z, c_x = rayleigh_line_load_amplitudes(RHO, VP, VS)
    c_r = rayleigh_speed(VP, VS)
    for index, tol_x, tol_z in ((3, 1e-4, 1e-3), (2, 1e-3, 1e-3)):
        tau_r = OFFSETS[index] / c_r
        win = np.abs(t - tau_r - T0) < 1.0 / F0
        ref_x = FORCE * c_x * _ricker_derivative(t[win] - tau_r)
        ref_z = FORCE * math.pi * c_z * _ricker_derivative_hilbert(t[win] - tau_r)
        assert normalised_l2_misfit(vx[index, win], ref_x) < tol_x
        assert normalised_l2_misfit(vz[index, win], ref_z) < tol_z


def test_symmetry_in_x(surface_run):
    """Mirror symmetry of the problem: vz(-x) = vz(x), vx(-x) = -vx(x)."""
    _, vx, vz = surface_run
    for pos, neg in ((1, 4), (3, 5)):
        assert normalised_l2_misfit(vz[neg], vz[pos]) < 1e-12
        assert normalised_l2_misfit(-vx[neg], vx[pos]) < 1e-12


def test_linear_in_force_inverse_in_shear_modulus():
    """Linear elasticity: the response is linear in the load and, at fixed
    wave speeds (fixed Poisson's ratio), inversely proportional to mu = rho vs^2."""
    t = np.arange(0.0, 0.8, DT)
    x = [400.0, -900.0]
    kw = dict(vp=VP, vs=VS, stf=lambda s: ricker(s, F0, T0))
    vx1, vz1 = lamb_surface_velocity(x, t, rho=RHO, force=FORCE, **kw)
    vx3, vz3 = lamb_surface_velocity(x, t, rho=RHO, force=3.0 * FORCE, **kw)
    vx2, vz2 = lamb_surface_velocity(x, t, rho=2.0 * RHO, force=FORCE, **kw)
    assert normalised_l2_misfit(vz3, 3.0 * vz1) < 1e-12
    assert normalised_l2_misfit(vx3, 3.0 * vx1) < 1e-12
    assert normalised_l2_misfit(2.0 * vz2, vz1) < 1e-12
    assert normalised_l2_misfit(2.0 * vx2, vx1) < 1e-12


def _smooth_step(s, t1=0.04, width=0.01):
    from scipy.special import erf

    return 0.5 * (1.0 + erf((s - t1) / width))


def test_static_limit_flamant():
    """Flamant (1892) / Johnson, Contact Mechanics (1985) eqs. 2.19: for a
    smooth step load F, once the Rayleigh wave has passed a surface point its
    horizontal displacement is the static -(1 - 2 nu) F sign(x) / (4 mu)
    (within 1e-4), and the vertical displacement grows like the logarithmic
    Flamant solution, t du_z/dt -> -(1 - nu) F / (pi mu) (within 1 % at
    t = 18 x/c_R)."""
    t = np.arange(0.0, 1.0, 0.001)
    x = np.array([100.0, -300.0])
    ux, uz = lamb_surface_velocity(
        x, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=_smooth_step, output="displacement"
    )
    _, vz = lamb_surface_velocity(x, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=_smooth_step)
    c_r = rayleigh_speed(VP, VS)
    static_ux = -(1.0 - 2.0 * NU) * FORCE / (4.0 * MU)
    for i in range(2):
        after = t > abs(x[i]) / c_r + 0.04 + 0.04
        np.testing.assert_allclose(ux[i, after], np.sign(x[i]) * static_ux, rtol=1e-4)
    late = np.argmin(np.abs(t - 18.0 * abs(x[0]) / c_r))
    slope = (t[late] - 0.04) * vz[0, late]
    assert slope == pytest.approx(-(1.0 - NU) * FORCE / (math.pi * MU), rel=1e-2)
    # displacement output is the time integral of the velocity output
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (vz[0, 1:] + vz[0, :-1])) * 0.001])
    assert normalised_l2_misfit(integral, uz[0]) < 1e-3


def test_depth_solution_obeys_navier_and_free_surface():
    """Navier equations rho u_tt = (lam + 2 mu) grad div u - mu curl curl u in
    the interior and the traction-free surface sigma_xz = sigma_zz = 0
    (Achenbach 1973, ch. 2), checked by second-order finite differences of
    :func:`lamb_velocity` (errors shrink 4x as the step halves); the depth
    solution tends to the surface one as z -> 0-."""
    lam, mu = lame_from_velocities(RHO, VP, VS)
    t = np.arange(0.0, 1.0, 0.001)
    stf = lambda s: ricker(s, F0, T0)  # noqa: E731
    h = 2.0
    x0, z0 = 1000.0, -300.0
    xx, zz = np.meshgrid(x0 + h * np.arange(-1, 2), z0 + h * np.arange(-1, 2), indexing="ij")
    ux, uz = lamb_velocity(xx, zz, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=stf, output="displacement")
    assert ux.shape == (3, 3, t.size)

    def d2t(u):
        return (u[2:] - 2.0 * u[1:-1] + u[:-2]) / 0.001**2

    def dxx(u):
        return ((u[2, 1] - 2.0 * u[1, 1] + u[0, 1]) / h**2)[1:-1]

    def dzz(u):
        return ((u[1, 2] - 2.0 * u[1, 1] + u[1, 0]) / h**2)[1:-1]

    def dxz(u):
        return ((u[2, 2] - u[2, 0] - u[0, 2] + u[0, 0]) / (4.0 * h * h))[1:-1]

    acc_x, acc_z = RHO * d2t(ux[1, 1]), RHO * d2t(uz[1, 1])
    res_x = acc_x - ((lam + 2 * mu) * dxx(ux) + mu * dzz(ux) + (lam + mu) * dxz(uz))
    res_z = acc_z - ((lam + 2 * mu) * dzz(uz) + mu * dxx(uz) + (lam + mu) * dxz(ux))
    assert np.linalg.norm(res_x) < 3e-3 * np.linalg.norm(acc_x)
    assert np.linalg.norm(res_z) < 3e-3 * np.linalg.norm(acc_z)

    errors = []
    for step in (2.0, 1.0):
        xs = x0 + step * np.arange(-1, 2)
        zs = -step * np.arange(3)
        xx, zz = np.meshgrid(xs, zs, indexing="ij")
        vx, vz = lamb_velocity(xx, zz, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=stf)
        dvx_dz = (3 * vx[1, 0] - 4 * vx[1, 1] + vx[1, 2]) / (2 * step)
        dvz_dz = (3 * vz[1, 0] - 4 * vz[1, 1] + vz[1, 2]) / (2 * step)
        dvz_dx = (vz[2, 0] - vz[0, 0]) / (2 * step)
        dvx_dx = (vx[2, 0] - vx[0, 0]) / (2 * step)
        sxz = np.linalg.norm(dvx_dz + dvz_dx) / np.linalg.norm(dvz_dx)
        szz = np.linalg.norm((lam + 2 * mu) * dvz_dz + lam * dvx_dx) / np.linalg.norm(lam * dvx_dx)
        errors.append((sxz, szz))
    assert errors[1][0] < 2e-3 and errors[1][1] < 5e-3
    assert errors[1][0] < 0.35 * errors[0][0] and errors[1][1] < 0.35 * errors[0][1]

    vx_s, vz_s = lamb_surface_velocity([x0], t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=stf)
    vx_d, vz_d = lamb_velocity([x0], -1e-3, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=stf)
    assert normalised_l2_misfit(vz_d, vz_s) < 1e-4
    assert normalised_l2_misfit(vx_d, vx_s) < 1e-3
    # causality at depth: nothing before r/vp (plus the Ricker onset)
    r = math.hypot(x0, z0)
    vx_d, vz_d = lamb_velocity(x0, z0, t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=stf)
    early = t < r / VP + T0 - 1.2 / F0
    assert np.abs(vz_d[early]).max() < 1e-3 * np.abs(vz_d).max()
    assert np.abs(vx_d[early]).max() < 1e-3 * np.abs(vx_d).max()


def test_input_validation():
    """API contract: t must start at 0 and be uniform; receivers in z <= 0, not at the load."""
    t = np.arange(0.0, 0.5, DT)
    kw = dict(rho=RHO, vp=VP, vs=VS, force=FORCE, stf=lambda s: ricker(s, F0, T0))
    with pytest.raises(ValueError):
        lamb_surface_velocity([100.0], t + 0.1, **kw)
    with pytest.raises(ValueError):
        lamb_surface_velocity([100.0], np.r_[t, 0.6], **kw)
    with pytest.raises(ValueError):
        lamb_surface_velocity([0.0], t, **kw)
    with pytest.raises(ValueError):
        lamb_velocity([100.0], 5.0, t, **kw)
    with pytest.raises(ValueError):
        lamb_surface_velocity([100.0], t, output="stress", **kw)
    with pytest.raises(ValueError):
        lamb_surface_velocity([100.0], t, rho=RHO, vp=VP, vs=VS, force=FORCE, stf=np.ones(3))
    vx, vz = lamb_surface_velocity(100.0, t, **kw)
    assert vx.shape == vz.shape == (t.size,)
    vx, vz = lamb_surface_velocity([100.0, 200.0], t, **kw)
    assert vx.shape == vz.shape == (2, t.size)
    # a zero load gives zero motion
    vx, vz = lamb_surface_velocity([100.0], t, rho=RHO, vp=VP, vs=VS, force=0.0, stf=kw["stf"])
    assert not vx.any() and not vz.any()
