"""The scalar formulas of the MCA model, each written once (model: ``docs/physics.md``,
and the module docstring of :mod:`parmca.mca.solver`).

The kernels of :mod:`parmca.mca` and :mod:`parmca.coupling` call these small
functions per pair, contact or automaton. They are plain ``@njit`` functions of
scalars returning scalars: numba compiles each one separately and LLVM inlines it
into the calling loop (no call is left in the kernels' LLVM IR). They take no arrays:
an array argument costs an atomic reference-count increment and decrement per call,
which inlining does not remove (measured, see ``BENCHMARKS.md``). The arithmetic is written
in exactly the order the kernels used before, so every result is the same to the bit
(no ``fastmath``: LLVM does not reorder floating-point operations).

They use IEEE division (``error_model="numpy"``), like the fused kernels: the
divisors (sums of shear moduli, masses, ``1 + eta dt/2``) are positive.

numba's on-disk cache (``cache=True``) checks only the source file of the kernel it
loads, not of the functions that kernel calls: after changing a formula here, clear the
``__pycache__`` folders of ``parmca/mca`` and ``parmca/coupling``.
"""
from __future__ import annotations

from numba import njit


_JIT = dict(cache=True, error_model="numpy")


@njit(**_JIT)
def pair_law(ga, gb, q):
    """Stiffness and mean-stress shares of a pair of shear moduli ``ga``, ``gb``.

    Two springs ``2 G_a/q`` and ``2 G_b/q`` in series: ``k = 2 G_a G_b / (q (G_a + G_b))``
    (``2G/d`` for equal materials); automaton a's share of the pair's mean-stress term
    is ``w_a = G_b/(G_a + G_b)``, b's ``w_b = G_a/(G_a + G_b)``. Returns ``(k, w_a, w_b)``.
    """
    gs = ga + gb
    return 2.0 * ga * gb / (q * gs), gb / gs, ga / gs


@njit(**_JIT)
def contact_response(s, t, apart, friction_sum):
    """The new ``(sigma, tau)`` of an UNLINKED pair from its elastic trial values ``s``,
    ``t``: nothing when apart (``r >= 2q``), otherwise compression only and
    ``|tau| <= mu |sigma|``, ``mu = friction_sum / 2`` the mean of the two automata's
    friction coefficients. (Linked pairs keep the trial values.)"""
    if apart:
        return 0.0, 0.0
    if s > 0.0:
        s = 0.0
    lim = -0.5 * friction_sum * s
    if t > lim:
        t = lim
    elif t < -lim:
        t = -lim
    return s, t


@njit(**_JIT)
def strain_share(dr, g_self, g_other):
    """Automaton's share ``dr G_o/(G_i + G_o)`` of a pair elongation ``dr`` in its
    volumetric strain sum (the elongation of its own spring of the two in series)."""
    return dr * g_other / (g_self + g_other)


@njit(**_JIT)
def strain_increment(acc, s_over_a, alpha_i):
    """Volumetric strain increment ``d theta_i = alpha_i (S/A) acc`` of automaton i from
    its strain sum ``acc`` (``alpha_i``: the free-surface factor, 1 in the bulk, where
    the product is skipped)."""
    d = s_over_a * acc
    if alpha_i != 1.0:
        d *= alpha_i
    return d


@njit(**_JIT)
def mean_stress_increment(kb, d):
    """Mean-stress increment ``K_i d theta`` of a volumetric strain increment ``d`` (same
    step, not lagged)."""
    return kb * d


@njit(**_JIT)
def pair_force(s, t, nx, nz):
    """Traction ``sigma n + tau t`` (t = (-n_z, n_x)) of a pair or contact on its a-end,
    per unit contact length: ``(fx, fz)``."""
    return s * nx - t * nz, s * nz + t * nx


@njit(**_JIT)
def stress_terms(s, t, nx, nz):
    """A pair's contribution ``sigma n n + tau sym(n t)`` to the averaged stress (before
    the factor ``q S / A``): ``(xx, zz, xz)``."""
    return s * nx * nx - t * nx * nz, s * nz * nz + t * nx * nz, s * nx * nz + 0.5 * t * (nx * nx - nz * nz)


@njit(**_JIT)
def out_of_plane(mean, sxx, szz):
    """Out-of-plane stress ``sigma_yy = 3 sigma_mean - sigma_xx - sigma_zz``."""
    return 3.0 * mean - sxx - szz


@njit(**_JIT)
def leapfrog(vx0, vz0, w0, fx, fz, tq, m, inertia, dt, hx, hz, hr):
    """Velocity update ``v(n-1/2) -> v(n+1/2)`` of one automaton under force ``(fx, fz)``
    and torque ``tq``, with the damping rates applied implicitly at the mid-point:
    ``v+ = ((1 - h) v- + dt F/m) / (1 + h)``, ``h = eta dt/2`` (stable for any eta).
    Undamped (all ``h`` zero): ``v+ = v- + dt F/m``, the same values without three
    exact divisions by 1. Returns ``(vx, vz, omega)``."""
    if hx == 0.0 and hz == 0.0 and hr == 0.0:
        return vx0 + dt * fx / m, vz0 + dt * fz / m, w0 + dt * tq / inertia
    return (((1.0 - hx) * vx0 + dt * fx / m) / (1.0 + hx), ((1.0 - hz) * vz0 + dt * fz / m) / (1.0 + hz),
            ((1.0 - hr) * w0 + dt * tq / inertia) / (1.0 + hr))


@njit(**_JIT)
def strip_damp(i, cf, strip_idx, strip_f, vx, vz, w):
    """The absorbing strip's factor on automaton ``i``'s new velocity and spin, walking the
    sorted ``strip_idx`` (cursor ``cf``) alongside the automata: returns ``(vx, vz, w, cf)``,
    unchanged for an automaton outside the strip."""
    if cf < strip_idx.shape[0] and strip_idx[cf] == i:
        sf = strip_f[cf]
        return vx * sf, vz * sf, w * sf, cf + 1
    return vx, vz, w, cf
