"""Dispersion-corrected inertia of the automata (``MCASpec.mass = "corrected"``).

The lumped mass of the automata makes P, S and Rayleigh waves late by a phase error of
second order in ``d`` (docs/mca-dispersion.md). The correction replaces the inverse
mass of the translations by

    ``W = M^-1 + alpha M^-1 L M^-1``,  ``(L a)_i = sum_j mu_ij (a_i - a_j)``,

the sum over the LINKED pairs of automaton i (unlinked contacts and broken pairs couple
no inertia), ``mu_ij = (m_i + m_j) / (2 c_L)``, ``c_L = 3 z / 2`` (z = 4 square, 6 hex),
so that the symbol of ``M^-1 L`` is ``B(k) = (k d)^2/6 + O(k^4)`` on both packings (the
normalisation of the grid's ``M_L^-1 (M_L - M_C)``, :mod:`parmca.grid.kernels`). The step
is ``v(n+1/2) = v(n-1/2) + dt W F``: with ``a0 = F/m`` it adds
``(alpha / m_i) sum_j mu_ij (a0_i - a0_j)`` to the acceleration of automaton i, i.e.
``F_i`` becomes ``F_i + alpha sum_j mu_ij (a0_i - a0_j)``. The rows of ``L`` sum to
zero and ``mu_ij = mu_ji``, so the pair terms cancel in ``sum_i F_i``: linear momentum is
exact. ``W`` is symmetric positive definite, so leapfrog conserves
``1/2 v(n-1/2) W^-1 v(n+1/2) + E_el`` exactly; :meth:`MCASolver.energies` reports the
first-order form ``W^-1 ~ M - alpha L`` (as the grid does with its corrected mass).
Rotations keep their lumped inertia (the analysis: the blend of the rotation does not
change the acoustic branches at (k d)^2).

``a0`` of a prescribed automaton (``group > 0``) is its prescribed acceleration
``(v_g - v)/dt`` (0 for a fixed one): what its neighbours' correction must see.
"""
from __future__ import annotations

from numba import njit

#: the default blends: the Rayleigh-wave blends of docs/mca-dispersion.md at Poisson's
#: ratios 0.25-0.3 (square 0.373-0.352, hexagonal 0.552-0.520)
DEFAULT_MASS_BLEND = {"square": 0.36, "hex": 0.535}
#: coordination of each packing (``c_L = 3 z / 2``)
COORDINATION = {"square": 4, "hex": 6}


def laplacian_scale(packing: str) -> float:
    """``1 / c_L``: mu_ij = (m_i + m_j)/2 times this."""
    return 1.0 / (1.5 * COORDINATION[packing])


@njit(cache=True)
def accelerations(n_own, dt, force, extra, mass, kin, group, gvel, a0):
    """``a0 = (F + extra)/m`` of the owned automata, the prescribed acceleration for
    ``group > 0`` (rows of ghosts are left for the exchange)."""
    for i in range(n_own):
        g = group[i]
        if g > 0:
            a0[i, 0] = (gvel[g, 0] - kin[i, 2]) / dt
            a0[i, 1] = (gvel[g, 1] - kin[i, 3]) / dt
        else:
            a0[i, 0] = (force[i, 0] + extra[i, 0]) / mass[i]
            a0[i, 1] = (force[i, 1] + extra[i, 1]) / mass[i]


@njit(cache=True)
def corrected_forces(n_own, ptr, ent, pa, pb, pstate, mat, area, a0, coef, force, extra, out):
    """``out_i = F_i + extra_i + coef sum_linked (m_i + m_j)/2 (a0_i - a0_j)``,
    ``coef = alpha / c_L``; the pairs in each automaton's CSR order (neighbour gid),
    so the sum is the same on any number of ranks. The masses are ``rho A`` from
    ``mat[:, 7]`` (ghosts included): the same product as the solver's masses."""
    for i in range(n_own):
        cx = 0.0
        cz = 0.0
        for e in range(ptr[i], ptr[i + 1]):
            c = ent[e]
            if c >= 0:
                p = c
                o = pb[p]
            else:
                p = -c - 1
                o = pa[p]
            if pstate[p] != 1:
                continue
            mu = 0.5 * (mat[i, 7] * area + mat[o, 7] * area)
            cx += mu * (a0[i, 0] - a0[o, 0])
            cz += mu * (a0[i, 1] - a0[o, 1])
        out[i, 0] = (force[i, 0] + extra[i, 0]) + coef * cx
        out[i, 1] = (force[i, 1] + extra[i, 1]) + coef * cz


@njit(cache=True)
def kinetic_correction(npairs, n_own, pa, pb, pstate, mat, area, vprev, kin, coef):
    """``-1/2 alpha v(n-1/2) L v(n+1/2)`` over the linked pairs whose a-end is owned
    (each pair counted once over the ranks), ``coef = alpha / c_L``."""
    e = 0.0
    for p in range(npairs):
        a = pa[p]
        if a >= n_own or pstate[p] != 1:
            continue
        b = pb[p]
        mu = 0.5 * (mat[a, 7] * area + mat[b, 7] * area)
        e += mu * ((vprev[a, 0] - vprev[b, 0]) * (kin[a, 2] - kin[b, 2])
                   + (vprev[a, 1] - vprev[b, 1]) * (kin[a, 3] - kin[b, 3]))
    return -0.5 * coef * e
