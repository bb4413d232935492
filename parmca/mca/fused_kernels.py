"""Fused kernels of the elastic MCA step: two walks over the pairs and one pass over the
automata per step (see :mod:`.kernels` for the array conventions).

The two kernels below walk the pairs in their stored order (by (gid_a, gid_b)) and the
owned automata in gid order together: ``pend[i]`` is the number of pairs whose a-end
gid is at most gid_i, so once the pairs before ``pend[i]`` are done, every pair of
automaton i is (its b-end pairs have a lower a-end gid). Each pair and each automaton
does exactly the arithmetic of pair_kinematics / mean_strain / pair_stress /
pair_forces, in the same order, so the results are the same to the bit; the pairs are
streamed once per pass instead of once per kernel, and the partner rows an automaton
reads were touched a column (nrows automata) earlier, i.e. are still in cache.
"""
from __future__ import annotations

import math

from numba import njit

from .formulas import (contact_response, leapfrog, mean_stress_increment, out_of_plane, pair_force, pair_law,
                       strain_increment, strain_share, stress_terms, strip_damp)
from .records import (ETA_OMEGA, ETA_X, ETA_Z, KIN_OMEGA, KIN_VX, KIN_VZ, KIN_X, KIN_Z, LINKED, MAT_D,
                      MAT_FRICTION, MAT_G, MAT_K, ST_MEAN, ST_XX, ST_XZ, ST_YY, ST_ZZ, SUM_FX, SUM_FZ, SUM_TAU,
                      SUM_XX, SUM_XZ, SUM_ZZ)


#: the fused kernels use IEEE division (no Python zero-division check per division; a
#: zero distance gives inf/nan, caught at the next neighbour search, where the plain
#: kernels raised ZeroDivisionError)
_FUSED = dict(cache=True, error_model="numpy")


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
    g0 = mat[0, MAT_G] if uniform and mat.shape[0] > 0 else 0.0
    # uniform: the bulk modulus of automaton 0 (equal to every automaton's): the mat rows
    # (64 B each, one cache line) are then not streamed at all by this walk
    k0 = mat[0, MAT_K] if uniform and mat.shape[0] > 0 else 0.0
    ic = 0
    for p in range(npairs):
        while ic < n_own and pend[ic] <= p:
            d = strain_increment(dth[ic] if pfirst[ic] >= 0 else 0.0, s_over_a, alpha[ic])
            dth[ic] = d
            st5[ic, ST_MEAN] += mean_stress_increment(k0 if uniform else mat[ic, MAT_K], d)
            ic += 1
        a = pa[p]
        b = pb[p]
        if a < n_own and pfirst[a] == p:
            dth[a] = 0.0
        if b < n_own and pfirst[b] == p:
            dth[b] = 0.0
        dx = kin[b, KIN_X] - kin[a, KIN_X]
        dz = kin[b, KIN_Z] - kin[a, KIN_Z]
        r = math.sqrt(dx * dx + dz * dz)
        nx = dx / r
        nz = dz / r
        mx = nx + pn[p, 0]
        mz = nz + pn[p, 1]
        mn = math.sqrt(mx * mx + mz * mz)
        tx = -mz / mn
        tz = mx / mn
        dvx = kin[b, KIN_VX] - kin[a, KIN_VX]
        dvz = kin[b, KIN_VZ] - kin[a, KIN_VZ]
        dr = r - pr[p]
        pdr[p] = dr
        pdl[p] = (dvx * tx + dvz * tz - q * (kin[a, KIN_OMEGA] + kin[b, KIN_OMEGA])) * dt
        pr[p] = r
        pn[p, 0] = nx
        pn[p, 1] = nz
        if pstate[p] == LINKED or r < two_q:
            if uniform:
                # both shares are dr * g0 / (g0 + g0): one division, not two
                sh = strain_share(dr, g0, g0)
                if a < n_own:
                    dth[a] += sh
                if b < n_own:
                    dth[b] += sh
            else:
                ga = mat[a, MAT_G]
                gb = mat[b, MAT_G]
                if a < n_own:
                    dth[a] += strain_share(dr, ga, gb)
                if b < n_own:
                    dth[b] += strain_share(dr, gb, ga)
    while ic < n_own:
        d = strain_increment(dth[ic] if pfirst[ic] >= 0 else 0.0, s_over_a, alpha[ic])
        dth[ic] = d
        st5[ic, ST_MEAN] += mean_stress_increment(k0 if uniform else mat[ic, MAT_K], d)
        ic += 1


@njit(**_FUSED)
def uniform_material(n_tot, mat):
    """True when G, K, D and friction are the same for all ``n_tot`` automata."""
    for i in range(1, n_tot):
        if (mat[i, MAT_G] != mat[0, MAT_G] or mat[i, MAT_K] != mat[0, MAT_K] or mat[i, MAT_D] != mat[0, MAT_D]
                or mat[i, MAT_FRICTION] != mat[0, MAT_FRICTION]):
            return False
    return True


@njit(**_FUSED)
def pair_stress_sums(n_own, npairs, pa, pb, pdr, pdl, pr, pstate, pn, mat, dth, q, two_q, psig, ptau, sums,
                     uniform, pfirst, pfac):
    """:func:`pair_stress` and the pair sums of :func:`pair_forces` in one walk (same
    results to the bit).

    ``pfac`` (npairs,), or empty: each pair's factor of an absorbing strip
    (:attr:`parmca.mca.MCASpec.strip`; 1 outside it), by which its new stresses are
    multiplied before they are stored and summed: what multiplying the stored stresses
    after the walk and summing them again gives, to the bit.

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
        k0, w0, _ = pair_law(mat[0, MAT_G], mat[0, MAT_G], q)
        ca0 = w0 * mat[0, MAT_D] * mat[0, MAT_K]
    damp = pfac.shape[0] > 0
    for p in range(npairs):
        a = pa[p]
        b = pb[p]
        if uniform:
            k = k0
            ds = k * pdr[p] + ca0 * dth[a] + ca0 * dth[b]
        else:
            k, wa, wb = pair_law(mat[a, MAT_G], mat[b, MAT_G], q)
            ds = (k * pdr[p] + wa * mat[a, MAT_D] * mat[a, MAT_K] * dth[a]
                  + wb * mat[b, MAT_D] * mat[b, MAT_K] * dth[b])
        s = psig[p] + ds
        t = ptau[p] + k * pdl[p]
        if pstate[p] != LINKED:
            s, t = contact_response(s, t, pr[p] >= two_q, mat[a, MAT_FRICTION] + mat[b, MAT_FRICTION])
        if damp:
            s *= pfac[p]
            t *= pfac[p]
        psig[p] = s
        ptau[p] = t
        nx = pn[p, 0]
        nz = pn[p, 1]
        fx, fz = pair_force(s, t, nx, nz)
        sxx, szz, sxz = stress_terms(s, t, nx, nz)
        if a < n_own:
            if pfirst[a] == p:
                sums[a, SUM_FX] = 0.0 + fx
                sums[a, SUM_FZ] = 0.0 + fz
                sums[a, SUM_TAU] = 0.0 + t
                sums[a, SUM_XX] = 0.0 + sxx
                sums[a, SUM_ZZ] = 0.0 + szz
                sums[a, SUM_XZ] = 0.0 + sxz
            else:
                sums[a, SUM_FX] += fx
                sums[a, SUM_FZ] += fz
                sums[a, SUM_TAU] += t
                sums[a, SUM_XX] += sxx
                sums[a, SUM_ZZ] += szz
                sums[a, SUM_XZ] += sxz
        if b < n_own:
            if pfirst[b] == p:
                sums[b, SUM_FX] = 0.0 + -fx
                sums[b, SUM_FZ] = 0.0 + -fz
                sums[b, SUM_TAU] = 0.0 + t
                sums[b, SUM_XX] = 0.0 + sxx
                sums[b, SUM_ZZ] = 0.0 + szz
                sums[b, SUM_XZ] = 0.0 + sxz
            else:
                sums[b, SUM_FX] += -fx
                sums[b, SUM_FZ] += -fz
                sums[b, SUM_TAU] += t
                sums[b, SUM_XX] += sxx
                sums[b, SUM_ZZ] += szz
                sums[b, SUM_XZ] += sxz


@njit(**_FUSED)
def install_pair_sums(n_own, sums, S, q, qs_over_a, force, torque, st5):
    """force, torque and averaged stress from the sums of :func:`pair_stress_sums`, scaled
    and written as pair_forces writes them."""
    for i in range(n_own):
        force[i, 0] = S * sums[i, SUM_FX]
        force[i, 1] = S * sums[i, SUM_FZ]
        torque[i] = q * S * sums[i, SUM_TAU]
        sxx = sums[i, SUM_XX] * qs_over_a
        szz = sums[i, SUM_ZZ] * qs_over_a
        st5[i, ST_XX] = sxx
        st5[i, ST_ZZ] = szz
        st5[i, ST_XZ] = sums[i, SUM_XZ] * qs_over_a
        st5[i, ST_YY] = out_of_plane(st5[i, ST_MEAN], sxx, szz)


@njit(**_FUSED)
def advance_automata(n_own, dt, sums, S, q, qs_over_a, st5, src_idx, src_val, kin, extra, use_extra, mass,
                     inertia, group, gvel, damp_idx, damp_eta, theta, xref, strip_idx, strip_f):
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
    strip_idx : (ns,) int64
        The automata in an absorbing strip (:attr:`parmca.mca.MCASpec.strip`), sorted;
        ``strip_f`` (ns,) their factors: v(n+1/2) and the spin times the factor after the
        update (its kinetic energy the undamped one's), before the move, as the solver's
        phases do it.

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
    cf = 0
    qS = q * S
    for i in range(n_own):
        # install_pair_sums
        fx = S * sums[i, SUM_FX]
        fz = S * sums[i, SUM_FZ]
        tq = qS * sums[i, SUM_TAU]
        sxx = sums[i, SUM_XX] * qs_over_a
        szz = sums[i, SUM_ZZ] * qs_over_a
        st5[i, ST_XX] = sxx
        st5[i, ST_ZZ] = szz
        st5[i, ST_XZ] = sums[i, SUM_XZ] * qs_over_a
        st5[i, ST_YY] = out_of_plane(st5[i, ST_MEAN], sxx, szz)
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
                hx = 0.5 * dt * damp_eta[e, ETA_X]
                hz = 0.5 * dt * damp_eta[e, ETA_Z]
                hr = 0.5 * dt * damp_eta[e, ETA_OMEGA]
            vx, vz, w = leapfrog(vx0, vz0, w0, fx, fz, tq, mass[i], inertia[i], dt, hx, hz, hr)
        ke += 0.5 * mass[i] * (vx0 * vx + vz0 * vz)
        kr += 0.5 * inertia[i] * w0 * w
        vx, vz, w, cf = strip_damp(i, cf, strip_idx, strip_f, vx, vz, w)
        kin[i, KIN_VX] = vx
        kin[i, KIN_VZ] = vz
        kin[i, KIN_OMEGA] = w
        # advance_position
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
