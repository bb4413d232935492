"""Per-pass pair kernels of the MCA step: pair response, forces and averaged stress,
free-surface stress, plasticity and fracture, stored energy.

Array layouts: :mod:`.records` (columns) and :mod:`.kernels` (pairs, CSR). The
elastic step runs the fused walks of :mod:`.fused_kernels` instead of
:func:`pair_forces` and :func:`pair_stress` except on its first step and after a
neighbour search (pair_forces) and with plasticity or fracture (pair_stress).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .formulas import contact_response, out_of_plane, pair_force, pair_law, stress_terms
from .records import (LINKED, BROKEN, MAT_D, MAT_FRICTION, MAT_G, MAT_K, MAT_SIGMA_C, MAT_SIGMA_T, MAT_YIELD,
                      ST_MEAN, ST_XX, ST_XZ, ST_YY, ST_ZZ)


@njit(cache=True)
def pair_forces(n_own, ptr, ent, pn, psig, ptau, S, q, qs_over_a, st5, force, torque):
    """Forces, torques and averaged stress of the owned automata from the pair state
    (free-surface automata are corrected afterwards by :func:`surface_stress`)."""
    for i in range(n_own):
        fx = 0.0
        fz = 0.0
        tq = 0.0
        sxx = 0.0
        szz = 0.0
        sxz = 0.0
        for e in range(ptr[i], ptr[i + 1]):
            c = ent[e]
            if c >= 0:
                p = c
                sg = 1.0
            else:
                p = -c - 1
                sg = -1.0
            nx = pn[p, 0]
            nz = pn[p, 1]
            s = psig[p]
            t = ptau[p]
            px, pz = pair_force(s, t, nx, nz)
            fx += sg * px
            fz += sg * pz
            tq += t
            cxx, czz, cxz = stress_terms(s, t, nx, nz)
            sxx += cxx
            szz += czz
            sxz += cxz
        force[i, 0] = S * fx
        force[i, 1] = S * fz
        torque[i] = q * S * tq
        sxx *= qs_over_a
        szz *= qs_over_a
        sxz *= qs_over_a
        st5[i, ST_XX] = sxx
        st5[i, ST_ZZ] = szz
        st5[i, ST_XZ] = sxz
        st5[i, ST_YY] = out_of_plane(st5[i, ST_MEAN], sxx, szz)


@njit(cache=True)
def surface_stress(sidx, ptr, ent, pn, psig, ptau, qs_over_a, st5, cinv):
    """Averaged stress ``sym(T C)`` of the free-surface automata ``sidx`` (local indices):
    ``T = (q S/A) sum_present t (x) n`` (t the pair traction), ``C = cinv[k]`` the inverse
    of ``(q S/A) sum_present n n`` (see :mod:`.surface`). Overwrites st5[i, 0:4]."""
    for k in range(sidx.shape[0]):
        i = sidx[k]
        txx = 0.0
        tzz = 0.0
        txz = 0.0
        tzx = 0.0
        for e in range(ptr[i], ptr[i + 1]):
            c = ent[e]
            p = c if c >= 0 else -c - 1
            nx = pn[p, 0]
            nz = pn[p, 1]
            s = psig[p]
            t = ptau[p]
            fx, fz = pair_force(s, t, nx, nz)
            txx += fx * nx
            txz += fx * nz
            tzx += fz * nx
            tzz += fz * nz
        cxx = cinv[k, 0]
        czz = cinv[k, 1]
        cxz = cinv[k, 2]
        sxx = qs_over_a * (txx * cxx + txz * cxz)
        szz = qs_over_a * (tzx * cxz + tzz * czz)
        sxz = 0.5 * qs_over_a * (txx * cxz + txz * czz + tzx * cxx + tzz * cxz)
        st5[i, ST_XX] = sxx
        st5[i, ST_ZZ] = szz
        st5[i, ST_XZ] = sxz
        st5[i, ST_YY] = out_of_plane(st5[i, ST_MEAN], sxx, szz)


@njit(cache=True)
def averaged_stress(n_own, ptr, ent, pn, psig, ptau, qs_over_a, st5):
    """Averaged stress only (used before plasticity / fracture checks)."""
    for i in range(n_own):
        sxx = 0.0
        szz = 0.0
        sxz = 0.0
        for e in range(ptr[i], ptr[i + 1]):
            c = ent[e]
            p = c if c >= 0 else -c - 1
            nx = pn[p, 0]
            nz = pn[p, 1]
            s = psig[p]
            t = ptau[p]
            cxx, czz, cxz = stress_terms(s, t, nx, nz)
            sxx += cxx
            szz += czz
            sxz += cxz
        sxx *= qs_over_a
        szz *= qs_over_a
        sxz *= qs_over_a
        st5[i, ST_XX] = sxx
        st5[i, ST_ZZ] = szz
        st5[i, ST_XZ] = sxz
        st5[i, ST_YY] = out_of_plane(st5[i, ST_MEAN], sxx, szz)


@njit(cache=True)
def pair_stress(npairs, pa, pb, pdr, pdl, pr, pstate, mat, dth, q, two_q, psig, ptau):
    """Many-body pair response, symmetric in the two automata (sigma_ij = sigma_ji).

    With springs 2G_a/q, 2G_b/q in series (k = 2 G_a G_b / (q (G_a + G_b))) and the
    mean-stress terms split so the responses of both ends are equal:
    ``d sigma = k dr + w_a D_a K_a dth_a + w_b D_b K_b dth_b``, ``d tau = k dl``,
    ``w_a = G_b/(G_a+G_b)``. Unlinked pairs: zero when apart (r >= 2q), otherwise
    compression only and |tau| <= mu |sigma| (mu = mean of the two frictions).
    """
    for p in range(npairs):
        a = pa[p]
        b = pb[p]
        k, wa, wb = pair_law(mat[a, MAT_G], mat[b, MAT_G], q)
        ds = (k * pdr[p] + wa * mat[a, MAT_D] * mat[a, MAT_K] * dth[a]
              + wb * mat[b, MAT_D] * mat[b, MAT_K] * dth[b])
        s = psig[p] + ds
        t = ptau[p] + k * pdl[p]
        if pstate[p] != LINKED:
            s, t = contact_response(s, t, pr[p] >= two_q, mat[a, MAT_FRICTION] + mat[b, MAT_FRICTION])
        psig[p] = s
        ptau[p] = t


@njit(cache=True)
def _sigma_int(sxx, szz, sxz, syy):
    m = (sxx + szz + syy) / 3.0
    a = sxx - m
    b = szz - m
    c = syy - m
    return math.sqrt(1.5 * (a * a + b * b + c * c + 2.0 * sxz * sxz)), m


@njit(cache=True)
def plastic_fracture(npairs, pa, pb, pn, psig, ptau, pstate, pbroke, st5, mat, pmf, ptf, q, plastic, fracture):
    """Automaton-level von Mises plasticity and Drucker-Prager pair fracture.

    Plasticity: ``f_i = min(1, Y_i / sigma_int_i)`` from the trial averaged stress; the
    pair's deviatoric part is scaled by ``min(f_a, f_b)`` about the mean of the two mean
    stresses: ``sigma <- m + f (sigma - m)``, ``tau <- f tau``.
    Fracture (linked pairs): the pair tensor is the mean of the two averaged stresses
    with its nn and nt components replaced by the pair's sigma and tau; the pair breaks
    when ``0.5 (a+1) sigma_int + 1.5 (a-1) sigma_mean >= sigma_c``, ``a = sigma_c/sigma_t``
    (tension positive; sigma_c, sigma_t the smaller of the two automata's). Returns the
    number of pairs broken in this call and flags them in ``pbroke``.

    ``pmf`` (per pair) is 1 but along a corrected hexagonal surface row, where a pair's
    spring is ``f`` times stiffer and carries, besides its own stress, the in-plane force
    of the row's missing slots (parmca/mca/surface.py): the criterion reads the pair's
    own, ``sigma`` with its spring part ``p = sigma - w_a D_a sigma_mean_a - w_b D_b
    sigma_mean_b`` taken ``pmf = 1 / f`` times (``q`` the automata's radius). On a
    hexagonal free side's end pairs, whose normal and shear springs are ``f_n`` and
    ``f_t`` times stiffer, ``pmf = 1 / f_n`` and ``ptf = 1 / f_t`` (1 elsewhere): the
    criterion reads ``tau`` taken ``ptf`` times.
    """
    nb = 0
    for p in range(npairs):
        a = pa[p]
        b = pb[p]
        pbroke[p] = 0
        if plastic:
            fa = 1.0
            fb = 1.0
            sa, ma = _sigma_int(st5[a, ST_XX], st5[a, ST_ZZ], st5[a, ST_XZ], st5[a, ST_YY])
            sb, mb = _sigma_int(st5[b, ST_XX], st5[b, ST_ZZ], st5[b, ST_XZ], st5[b, ST_YY])
            if sa > mat[a, MAT_YIELD]:
                fa = mat[a, MAT_YIELD] / sa
            if sb > mat[b, MAT_YIELD]:
                fb = mat[b, MAT_YIELD] / sb
            f = min(fa, fb)
            if f < 1.0:
                m = 0.5 * (st5[a, ST_MEAN] + st5[b, ST_MEAN])
                psig[p] = m + f * (psig[p] - m)
                ptau[p] = f * ptau[p]
        if fracture and pstate[p] == LINKED:
            sc = min(mat[a, MAT_SIGMA_C], mat[b, MAT_SIGMA_C])
            if sc == np.inf:
                continue
            stt = min(mat[a, MAT_SIGMA_T], mat[b, MAT_SIGMA_T])
            ac = 0.0 if stt == np.inf else sc / stt
            nx = pn[p, 0]
            nz = pn[p, 1]
            txx = 0.5 * (st5[a, ST_XX] + st5[b, ST_XX])
            tzz = 0.5 * (st5[a, ST_ZZ] + st5[b, ST_ZZ])
            txz = 0.5 * (st5[a, ST_XZ] + st5[b, ST_XZ])
            tyy = 0.5 * (st5[a, ST_YY] + st5[b, ST_YY])
            ttt = txx * nz * nz + tzz * nx * nx - 2.0 * txz * nx * nz
            snn = psig[p]
            if pmf[p] != 1.0:
                _, wa, wb = pair_law(mat[a, MAT_G], mat[b, MAT_G], q)
                sp = snn - wa * mat[a, MAT_D] * st5[a, ST_MEAN] - wb * mat[b, MAT_D] * st5[b, ST_MEAN]
                snn -= (1.0 - pmf[p]) * sp
            sint, sm = _sigma_int(snn, ttt, ptau[p] * ptf[p], tyy)
            eq = 0.5 * (ac + 1.0) * sint + 1.5 * (ac - 1.0) * sm
            if eq >= sc:
                pstate[p] = BROKEN
                pbroke[p] = 1
                nb += 1
    return nb


@njit(cache=True)
def elastic_energy(npairs, n_own, pa, pb, psig, ptau, mat, st5, q, S, A, alpha):
    """Stored elastic energy of the pairs whose a-end is owned plus the owned mean-stress term.

    ``E = sum_pairs S (p^2 + tau^2) / (2k) + sum_i D_i A sigma_mean_i^2 / (2 K_i)`` with
    ``p = sigma - w_a D_a sigma_mean_a - w_b D_b sigma_mean_b`` (the pair-spring part).
    Exact (the potential of which the forces are the gradient) for the linear bonded
    model: W = sum_pairs (k S/2) (dr^2 + dl^2) + sum_i (D_i K_i A/2) theta_i^2 / alpha_i
    (alpha_i the free-surface factor, 1 in the bulk).
    """
    e = 0.0
    for p in range(npairs):
        a = pa[p]
        if a >= n_own:
            continue
        b = pb[p]
        k, wa, wb = pair_law(mat[a, MAT_G], mat[b, MAT_G], q)
        pp = psig[p] - wa * mat[a, MAT_D] * st5[a, ST_MEAN] - wb * mat[b, MAT_D] * st5[b, ST_MEAN]
        e += S * (pp * pp + ptau[p] * ptau[p]) / (2.0 * k)
    for i in range(n_own):
        if mat[i, MAT_K] > 0.0:
            e += mat[i, MAT_D] * A * st5[i, ST_MEAN] * st5[i, ST_MEAN] / (2.0 * mat[i, MAT_K] * alpha[i])
    return e
