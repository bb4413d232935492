"""Helpers for tests and benchmarks of the MCA solver (serial set-up, linear operators)."""
from __future__ import annotations

import numpy as np
from mpi4py import MPI

from ..layout import Layout, RegionExtent
from .solver import MCASolver
from .spec import MCASpec


def strip_for(spec: MCASpec, comm=MPI.COMM_SELF):
    """The StripDecomposition of ``spec``'s automaton columns over ``comm``."""
    return Layout(comm, [RegionExtent("mca", spec.ncols, spec.nrows, spec.x0, spec.x1)]).strip("mca")


def make_solver(spec: MCASpec, comm=MPI.COMM_SELF, **kw) -> MCASolver:
    return MCASolver(spec, strip_for(spec, comm), **kw)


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
        s._kin[i, 2 + c] = 1.0
        s.advance_position(h)
        s.update_internal(h)
        s.compute_forces(0.0)
        Kmat[:, k] = -np.column_stack([s.force, s.torque]).ravel() / h
    M = np.column_stack([s0.mass, s0.mass, s0.inertia]).ravel()
    return Kmat, M, s0
