r"""A pressurised cylindrical cavity in an infinite elastic medium (plane strain).

Problem and conventions
-----------------------
A circular hole of radius ``a`` in an unbounded, isotropic, linear elastic solid; its
wall carries the pressure ``pressure * stf(t)`` (Pa, positive pushes the wall out: the
radial stress at the wall is ``sigma_rr(a, t) = -pressure * stf(t)``, tension positive).
The solid is at rest for ``t < 0``. The motion is radial and depends on ``r`` and ``t``
only: a cylindrical P wave (no S wave is excited). Returned: the radial particle
velocity ``v_r`` (m/s, positive outwards) or displacement.

Method
------
Frequency domain with a complex frequency, as :mod:`parmca.reference.lamb` (time
dependence ``exp(i omega t)``, ``omega -> omega - i omega_I``, the result multiplied
back by ``exp(omega_I t)``). The displacement potential of the outgoing wave is
``phi = A H0(k r)``, ``k = omega / vp``, ``H_n`` the Hankel functions of the second
kind (outgoing for ``exp(i omega t)``); ``u_r = phi' = -A k H1(k r)`` and

    ``sigma_rr = -A k^2 [(lambda + 2 mu) H0(k r) - 2 mu H1(k r) / (k r)]``,

so the wall condition gives ``A = p / (k^2 [(lambda + 2 mu) H0(k a) - 2 mu H1(k a) /
(k a)])``. Its static limit (``k -> 0``) is Lame's ``u_r = p a^2 / (2 mu r)``
(Timoshenko & Goodier 1970, section 30); the transient problem is Selberg's (1952) and
Miklowitz's (1978, section 4.9). The exponentially scaled Hankel functions keep the
ratio ``H1(k r) / H0(k a)`` finite at high frequency.

Accuracy
--------
Checked in ``tests/physics/test_cavity_reference.py``: the static limit of a step
pressure (``u_r -> p a^2 / (2 mu r)``), causality (nothing before ``(r - a) / vp``),
the radial equation of motion and the wall's traction by finite differences of the
returned field.

References
----------
Selberg, H. L. (1952). Transient compression waves from spherical and cylindrical
    cavities. *Arkiv for Fysik* 5, 97-108.
Miklowitz, J. (1978). *The Theory of Elastic Waves and Waveguides*, North-Holland.
Timoshenko, S. P. & Goodier, J. N. (1970). *Theory of Elasticity*, 3rd ed., McGraw-Hill.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import fft as _fft
from scipy.special import hankel2e

from .lamb import _complex_frequencies, _time_axis


def cavity_velocity(r, t, *, rho, vp, vs, radius, pressure, stf, output="velocity", omega_imag=None,
                    f_max=None, pad_factor=4, tol=1e-7):
    """Radial motion at distances ``r`` from the axis of a pressurised cylindrical cavity.

    Parameters
    ----------
    r : float or array_like
        Distances from the cavity's axis (m), ``r >= radius``.
    t : array_like
        Uniformly spaced times starting at 0 (s).
    rho, vp, vs : float
        Density (kg/m^3), P and S speeds (m/s).
    radius : float
        Cavity radius ``a`` (m).
    pressure : float
        Pressure amplitude (Pa), positive pushes the wall out.
    stf : callable or array_like
        Pressure history (dimensionless), a function of time or samples on ``t``.
    output : {"velocity", "displacement"}, optional
    omega_imag : float, optional
        Imaginary part of the frequency (1/s); default ``ln(1e8) / T_fft``.
    f_max : float, optional
        Highest frequency used (Hz); default: where the spectrum falls below ``tol`` of
        its peak.
    pad_factor : int, optional
        FFT length in units of ``len(t)``.
    tol : float, optional
        Relative spectral threshold of the default ``f_max``.

    Returns
    -------
    ndarray
        ``v_r`` (or ``u_r``), shape ``np.shape(r) + (len(t),)``.
    """
    if output not in ("velocity", "displacement"):
        raise ValueError(f"output must be 'velocity' or 'displacement', got {output!r}")
    if not (rho > 0 and vs > 0 and vp > vs * math.sqrt(4.0 / 3.0)):
        raise ValueError("need rho > 0 and vp > sqrt(4/3) vs > 0")
    if not radius > 0:
        raise ValueError(f"radius = {radius!r} must be > 0")
    r = np.asarray(r, dtype=float)
    if np.any(r < radius * (1.0 - 1e-12)):
        raise ValueError("receivers must lie in the solid, r >= radius")
    t, dt = _time_axis(t)
    nt = t.size
    mu = rho * vs ** 2
    lam2mu = rho * vp ** 2
    n_fft, w_i, omega, w_c, spec, n_w = _complex_frequencies(stf, nt, dt, output, omega_imag, f_max, pad_factor,
                                                             tol)
    out = np.zeros((r.size, nt))
    if pressure == 0 or n_w == 0:
        return out.reshape(r.shape + (nt,))
    k = w_c[:n_w] / vp
    ka = k * radius
    # H_n(z) = hankel2e(n, z) exp(-i z): the common factor exp(-i k (r - a)) is the
    # travel from the wall
    wall = lam2mu * hankel2e(0, ka) - 2.0 * mu * hankel2e(1, ka) / ka
    amp = pressure / (k ** 2 * wall)
    kr = k[None, :] * r.ravel()[:, None]
    u = -amp[None, :] * k[None, :] * hankel2e(1, kr) * np.exp(-1j * k[None, :] * (r.ravel()[:, None] - radius))
    resp = np.zeros((r.size, omega.size), dtype=complex)
    resp[:, :n_w] = u * spec[None, :n_w]
    full = _fft.irfft(resp, n=n_fft, axis=1)[:, :nt] * np.exp(w_i * t)[None, :]
    return full.reshape(r.shape + (nt,))
