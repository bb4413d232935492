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
    g = geometry(packing, d)
    i = np.repeat(np.arange(col_start, col_stop, dtype=np.int64), nrows)
    k = np.tile(np.arange(nrows, dtype=np.int64), max(0, col_stop - col_start))
    if packing == "square":
        x = x0 + (i + 0.5) * d
    else:
        x = x0 + (i + 0.25 + 0.5 * (k % 2)) * d
    z = z1 - 0.5 * d - k * g.row_spacing
    return i * nrows + k, x, z, i, k
