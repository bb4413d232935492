"""numba kernels of the dispersion-corrected mass (:mod:`.inertia`; array conventions
and named columns: :mod:`.kernels`, :mod:`.records`).

``a0 = F/m`` of every automaton, then ``F_i + coef sum_linked mu_ij (a0_i - a0_j)``,
``coef = 1 / c_L``, ``mu_ij = (mt_i + mt_j)/2`` with the blend-weighted masses ``mt = alpha m``
(:mod:`.inertia`), summed over each automaton's CSR
entries (sorted by the neighbour's gid), so that the sum is the same on any number of
ranks. That walk over the linked pairs is written out in each kernel that needs it
(:func:`corrected_forces`, :func:`linked_neighbours`, :func:`surface_row_terms`): a
helper taking the arrays would be inlined but keep an atomic reference-count update of
each array per call (:mod:`.formulas`, BENCHMARKS.md). The fused pair of kernels
(:func:`install_accelerations`, :func:`corrected_advance`) does, per automaton, the
arithmetic of the phase kernels (:func:`.fused_kernels.install_pair_sums`, the sources,
:func:`accelerations`, :func:`corrected_forces`, :func:`.automaton_kernels.advance_velocity`
with the corrected force and a zero extra force, :func:`.automaton_kernels.advance_position`)
in their order, so both paths give the same bits (tests/physics/test_mca_dispersion_mass.py).
"""
from __future__ import annotations

from numba import njit

from .formulas import leapfrog, out_of_plane, strip_damp
from .records import (ETA_OMEGA, ETA_X, ETA_Z, KIN_OMEGA, KIN_VX, KIN_VZ, KIN_X, KIN_Z, LINKED, ST_MEAN, ST_XX,
                      ST_XZ, ST_YY, ST_ZZ, SUM_FX, SUM_FZ, SUM_TAU, SUM_XX, SUM_XZ, SUM_ZZ)

#: IEEE division as in the fused kernels (the divisors, masses and dt, are positive)
_JIT = dict(cache=True, error_model="numpy")


@njit(**_JIT)
def accelerations(n_own, dt, force, extra, mass, kin, group, gvel, a0):
    """``a0 = (F + extra)/m`` of the owned automata, the prescribed acceleration
    ``(v_g - v)/dt`` for ``group > 0`` (rows of ghosts are left for the exchange)."""
    for i in range(n_own):
        g = group[i]
        if g > 0:
            a0[i, 0] = (gvel[g, 0] - kin[i, KIN_VX]) / dt
            a0[i, 1] = (gvel[g, 1] - kin[i, KIN_VZ]) / dt
        else:
            a0[i, 0] = (force[i, 0] + extra[i, 0]) / mass[i]
            a0[i, 1] = (force[i, 1] + extra[i, 1]) / mass[i]


@njit(**_JIT)
def corrected_forces(n_own, ptr, ent, pa, pb, pstate, mt, a0, coef, force, extra, out):
    """``out_i = F_i + extra_i + coef sum_linked (m_i + m_j)/2 (a0_i - a0_j)``.
    ``mt`` (n_tot,): the masses ``rho A`` of owned automata and ghosts."""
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
            if pstate[p] != LINKED:
                continue
            mu = 0.5 * (mt[i] + mt[o])
            cx += mu * (a0[i, 0] - a0[o, 0])
            cz += mu * (a0[i, 1] - a0[o, 1])
        out[i, 0] = (force[i, 0] + extra[i, 0]) + coef * cx
        out[i, 1] = (force[i, 1] + extra[i, 1]) + coef * cz


@njit(**_JIT)
def surface_row_terms(sidx, top, ptr, ent, pa, pb, pstate, mt, a0, coef_s, out):
    """``out[k] = coef_s sum (m_i + m_j)/2 (a0_i,x - a0_j,x)`` of automaton ``i = sidx[k]``
    of the top row over its linked pairs to automata ``j`` of the top row (``top`` (n_tot,)
    flags): the surface blend along the row (:mod:`.inertia`). A top-row automaton has
    two such partners, so the sum does not depend on their order (the same on any
    number of ranks)."""
    for k in range(sidx.shape[0]):
        i = sidx[k]
        c = 0.0
        for e in range(ptr[i], ptr[i + 1]):
            ce = ent[e]
            if ce >= 0:
                p = ce
                o = pb[p]
            else:
                p = -ce - 1
                o = pa[p]
            if pstate[p] != LINKED or not top[o]:
                continue
            c += 0.5 * (mt[i] + mt[o]) * (a0[i, 0] - a0[o, 0])
        out[k] = coef_s * c


@njit(**_JIT)
def kinetic_correction(npairs, n_own, pa, pb, pstate, mt, vprev, kin, coef, top, mts, coef_s):
    """``-1/2 v(n-1/2) (L_alpha + alpha_s L_s) v(n+1/2)`` over the linked pairs whose a-end
    is owned (each pair counted once over the ranks): ``L_alpha`` with the pair masses
    ``mt`` (blend-weighted, :mod:`.inertia`) and ``coef = 1 / c_L``, ``L_s`` with the plain
    masses ``mts`` and ``coef_s = alpha_s / c_L`` on the x-components of the pairs between
    top-row automata (``top``); ``vprev`` (n_tot, 2)."""
    e = 0.0
    es = 0.0
    for p in range(npairs):
        a = pa[p]
        if a >= n_own or pstate[p] != LINKED:
            continue
        b = pb[p]
        mu = 0.5 * (mt[a] + mt[b])
        e += mu * ((vprev[a, 0] - vprev[b, 0]) * (kin[a, KIN_VX] - kin[b, KIN_VX])
                   + (vprev[a, 1] - vprev[b, 1]) * (kin[a, KIN_VZ] - kin[b, KIN_VZ]))
        if coef_s != 0.0 and top[a] and top[b]:
            es += 0.5 * (mts[a] + mts[b]) * (vprev[a, 0] - vprev[b, 0]) * (kin[a, KIN_VX] - kin[b, KIN_VX])
    return -0.5 * coef * e - 0.5 * coef_s * es


@njit(**_JIT)
def linked_neighbours(n_own, ptr, ent, pa, pb, pstate, lptr, lnb):
    """The linked neighbours of each owned automaton in CSR order (``lptr`` (n_own+1),
    ``lnb`` local indices, at least as long as ``ent``): the entries of ``ptr``/``ent``
    whose pair is LINKED, with the pair decoded to the neighbour's index once, so that the
    fused corrected step (:func:`corrected_advance`) walks only the pairs that couple
    inertia, in the same order (the same sums) without reading ``ent``, ``pstate`` and
    ``pa``/``pb`` per entry and step."""
    k = 0
    for i in range(n_own):
        lptr[i] = k
        for e in range(ptr[i], ptr[i + 1]):
            c = ent[e]
            if c >= 0:
                p = c
                o = pb[p]
            else:
                p = -c - 1
                o = pa[p]
            if pstate[p] == LINKED:
                lnb[k] = o
                k += 1
    lptr[n_own] = k


@njit(**_JIT)
def uniform_masses(mt):
    """True when all masses ``mt`` (owned and ghosts) are the same number."""
    for i in range(1, mt.shape[0]):
        if mt[i] != mt[0]:
            return False
    return True


@njit(**_JIT)
def install_accelerations(n_own, dt, sums, S, qs_over_a, st5, src_idx, src_val, kin, extra, use_extra, mass,
                          group, gvel, a0):
    """Pass A of the fused corrected step: averaged stress (``ST_XX .. ST_YY``) as
    install_pair_sums writes it and ``a0`` (:func:`accelerations`) of the owned automata,
    from ``fe = S sums + sources + extra``. ``use_extra``: as for
    :func:`.fused_kernels.advance_automata`. ``fe`` is not stored: :func:`corrected_advance`
    computes it again with the same operations (32 B per automaton less to write and read)."""
    ns = src_idx.shape[0]
    cs = 0
    for i in range(n_own):
        fx = S * sums[i, SUM_FX]
        fz = S * sums[i, SUM_FZ]
        sxx = sums[i, SUM_XX] * qs_over_a
        szz = sums[i, SUM_ZZ] * qs_over_a
        st5[i, ST_XX] = sxx
        st5[i, ST_ZZ] = szz
        st5[i, ST_XZ] = sums[i, SUM_XZ] * qs_over_a
        st5[i, ST_YY] = out_of_plane(st5[i, ST_MEAN], sxx, szz)
        g = group[i]
        if g > 0:
            # the prescribed acceleration does not depend on the force: skip it
            while cs < ns and src_idx[cs] == i:
                cs += 1
            a0[i, 0] = (gvel[g, 0] - kin[i, KIN_VX]) / dt
            a0[i, 1] = (gvel[g, 1] - kin[i, KIN_VZ]) / dt
            continue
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
        a0[i, 0] = fx / mass[i]
        a0[i, 1] = fz / mass[i]


@njit(**_JIT)
def corrected_advance(n_own, dt, lptr, lnb, mt, uniform, a0, coef, sidx, sterm, sums, S, q, src_idx, src_val, extra,
                      use_extra, kin, mass, inertia, group, gvel, damp_idx, damp_eta, theta, xref, strip_idx, strip_f):
    """Pass B of the fused corrected step: the corrected force (:func:`corrected_forces`,
    over the linked neighbours ``lptr``/``lnb`` of :func:`linked_neighbours`), velocity and
    position of the owned automata; returns ``ke, kr, dmax`` as
    :func:`.fused_kernels.advance_automata` does (the kinetic energies with the lumped
    mass; :mod:`.inertia` adds the blend's share).

    ``fe = S sums + sources + extra`` is computed as :func:`install_accelerations`
    computes it (the same operations in the same order, so the same values). With
    ``uniform`` (all of ``mt`` one number, :func:`uniform_masses`) the pair mass
    ``(m_i + m_j)/2`` is computed once (the same value for every pair) and the partners'
    masses are not read. ``strip_idx``, ``strip_f``: the absorbing strip's automata and
    factors, as :func:`.fused_kernels.advance_automata` takes them. ``sidx``, ``sterm``: the top-row
    automata (sorted) and their surface-blend x-forces (:func:`surface_row_terms`), added
    after the pair sum as the phase path adds them."""
    ke = 0.0
    kr = 0.0
    dmax = 0.0
    ns = src_idx.shape[0]
    nd = damp_idx.shape[0]
    cs = 0
    cd = 0
    cf = 0
    nsp = sidx.shape[0]
    cp = 0
    qS = q * S
    mu0 = 0.5 * (mt[0] + mt[0]) if uniform and mt.shape[0] > 0 else 0.0
    for i in range(n_own):
        cx = 0.0
        cz = 0.0
        ax = a0[i, 0]
        az = a0[i, 1]
        if uniform:
            for k in range(lptr[i], lptr[i + 1]):
                o = lnb[k]
                cx += mu0 * (ax - a0[o, 0])
                cz += mu0 * (az - a0[o, 1])
        else:
            mi = mt[i]
            for k in range(lptr[i], lptr[i + 1]):
                o = lnb[k]
                mu = 0.5 * (mi + mt[o])
                cx += mu * (ax - a0[o, 0])
                cz += mu * (az - a0[o, 1])
        # fe, as install_accelerations computes it
        fx = S * sums[i, SUM_FX]
        fz = S * sums[i, SUM_FZ]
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
        fx = fx + coef * cx
        fz = fz + coef * cz
        while cp < nsp and sidx[cp] == i:
            fx = fx + sterm[cp]
            cp += 1
        tq = qS * sums[i, SUM_TAU]
        damped = cd < nd and damp_idx[cd] == i
        k = cd
        if damped:
            cd += 1
        vx0 = kin[i, KIN_VX]
        vz0 = kin[i, KIN_VZ]
        w0 = kin[i, KIN_OMEGA]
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
                hx = 0.5 * dt * damp_eta[k, ETA_X]
                hz = 0.5 * dt * damp_eta[k, ETA_Z]
                hr = 0.5 * dt * damp_eta[k, ETA_OMEGA]
            # + 0.0: the zero extra force of the phase path (same bits)
            vx, vz, w = leapfrog(vx0, vz0, w0, fx + 0.0, fz + 0.0, tq, mass[i], inertia[i], dt, hx, hz, hr)
        ke += 0.5 * mass[i] * (vx0 * vx + vz0 * vz)
        kr += 0.5 * inertia[i] * w0 * w
        vx, vz, w, cf = strip_damp(i, cf, strip_idx, strip_f, vx, vz, w)
        kin[i, KIN_VX] = vx
        kin[i, KIN_VZ] = vz
        kin[i, KIN_OMEGA] = w
        x = kin[i, KIN_X] + dt * vx
        z = kin[i, KIN_Z] + dt * vz
        kin[i, KIN_X] = x
        kin[i, KIN_Z] = z
        theta[i] += dt * w
        dx = x - xref[i, 0]
        dz = z - xref[i, 1]
        d2 = dx * dx + dz * dz
        if d2 > dmax:
            dmax = d2
    return ke, kr, dmax
