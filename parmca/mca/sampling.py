"""Receivers in the automata: the interpolation stencil of sample points.

The lattice interpolant of :func:`.packing.interpolation_stencil` (linear on the
triangles of the hexagonal lattice, bilinear on the squares of the square one) is exact
for linear fields, so a receiver reads the field at its own position; a point on a
centre reads that automaton. The lattice is the initial one (receivers move with the
material, as on the grid), so the stencil depends on nothing but the ids: the same on
any number of ranks and after a restart.
"""
from __future__ import annotations

import numpy as np

from . import kernels as K
from .packing import centre, interpolation_stencil


def lattice_positions(spec, nrows, gid):
    """Initial centres (n, 2) of the automata with global ids ``gid`` (ids are
    column-major, ``gid = i * nrows + k``; see :mod:`.packing`)."""
    x, z = centre(spec.packing, spec.d, spec.x0, spec.z1, gid // nrows, gid % nrows)
    return np.ascontiguousarray(np.column_stack([x, z]))


def stencil(spec, ncols, nrows, gid, n_tot, lookup, pts):
    """Local indices (m, k) (-1: unused) and weights (m, k) of the automata that
    interpolate the velocity at points ``pts`` (m, 2), from the automata held locally
    (owned and ghosts, ``gid[:n_tot]``, ``lookup``: gid -> local index or -1).

    Where a weighted stencil automaton is not held locally (it moved away after
    fracture) the weights are renormalised over the others; in an intact lattice the
    stencil of a point a rank owns lies within its ghost band. A lattice of one row or
    column falls back to the kernel average of :func:`.automaton_kernels.sample_weights`.
    """
    if ncols >= 2 and nrows >= 2:
        g, w = interpolation_stencil(spec.packing, spec.d, spec.x0, spec.z1, ncols, nrows, pts[:, 0], pts[:, 1])
        li = lookup(np.maximum(g, 0)) if n_tot else np.full(g.shape, -1)
        idx = np.where((g >= 0) & (li >= 0) & (li < n_tot), li, -1).astype(np.int64)
        missing = np.nonzero(((g >= 0) & (idx < 0) & (w != 0.0)).any(axis=1))[0]
        if missing.size:
            w[missing] = np.where(idx[missing] >= 0, w[missing], 0.0)
            tot = w[missing].sum(axis=1)
            w[missing] /= np.where(tot == 0.0, 1.0, tot)[:, None]
        return np.ascontiguousarray(idx), np.ascontiguousarray(w)
    idx = np.full((pts.shape[0], 8), -1, np.int64)
    w = np.zeros((pts.shape[0], 8))
    if n_tot:
        K.sample_weights(np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]),
                         lattice_positions(spec, nrows, gid[:n_tot]), n_tot, spec.d, idx, w)
    return idx, w
