"""Where hexagonal rows lie in zones (``mca.packing = "hex"`` with ``medium.stacking = "zones"``).

A horizontal matching line is exact for hexagonal rows when the row next to it lies half
a row (``sqrt(3)/4 d``) from it: the contact points ``q n`` of its two slanted lattice
directions across the line then lie on the line (:mod:`parmca.coupling.horizontal`).
Rows lie ``sqrt(3)/2 d`` apart, so a zone's top and bottom edges, both on grid lines,
can both have their rows half a row in only if the zone's height is a whole number of
rows, which a height rational in ``d`` never is exactly (docs/zones.md, "Hexagonal
packing in zones"). What is built: the rows share one phase (one packing over the
zones' bounding box, or the medium's for grid zones inside automata), which is

* fixed by the free surface where automata reach it (the top row ``d/2`` below it, as in
  a medium all of automata): grid zones inside automata, or an automata zone on the
  surface;
* otherwise chosen so that the largest misfit over all horizontal matching edges is
  least (one zone: its rows centred between its top and bottom edges);

and every horizontal edge of a zone inside the medium must then find its next row within
:data:`HEX_EDGE_FIT` ``grid.dx`` of half a row from it. A case that does not gets an error that
names the edge, its misfit and the nearest heights (or positions) that fit.

The misfit ``e`` leaves a layer of thickness ``|e|`` doubled or missing along that edge
(the contacts keep their length ``d/2``, so their points lie ``e`` off the edge: the
zone's code as it is, docs/zones.md option 2): a reflection of order ``k e`` and, in the
patch test, edge-node forces of order ``e / grid.dx`` of one contact's force.
The check asks ``|e| <= HEX_EDGE_FIT grid.dx`` of every such edge.
"""
from __future__ import annotations

import math

from .settings import CaseError

#: the largest misfit, in units of ``grid.dx``, of the row next to a horizontal matching
#: edge of a hexagonal zone from half a row (``sqrt(3)/4 d``) off the edge: the patch
#: test's error at the edge's nodes goes with ``misfit / grid.dx`` and the reflection of
#: the doubled or missing layer with ``misfit`` over the wavelength, which the pitch
#: resolves. A zone whose height misses a whole number of rows by ``2 * HEX_EDGE_FIT
#: dx`` (0.25 m at 5 m) scatters a plane P wave at 60 cells per wavelength about 0.5%
#: more than a square zone (docs/zones.md)
HEX_EDGE_FIT = 0.025


def _row(d: float) -> float:
    return 0.5 * math.sqrt(3.0) * d


def _wrap(v: float, s: float) -> float:
    """``v`` folded into ``[-s/2, s/2)``."""
    return (v + 0.5 * s) % s - 0.5 * s


def row_targets(medium, d: float) -> list:
    """Where a row must lie for each horizontal matching edge: ``(zone, side, edge_z,
    row_z)``, the row half a row inside the automata from the edge (below an automata
    zone's top edge, above its bottom edge; outside a grid zone's). Edges on the
    surface or the medium's bottom are no matching lines."""
    b = 0.5 * _row(d)
    automata_zones = medium.regions[0] == "grid"
    out = []
    for k, zn in enumerate(medium.zones):
        sides = medium.zone_sides(k)
        if not sides["top"]:
            out.append((k, "top", zn.z_max, zn.z_max - b if automata_zones else zn.z_max + b))
        if not sides["bottom"]:
            out.append((k, "bottom", zn.z_min, zn.z_min + b if automata_zones else zn.z_min - b))
    return out


def fixed_by_surface(medium) -> bool:
    """Whether the free surface sets the rows' phase (automata at the surface)."""
    return medium.regions[0] == "mca" or any(medium.zone_sides(k)["top"] for k in range(len(medium.zones)))


def row_phase(medium, d: float) -> float:
    """A height ``z`` on which a row lies (every row lies a whole number of rows from it):
    ``-d/2`` where the surface fixes it, else the phase with the least largest misfit
    over :func:`row_targets` (on a circle of circumference one row the minimax point is
    one target or the midpoint of two, so those candidates are all there is to try)."""
    if fixed_by_surface(medium):
        return -0.5 * d
    s = _row(d)
    targets = [t[3] for t in row_targets(medium, d)]
    if not targets:
        return -0.5 * d
    cands = list(targets)
    for i, a in enumerate(targets):
        for c in targets[i + 1:]:
            mid = a + 0.5 * _wrap(c - a, s)
            cands += [mid, mid + 0.5 * s]
    best = min(cands, key=lambda p: (round(max(abs(_wrap(t - p, s)) for t in targets) / s, 12), cands.index(p)))
    return best


def misfits(medium, d: float) -> list:
    """``(zone, side, edge_z, misfit)`` for every horizontal matching edge: the signed
    distance of the nearest row from where it should lie (:func:`row_targets`)."""
    s, p = _row(d), row_phase(medium, d)
    return [(k, side, ez, _wrap(p - rz, s)) for k, side, ez, rz in row_targets(medium, d)]


def top_row(medium, d: float, z_top: float) -> float:
    """The highest row below ``z_top``: the row next to an edge at ``z_top`` lies half a
    row below it give or take its misfit (the top row ``d/2`` below the surface), the
    next one up above ``z_top``."""
    s, p = _row(d), row_phase(medium, d)
    return p + s * math.floor((z_top - 1e-9 * s - p) / s)


def check_hex_rows(case) -> None:
    """Every horizontal matching edge of a hexagonal zone finds its row (module docstring)."""
    m, d, dx = case.medium, case.mca.d, case.grid.dx
    s = _row(d)
    tol = HEX_EDGE_FIT * dx * (1 + 1e-9)
    why = ("the free surface fixes the rows (the top row d/2 below it)" if fixed_by_surface(m)
           else "the rows are placed for the least misfit over all zones' horizontal edges")
    for k, side, ez, e in misfits(m, d):
        if abs(e) <= tol:
            continue
        zn = m.zones[k]
        hint = ""
        if not fixed_by_surface(m) and len(m.zones) == 1:
            h = zn.z_max - zn.z_min
            fits = [n * dx for n in range(max(1, int(h / dx) - 40), int(h / dx) + 41)
                    if abs(_wrap(n * dx, s)) <= 2 * tol]
            near = sorted(fits, key=lambda v: (abs(v - h), v))[:2]
            hint = (f"; the zone's height {h:g} m holds {h / s:.2f} rows: heights that hold a whole number "
                    f"to within {2 * HEX_EDGE_FIT:g} grid.dx: " + ", ".join(f"{v:g} m ({v / s:.2f} rows)" for v in sorted(near)))
        else:
            p = row_phase(m, d)
            off = next(rz - z for kk, sd, z, rz in row_targets(m, d) if kk == k and sd == side)
            fits = [n * dx for n in range(int(round(ez / dx)) - 40, int(round(ez / dx)) + 41)
                    if -m.depth < n * dx < 0.0 and abs(_wrap(p - (n * dx + off), s)) <= tol]
            near = sorted(fits, key=lambda v: (abs(v - ez), v))[:2]
            if near:
                hint = ("; edge heights that fit: " if fixed_by_surface(m) else
                        "; edge heights that fit the rows as the other edges place them: ")
                hint += ", ".join(f"{v:g} m" for v in sorted(near))
        raise CaseError(f"medium.zones[{k}]: with mca.packing = 'hex' the row next to its {side} edge (z = {ez:g} m) "
                        f"must lie half a row (sqrt(3)/4 d = {0.5 * s:.4g} m) from it to within "
                        f"{HEX_EDGE_FIT:g} grid.dx = {tol:.3g} m, and it lies {e:+.3g} m off ({why}; "
                        f"rows sqrt(3)/2 d = {s:.4g} m apart){hint} (docs/zones.md, 'Hexagonal packing in zones')")
