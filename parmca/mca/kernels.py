"""numba kernels of the MCA time step (no Python loop over automata or pairs).

Array conventions (local arrays of one rank; owned automata first, then ghosts):

``kin``  (n_tot, 5)  x, z, vx, vz, omega
``mat``  (n_tot, 8)  G, K, D, yield_stress, sigma_c, sigma_t, friction, rho
``st5``  (n_tot, 5)  averaged stress xx, zz, xz, yy (out of plane), mean stress
``dth``  (n_tot,)    volumetric strain increment of the current step
pairs    ``pa, pb`` local indices with gid[pa] < gid[pb]; ``pn`` (np, 2) unit vector
         from a to b; ``pr`` distance; ``psig, ptau`` specific normal and tangential
         force (Pa, tension positive; tau along t = (-n_z, n_x)); ``pstate`` 1 linked,
         0 unlinked contact, 2 broken (unlinked, was linked); ``pdr, pdl`` increments.
CSR      ``ptr`` (n_own+1), ``ent``: entry ``c >= 0`` is pair c seen from its a-end,
         ``c < 0`` pair ``-c-1`` seen from its b-end; entries of one automaton are sorted
         by the neighbour's gid, which fixes every summation order.
``pend``  (n_own,)  pair cursor of the fused elastic walks (:func:`kinematics_mean_strain`,
         :func:`pair_stress_sums`): pairs before ``pend[i]`` have a-end gid <= gid_i. The
         fused walks scatter each pair's contributions to its owned ends in pair order,
         which is each automaton's neighbour-gid order, so they sum exactly as the
         per-pass kernels do: pair_forces (still used for the first step and after a
         neighbour search), pair_stress (still used with plasticity/fracture),
         pair_kinematics and mean_strain (the reference formulas, which the solver no
         longer calls; tests/unit/test_mca_api.py checks the fused walk against them
         to the bit).
``pfirst`` (n_own,)  first pair of each owned automaton (:func:`first_pairs`): the fused
         walks start an automaton's sums there instead of zeroing them in a pass of
         their own.

Elastic step of :meth:`MCASolver.step`: the two fused pair walks, then ONE pass over the
automata, :func:`advance_automata` (pair-sum install, sources, velocity, position),
instead of install_pair_sums, advance_velocity and advance_position; the phase API
(which couplings use to add forces in between) keeps these three.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

LINKED = 1
CONTACT = 0
BROKEN = 2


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
            fx += sg * (s * nx - t * nz)
            fz += sg * (s * nz + t * nx)
            tq += t
            sxx += s * nx * nx - t * nx * nz
            szz += s * nz * nz + t * nx * nz
            sxz += s * nx * nz + 0.5 * t * (nx * nx - nz * nz)
        force[i, 0] = S * fx
        force[i, 1] = S * fz
        torque[i] = q * S * tq
        sxx *= qs_over_a
        szz *= qs_over_a
        sxz *= qs_over_a
        st5[i, 0] = sxx
        st5[i, 1] = szz
        st5[i, 2] = sxz
        st5[i, 3] = 3.0 * st5[i, 4] - sxx - szz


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
            fx = s * nx - t * nz
            fz = s * nz + t * nx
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
        st5[i, 0] = sxx
        st5[i, 1] = szz
        st5[i, 2] = sxz
        st5[i, 3] = 3.0 * st5[i, 4] - sxx - szz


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
            sxx += s * nx * nx - t * nx * nz
            szz += s * nz * nz + t * nx * nz
            sxz += s * nx * nz + 0.5 * t * (nx * nx - nz * nz)
        sxx *= qs_over_a
        szz *= qs_over_a
        sxz *= qs_over_a
        st5[i, 0] = sxx
        st5[i, 1] = szz
        st5[i, 2] = sxz
        st5[i, 3] = 3.0 * st5[i, 4] - sxx - szz


@njit(cache=True)
def advance_velocity(n_own, dt, kin, force, torque, extra, mass, inertia, eta, group, gvel):
    """Leapfrog velocity update v(n-1/2) -> v(n+1/2); returns the time-centred energies.

    Damping rates ``eta`` (n, 3) (x, z, rotation; 1/s) are applied implicitly at the
    mid-point: ``v+ = ((1 - eta dt/2) v- + dt F/m) / (1 + eta dt/2)``, stable for any
    eta. Automata of ``group > 0`` take the prescribed velocity ``gvel[group]`` and
    omega = 0. Returns ``sum 1/2 m v- . v+`` and ``sum 1/2 I w- w+`` (the kinetic
    energy at the whole step that leapfrog conserves exactly with the stored energy
    in the linear regime).
    """
    ke = 0.0
    kr = 0.0
    for i in range(n_own):
        vx0 = kin[i, 2]
        vz0 = kin[i, 3]
        w0 = kin[i, 4]
        g = group[i]
        if g > 0:
            vx = gvel[g, 0]
            vz = gvel[g, 1]
            w = 0.0
        else:
            hx = 0.5 * dt * eta[i, 0]
            hz = 0.5 * dt * eta[i, 1]
            hr = 0.5 * dt * eta[i, 2]
            if hx == 0.0 and hz == 0.0 and hr == 0.0:
                # undamped: the same values without the three exact divisions by 1.0
                vx = vx0 + dt * (force[i, 0] + extra[i, 0]) / mass[i]
                vz = vz0 + dt * (force[i, 1] + extra[i, 1]) / mass[i]
                w = w0 + dt * torque[i] / inertia[i]
            else:
                vx = ((1.0 - hx) * vx0 + dt * (force[i, 0] + extra[i, 0]) / mass[i]) / (1.0 + hx)
                vz = ((1.0 - hz) * vz0 + dt * (force[i, 1] + extra[i, 1]) / mass[i]) / (1.0 + hz)
                w = ((1.0 - hr) * w0 + dt * torque[i] / inertia[i]) / (1.0 + hr)
        ke += 0.5 * mass[i] * (vx0 * vx + vz0 * vz)
        kr += 0.5 * inertia[i] * w0 * w
        kin[i, 2] = vx
        kin[i, 3] = vz
        kin[i, 4] = w
    return ke, kr


@njit(cache=True)
def advance_position(n_own, dt, kin, theta, xref):
    """x(n) -> x(n+1), angle too; returns the largest squared move since the last search."""
    dmax = 0.0
    for i in range(n_own):
        x = kin[i, 0] + dt * kin[i, 2]
        z = kin[i, 1] + dt * kin[i, 3]
        kin[i, 0] = x
        kin[i, 1] = z
        theta[i] += dt * kin[i, 4]
        dx = x - xref[i, 0]
        dz = z - xref[i, 1]
        d2 = dx * dx + dz * dz
        if d2 > dmax:
            dmax = d2
    return dmax


@njit(cache=True)
def pair_kinematics(npairs, pa, pb, kin, pn, pr, pdr, pdl, q, dt):
    """Normal and shear increments of every pair from the new positions and velocities.

    ``dr = r(n+1) - r(n)`` (exact distance change, objective under rigid rotation);
    ``dl = [(V_b - V_a) . t - (w_a + w_b) q] dt`` with t the tangent of the mid-step
    direction ``(n(n) + n(n+1))/|...|``. Stores the new n and r.
    """
    for p in range(npairs):
        a = pa[p]
        b = pb[p]
        dx = kin[b, 0] - kin[a, 0]
        dz = kin[b, 1] - kin[a, 1]
        r = math.sqrt(dx * dx + dz * dz)
        nx = dx / r
        nz = dz / r
        mx = nx + pn[p, 0]
        mz = nz + pn[p, 1]
        mn = math.sqrt(mx * mx + mz * mz)
        tx = -mz / mn
        tz = mx / mn
        dvx = kin[b, 2] - kin[a, 2]
        dvz = kin[b, 3] - kin[a, 3]
        pdr[p] = r - pr[p]
        pdl[p] = (dvx * tx + dvz * tz - q * (kin[a, 4] + kin[b, 4])) * dt
        pr[p] = r
        pn[p, 0] = nx
        pn[p, 1] = nz


@njit(cache=True)
def mean_strain(n_own, ptr, ent, pa, pb, pdr, pr, pstate, mat, s_over_a, two_q, alpha, dth, st5):
    """Volumetric strain increment of each owned automaton and its mean stress.

    ``dth_i = (S/A) sum_j w_ij dr_ij`` over linked pairs and unlinked pairs in contact,
    with ``w_ij = G_j/(G_i + G_j)`` the share of the pair elongation taken by automaton i
    when the pair acts as two springs 2G_i/q, 2G_j/q in series (1/2 for equal
    materials, so dth = (q S/A) sum dr/d = trace of a uniform strain increment).
    ``sigma_mean += K dth`` (same step: no lag). Free-surface automata scale the sum
    by ``alpha_i`` (1 in the bulk; see :mod:`.surface`).
    """
    for i in range(n_own):
        gi = mat[i, 0]
        acc = 0.0
        for e in range(ptr[i], ptr[i + 1]):
            c = ent[e]
            if c >= 0:
                p = c
                o = pb[p]
            else:
                p = -c - 1
                o = pa[p]
            if pstate[p] == 1 or pr[p] < two_q:
                go = mat[o, 0]
                acc += pdr[p] * go / (gi + go)
        d = s_over_a * acc
        if alpha[i] != 1.0:
            d *= alpha[i]
        dth[i] = d
        st5[i, 4] += mat[i, 1] * d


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
        ga = mat[a, 0]
        gb = mat[b, 0]
        gs = ga + gb
        k = 2.0 * ga * gb / (q * gs)
        ds = k * pdr[p] + (gb / gs) * mat[a, 2] * mat[a, 1] * dth[a] + (ga / gs) * mat[b, 2] * mat[b, 1] * dth[b]
        s = psig[p] + ds
        t = ptau[p] + k * pdl[p]
        if pstate[p] != 1:
            if pr[p] >= two_q:
                s = 0.0
                t = 0.0
            else:
                if s > 0.0:
                    s = 0.0
                lim = -0.5 * (mat[a, 6] + mat[b, 6]) * s
                if t > lim:
                    t = lim
                elif t < -lim:
                    t = -lim
        psig[p] = s
        ptau[p] = t


# ---------------------------------------------------------------------- fused elastic step
# The two kernels below walk the pairs in their stored order (by (gid_a, gid_b)) and the
# owned automata in gid order together: ``pend[i]`` is the number of pairs whose a-end
# gid is at most gid_i, so once the pairs before ``pend[i]`` are done, every pair of
# automaton i is (its b-end pairs have a lower a-end gid). Each pair and each automaton
# does exactly the arithmetic of pair_kinematics / mean_strain / pair_stress /
# pair_forces, in the same order, so the results are the same to the bit; the pairs are
# streamed once per pass instead of once per kernel, and the partner rows an automaton
# reads were touched a column (nrows automata) earlier, i.e. are still in cache.


@njit(cache=True)
def pair_cursor(n_own, npairs, gid, pa, pend):
    """``pend[i]`` = number of pairs with gid[pa] <= gid[i] (pairs sorted by (gid_a, gid_b),
    owned automata sorted by gid)."""
    p = 0
    for i in range(n_own):
        g = gid[i]
        while p < npairs and gid[pa[p]] <= g:
            p += 1
        pend[i] = p


@njit(cache=True)
def first_pairs(n_own, ptr, ent, pfirst):
    """``pfirst[i]`` = the first pair (in pair order) of owned automaton i, -1 if it has
    none: the pair of its first CSR entry (entries are in pair order)."""
    for i in range(n_own):
        if ptr[i] < ptr[i + 1]:
            c = ent[ptr[i]]
            pfirst[i] = c if c >= 0 else -c - 1
        else:
            pfirst[i] = -1


#: the fused kernels use IEEE division (no Python zero-division check per division; a
#: zero distance gives inf/nan, caught at the next neighbour search, where the plain
#: kernels raised ZeroDivisionError)
_FUSED = dict(cache=True, error_model="numpy")


@njit(**_FUSED)
def kinematics_mean_strain(n_own, npairs, pend, pa, pb, kin, pn, pr, pdr, pdl, pstate, mat, q, dt, s_over_a,
                           two_q, alpha, dth, st5, uniform, pfirst):
    """:func:`pair_kinematics` and :func:`mean_strain` in one walk over the pairs (same
    results to the bit).

    Each pair adds its share ``dr G_o/(G_i + G_o)`` to the strain sum of each owned end.
    Pairs are stored in (gid_a, gid_b) order, so every automaton receives its shares in
    the order of its neighbours' gids, the order in which mean_strain sums them. Once the
    pairs before ``pend[i]`` are done, automaton i has all its shares and is finalised
    (its partners' rows were touched a column earlier, so they are still in cache).
    With ``uniform`` (:func:`uniform_material`) the shear moduli are not loaded per pair
    and the bulk modulus not per automaton: the walk then reads no ``mat`` row (64 B per
    automaton less from memory at sizes beyond the caches; the same values).

    ``pfirst[i]`` (:func:`first_pairs`) is the first pair of owned automaton i (-1:
    none): its strain sum is set to zero there, in the walk, instead of in a pass of its
    own before it (the same sums: every share is added after the zero, in pair order).
    """
    g0 = mat[0, 0] if uniform and mat.shape[0] > 0 else 0.0
    # uniform: the bulk modulus of automaton 0 (equal to every automaton's): the mat rows
    # (64 B each, one cache line) are then not streamed at all by this walk
    k0 = mat[0, 1] if uniform and mat.shape[0] > 0 else 0.0
    ic = 0
    for p in range(npairs):
        while ic < n_own and pend[ic] <= p:
            d = s_over_a * (dth[ic] if pfirst[ic] >= 0 else 0.0)
            if alpha[ic] != 1.0:
                d *= alpha[ic]
            dth[ic] = d
            st5[ic, 4] += (k0 if uniform else mat[ic, 1]) * d
            ic += 1
        a = pa[p]
        b = pb[p]
        if a < n_own and pfirst[a] == p:
            dth[a] = 0.0
        if b < n_own and pfirst[b] == p:
            dth[b] = 0.0
        dx = kin[b, 0] - kin[a, 0]
        dz = kin[b, 1] - kin[a, 1]
        r = math.sqrt(dx * dx + dz * dz)
        nx = dx / r
        nz = dz / r
        mx = nx + pn[p, 0]
        mz = nz + pn[p, 1]
        mn = math.sqrt(mx * mx + mz * mz)
        tx = -mz / mn
        tz = mx / mn
        dvx = kin[b, 2] - kin[a, 2]
        dvz = kin[b, 3] - kin[a, 3]
        dr = r - pr[p]
        pdr[p] = dr
        pdl[p] = (dvx * tx + dvz * tz - q * (kin[a, 4] + kin[b, 4])) * dt
        pr[p] = r
        pn[p, 0] = nx
        pn[p, 1] = nz
        if pstate[p] == 1 or r < two_q:
            if uniform:
                # both shares are dr * g0 / (g0 + g0): one division, not two
                sh = dr * g0 / (g0 + g0)
                if a < n_own:
                    dth[a] += sh
                if b < n_own:
                    dth[b] += sh
            else:
                ga = mat[a, 0]
                gb = mat[b, 0]
                if a < n_own:
                    dth[a] += dr * gb / (ga + gb)
                if b < n_own:
                    dth[b] += dr * ga / (gb + ga)
    while ic < n_own:
        d = s_over_a * (dth[ic] if pfirst[ic] >= 0 else 0.0)
        if alpha[ic] != 1.0:
            d *= alpha[ic]
        dth[ic] = d
        st5[ic, 4] += (k0 if uniform else mat[ic, 1]) * d
        ic += 1


@njit(**_FUSED)
def uniform_material(n_tot, mat):
    """True when G, K, D and friction are the same for all ``n_tot`` automata."""
    for i in range(1, n_tot):
        if mat[i, 0] != mat[0, 0] or mat[i, 1] != mat[0, 1] or mat[i, 2] != mat[0, 2] or mat[i, 6] != mat[0, 6]:
            return False
    return True


@njit(**_FUSED)
def pair_stress_sums(n_own, npairs, pa, pb, pdr, pdl, pr, pstate, pn, mat, dth, q, two_q, psig, ptau, sums,
                     uniform, pfirst):
    """:func:`pair_stress` and the pair sums of :func:`pair_forces` in one walk (same
    results to the bit).

    The first pair of an automaton (``pfirst``, :func:`first_pairs`) stores
    ``0.0 + contribution`` (exactly what adding it to a zeroed row gives, -0.0 included)
    instead of adding to the row: the rows need no zeroing pass (the rows of automata
    without pairs are zero from the allocation and never written).

    Each pair's response and its contributions (force along n and t, torque, averaged
    stress) are computed once and added to both owned ends (the b-end with the force
    reversed) in pair order = each automaton's neighbour-gid order. ``sums[i]`` holds the
    unscaled sums; :func:`install_pair_sums` scales them as pair_forces does. With
    ``uniform`` (all automata of one material, :func:`uniform_material`) the pair
    stiffness and the mean-stress weights are the same for every pair and are computed
    once, with the same operations (so the same values) as per pair.
    """
    k0 = 0.0
    ca0 = 0.0
    if uniform and npairs > 0:
        g = mat[0, 0]
        gs = g + g
        k0 = 2.0 * g * g / (q * gs)
        ca0 = (g / gs) * mat[0, 2] * mat[0, 1]
    for p in range(npairs):
        a = pa[p]
        b = pb[p]
        if uniform:
            k = k0
            ds = k * pdr[p] + ca0 * dth[a] + ca0 * dth[b]
        else:
            ga = mat[a, 0]
            gb = mat[b, 0]
            gs = ga + gb
            k = 2.0 * ga * gb / (q * gs)
            ds = k * pdr[p] + (gb / gs) * mat[a, 2] * mat[a, 1] * dth[a] + (ga / gs) * mat[b, 2] * mat[b, 1] * dth[b]
        s = psig[p] + ds
        t = ptau[p] + k * pdl[p]
        if pstate[p] != 1:
            if pr[p] >= two_q:
                s = 0.0
                t = 0.0
            else:
                if s > 0.0:
                    s = 0.0
                lim = -0.5 * (mat[a, 6] + mat[b, 6]) * s
                if t > lim:
                    t = lim
                elif t < -lim:
                    t = -lim
        psig[p] = s
        ptau[p] = t
        nx = pn[p, 0]
        nz = pn[p, 1]
        fx = s * nx - t * nz
        fz = s * nz + t * nx
        sxx = s * nx * nx - t * nx * nz
        szz = s * nz * nz + t * nx * nz
        sxz = s * nx * nz + 0.5 * t * (nx * nx - nz * nz)
        if a < n_own:
            if pfirst[a] == p:
                sums[a, 0] = 0.0 + fx
                sums[a, 1] = 0.0 + fz
                sums[a, 2] = 0.0 + t
                sums[a, 3] = 0.0 + sxx
                sums[a, 4] = 0.0 + szz
                sums[a, 5] = 0.0 + sxz
            else:
                sums[a, 0] += fx
                sums[a, 1] += fz
                sums[a, 2] += t
                sums[a, 3] += sxx
                sums[a, 4] += szz
                sums[a, 5] += sxz
        if b < n_own:
            if pfirst[b] == p:
                sums[b, 0] = 0.0 + -fx
                sums[b, 1] = 0.0 + -fz
                sums[b, 2] = 0.0 + t
                sums[b, 3] = 0.0 + sxx
                sums[b, 4] = 0.0 + szz
                sums[b, 5] = 0.0 + sxz
            else:
                sums[b, 0] += -fx
                sums[b, 1] += -fz
                sums[b, 2] += t
                sums[b, 3] += sxx
                sums[b, 4] += szz
                sums[b, 5] += sxz


@njit(**_FUSED)
def install_pair_sums(n_own, sums, S, q, qs_over_a, force, torque, st5):
    """force, torque and averaged stress from the sums of :func:`pair_stress_sums`, scaled
    and written as pair_forces writes them."""
    for i in range(n_own):
        force[i, 0] = S * sums[i, 0]
        force[i, 1] = S * sums[i, 1]
        torque[i] = q * S * sums[i, 2]
        sxx = sums[i, 3] * qs_over_a
        szz = sums[i, 4] * qs_over_a
        st5[i, 0] = sxx
        st5[i, 1] = szz
        st5[i, 2] = sums[i, 5] * qs_over_a
        st5[i, 3] = 3.0 * st5[i, 4] - sxx - szz


@njit(**_FUSED)
def advance_automata(n_own, dt, sums, S, q, qs_over_a, st5, src_idx, src_val, kin, extra, use_extra, mass,
                     inertia, group, gvel, damp_idx, damp_eta, theta, xref):
    """:func:`install_pair_sums`, the sources, :func:`advance_velocity` and
    :func:`advance_position` in one pass over the owned automata (same results to the bit).

    Used by :meth:`MCASolver.step` when the pair sums of the last elastic pair update are
    valid: nothing can write the forces between the phases there, so the force of an
    automaton goes from the pair sums straight into its velocity update and the
    automaton arrays are streamed once per step instead of three times. Each automaton
    does the arithmetic of the three kernels in their order; ``force`` and ``torque`` are
    not stored (only the phase API, :meth:`MCASolver.compute_forces`, fills them).

    Parameters
    ----------
    n_own : int
    dt : float
    sums : (n_own, 6) pair sums of :func:`pair_stress_sums`
    S, q, qs_over_a : float
        Contact length, half size and ``q S / A``, as for install_pair_sums.
    st5 : (n_tot, 5) averaged stress, columns 0-3 written as install_pair_sums does
    src_idx : (m,) int64
        Owned automata loaded by a source, sorted (stably) by index.
    src_val : (m, 2)
        The source forces, for each automaton in the order of the solver's sources
        (Force sources, then plane waves): added one by one, as compute_forces adds them.
    kin : (n_tot, 5) x, z, vx, vz, omega (owned rows updated)
    extra : (n_own, 2) coupling force
    use_extra : bool
        False when ``extra`` is known to be all +0.0: ``+ 0.0`` is added instead of the
        loaded value (the same bits; 16 B per automaton not read).
    mass, inertia : (n_own,)
    group : (n_own,) int8 prescribed-velocity group (0 = free)
    gvel : (ngroups, 2) group velocities at the half step
    damp_idx : (nd,) int64
        The automata with a non-zero damping rate, sorted; ``damp_eta`` (nd, 3) their
        rates. All others have rates 0, for which :func:`advance_velocity` takes its
        undamped branch; the (n, 3) rate array (zero away from absorbing strips) is not
        streamed.
    theta : (n_own,) rotation angle
    xref : (n_own, 2) positions at the last neighbour search

    Returns
    -------
    ke, kr : float
        Time-centred kinetic energies, as advance_velocity returns them.
    dmax : float
        Largest squared move since the last search, as advance_position returns it.
    """
    ke = 0.0
    kr = 0.0
    dmax = 0.0
    ns = src_idx.shape[0]
    nd = damp_idx.shape[0]
    cs = 0
    cd = 0
    qS = q * S
    for i in range(n_own):
        # install_pair_sums
        fx = S * sums[i, 0]
        fz = S * sums[i, 1]
        tq = qS * sums[i, 2]
        sxx = sums[i, 3] * qs_over_a
        szz = sums[i, 4] * qs_over_a
        st5[i, 0] = sxx
        st5[i, 1] = szz
        st5[i, 2] = sums[i, 5] * qs_over_a
        st5[i, 3] = 3.0 * st5[i, 4] - sxx - szz
        # sources, in the order compute_forces adds them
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
        # advance_velocity
        damped = cd < nd and damp_idx[cd] == i
        e = cd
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
                hx = 0.5 * dt * damp_eta[e, 0]
                hz = 0.5 * dt * damp_eta[e, 1]
                hr = 0.5 * dt * damp_eta[e, 2]
            if hx == 0.0 and hz == 0.0 and hr == 0.0:
                vx = vx0 + dt * fx / mass[i]
                vz = vz0 + dt * fz / mass[i]
                w = w0 + dt * tq / inertia[i]
            else:
                vx = ((1.0 - hx) * vx0 + dt * fx / mass[i]) / (1.0 + hx)
                vz = ((1.0 - hz) * vz0 + dt * fz / mass[i]) / (1.0 + hz)
                w = ((1.0 - hr) * w0 + dt * tq / inertia[i]) / (1.0 + hr)
        ke += 0.5 * mass[i] * (vx0 * vx + vz0 * vz)
        kr += 0.5 * inertia[i] * w0 * w
        kin[i, 2] = vx
        kin[i, 3] = vz
        kin[i, 4] = w
        # advance_position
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


@njit(cache=True)
def _sigma_int(sxx, szz, sxz, syy):
    m = (sxx + szz + syy) / 3.0
    a = sxx - m
    b = szz - m
    c = syy - m
    return math.sqrt(1.5 * (a * a + b * b + c * c + 2.0 * sxz * sxz)), m


@njit(cache=True)
def plastic_fracture(npairs, pa, pb, pn, psig, ptau, pstate, pbroke, st5, mat, plastic, fracture):
    """Automaton-level von Mises plasticity and Drucker-Prager pair fracture.

    Plasticity: ``f_i = min(1, Y_i / sigma_int_i)`` from the trial averaged stress; the
    pair's deviatoric part is scaled by ``min(f_a, f_b)`` about the mean of the two mean
    stresses: ``sigma <- m + f (sigma - m)``, ``tau <- f tau``.
    Fracture (linked pairs): the pair tensor is the mean of the two averaged stresses
    with its nn and nt components replaced by the pair's sigma and tau; the pair breaks
    when ``0.5 (a+1) sigma_int + 1.5 (a-1) sigma_mean >= sigma_c``, ``a = sigma_c/sigma_t``
    (tension positive; sigma_c, sigma_t the smaller of the two automata's). Returns the
    number of pairs broken in this call and flags them in ``pbroke``.
    """
    nb = 0
    for p in range(npairs):
        a = pa[p]
        b = pb[p]
        pbroke[p] = 0
        if plastic:
            fa = 1.0
            fb = 1.0
            sa, ma = _sigma_int(st5[a, 0], st5[a, 1], st5[a, 2], st5[a, 3])
            sb, mb = _sigma_int(st5[b, 0], st5[b, 1], st5[b, 2], st5[b, 3])
            if sa > mat[a, 3]:
                fa = mat[a, 3] / sa
            if sb > mat[b, 3]:
                fb = mat[b, 3] / sb
            f = min(fa, fb)
            if f < 1.0:
                m = 0.5 * (st5[a, 4] + st5[b, 4])
                psig[p] = m + f * (psig[p] - m)
                ptau[p] = f * ptau[p]
        if fracture and pstate[p] == 1:
            sc = min(mat[a, 4], mat[b, 4])
            if sc == np.inf:
                continue
            stt = min(mat[a, 5], mat[b, 5])
            ac = 0.0 if stt == np.inf else sc / stt
            nx = pn[p, 0]
            nz = pn[p, 1]
            txx = 0.5 * (st5[a, 0] + st5[b, 0])
            tzz = 0.5 * (st5[a, 1] + st5[b, 1])
            txz = 0.5 * (st5[a, 2] + st5[b, 2])
            tyy = 0.5 * (st5[a, 3] + st5[b, 3])
            ttt = txx * nz * nz + tzz * nx * nx - 2.0 * txz * nx * nz
            sint, sm = _sigma_int(psig[p], ttt, ptau[p], tyy)
            eq = 0.5 * (ac + 1.0) * sint + 1.5 * (ac - 1.0) * sm
            if eq >= sc:
                pstate[p] = 2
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
        ga = mat[a, 0]
        gb = mat[b, 0]
        gs = ga + gb
        k = 2.0 * ga * gb / (q * gs)
        pp = psig[p] - (gb / gs) * mat[a, 2] * st5[a, 4] - (ga / gs) * mat[b, 2] * st5[b, 4]
        e += S * (pp * pp + ptau[p] * ptau[p]) / (2.0 * k)
    for i in range(n_own):
        if mat[i, 1] > 0.0:
            e += mat[i, 2] * A * st5[i, 4] * st5[i, 4] / (2.0 * mat[i, 1] * alpha[i])
    return e


@njit(cache=True)
def cell_search(x, z, gid, n_own, rc, out_i, out_j, fill):
    """Cell-list search of all pairs closer than ``rc`` with at least one owned end.

    Returns the number of pairs; when ``fill`` writes local indices (lower gid first)
    into ``out_i, out_j`` (call once to count, once to fill).
    """
    n = x.shape[0]
    if n == 0:
        return 0
    xmin = x[0]
    xmax = x[0]
    zmin = z[0]
    zmax = z[0]
    for i in range(n):
        xmin = min(xmin, x[i])
        xmax = max(xmax, x[i])
        zmin = min(zmin, z[i])
        zmax = max(zmax, z[i])
    ncx = int((xmax - xmin) / rc) + 1
    ncz = int((zmax - zmin) / rc) + 1
    head = np.full(ncx * ncz, -1, np.int64)
    nxt = np.empty(n, np.int64)
    cx = np.empty(n, np.int64)
    cz = np.empty(n, np.int64)
    for i in range(n):
        ix = int((x[i] - xmin) / rc)
        iz = int((z[i] - zmin) / rc)
        cx[i] = ix
        cz[i] = iz
        c = ix * ncz + iz
        nxt[i] = head[c]
        head[c] = i
    rc2 = rc * rc
    cnt = 0
    for i in range(n):
        for jx in range(max(cx[i] - 1, 0), min(cx[i] + 2, ncx)):
            for jz in range(max(cz[i] - 1, 0), min(cz[i] + 2, ncz)):
                j = head[jx * ncz + jz]
                while j >= 0:
                    if gid[j] > gid[i] and (i < n_own or j < n_own):
                        dx = x[j] - x[i]
                        dz = z[j] - z[i]
                        if dx * dx + dz * dz < rc2:
                            if fill:
                                out_i[cnt] = i
                                out_j[cnt] = j
                            cnt += 1
                    j = nxt[j]
    return cnt


@njit(cache=True)
def nearest_owned(px, pz, kin, n_own, out):
    """Local index of the owned automaton nearest to each point (brute force)."""
    for k in range(px.shape[0]):
        best = -1
        bd = np.inf
        for i in range(n_own):
            dx = kin[i, 0] - px[k]
            dz = kin[i, 1] - pz[k]
            d2 = dx * dx + dz * dz
            if d2 < bd:
                bd = d2
                best = i
        out[k] = best


@njit(cache=True)
def sample_weights(px, pz, pos, n_tot, radius, idx, w):
    """Interpolation stencil of each point: automata (owned and ghosts) closer than
    ``radius``, weights ``(1 - r/radius)^2`` normalised to 1 (at most ``idx.shape[1]``
    nearest kept). A point on a centre takes that automaton alone; a point midway
    between two takes both equally, so sampling is symmetric (no tie-break bias).
    Points with no automaton in reach fall back to the nearest one."""
    kmax = idx.shape[1]
    for k in range(px.shape[0]):
        cnt = 0
        best = -1
        bd = np.inf
        for i in range(n_tot):
            dx = pos[i, 0] - px[k]
            dz = pos[i, 1] - pz[k]
            r = math.sqrt(dx * dx + dz * dz)
            if r < bd:
                bd = r
                best = i
            if r < radius:
                wt = (1.0 - r / radius) ** 2
                if cnt < kmax:
                    idx[k, cnt] = i
                    w[k, cnt] = wt
                    cnt += 1
                else:
                    # replace the smallest weight
                    jm = 0
                    for j in range(1, kmax):
                        if w[k, j] < w[k, jm]:
                            jm = j
                    if wt > w[k, jm]:
                        idx[k, jm] = i
                        w[k, jm] = wt
        if cnt == 0 and best >= 0:
            idx[k, 0] = best
            w[k, 0] = 1.0
            cnt = 1
        tot = 0.0
        for j in range(cnt):
            tot += w[k, j]
        for j in range(cnt):
            w[k, j] /= tot
        for j in range(cnt, kmax):
            idx[k, j] = -1
            w[k, j] = 0.0


@njit(cache=True)
def sample_velocity(idx, w, kin, out):
    for k in range(idx.shape[0]):
        vx = 0.0
        vz = 0.0
        for j in range(idx.shape[1]):
            i = idx[k, j]
            if i >= 0:
                vx += w[k, j] * kin[i, 2]
                vz += w[k, j] * kin[i, 3]
        out[k, 0] = vx
        out[k, 1] = vz


# ---------------------------------------------------------------------- neighbour-search helpers
@njit(cache=True)
def strictly_increasing(a):
    """True when ``a[k] < a[k+1]`` for all k (a sorted, duplicate-free key list)."""
    for k in range(a.shape[0] - 1):
        if a[k] >= a[k + 1]:
            return False
    return True


@njit(cache=True)
def first_of_sorted(key, order, out):
    """``out[k]`` = 1 where ``key[order[k]]`` differs from the previous one (sorted by a
    STABLE argsort, so the kept entry is the first occurrence: np.unique's return_index)."""
    n = order.shape[0]
    for k in range(n):
        out[k] = 1 if k == 0 or key[order[k]] != key[order[k - 1]] else 0


@njit(cache=True)
def in_sorted(sorted_keys, queries, out):
    """``out[k]`` = 1 where ``queries[k]`` occurs in ``sorted_keys`` (binary search)."""
    n = sorted_keys.shape[0]
    for k in range(queries.shape[0]):
        q = queries[k]
        lo = 0
        hi = n
        while lo < hi:
            mid = (lo + hi) >> 1
            if sorted_keys[mid] < q:
                lo = mid + 1
            else:
                hi = mid
        out[k] = 1 if lo < n and sorted_keys[lo] == q else 0


@njit(cache=True)
def merge_order(key_a, key_b, order):
    """Order of the union of two sorted key lists (a first on ties, like a stable sort
    of their concatenation): ``order[k]`` indexes the concatenation ``[a, b]``."""
    na = key_a.shape[0]
    nb = key_b.shape[0]
    i = 0
    j = 0
    k = 0
    while i < na and j < nb:
        if key_b[j] < key_a[i]:
            order[k] = na + j
            j += 1
        else:
            order[k] = i
            i += 1
        k += 1
    while i < na:
        order[k] = i
        i += 1
        k += 1
    while j < nb:
        order[k] = na + j
        j += 1
        k += 1


@njit(cache=True)
def build_csr(npairs, n_own, la, lb, ptr, ent):
    """CSR of the owned automata's pair entries sorted by the neighbour's gid, for pairs
    sorted by (gid_a, gid_b) with gid_a < gid_b: an automaton first sees the pairs of
    which it is the b-end (neighbour gids below its own, in increasing gid_a order),
    then those of which it is the a-end (increasing gid_b). Same result as a lexsort on
    (owner, neighbour gid)."""
    nb = np.zeros(n_own, np.int64)
    cnt = np.zeros(n_own, np.int64)
    for p in range(npairs):
        if la[p] < n_own:
            cnt[la[p]] += 1
        if lb[p] < n_own:
            cnt[lb[p]] += 1
            nb[lb[p]] += 1
    ptr[0] = 0
    for i in range(n_own):
        ptr[i + 1] = ptr[i] + cnt[i]
    pos_b = np.empty(n_own, np.int64)
    pos_a = np.empty(n_own, np.int64)
    for i in range(n_own):
        pos_b[i] = ptr[i]
        pos_a[i] = ptr[i] + nb[i]
    for p in range(npairs):
        b = lb[p]
        if b < n_own:
            ent[pos_b[b]] = -p - 1
            pos_b[b] += 1
        a = la[p]
        if a < n_own:
            ent[pos_a[a]] = p
            pos_a[a] += 1
