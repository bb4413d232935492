"""numba kernels of the matching-line contacts (one loop over contacts, fixed order)."""
from __future__ import annotations

from numba import njit

from ..mca.formulas import mean_stress_increment, out_of_plane, pair_force, strain_increment, stress_terms
from ..mca.records import KIN_OMEGA, KIN_VX, KIN_VZ, MAT_D, MAT_K, ST_MEAN, ST_XX, ST_XZ, ST_YY, ST_ZZ


@njit(cache=True)
def contact_forces(nc, li, cn, cS, cq, qs_over_a, sig, tau, force, torque, st5, cforce, cfix, ccinv):
    """Forces of the matching-line contacts on their automata.

    Contact c acts on automaton ``li[c]`` like one half of an MCA pair of normal
    ``cn[c]`` (automaton -> contact point): force ``S (sigma n + tau t)`` (also stored in
    ``cforce[c]``), torque ``q S tau``, and its share of the averaged stress: as a bulk
    pair's, or, where ``cfix[c]`` (a hexagonal automaton with the free-surface
    correction), ``sym(t (x) n C)`` with ``C = ccinv[c]`` (xx, zz, xz), as the
    automaton's pairs (:func:`parmca.mca.pair_kernels.surface_stress`).
    """
    for c in range(nc):
        a = li[c]
        nx = cn[c, 0]
        nz = cn[c, 1]
        s = sig[c]
        t = tau[c]
        px, pz = pair_force(s, t, nx, nz)
        fx = cS[c] * px
        fz = cS[c] * pz
        force[a, 0] += fx
        force[a, 1] += fz
        torque[a] += cq[c] * cS[c] * t
        _stress_share(st5, a, qs_over_a[c], s, t, px, pz, nx, nz, cfix[c], ccinv[c, 0], ccinv[c, 1], ccinv[c, 2])
        cforce[c, 0] = fx
        cforce[c, 1] = fz


@njit(cache=True, inline="always")
def _stress_share(st5, a, w, s, t, px, pz, nx, nz, fix, kxx, kzz, kxz):
    """Contact's share ``w = q S / A`` of automaton ``a``'s averaged stress (see
    :func:`contact_forces`), its ``sigma_yy`` refreshed."""
    if fix:
        st5[a, ST_XX] += w * (px * nx * kxx + px * nz * kxz)
        st5[a, ST_ZZ] += w * (pz * nx * kxz + pz * nz * kzz)
        st5[a, ST_XZ] += 0.5 * w * (px * nx * kxz + px * nz * kzz + pz * nx * kxx + pz * nz * kxz)
    else:
        cxx, czz, cxz = stress_terms(s, t, nx, nz)
        st5[a, ST_XX] += w * cxx
        st5[a, ST_ZZ] += w * czz
        st5[a, ST_XZ] += w * cxz
    st5[a, ST_YY] = out_of_plane(st5[a, ST_MEAN], st5[a, ST_XX], st5[a, ST_ZZ])


@njit(cache=True)
def contact_stress_share(nc, li, cn, qs_over_a, sig, tau, st5, cfix, ccinv):
    """Only the contacts' share of their automata's averaged stress (as in
    :func:`contact_forces`), for the strength criteria of the automata's stress update."""
    for c in range(nc):
        nx = cn[c, 0]
        nz = cn[c, 1]
        px, pz = pair_force(sig[c], tau[c], nx, nz)
        _stress_share(st5, li[c], qs_over_a[c], sig[c], tau[c], px, pz, nx, nz, cfix[c], ccinv[c, 0], ccinv[c, 1],
                      ccinv[c, 2])


@njit(cache=True)
def spread_reactions(nc, cforce, weights, nodes, reaction):
    """The contacts' reactions ``-cforce[c]`` on the grid nodes ``nodes[c, :]`` (index -1:
    a node of another rank, skipped), with the interpolation weights that carry the
    grid's motion to the contact point (the transpose, so that the power exchanged is
    the same on both sides). Summed per node in contact order, from zero."""
    reaction[:, :] = 0.0
    for c in range(nc):
        fx = cforce[c, 0]
        fz = cforce[c, 1]
        for j in range(nodes.shape[1]):
            n = nodes[c, j]
            if n >= 0:
                reaction[n, 0] -= weights[c, j] * fx
                reaction[n, 1] -= weights[c, j] * fz


@njit(cache=True)
def contact_strain(nc, li, cn, cq, s_over_a, alpha, weights, nodes, vnode, kin, mat, dt, dr, dl, dth, st5):
    """Elongation and shear increments of the contacts; their share of the automata's
    volumetric strain (and mean stress), as the pair walk
    (:func:`parmca.mca.fused_kernels.kinematics_mean_strain`) does for pairs: the
    automaton takes the whole elongation of its half pair, scaled by its free-surface
    factor ``alpha`` (1 but at a corner of the free surface and the line)."""
    for c in range(nc):
        a = li[c]
        vx = 0.0
        vz = 0.0
        for j in range(nodes.shape[1]):
            vx += weights[c, j] * vnode[nodes[c, j], 0]
            vz += weights[c, j] * vnode[nodes[c, j], 1]
        dvx = vx - kin[a, KIN_VX]
        dvz = vz - kin[a, KIN_VZ]
        nx = cn[c, 0]
        nz = cn[c, 1]
        dr[c] = (dvx * nx + dvz * nz) * dt
        dl[c] = (-dvx * nz + dvz * nx - cq[c] * kin[a, KIN_OMEGA]) * dt
        d = strain_increment(dr[c], s_over_a[c], alpha[a])
        dth[a] += d
        st5[a, ST_MEAN] += mean_stress_increment(mat[a, MAT_K], d)


@njit(cache=True)
def contact_stress(nc, li, ckn, ck, mat, dth, dr, dl, sig, tau):
    """Many-body response of the contacts: ``d sigma = kn dr + D K d theta``, ``d tau = k dl``.

    ``k = 2 G / q`` is the stiffness of the automaton's half of a pair (``kn``: the same,
    or stiffer by a hexagonal surface row's membrane factor); the whole mean-stress term
    is the automaton's (the grid side has its own stress). Under a uniform strain this
    gives the traction of Hooke's law on the matching line.
    """
    for c in range(nc):
        a = li[c]
        sig[c] += ckn[c] * dr[c] + mat[a, MAT_D] * mat[a, MAT_K] * dth[a]
        tau[c] += ck[c] * dl[c]
