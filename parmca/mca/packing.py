"""Packings of movable cellular automata: where the centres are and what each cell is.

Coordinates: x to the right, z UP; the free surface of a half-space is the top edge.
All automata have the same size ``d`` (diameter of the inscribed circle = distance
between the centres of linked neighbours), unit thickness.

Square packing
    4 neighbours, cell = square of side ``d``: area ``A = d**2``, contact length
    ``S = d``, moment of inertia ``I = m d**2 / 6``.
    Centres ``x = x0 + (i + 1/2) d``, ``z = z1 - (k + 1/2) d``.
Hexagonal close packing
    6 neighbours, cell = regular hexagon with apothem ``d/2`` (side ``s = d/sqrt 3``):
    ``A = sqrt(3)/2 d**2``, ``S = s = d/sqrt 3``, polar moment of a regular hexagon
    ``I = 5/12 m s**2 = 5 m d**2 / 36``. Rows ``sqrt(3)/2 d`` apart, alternate rows shifted
    by ``d/2``: ``x = x0 + (i + 1/4 + (k mod 2)/2) d``, ``z = z1 - d/2 - k sqrt(3)/2 d``.

In both, rows ``k = 0, 1, ...`` are counted from the TOP (``z1 - d/2``) downwards while
the centre stays at or above ``z0 + d/2``, and ``i = 0 .. ncols-1`` with
``ncols = (x1 - x0)/d`` (must be an integer). The automaton column used by the strip
decomposition is ``i = floor((x - x0)/d)`` of the initial centre (never on a column
edge, thanks to the 1/4 shift of hexagonal rows). Global ids are column-major,
``gid = i * nrows + k``, so strips of columns are contiguous gid ranges.
For both packings ``sum_j q S / A  n_j n_j = I`` (q = d/2), the identity behind the
exact patch test.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PACKINGS = ("square", "hex")


@dataclass(frozen=True)
class PackingGeometry:
    """Per-automaton geometry of a packing (unit thickness)."""

    name: str
    d: float
    area: float           #: cell area A
    contact: float        #: contact length S of a pair
    q: float              #: centre-to-contact distance, d/2
    inertia_factor: float  #: I = inertia_factor * m * d**2
    row_spacing: float    #: distance between rows
    coordination: int     #: neighbours in the perfect packing

    @property
    def side_length_x(self) -> float:
        """Boundary length an automaton of the top/bottom row represents."""
        return self.d

    @property
    def side_length_z(self) -> float:
        """Boundary length an automaton of the left/right column represents."""
        return self.row_spacing


def geometry(packing: str, d: float) -> PackingGeometry:
    """Geometry constants of ``packing`` ("square" or "hex") for automaton size ``d``."""
    if packing == "square":
        return PackingGeometry("square", d, d * d, d, 0.5 * d, 1.0 / 6.0, d, 4)
    if packing == "hex":
        return PackingGeometry("hex", d, 0.5 * math.sqrt(3.0) * d * d, d / math.sqrt(3.0), 0.5 * d,
                               5.0 / 36.0, 0.5 * math.sqrt(3.0) * d, 6)
    raise ValueError(f"packing = {packing!r}; allowed: 'square', 'hex'")


def n_columns(d: float, x0: float, x1: float) -> int:
    """Number of automaton columns ``(x1 - x0)/d`` (raises if not an integer)."""
    r = (x1 - x0) / d
    n = int(round(r))
    if n < 1 or abs(r - n) > 1e-9 * max(1.0, r):
        raise ValueError(f"(x1 - x0)/d = {r:.12g} must be a positive integer (automaton columns)")
    return n


def n_rows(packing: str, d: float, z0: float, z1: float) -> int:
    """Number of rows whose centre ``z1 - d/2 - k*spacing`` is >= ``z0 + d/2``."""
    g = geometry(packing, d)
    span = (z1 - z0) - d
    if span < -1e-9 * d:
        return 0
    return int(math.floor(span / g.row_spacing + 1e-9)) + 1


def centres(packing: str, d: float, x0: float, x1: float, z0: float, z1: float,
            col_start: int = 0, col_stop: int | None = None):
    """Initial centres of the automata of columns ``[col_start, col_stop)``.

    Returns
    -------
    gid : int64 (n,)  column-major global ids (``i * nrows + k``)
    x, z : float64 (n,)
    col, row : int64 (n,)
    """
    ncols = n_columns(d, x0, x1)
    nrows = n_rows(packing, d, z0, z1)
    if col_stop is None:
        col_stop = ncols
    col_start = max(0, col_start)
    col_stop = min(ncols, col_stop)
    i = np.repeat(np.arange(col_start, col_stop, dtype=np.int64), nrows)
    k = np.tile(np.arange(nrows, dtype=np.int64), max(0, col_stop - col_start))
    x, z = centre(packing, d, x0, z1, i, k)
    return i * nrows + k, x, z, i, k


def row_shift(packing: str, k):
    """Offset, in units of ``d``, of the centres of row ``k`` from their column's left
    edge: 1/2 (square), 1/4 on even and 3/4 on odd rows (hex)."""
    if packing == "square":
        return 0.5
    return 0.25 + 0.5 * (k % 2)


def centre(packing: str, d: float, x0: float, z1: float, i, k):
    """Initial centre ``(x, z)`` of the automaton of column ``i``, row ``k`` (scalars or
    arrays): ``x = x0 + (i + row_shift(k)) d``, ``z = z1 - d/2 - k * row_spacing``."""
    x = x0 + (i + row_shift(packing, k)) * d
    z = z1 - 0.5 * d - k * geometry(packing, d).row_spacing
    return x, z


def interpolation_stencil(packing: str, d: float, x0: float, z1: float, ncols: int, nrows: int, px, pz):
    """Lattice interpolation of a field known at the initial centres: the linear
    interpolant on the triangles of the hexagonal lattice (three centres), the bilinear
    one on the squares of the square lattice (four centres).

    Both reproduce any linear field exactly, so a receiver reads the field at its own
    position to second order in ``d``; on a centre it reads that automaton alone. (A
    kernel average over the automata within ``d`` is not first-order exact on the
    hexagonal lattice: its weighted centroid lies off the point, e.g. 0.13 d to the left
    of a point midway between two rows, which delays or advances a sampled wave by
    0.13 d / c.) A point outside the lattice hull (within half a cell of the region's
    edge) takes the linear function of the nearest cell (extrapolation).

    Parameters
    ----------
    px, pz : (m,) point coordinates; needs ``ncols >= 2`` and ``nrows >= 2``.

    Returns
    -------
    gid : int64 (m, 4) global ids of the stencil (-1 in unused slots)
    w : float64 (m, 4) weights, summing to 1 for each point
    """
    px = np.asarray(px, float)
    pz = np.asarray(pz, float)
    if ncols < 2 or nrows < 2:
        raise ValueError("lattice interpolation needs at least two columns and two rows of automata")
    m = px.shape[0]
    gid = np.full((m, 4), -1, np.int64)
    w = np.zeros((m, 4))
    if packing == "square":
        s = (px - x0) / d - 0.5
        r = (z1 - pz) / d - 0.5
        a = np.clip(np.floor(s), 0, ncols - 2).astype(np.int64)
        b = np.clip(np.floor(r), 0, nrows - 2).astype(np.int64)
        al = s - a
        be = r - b
        cols = np.stack([a, a + 1, a, a + 1], axis=1)
        rows = np.stack([b, b, b + 1, b + 1], axis=1)
        w[:] = np.stack([(1 - al) * (1 - be), al * (1 - be), (1 - al) * be, al * be], axis=1)
        gid[:] = cols * nrows + rows
        return gid, w
    if packing != "hex":
        raise ValueError(f"packing = {packing!r}; allowed: 'square', 'hex'")
    h = 0.5 * math.sqrt(3.0) * d
    r = (z1 - 0.5 * d - pz) / h
    b = np.clip(np.floor(r), 0, nrows - 2).astype(np.int64)
    be = r - b
    odd = (b % 2) == 1
    # row b+1 is shifted by +d/2 (b even) or -d/2 (b odd) against row b; in the sheared
    # coordinate u' = u - shift * beta the two rows' centres sit at the same integers
    shift = np.where(odd, -0.5, 0.5)
    u = (px - x0) / d - row_shift("hex", b) - shift * be
    a = np.clip(np.floor(u), 0, ncols - 2).astype(np.int64)
    al = u - a
    # corners A (a, b), B (a+1, b), C (a, b+1), D (a+1, b+1): the lattice edge is A-D
    # for odd b, B-C for even b
    A, B, C, D = a * nrows + b, (a + 1) * nrows + b, a * nrows + b + 1, (a + 1) * nrows + b + 1
    upper = al >= be            # odd b: triangle A B D, else A C D
    lower = al + be <= 1.0      # even b: triangle A B C, else B C D
    k = odd & upper
    gid[k, :3] = np.stack([A[k], B[k], D[k]], axis=1)
    w[k, :3] = np.stack([1 - al[k], al[k] - be[k], be[k]], axis=1)
    k = odd & ~upper
    gid[k, :3] = np.stack([A[k], C[k], D[k]], axis=1)
    w[k, :3] = np.stack([1 - be[k], be[k] - al[k], al[k]], axis=1)
    k = ~odd & lower
    gid[k, :3] = np.stack([A[k], B[k], C[k]], axis=1)
    w[k, :3] = np.stack([1 - al[k] - be[k], al[k], be[k]], axis=1)
    k = ~odd & ~lower
    gid[k, :3] = np.stack([B[k], C[k], D[k]], axis=1)
    w[k, :3] = np.stack([1 - be[k], 1 - al[k], al[k] + be[k] - 1], axis=1)
    return gid, w
