"""Two-row windows for the contacts of hexagonal rows across a vertical edge.

Hexagonal rows lie ``h = sqrt(3)/2 d`` apart and alternate a quarter cell over and short
of a vertical edge (a zone's side edge, :mod:`.zone`, or the straight vertical line,
:mod:`.line`). The contacts there are the 180-degree one of every row, a quarter cell
beyond or short of the edge, and the 120- and 240-degree ones of alternate rows, on the
edge half a row above and below their automaton. Under a uniform stress their forces,
``S sigma n``, form a pattern along the edge that repeats every two rows: loads of
alternating sizes at every half row, the slanted contacts' ``sigma_zz``
(``sigma_xz``) parts alternating in sign, the 180-degree ones alternating in ``x``
about the edge. A node's linear shape function sampled at those points sums to the
continuum's traction only on average (0.27 of one contact's force off at ``d = dx``).

Averaged over a window of two rows (``2 h``) centred on its point, each contact's load
becomes a uniform density over the window, and a pattern of period ``2 h`` spread so
adds up to a uniform traction: ``sum_c f_c (1 / 2h) int_window N_j dz`` is the
continuum's ``int t N_j dz`` for every node whose support the pattern covers. The same
weights carry the grid's motion to the contact (the transposed weights): the average of
a linear field over a centred window is its value at the point, so a uniform strain
still reaches the automata exactly; the weights sum to one (momentum) and are used both
ways (the power exchanged). Near the ends of the edge the window shrinks symmetrically
to stay inside it (a zone's corners then refit the weights, :mod:`.corner_fit`). The
price is a smoothing of the contacts' motion over two rows, a second-order term
``(k h)^2 / 6`` (docs/zones.md, "Hexagonal packing in zones").
"""
from __future__ import annotations

import numpy as np


def hat_integral(t):
    """``int_{-inf}^t max(0, 1 - |u|) du``: the integral of a node's linear shape
    function, in units of the pitch, up to ``t`` pitches from the node."""
    t = np.clip(t, -1.0, 1.0)
    return np.where(t <= 0.0, 0.5 * (t + 1.0) ** 2, 1.0 - 0.5 * (1.0 - t) ** 2)


def row_windows(d: float, pz, lo, hi, xi, z0: float, dx: float, nz: int):
    """The weights of contacts at heights ``pz`` across a vertical edge: bilinear in the
    two node columns (``1 - xi`` on the first, ``xi`` on the second), in ``z`` the
    average of the nodes' shape functions over ``[pz - w, pz + w]``, ``w = min(h,
    pz - lo, hi - pz)`` (``h = sqrt(3)/2 d``; ``lo``, ``hi``: the edge's ends).

    Returns
    -------
    weights : float64 (n, 2 m)
        Column 0's ``m`` node rows, then column 1's.
    rows : int64 (n, 2 m)
        Their node rows (counted from ``z0`` in steps of ``dx``, within ``[0, nz]``); a
        row the window misses has weight zero and repeats the window's first row, so a
        contact names no node beyond the ones it moves.
    cols : int64 (n, 2 m)
        0 or 1: which column.
    """
    pz, lo, hi, xi = (np.asarray(v, dtype=float) for v in (pz, lo, hi, xi))
    h = 0.5 * np.sqrt(3.0) * d
    m = int(np.ceil(2.0 * h / dx)) + 2  # node rows a window of 2 h can touch
    w = np.minimum(h, np.minimum(pz - lo, hi - pz))
    if np.any(w <= 1e-9 * d):
        raise RuntimeError("internal: a contact across a vertical edge of hexagonal rows lies at its end")
    a, b = pz - w, pz + w
    k0 = np.floor((a - z0) / dx + 1e-12).astype(np.int64)
    rows = k0[:, None] + np.arange(m)[None, :]
    zr = z0 + rows * dx
    wz = dx * (hat_integral((b[:, None] - zr) / dx) - hat_integral((a[:, None] - zr) / dx)) / (2 * w[:, None])
    if np.any(wz[(rows < 0) | (rows > nz)] > 0):
        raise RuntimeError("internal: a contact's window across a vertical edge of hexagonal rows leaves the grid")
    rows = np.where(wz > 0, rows, np.take_along_axis(rows, np.argmax(wz > 0, axis=1)[:, None], axis=1))
    weights = np.concatenate([(1.0 - xi)[:, None] * wz, xi[:, None] * wz], axis=1)
    cols = np.repeat(np.array([[0, 1]], dtype=np.int64), m, axis=1)
    return (np.ascontiguousarray(weights), np.ascontiguousarray(np.concatenate([rows, rows], axis=1)),
            np.ascontiguousarray(np.broadcast_to(cols, weights.shape)))
