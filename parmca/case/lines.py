"""Straight matching lines (``medium.stacking = "x" | "z"``): what a case needs of them
beyond the medium's own checks (the coupling itself is :mod:`parmca.coupling.line` and
:mod:`parmca.coupling.horizontal`)."""
from __future__ import annotations

from ..stability import HEX_ROW
from .settings import CaseError


def check_hex_rows_above_line(case) -> None:
    """Hexagonal automata above a horizontal matching line
    (:meth:`parmca.case.schema.Case.check`)."""
    m = case.medium
    # rows are counted from the surface (centre d/2 below it, sqrt(3)/2 d apart); the
    # row on the line must have its centre half a row above it, so that its six
    # pairs' contact points across the line lie on the line
    z0, z1 = m.region_depths("mca")
    row = HEX_ROW * case.mca.d
    n = (z1 - z0 - 0.5 * case.mca.d) / row + 0.5
    if abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) < 2:
        fit = 0.5 * case.mca.d + (max(2, round(n)) - 0.5) * row
        raise CaseError(f"medium.matching_lines: hexagonal automata above a horizontal matching line need "
                        f"a layer height of d/2 + (n - 1/2) sqrt(3)/2 d for a whole number n of rows, so "
                        f"that the lowest row lies half a row above the line; {z1 - z0:g} m gives "
                        f"n = {n:.4g} (nearest: {fit:.6g} m, i.e. matching_lines = [{-fit:.6g}])")
