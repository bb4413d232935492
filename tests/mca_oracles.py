"""Test-only oracles and helpers of the MCA solver (parmca itself does not call them).

* :func:`pair_kinematics` and :func:`mean_strain`: the per-pass reference formulas of
  the pair kinematics and the volumetric strain, which the solver's fused walk
  (:func:`parmca.mca.fused_kernels.kinematics_mean_strain`) replaces;
  tests/unit/test_mca_api.py checks it against them to the bit.
* :func:`hooke_plane_strain`, :func:`impose_displacement`, :func:`stiffness_matrix`:
  the continuum reference and the linearised operator of the physics tests.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from parmca.mca.records import KIN_OMEGA, KIN_VX, KIN_VZ, KIN_X, KIN_Z, LINKED, MAT_G, MAT_K, ST_MEAN
from parmca.mca.solver import MCASolver
from parmca.mca.spec import MCASpec
from parmca.mca.testing import make_solver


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
        pdr[p] = r - pr[p]
        pdl[p] = (dvx * tx + dvz * tz - q * (kin[a, KIN_OMEGA] + kin[b, KIN_OMEGA])) * dt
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
        gi = mat[i, MAT_G]
        acc = 0.0
        for e in range(ptr[i], ptr[i + 1]):
            c = ent[e]
            if c >= 0:
                p = c
                o = pb[p]
            else:
                p = -c - 1
                o = pa[p]
            if pstate[p] == LINKED or pr[p] < two_q:
                go = mat[o, MAT_G]
                acc += pdr[p] * go / (gi + go)
        d = s_over_a * acc
        if alpha[i] != 1.0:
            d *= alpha[i]
        dth[i] = d
        st5[i, ST_MEAN] += mat[i, MAT_K] * d


def hooke_plane_strain(eps, G, K):
    """Continuum plane-strain stress (xx, zz, xz, yy) of the in-plane strain (exx, ezz, exz)."""
    exx, ezz, exz = eps
    lam = K - 2.0 * G / 3.0
    tr = exx + ezz
    return np.array([lam * tr + 2 * G * exx, lam * tr + 2 * G * ezz, 2 * G * exz, lam * tr])


def impose_displacement(solver: MCASolver, u, phi=None, h=1e-6):
    """Move the owned automata by ``u`` (n, 2) and rotate them by ``phi`` in one
    kinematic update (pair state follows incrementally), then zero the velocities."""
    n = solver.n_own
    solver.velocity[:] = np.asarray(u) / h
    solver.omega[:] = 0.0 if phi is None else np.asarray(phi) / h
    solver.advance_position(h)
    solver.update_internal(h)
    solver.velocity[:] = 0.0
    solver.omega[:] = 0.0
    assert solver.n_own == n


def stiffness_matrix(spec: MCASpec, h=1e-7):
    """Linearised stiffness K (3N x 3N, DOFs x, z, rotation per automaton) and masses.

    Column k is ``-force / h`` after moving DOF k by h from the unloaded packing.
    """
    s0 = make_solver(spec)
    n = s0.n_own
    Kmat = np.zeros((3 * n, 3 * n))
    for k in range(3 * n):
        s = make_solver(spec)
        s.track_energy = False
        i, c = divmod(k, 3)
        s._kin[i, KIN_VX + c] = 1.0  # c = 0, 1, 2: vx, vz, omega
        s.advance_position(h)
        s.update_internal(h)
        s.compute_forces(0.0)
        Kmat[:, k] = -np.column_stack([s.force, s.torque]).ravel() / h
    M = np.column_stack([s0.mass, s0.mass, s0.inertia]).ravel()
    return Kmat, M, s0


def step_by_phases(solver: MCASolver, dt, t):
    """One step through the phase API (what couplings use), against which
    :meth:`MCASolver.step`'s fused passes are checked bit for bit."""
    solver.compute_forces(t)
    solver.advance_velocity(dt)
    solver.advance_position(dt)
    solver.update_internal(dt)


def assert_same_state(a: MCASolver, b: MCASolver):
    """Positions, velocities, stresses and rotations of the owned automata equal to the bit."""
    for x, y in ((a._kin, b._kin), (a._st5, b._st5), (a._theta, b._theta)):
        assert np.array_equal(x[:a.n_own], y[:b.n_own])
