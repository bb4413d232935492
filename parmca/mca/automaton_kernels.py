"""Automaton kernels of the MCA step (velocity and position updates of the phase API)
and of the receivers (interpolation weights, sampled velocity).

Array layouts: :mod:`.records`. The elastic step of :meth:`MCASolver.step` runs
:func:`.fused_kernels.advance_automata` instead of :func:`advance_velocity` and
:func:`advance_position` once the pair sums are valid.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .formulas import leapfrog
from .records import ETA_OMEGA, ETA_X, ETA_Z, KIN_OMEGA, KIN_VX, KIN_VZ, KIN_X, KIN_Z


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
        vx0 = kin[i, KIN_VX]
        vz0 = kin[i, KIN_VZ]
        w0 = kin[i, KIN_OMEGA]
        g = group[i]
        if g > 0:
            vx = gvel[g, 0]
            vz = gvel[g, 1]
            w = 0.0
        else:
            hx = 0.5 * dt * eta[i, ETA_X]
            hz = 0.5 * dt * eta[i, ETA_Z]
            hr = 0.5 * dt * eta[i, ETA_OMEGA]
            vx, vz, w = leapfrog(vx0, vz0, w0, force[i, 0] + extra[i, 0], force[i, 1] + extra[i, 1], torque[i],
                                 mass[i], inertia[i], dt, hx, hz, hr)
        ke += 0.5 * mass[i] * (vx0 * vx + vz0 * vz)
        kr += 0.5 * inertia[i] * w0 * w
        kin[i, KIN_VX] = vx
        kin[i, KIN_VZ] = vz
        kin[i, KIN_OMEGA] = w
    return ke, kr


@njit(cache=True)
def advance_position(n_own, dt, kin, theta, xref):
    """x(n) -> x(n+1), angle too; returns the largest squared move since the last search."""
    dmax = 0.0
    for i in range(n_own):
        x = kin[i, KIN_X] + dt * kin[i, KIN_VX]
        z = kin[i, KIN_Z] + dt * kin[i, KIN_VZ]
        kin[i, KIN_X] = x
        kin[i, KIN_Z] = z
        theta[i] += dt * kin[i, KIN_OMEGA]
        dx = x - xref[i, 0]
        dz = z - xref[i, 1]
        d2 = dx * dx + dz * dz
        if d2 > dmax:
            dmax = d2
    return dmax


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
                vx += w[k, j] * kin[i, KIN_VX]
                vz += w[k, j] * kin[i, KIN_VZ]
        out[k, 0] = vx
        out[k, 1] = vz
