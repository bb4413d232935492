"""numba kernels of the boundary ring of sub-stepped node rectangles (issue 12).

:meth:`parmca.grid.GridSolver.subcycle_rectangles` sub-steps rectangles of grid nodes
around automata zones; the ring of nodes just outside them, the *boundary*, takes the
fine zones' impulses at every sub-step and moves with them (the solver's docstring).
Its bookkeeping was numpy on small gathered arrays, a dozen array operations per phase
and sub-step, which cost more than the ring's own kernels (BENCHMARKS.md, "Sub-steps at
an automata zone").  These kernels do the same operations, element by element in the
same order, so every bit is unchanged: each value is formed as the numpy expression it
replaces formed it (a float32 state rounded once per store, as numpy's in-place update
of a float32 array with a float64 operand does).

``P`` (nnc, 4, nk) and ``Z`` (nzc, 12, nz) are the solver's node and zone state
(:mod:`.kernels`), ``force`` (nnc, nk, 2) its node forces; ``bi``, ``bk`` (nb,) the
boundary nodes' local column and row.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .jit import OPTS


@njit(**OPTS)
def side_forces_rects(Z, jw, je, ks, kn, mask, out):
    """The fine zones' forces on the boundary nodes into ``out`` (nb, 2).

    ``jw, je, ks, kn`` (nb,): the local zone columns west and east and rows south and
    north of each node; ``mask`` (4, nb) uint8: which of its zones SW, SE, NW, NE are
    fine.  Each zone's term as :func:`.node_kernels.node_forces` adds it, a zone not fine
    giving +0.0: ``(f_sw + f_se) + (f_nw + f_ne)``.
    """
    for n in range(out.shape[0]):
        w, e, s, q = jw[n], je[n], ks[n], kn[n]
        for c in range(2):
            f_sw = np.float64(Z[w, 8 + c, s]) - np.float64(Z[w, 4 + c, s]) if mask[0, n] else 0.0
            f_se = -(np.float64(Z[e, 6 + c, s]) + np.float64(Z[e, 8 + c, s])) if mask[1, n] else 0.0
            f_nw = np.float64(Z[w, 6 + c, q]) if mask[2, n] else 0.0
            f_ne = np.float64(Z[e, 4 + c, q]) if mask[3, n] else 0.0
            out[n, c] = (f_sw + f_se) + (f_nw + f_ne)


@njit(**OPTS)
def subtract_boundary(force, bi, bk, coef, fb):
    """``force[bi, bk] -= coef * fb``: the boundary keeps the fine zones' force of the
    first sub-step only."""
    for n in range(bi.shape[0]):
        for c in range(2):
            force[bi[n], bk[n], c] = force[bi[n], bk[n], c] - coef * fb[n, c]


@njit(**OPTS)
def boundary_kick(P, bi, bk, h, half_dt, fb, mass, dash, fac):
    """The fine zones' impulse ``h fb`` on the boundary's velocities, with the factors of
    its (coarse) velocity update: ``v += (h fb / (m + (dt/2) c)) g``."""
    for n in range(bi.shape[0]):
        for c in range(2):
            dv = ((h * fb[n, c]) / (mass[n, 0] + half_dt * dash[n, c])) * fac[n, c]
            P[bi[n], 2 + c, bk[n]] = P[bi[n], 2 + c, bk[n]] + dv


@njit(**OPTS)
def boundary_drift(P, bi, bk, h, vsum, move):
    """Add the boundary's velocities to ``vsum`` (nb, 2) and, if ``move``, move it by
    ``h v``; ``h`` of the state's precision (numpy multiplies a float32 array by a
    Python float in float32)."""
    for n in range(bi.shape[0]):
        for c in range(2):
            vsum[n, c] = vsum[n, c] + P[bi[n], 2 + c, bk[n]]
        if move:
            for c in range(2):
                P[bi[n], c, bk[n]] = P[bi[n], c, bk[n]] + h * P[bi[n], 2 + c, bk[n]]


@njit(**OPTS)
def gather_boundary(P, bi, bk, r0, out):
    """``out = P[bi, r0:r0 + 2, bk]`` (nb, 2)."""
    for n in range(bi.shape[0]):
        for c in range(2):
            out[n, c] = P[bi[n], r0 + c, bk[n]]


@njit(**OPTS)
def scatter_boundary(P, bi, bk, r0, vals, scale):
    """``P[bi, r0:r0 + 2, bk] = vals / scale`` (``scale`` 1 puts ``vals`` back as they are)."""
    for n in range(bi.shape[0]):
        for c in range(2):
            P[bi[n], r0 + c, bk[n]] = vals[n, c] / scale
