r"""Lamb's problem in plane strain: a vertical line load on an elastic half-space.

Problem and conventions
-----------------------
An isotropic elastic half-space occupies ``z < 0`` (the z axis points UP, the
free surface is ``z = 0``).  A vertical line load of ``force * stf(t)`` newtons
per metre of thickness acts at ``x = 0`` on the surface; a POSITIVE force
points DOWNWARD, i.e. into the half-space (the surface traction is
``sigma_zz(x, 0, t) = -force * stf(t) * delta(x)``, ``sigma_xz = 0``).  The
returned quantities are particle VELOCITIES in m/s (or displacements in m
with ``output="displacement"``): ``vz`` positive UP, ``vx`` positive in
``+x``.  The field is symmetric in ``x`` for ``vz`` and antisymmetric for
``vx``.  All quantities are SI.  The medium is at rest for ``t < 0`` and the
load history should start (numerically) at zero at ``t = 0``.

Method
------
Discrete-wavenumber method with complex frequency (Bouchon & Aki 1977;
Bouchon 1981).  The single load is replaced by a periodic row of loads a
distance ``L`` apart, so that the horizontal wavenumber integral becomes the
exact sum over ``k_n = 2 pi n / L``; ``L`` is chosen so that no image arrives
inside the requested time window.  Frequencies are given a negative imaginary
part ``omega - i omega_I`` (time dependence ``exp(i omega t)``), which damps
the time-domain wrap-around of the FFT; the result is multiplied back by
``exp(omega_I t)``.  From the free-surface conditions with potentials decaying
into ``z < 0`` the (k, omega) displacement at depth ``z <= 0`` is, with
``nu_p = sqrt(k^2 - omega^2/vp^2)``, ``nu_s = sqrt(k^2 - omega^2/vs^2)``
(``Re >= 0``), ``beta = 2 k^2 - omega^2/vs^2`` and the Rayleigh function
``R = beta^2 - 4 k^2 nu_p nu_s``::

    u_z = -F nu_p (beta e^{nu_p z} - 2 k^2 e^{nu_s z}) / (mu R)
    u_x = -i k F (beta e^{nu_p z} - 2 nu_p nu_s e^{nu_s z}) / (mu R)

with ``u(x) = (1/2 pi) int u(k) e^{i k x} dk``; on the surface these are
``u_z = (omega^2/vs^2) nu_p F / (mu R)`` and
``u_x = -i k F (beta - 2 nu_p nu_s) / (mu R)``.  Their large-k (static,
Flamant) asymptote ``u_z ~ -F (1 - nu)/(mu |k|)``,
``u_x ~ i F (1 - 2 nu)/(2 mu k)`` (times ``e^{|k| z}`` plus the
Flamant depth terms) decays only like ``1/k`` on the surface; it is
subtracted from every term of the sum and its periodic sum is added back in
closed form (``-(1/pi) ln|2 sin(pi x / L)|`` and a sawtooth on the surface),
so the remaining sum converges like ``k^-3`` and is cut at
``8 omega_max / vs``.

Accuracy
--------
Checked in ``tests/physics/test_lamb_reference.py`` against an independent
Cagniard-de Hoop evaluation of the surface Green's function (Lamb 1904;
Miklowitz 1978 ch. 7) convolved numerically with the source: for a Ricker
source the normalised L2 misfit is about 1e-6 at 10 and 30 S wavelengths and
a few 1e-5 at one wavelength (limited by the quadrature of the check; the
tests require < 1e-3), for Poisson's ratios 0.05 to 0.49.  Also checked: the
Flamant static limit (plateau ``u_x = -(1 - 2 nu) F sign(x) / (4 mu)`` after
the Rayleigh wave, to 1e-6; logarithmic growth of ``u_z``), the Rayleigh-pole
amplitudes of :func:`rayleigh_line_load_amplitudes`, causality before the P
arrival, the Rayleigh speed, symmetry, scaling, and (for points at depth) the
Navier equations and the traction-free surface by finite differences.  The
result is band-limited to ``f_max``: a source whose spectrum decays slowly
(e.g. :func:`~parmca.reference.waves.sin2_pulse`) needs a larger ``f_max``
or a low-pass filtered comparison.  Cost grows like
``f_max^2 t_max (max|x| + vp t_max)``.

References
----------
Lamb, H. (1904). On the propagation of tremors over the surface of an
    elastic solid. *Phil. Trans. R. Soc. A* 203, 1-42.
Bouchon, M. & Aki, K. (1977). Discrete wave-number representation of seismic
    source wave fields. *Bull. Seismol. Soc. Am.* 67, 259-277.
Bouchon, M. (1981). A simple method to calculate Green's functions for
    elastic layered media. *Bull. Seismol. Soc. Am.* 71, 959-971.
Miklowitz, J. (1978). *The Theory of Elastic Waves and Waveguides*,
    North-Holland, ch. 7 (Cagniard-de Hoop solution of Lamb's problem).
Achenbach, J. D. (1973). *Wave Propagation in Elastic Solids*, North-Holland.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import fft as _fft

from .waves import rayleigh_speed

__all__ = [
    "lamb_surface_velocity",
    "lamb_velocity",
    "lamb_arrival_times",
    "head_wave_time",
    "rayleigh_line_load_amplitudes",
]

# Largest number of complex (frequency x wavenumber) entries held at once.
_CHUNK_ENTRIES = 1_500_000


def lamb_arrival_times(x, vp, vs):
    """Arrival times at surface receivers for a surface line load at ``x = 0``.

    Parameters
    ----------
    x : float or array_like
        Horizontal offsets of the receivers (m); the sign does not matter.
    vp, vs : float
        P- and S-wave speeds (m/s).

    Returns
    -------
    dict
        ``P = |x|/vp``, ``S = |x|/vs``, ``R = |x|/c_R`` (Rayleigh wave, see
        :func:`parmca.reference.rayleigh_speed`) and ``head``.  For a receiver
        on the surface the head (von Schmidt, conical S) wave front touches
        the surface at the P front, so ``head`` equals ``P`` there; use
        :func:`head_wave_time` for receivers at depth.  Values are floats for
        scalar ``x`` and arrays otherwise (seconds).
    """
    ax = np.abs(np.asarray(x, dtype=float))
    c_r = rayleigh_speed(vp, vs)
    out = {"P": ax / vp, "S": ax / vs, "R": ax / c_r, "head": ax / vp}
    if ax.ndim == 0:
        out = {key: float(value) for key, value in out.items()}
    return out


def head_wave_time(x, z, vp, vs, *, mask=False):
    """Arrival time of the S head (von Schmidt) wave of a surface line load.

    The P wave grazing along the free surface sheds a plane S wave whose front
    makes the critical angle ``asin(vs/vp)`` with the vertical; it reaches the
    point ``(x, z)`` at ``|x|/vp + |z| sqrt(1/vs^2 - 1/vp^2)``.  The wave exists
    only beyond the critical ray, ``|x| >= |z| vs / sqrt(vp^2 - vs^2)``, where
    it arrives between the direct P and the direct S waves; on the surface
    (``z = 0``) its time equals the P time.

    Parameters
    ----------
    x, z : float or array_like
        Receiver offset and depth coordinate (m); signs do not matter.
    vp, vs : float
        P- and S-wave speeds (m/s).
    mask : bool, optional
        If True, return NaN where the head wave does not exist.

    Returns
    -------
    float or ndarray
        Arrival time (s).
    """
    ax = np.abs(np.asarray(x, dtype=float))
    az = np.abs(np.asarray(z, dtype=float))
    time = ax / vp + az * math.sqrt(1.0 / vs**2 - 1.0 / vp**2)
    if mask:
        exists = ax >= az * vs / math.sqrt(vp**2 - vs**2)
        time = np.where(exists, time, np.nan)
    return float(time) if np.ndim(time) == 0 else time


def rayleigh_line_load_amplitudes(rho, vp, vs):
    """Surface Rayleigh-wave amplitudes of Lamb's plane-strain problem.

    For a unit impulsive line load ``delta(t)`` (N s/m, downward) the Rayleigh
    pole of the Cagniard-de Hoop solution gives the surface displacement terms

    ``u_z^R = c_z PV 1/(t - |x|/c_R)``  and
    ``u_x^R = sign(x) c_x delta(t - |x|/c_R)``

    independent of distance (no geometric spreading in 2D).  For a load
    history ``F(t)`` this reads ``u_z^R = pi c_z H[F](t - |x|/c_R)`` (``H`` the
    Hilbert transform, ``H[cos] = sin``) and
    ``u_x^R = sign(x) c_x F(t - |x|/c_R)``; the same holds for velocities with
    ``F'``.  With slownesses ``s_p = 1/vp``, ``s_s = 1/vs``, ``T_R = 1/c_R``,
    ``a = sqrt(T_R^2 - s_p^2)``, ``b = sqrt(T_R^2 - s_s^2)`` and
    ``D = dR/dT`` at ``T_R`` of ``R(T) = (s_s^2 - 2T^2)^2 - 4 T^2 a(T) b(T)``::

        c_z = s_s^2 a / (pi mu D),   c_x = -T_R (s_s^2 - 2 T_R^2 + 2 a b) / (mu D)

    Parameters
    ----------
    rho : float
        Density (kg/m^3).
    vp, vs : float
        P- and S-wave speeds (m/s).

    Returns
    -------
    c_z : float
        Coefficient of the principal-value term (m^2/N).  Negative: the
        Rayleigh displacement of a step load is a downward logarithmic spike.
    c_x : float
        Coefficient of the delta term (m^2/N).  Negative: the surface jumps
        toward the load as the Rayleigh wave of a step load passes.
    """
    mu = rho * vs**2
    sp2 = 1.0 / vp**2
    ss2 = 1.0 / vs**2
    t_r = 1.0 / rayleigh_speed(vp, vs)
    a = math.sqrt(t_r**2 - sp2)
    b = math.sqrt(t_r**2 - ss2)
    c = ss2 - 2.0 * t_r**2
    d = -8.0 * t_r * c - 8.0 * t_r * a * b - 4.0 * t_r**3 * (b / a + a / b)
    c_z = ss2 * a / (math.pi * mu * d)
    c_x = -t_r * (c + 2.0 * a * b) / (mu * d)
    return c_z, c_x


def lamb_surface_velocity(
    x,
    t,
    *,
    rho,
    vp,
    vs,
    force,
    stf,
    output="velocity",
    period_length=None,
    omega_imag=None,
    f_max=None,
    k_max=None,
    pad_factor=4,
    tol=1e-7,
):
    """Surface motion of Lamb's plane-strain problem (vertical line load).

    Conventions as in the module docstring: half-space ``z < 0``, z up, load
    ``force * stf(t)`` (N/m) at ``x = 0`` pointing down (into the solid),
    ``vz`` positive up, ``vx`` positive in ``+x``.

    Parameters
    ----------
    x : float or array_like
        Horizontal receiver offsets (m), nonzero; negative allowed.
    t : array_like
        Uniformly spaced times starting at 0 (s).
    rho : float
        Density (kg/m^3).
    vp, vs : float
        P- and S-wave speeds (m/s).
    force : float
        Load amplitude (N/m), positive downward.
    stf : callable or array_like
        Source time function (dimensionless): a function of time (evaluated
        on ``t`` and beyond it, on the padded FFT grid), or samples on ``t``
        (held at their last value beyond the window).
    output : {"velocity", "displacement"}, optional
        Particle velocity (m/s, default) or displacement (m).
    period_length : float, optional
        Spacing ``L`` (m) of the periodic row of loads; default
        ``1.1 (max|x| + vp t_max)``, so no image arrives before ``t_max``.
    omega_imag : float, optional
        Imaginary part of the frequency (1/s); default
        ``ln(1e8) / T_fft`` (wrap-around damped to about 1e-8).
    f_max : float, optional
        Highest frequency used (Hz); default: where the spectrum of the
        source (times ``omega`` for velocity) falls below ``tol`` of its peak.
    k_max : float, optional
        Largest wavenumber summed (1/m); default ``8 omega_max / vs``.
    pad_factor : int, optional
        FFT length in units of ``len(t)`` (default 4).
    tol : float, optional
        Relative spectral threshold for the default ``f_max``.

    Returns
    -------
    vx, vz : ndarray
        Horizontal and vertical particle velocity (m/s), shape
        ``np.shape(x) + (len(t),)`` (a 1-D ``x`` gives ``(len(x), len(t))``).
    """
    x = np.asarray(x, dtype=float)
    return _dwn(
        x, np.zeros_like(x), t, rho=rho, vp=vp, vs=vs, force=force, stf=stf,
        output=output, period_length=period_length, omega_imag=omega_imag,
        f_max=f_max, k_max=k_max, pad_factor=pad_factor, tol=tol,
    )


def lamb_velocity(
    x,
    z,
    t,
    *,
    rho,
    vp,
    vs,
    force,
    stf,
    output="velocity",
    period_length=None,
    omega_imag=None,
    f_max=None,
    k_max=None,
    pad_factor=4,
    tol=1e-7,
):
    """Motion at any point ``(x, z)``, ``z <= 0``, of Lamb's plane-strain problem.

    Same method, conventions and optional parameters as
    :func:`lamb_surface_velocity`; ``x`` and ``z`` are broadcast against each
    other.  Points at depth converge faster than surface points (the
    wavenumber integrand decays like ``exp(k z)``).

    Parameters
    ----------
    x, z : float or array_like
        Receiver coordinates (m); ``z <= 0`` (the solid is ``z < 0``), and
        ``(x, z) != (0, 0)``.
    t : array_like
        Uniformly spaced times starting at 0 (s).
    rho, vp, vs, force, stf, output, period_length, omega_imag, f_max, \
k_max, pad_factor, tol
        See :func:`lamb_surface_velocity`.

    Returns
    -------
    vx, vz : ndarray
        Particle velocity (m/s), ``vz`` positive up, shape
        ``np.broadcast_shapes(np.shape(x), np.shape(z)) + (len(t),)``.
    """
    x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
    return _dwn(
        x, z, t, rho=rho, vp=vp, vs=vs, force=force, stf=stf, output=output,
        period_length=period_length, omega_imag=omega_imag, f_max=f_max,
        k_max=k_max, pad_factor=pad_factor, tol=tol,
    )


# --------------------------------------------------------------------------
# implementation
# --------------------------------------------------------------------------


def _time_axis(t):
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("t must be a 1-D array of at least two times")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0:
        raise ValueError("t must increase")
    if abs(t[0]) > 1e-9 * dt:
        raise ValueError(f"t must start at 0, got t[0]={t[0]!r}")
    if np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
        raise ValueError("t must be uniformly spaced")
    return t, dt


def _source_samples(stf, nt, n_fft, dt):
    """Load history on the padded grid, smoothly tapered to 0 near its end."""
    t_ext = np.arange(n_fft) * dt
    if callable(stf):
        samples = np.broadcast_to(np.asarray(stf(t_ext), dtype=float), t_ext.shape).copy()
    else:
        samples = np.asarray(stf, dtype=float)
        if samples.shape != (nt,):
            raise ValueError(f"stf array must have shape ({nt},), got {samples.shape}")
        samples = np.concatenate([samples, np.full(n_fft - nt, samples[-1])])
    if not np.all(np.isfinite(samples)):
        raise ValueError("stf must be finite")
    # Changing the load after the window cannot act inside it (causality);
    # the taper only keeps the wrapped-around tail smooth and small.
    t_end = (nt - 1) * dt
    t_a = t_end + 0.25 * (n_fft * dt - t_end)
    t_b = t_end + 0.75 * (n_fft * dt - t_end)
    ramp = np.clip((t_ext - t_a) / (t_b - t_a), 0.0, 1.0)
    return samples * 0.5 * (1.0 + np.cos(np.pi * ramp))


def _complex_frequencies(stf, nt, dt, output, omega_imag, f_max, pad_factor, tol):
    """The source's spectrum on the complex frequencies ``omega - i omega_I``.

    Returns ``(n_fft, omega_I, omega, w_c, spec, n_w)``: the padded FFT length, the
    imaginary part, the real and complex frequencies, the damped load's spectrum times
    ``i w_c`` for velocity (1 for displacement), and how many frequencies carry it
    (``f_max``, or where it falls below ``tol`` of its peak; 0 for a zero load). The
    time series is ``exp(omega_I t) irfft(H(w_c) spec)`` for a transfer function ``H``.
    """
    n_fft = _fft.next_fast_len(int(math.ceil(max(pad_factor, 1.5) * nt)), real=True)
    t_fft = n_fft * dt
    w_i = math.log(1e8) / t_fft if omega_imag is None else float(omega_imag)
    samples = _source_samples(stf, nt, n_fft, dt)
    t_ext = np.arange(n_fft) * dt
    spectrum = _fft.rfft(samples * np.exp(-w_i * t_ext))
    omega = 2.0 * math.pi * _fft.rfftfreq(n_fft, dt)
    w_c = omega - 1j * w_i
    factor = 1j * w_c if output == "velocity" else np.ones_like(w_c)
    spec = spectrum * factor
    weighted = np.abs(spec)
    if weighted.max() == 0:
        return n_fft, w_i, omega, w_c, spec, 0
    if f_max is None:
        n_w = int(np.nonzero(weighted > tol * weighted.max())[0][-1]) + 2
    else:
        n_w = int(np.searchsorted(omega, 2.0 * math.pi * f_max, side="right"))
    return n_fft, w_i, omega, w_c, spec, max(2, min(n_w, omega.size))


def _static_periodic(x, z, L, nu, mu):
    """Closed-form periodic sums of the static (Flamant) asymptotes, per unit F.

    ``uz0 = (2/L) sum_{n>=1} u_z0(k_n) cos(k_n x)`` and
    ``ux0 = (1/L) sum_{n>=1} 2i u_x0(k_n) sin(k_n x)`` with
    ``u_z0 = e^{kz} (-(1-nu)/k + z/2)/mu``,
    ``u_x0 = i e^{kz} ((1-2nu)/k + z)/(2 mu)``.
    """
    dk = 2.0 * math.pi / L
    theta = dk * x
    q = math.exp(dk * z)
    # 1 - 2 q cos(theta) + q^2, written without cancellation
    den = (1.0 - q) ** 2 + 4.0 * q * np.sin(0.5 * theta) ** 2
    uz0 = ((1.0 - nu) / (2.0 * math.pi) * np.log(den) + (z / L) * (q * np.cos(theta) - q * q) / den) / mu
    ux0 = -(
        (1.0 - 2.0 * nu) / (2.0 * math.pi) * np.arctan2(q * np.sin(theta), 1.0 - q * np.cos(theta))
        + (z / L) * q * np.sin(theta) / den
    ) / mu
    return uz0, ux0


def _kernel(k, w_c, z, vp, vs, mu, nu):
    """(k, omega) surface/depth displacement per unit F minus its static part.

    ``k`` has shape (1, N) and is > 0; ``w_c`` has shape (M, 1).
    """
    kp2 = (w_c / vp) ** 2
    ks2 = (w_c / vs) ** 2
    k2 = k * k
    nup = np.sqrt(k2 - kp2)
    nus = np.sqrt(k2 - ks2)
    beta = 2.0 * k2 - ks2
    pp = nup * nus
    large = k2 > 4.0 * np.abs(ks2)
    # Rayleigh function; for large k the rationalised form avoids the
    # cancellation of the k^4 terms.
    r_direct = beta * beta - 4.0 * k2 * pp
    with np.errstate(all="ignore"):
        num = ((-16.0 * (ks2 - kp2) * k2 + (24.0 * ks2 * ks2 - 16.0 * kp2 * ks2)) * k2 - 8.0 * ks2**3) * k2 + ks2**4
        r_stable = num / (beta * beta + 4.0 * k2 * pp)
    rayl = np.where(large, r_stable, r_direct)
    if z == 0.0:
        uz = ks2 * nup / (mu * rayl)
        with np.errstate(all="ignore"):
            g_stable = (4.0 * k2 * kp2 + ks2 * ks2 - 4.0 * kp2 * ks2) / (beta + 2.0 * pp)
        g = np.where(large, g_stable, beta - 2.0 * pp)
        ux = -1j * k * g / (mu * rayl)
        uz0 = -(1.0 - nu) / (mu * k)
        ux0 = 1j * (1.0 - 2.0 * nu) / (2.0 * mu * k)
    else:
        ep = np.exp(nup * z)
        es = np.exp(nus * z)
        uz = -nup * (beta * ep - 2.0 * k2 * es) / (mu * rayl)
        ux = -1j * k * (beta * ep - 2.0 * pp * es) / (mu * rayl)
        ekz = np.exp(k * z)
        uz0 = ekz * (-(1.0 - nu) / k + 0.5 * z) / mu
        ux0 = 0.5j * ekz * ((1.0 - 2.0 * nu) / k + z) / mu
    return uz - uz0, ux - ux0


def _kernel_k0(w_c, z, vp, vs, mu):
    """u_z at k = 0 (a plane P wave), per unit F; u_x vanishes there."""
    ks2 = (w_c / vs) ** 2
    nup = np.sqrt(-((w_c / vp) ** 2))
    return nup * np.exp(nup * z) / (mu * ks2)


def _dwn(x, z, t, *, rho, vp, vs, force, stf, output, period_length, omega_imag,
         f_max, k_max, pad_factor, tol):
    if output not in ("velocity", "displacement"):
        raise ValueError(f"output must be 'velocity' or 'displacement', got {output!r}")
    if not (rho > 0 and vs > 0 and vp > vs * math.sqrt(4.0 / 3.0)):
        raise ValueError("need rho > 0 and vp > sqrt(4/3) vs > 0")
    if np.any(z > 0):
        raise ValueError("receivers must be in the solid, z <= 0 (z points up)")
    if np.any((x == 0) & (z == 0)):
        raise ValueError("the motion at the load point x = z = 0 is singular")
    t, dt = _time_axis(t)
    nt = t.size
    shape = x.shape
    xf = x.ravel()
    zf = z.ravel()
    mu = rho * vs**2
    nu = (vp**2 - 2.0 * vs**2) / (2.0 * (vp**2 - vs**2))
    t_end = t[-1]

    n_fft, w_i, omega, w_c, spec, n_w = _complex_frequencies(stf, nt, dt, output, omega_imag, f_max, pad_factor,
                                                             tol)
    vx = np.zeros((xf.size, nt))
    vz = np.zeros((xf.size, nt))
    if force == 0 or n_w == 0:
        return vx.reshape(shape + (nt,)), vz.reshape(shape + (nt,))

    L = 1.1 * (np.max(np.abs(xf)) + vp * t_end) if period_length is None else float(period_length)
    dk = 2.0 * math.pi / L
    k_abs_max = 8.0 * abs(w_c[n_w - 1]) / vs if k_max is None else float(k_max)
    n_k_total = max(8, int(math.ceil(k_abs_max / dk)))
    kn = dk * np.arange(1, n_k_total + 1)

    uz_w = np.zeros((xf.size, omega.size), dtype=complex)
    ux_w = np.zeros((xf.size, omega.size), dtype=complex)
    for depth in np.unique(zf):
        sel = np.nonzero(zf == depth)[0]
        xs = xf[sel]
        cos_w = (2.0 / L) * np.cos(np.outer(kn, xs))
        sin_w = (2.0j / L) * np.sin(np.outer(kn, xs))
        g0z, g0x = _static_periodic(xs, depth, L, nu, mu)
        uz_w[sel, :n_w] = (g0z[:, None] + _kernel_k0(w_c[None, :n_w], depth, vp, vs, mu) / L)
        ux_w[sel, :n_w] = g0x[:, None]
        start = 0
        while start < n_w:
            stop = min(n_w, start + max(1, _CHUNK_ENTRIES // n_k_total))
            rz, rx = _kernel(kn[None, :], w_c[start:stop, None], depth, vp, vs, mu, nu)
            uz_w[sel, start:stop] += (rz @ cos_w).T
            ux_w[sel, start:stop] += (rx @ sin_w).T
            start = stop

    gain = force * np.exp(w_i * t[None, :])
    vz = _fft.irfft(uz_w * spec[None, :], n_fft, axis=1)[:, :nt] * gain
    vx = _fft.irfft(ux_w * spec[None, :], n_fft, axis=1)[:, :nt] * gain
    return vx.reshape(shape + (nt,)), vz.reshape(shape + (nt,))

