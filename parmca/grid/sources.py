"""Nodal weights of point (line) loads and plane-wave tractions on the grid."""
from __future__ import annotations

import math

import numpy as np

from ..loads import Force, PlaneWave
from .spec import GridSpec


def _hat_antiderivative(s):
    """Integral of the unit hat ``max(0, 1 - |s|)`` from -inf to ``s``."""
    if s <= -1.0:
        return 0.0
    if s <= 0.0:
        return 0.5 * (s + 1.0) ** 2
    if s <= 1.0:
        return 1.0 - 0.5 * (1.0 - s) ** 2
    return 1.0


def force_weights(spec: GridSpec, f: Force):
    """Global nodes and weights of a :class:`Force`.

    Returns ``(columns, row, weights)``: node columns, the node row nearest to ``f.z``
    and weights summing to 1 (``math.fsum``; the last weight absorbs the round-off).
    The load interval ``[x - width/2, x + width/2]`` is clipped to the grid.
    """
    if not (spec.x0 - 1e-9 * spec.dx <= f.x <= spec.x1 + 1e-9 * spec.dx
            and spec.z0 - 1e-9 * spec.dx <= f.z <= spec.z1 + 1e-9 * spec.dx):
        raise ValueError(f"Force at ({f.x}, {f.z}) lies outside the grid "
                         f"[{spec.x0}, {spec.x1}] x [{spec.z0}, {spec.z1}]")
    h = spec.dx
    row = int(min(max(round((f.z - spec.z0) / h), 0), spec.nz))
    if f.width == 0.0:
        col = int(min(max(round((f.x - spec.x0) / h), 0), spec.nx))
        return np.array([col]), row, np.array([1.0])
    a = max(f.x - 0.5 * f.width, spec.x0)
    b = min(f.x + 0.5 * f.width, spec.x1)
    if b <= a:
        raise ValueError(f"Force at x = {f.x} with width {f.width}: no part of the load lies on the grid")
    lo = max(int(math.floor((a - spec.x0) / h)), 0)
    hi = min(int(math.ceil((b - spec.x0) / h)), spec.nx)
    cols = np.arange(lo, hi + 1)
    w = np.array([_hat_antiderivative((b - spec.x0) / h - c) - _hat_antiderivative((a - spec.x0) / h - c)
                  for c in cols])
    keep = w > 0
    cols, w = cols[keep], w[keep]
    w = w / math.fsum(w)
    w[-1] = 1.0 - math.fsum(w[:-1])
    return cols, row, w


def plane_wave_nodes(spec: GridSpec, pw: PlaneWave):
    """Global nodes ``(columns, rows)`` of the side and their force per unit traction (N/m
    per Pa): half of each edge segment beside a node, none of a void zone's
    (:attr:`GridSpec.void`), whose stretch of the side belongs to an automata zone."""
    h = spec.dx
    if pw.side in ("left", "right"):
        n = spec.nz
        rows = np.arange(n + 1)
        cols = np.full(n + 1, 0 if pw.side == "left" else spec.nx)
    else:
        n = spec.nx
        cols = np.arange(n + 1)
        rows = np.full(n + 1, 0 if pw.side == "bottom" else spec.nz)
    # each node takes half of each material edge segment beside it: a void zone's
    # segment (GridSpec.void, an automata zone on this side) is loaded by the automata
    seg = np.ones(n)
    if spec.void is not None:
        edge = {"left": spec.void[0, :], "right": spec.void[-1, :], "bottom": spec.void[:, 0],
                "top": spec.void[:, -1]}[pw.side]
        seg = np.where(edge, 0.0, 1.0)
    length = 0.5 * h * (np.concatenate([[0.0], seg]) + np.concatenate([seg, [0.0]]))
    keep = length > 0
    return cols[keep], rows[keep], length[keep]
