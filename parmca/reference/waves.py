"""Elementary wave formulas used by the analytic reference solutions.

Everything is in SI units: density in kg/m^3, velocities in m/s, moduli in
Pa, times in s, frequencies in Hz.  Poisson's ratio is the usual
three-dimensional one; it is also the one that governs plane strain.

References
----------
Achenbach, J. D. (1973). *Wave Propagation in Elastic Solids*, North-Holland,
    sections 5.11 (Rayleigh waves).
Viktorov, I. A. (1967). *Rayleigh and Lamb Waves*, Plenum Press (the
    approximation ``c_R/c_s ~ (0.862 + 1.14 nu)/(1 + nu)``).
Ricker, N. (1953). The form and laws of propagation of seismic wavelets.
    *Geophysics* 18, 10-40.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "wave_speeds",
    "lame_from_velocities",
    "poisson_ratio",
    "rayleigh_speed",
    "ricker",
    "sin2_pulse",
    "normalised_l2_misfit",
]


def _bulk_shear(K, G, E, nu):
    """Return (K, G) from any two of the four isotropic elastic constants."""
    given = {n: v for n, v in (("K", K), ("G", G), ("E", E), ("nu", nu)) if v is not None}
    if len(given) != 2:
        raise ValueError(
            "give exactly two of K, G, E, nu (or vp and vs); got "
            + (", ".join(sorted(given)) or "none")
        )
    if K is not None and G is not None:
        pass
    elif E is not None and nu is not None:
        G = E / (2.0 * (1.0 + nu))
        K = E / (3.0 * (1.0 - 2.0 * nu))
    elif E is not None and G is not None:
        K = E * G / (3.0 * (3.0 * G - E))
    elif K is not None and nu is not None:
        G = 3.0 * K * (1.0 - 2.0 * nu) / (2.0 * (1.0 + nu))
    elif G is not None and nu is not None:
        K = 2.0 * G * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu))
    elif K is not None and E is not None:
        G = 3.0 * K * E / (9.0 * K - E)
    return K, G


def wave_speeds(rho, vp=None, vs=None, *, K=None, G=None, E=None, nu=None):
    """P- and S-wave speeds of an isotropic elastic solid.

    Give either both velocities, one velocity and Poisson's ratio ``nu``, or
    any two of the elastic constants ``K`` (bulk modulus), ``G`` (shear
    modulus), ``E`` (Young's modulus) and ``nu`` (Poisson's ratio).

    Parameters
    ----------
    rho : float
        Density (kg/m^3).
    vp, vs : float, optional
        P- and S-wave speeds (m/s).
    K, G, E : float, optional
        Bulk, shear and Young's moduli (Pa).
    nu : float, optional
        Poisson's ratio (dimensionless).

    Returns
    -------
    vp, vs : float
        P-wave speed ``sqrt((K + 4G/3)/rho)`` and S-wave speed
        ``sqrt(G/rho)`` (m/s).

    Raises
    ------
    ValueError
        If the combination of inputs does not determine both speeds, or the
        result is not physical (``rho <= 0``, ``G <= 0`` or ``K + 4G/3 <= G``).
    """
    if not rho > 0:
        raise ValueError(f"rho must be positive, got {rho!r}")
    if vp is not None or vs is not None:
        if K is not None or G is not None or E is not None:
            raise ValueError("give velocities or moduli, not both")
        if vp is not None and vs is not None:
            if nu is not None:
                raise ValueError("vp, vs and nu over-determine the material")
        elif nu is not None:
            ratio = math.sqrt(2.0 * (1.0 - nu) / (1.0 - 2.0 * nu))
            if vp is None:
                vp = vs * ratio
            else:
                vs = vp / ratio
        else:
            raise ValueError("give both vp and vs, or one of them and nu")
        vp, vs = float(vp), float(vs)
    else:
        K, G = _bulk_shear(K, G, E, nu)
        if not G > 0:
            raise ValueError(f"shear modulus must be positive, got {G!r}")
        vp = math.sqrt((K + 4.0 * G / 3.0) / rho)
        vs = math.sqrt(G / rho)
    if not (vs > 0 and vp > vs):
        raise ValueError(f"need 0 < vs < vp, got vp={vp!r}, vs={vs!r}")
    return vp, vs


def lame_from_velocities(rho, vp, vs):
    """Lame constants from density and wave speeds.

    Parameters
    ----------
    rho : float or array_like
        Density (kg/m^3).
    vp, vs : float or array_like
        P- and S-wave speeds (m/s).

    Returns
    -------
    lam, mu : float or ndarray
        ``lam = rho (vp^2 - 2 vs^2)`` and ``mu = rho vs^2`` (Pa).
    """
    mu = rho * vs**2
    lam = rho * vp**2 - 2.0 * mu
    return lam, mu


def poisson_ratio(vp, vs):
    """Poisson's ratio from the wave speeds.

    Parameters
    ----------
    vp, vs : float or array_like
        P- and S-wave speeds (m/s).

    Returns
    -------
    nu : float or ndarray
        ``(vp^2 - 2 vs^2) / (2 (vp^2 - vs^2))``.
    """
    vp2 = np.asarray(vp, dtype=float) ** 2
    vs2 = np.asarray(vs, dtype=float) ** 2
    out = (vp2 - 2.0 * vs2) / (2.0 * (vp2 - vs2))
    return float(out) if np.ndim(out) == 0 else out


def rayleigh_speed(vp, vs):
    """Rayleigh-wave speed of an elastic half-space.

    Solves the Rayleigh equation
    ``(2 - xi)^2 = 4 sqrt(1 - xi vs^2/vp^2) sqrt(1 - xi)`` for
    ``xi = c_R^2 / vs^2`` in its rationalised (cubic) form
    ``xi^3 - 8 xi^2 + (24 - 16 g) xi - 16 (1 - g) = 0``, ``g = vs^2/vp^2``,
    which has exactly one root in ``(0, 1)`` (Achenbach 1973, sec. 5.11).

    Parameters
    ----------
    vp, vs : float
        P- and S-wave speeds (m/s), ``vp > vs > 0``.

    Returns
    -------
    float
        Rayleigh speed ``c_R`` (m/s), ``0 < c_R < vs``; ``c_R = 0.919402 vs``
        at Poisson's ratio 0.25.
    """
    vp = float(vp)
    vs = float(vs)
    if not (vs > 0 and vp > vs):
        raise ValueError(f"need 0 < vs < vp, got vp={vp!r}, vs={vs!r}")
    g = (vs / vp) ** 2

    def cubic(xi):
        return ((xi - 8.0) * xi + (24.0 - 16.0 * g)) * xi - 16.0 * (1.0 - g)

    xi = brentq(cubic, 0.0, 1.0, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
    return vs * math.sqrt(xi)


def rayleigh_eigenfunction(vp, vs, rho, k, z):
    """Displacement of the Rayleigh mode of an elastic half-space ``z < 0`` at depth ``z``.

    ``u = (u_x, u_z) exp(i (k x - omega t))`` with ``omega = c_R k``: potentials
    ``phi = A exp(q z)``, ``psi = B exp(s z)`` (``q = k sqrt(1 - c_R^2/vp^2)``,
    ``s = k sqrt(1 - c_R^2/vs^2)``), ``u_x = d_x phi - d_z psi``, ``u_z = d_z phi + d_x psi``;
    the free surface's ``sigma_xz = 0`` gives ``B = 2 i k q A / (k^2 + s^2)``, so ::

        u_x = i k (exp(q z) - 2 q s / (k^2 + s^2) exp(s z)) A
        u_z =   q (exp(q z) - 2 k^2  / (k^2 + s^2) exp(s z)) A

    (``sigma_zz = 0`` holds by the Rayleigh equation; Achenbach 1973, sec. 5.11).
    ``A`` is real and positive and normalises the mode to unit mass per unit length of
    surface: ``int_{-inf}^0 rho |u|^2 dz = 1``, the normalisation under which a line
    force ``f exp(i k x)`` on the surface excites ``u(z) conj(u_z(0)) f / (omega_R^2 -
    omega^2)`` of this mode (modal superposition).

    Parameters
    ----------
    vp, vs, rho : float
        Wave speeds (m/s) and density (kg/m^3).
    k : float
        Wavenumber (1/m), ``k > 0``.
    z : float or array_like
        Height (m), ``z <= 0`` (0 is the surface).

    Returns
    -------
    ux, uz : complex ndarrays shaped like ``z`` (``u_x`` imaginary, ``u_z`` real)
    """
    z = np.asarray(z, float)
    if np.any(z > 0):
        raise ValueError("rayleigh_eigenfunction: the half-space is z <= 0")
    c = rayleigh_speed(vp, vs)
    q = k * math.sqrt(1.0 - (c / vp) ** 2)
    s = k * math.sqrt(1.0 - (c / vs) ** 2)
    c1 = 2.0 * q * s / (k * k + s * s)
    c2 = 2.0 * k * k / (k * k + s * s)
    # int of exp(a z) over z < 0 is 1/a
    norm = (k * k * (0.5 / q - 2.0 * c1 / (q + s) + 0.5 * c1 * c1 / s)
            + q * q * (0.5 / q - 2.0 * c2 / (q + s) + 0.5 * c2 * c2 / s))
    a = 1.0 / math.sqrt(rho * norm)
    ux = 1j * k * a * (np.exp(q * z) - c1 * np.exp(s * z))
    uz = (q * a * (np.exp(q * z) - c2 * np.exp(s * z))).astype(complex)
    return ux, uz


def ricker(t, f0, t0):
    """Ricker wavelet (second derivative of a Gaussian, peak value 1).

    Parameters
    ----------
    t : float or array_like
        Time (s).
    f0 : float
        Peak frequency (Hz).
    t0 : float
        Time of the central peak (s); ``t0 >= 1.2/f0`` makes the wavelet
        start below 1e-6 of its peak at ``t = 0``.

    Returns
    -------
    ndarray or float
        ``(1 - 2 pi^2 f0^2 (t - t0)^2) exp(-pi^2 f0^2 (t - t0)^2)``.
    """
    a = (np.pi * f0 * (np.asarray(t, dtype=float) - t0)) ** 2
    return (1.0 - 2.0 * a) * np.exp(-a)


def sin2_pulse(t, duration):
    """Smooth one-sided pulse ``sin^2(pi t / duration)`` on ``[0, duration]``.

    Parameters
    ----------
    t : float or array_like
        Time (s).
    duration : float
        Pulse length (s).

    Returns
    -------
    ndarray or float
        ``sin^2(pi t / duration)`` for ``0 <= t <= duration``, else 0.
    """
    t = np.asarray(t, dtype=float)
    inside = (t >= 0.0) & (t <= duration)
    return np.where(inside, np.sin(np.pi * t / duration) ** 2, 0.0)


def normalised_l2_misfit(trace, reference):
    """Normalised L2 misfit ``||trace - reference||_2 / ||reference||_2``.

    The norms run over all elements of the (broadcast) arrays, so a set of
    traces is compared as one.

    Parameters
    ----------
    trace, reference : array_like
        Arrays of the same shape (or broadcastable).

    Returns
    -------
    float
        The misfit (0 for identical arrays).

    Raises
    ------
    ValueError
        If the reference is identically zero.
    """
    trace = np.asarray(trace, dtype=float)
    reference = np.asarray(reference, dtype=float)
    ref_norm = np.linalg.norm(reference.ravel())
    if ref_norm == 0.0:
        raise ValueError("reference is identically zero; the normalised misfit is undefined")
    diff = np.broadcast_to(trace, np.broadcast_shapes(trace.shape, reference.shape)) - reference
    return float(np.linalg.norm(diff.ravel()) / ref_norm)
