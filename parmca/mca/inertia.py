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


def all_masses(mat, area):
    """``rho A`` of every local automaton (owned and ghosts) from ``mat[:, 7]``: the same
    product as the solver's masses, so a pair's ``mu`` is the same number on both ranks."""
    return mat[:, 7] * area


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
def corrected_forces(n_own, ptr, ent, pa, pb, pstate, mt, a0, coef, force, extra, out):
    """``out_i = F_i + extra_i + coef sum_linked (m_i + m_j)/2 (a0_i - a0_j)``,
    ``coef = alpha / c_L``; the pairs in each automaton's CSR order (neighbour gid),
    so the sum is the same on any number of ranks. ``mt`` (n_tot,): the masses
    ``rho A`` of owned automata and ghosts (:func:`all_masses`)."""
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
            mu = 0.5 * (mt[i] + mt[o])
            cx += mu * (a0[i, 0] - a0[o, 0])
            cz += mu * (a0[i, 1] - a0[o, 1])
        out[i, 0] = (force[i, 0] + extra[i, 0]) + coef * cx
        out[i, 1] = (force[i, 1] + extra[i, 1]) + coef * cz


@njit(cache=True)
def kinetic_correction(npairs, n_own, pa, pb, pstate, mt, vprev, kin, coef):
    """``-1/2 alpha v(n-1/2) L v(n+1/2)`` over the linked pairs whose a-end is owned
    (each pair counted once over the ranks), ``coef = alpha / c_L``."""
    e = 0.0
    for p in range(npairs):
        a = pa[p]
        if a >= n_own or pstate[p] != 1:
            continue
        b = pb[p]
        mu = 0.5 * (mt[a] + mt[b])
        e += mu * ((vprev[a, 0] - vprev[b, 0]) * (kin[a, 2] - kin[b, 2])
                   + (vprev[a, 1] - vprev[b, 1]) * (kin[a, 3] - kin[b, 3]))
    return -0.5 * coef * e


# ---------------------------------------------------------------------- fused corrected step
# MCASolver.step with the corrected mass and valid pair sums: pass A installs the pair
# sums and the sources and forms a0, the ghosts' a0 are exchanged, pass B adds the
# correction and advances velocity and position. Each automaton does the arithmetic of
# the phases (compute_forces' install and sources, accelerations, corrected_forces,
# advance_velocity with the corrected force and a zero extra force, advance_position) in
# their order, so the results are those of the phase path to the bit
# (tests/physics/test_mca_dispersion_mass.py checks it).


@njit(cache=True)
def install_accelerations(n_own, dt, sums, S, qs_over_a, st5, src_idx, src_val, kin, extra, use_extra, mass,
                          group, gvel, fe, a0):
    """Pass A: averaged stress (columns 0-3 of ``st5``) as install_pair_sums writes it,
    ``fe = S sums + sources + extra`` and ``a0`` (:func:`accelerations`) of the owned
    automata."""
    ns = src_idx.shape[0]
    cs = 0
    for i in range(n_own):
        fx = S * sums[i, 0]
        fz = S * sums[i, 1]
        sxx = sums[i, 3] * qs_over_a
        szz = sums[i, 4] * qs_over_a
        st5[i, 0] = sxx
        st5[i, 1] = szz
        st5[i, 2] = sums[i, 5] * qs_over_a
        st5[i, 3] = 3.0 * st5[i, 4] - sxx - szz
        while cs < ns and src_idx[cs] == i:
            fx += src_val[cs, 0]
            fz += src_val[cs, 1]
            cs += 1
        if use_extra:
            fx += extra[i, 0]
            fz += extra[i, 1]
        else:
            fx += 0.0
            fz += 0.0
        fe[i, 0] = fx
        fe[i, 1] = fz
        g = group[i]
        if g > 0:
            a0[i, 0] = (gvel[g, 0] - kin[i, 2]) / dt
            a0[i, 1] = (gvel[g, 1] - kin[i, 3]) / dt
        else:
            a0[i, 0] = fx / mass[i]
            a0[i, 1] = fz / mass[i]


@njit(cache=True)
def corrected_advance(n_own, dt, ptr, ent, pa, pb, pstate, mt, a0, coef, fe, sums, S, q, kin, mass,
                      inertia, group, gvel, damp_idx, damp_eta, theta, xref):
    """Pass B: the corrected force (:func:`corrected_forces`), velocity and position of
    the owned automata; returns ``ke, kr, dmax`` as ``advance_automata`` does (the
    kinetic energies with the lumped mass; the solver adds the blend's share)."""
    ke = 0.0
    kr = 0.0
    dmax = 0.0
    nd = damp_idx.shape[0]
    cd = 0
    qS = q * S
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
            mu = 0.5 * (mt[i] + mt[o])
            cx += mu * (a0[i, 0] - a0[o, 0])
            cz += mu * (a0[i, 1] - a0[o, 1])
        fx = fe[i, 0] + coef * cx
        fz = fe[i, 1] + coef * cz
        tq = qS * sums[i, 2]
        damped = cd < nd and damp_idx[cd] == i
        k = cd
        if damped:
            cd += 1
        vx0 = kin[i, 2]
        vz0 = kin[i, 3]
        w0 = kin[i, 4]
        g = group[i]
        if g > 0:
            vx = gvel[g, 0]
            vz = gvel[g, 1]
            w = 0.0
        else:
            hx = 0.0
            hz = 0.0
            hr = 0.0
            if damped:
                hx = 0.5 * dt * damp_eta[k, 0]
                hz = 0.5 * dt * damp_eta[k, 1]
                hr = 0.5 * dt * damp_eta[k, 2]
            # (+ 0.0: the zero extra force of the phase path)
            if hx == 0.0 and hz == 0.0 and hr == 0.0:
                vx = vx0 + dt * (fx + 0.0) / mass[i]
                vz = vz0 + dt * (fz + 0.0) / mass[i]
                w = w0 + dt * tq / inertia[i]
            else:
                vx = ((1.0 - hx) * vx0 + dt * (fx + 0.0) / mass[i]) / (1.0 + hx)
                vz = ((1.0 - hz) * vz0 + dt * (fz + 0.0) / mass[i]) / (1.0 + hz)
                w = ((1.0 - hr) * w0 + dt * tq / inertia[i]) / (1.0 + hr)
        ke += 0.5 * mass[i] * (vx0 * vx + vz0 * vz)
        kr += 0.5 * inertia[i] * w0 * w
        kin[i, 2] = vx
        kin[i, 3] = vz
        kin[i, 4] = w
        x = kin[i, 0] + dt * vx
        z = kin[i, 1] + dt * vz
        kin[i, 0] = x
        kin[i, 1] = z
        theta[i] += dt * w
        dx = x - xref[i, 0]
        dz = z - xref[i, 1]
        d2 = dx * dx + dz * dz
        if d2 > dmax:
            dmax = d2
    return ke, kr, dmax
