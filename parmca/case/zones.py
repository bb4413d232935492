"""Automata zones inside the grid: the rectangles of ``medium.stacking = "zones"`` and
what a case needs of them (the coupling itself is :mod:`parmca.coupling.zone`).

Zones may not overlap. Automata zones may touch: rectangles that share a stretch of an
edge are one body of automata (:func:`bodies`, :func:`in_union`), rectangles that meet
at a corner point two bodies; otherwise two zones lie at least one grid zone apart (an
error names the two). A body may span the medium from side to side; zones that together
cover the medium are refused (a medium of one region kind). Grid zones inside automata
likewise: touching ones are one grid body (docs/zone-edges.md, "Touching grid
zones"), others lie a grid zone apart or more; they may touch the free surface, free,
fixed, roller or absorbing sides and the side a plane wave enters through, and lie in
the automata's absorbing strip, not in their sponge (:func:`_check_grid_zone`;
docs/zone-edges.md, "Grid zones on the sides of the medium", "Grid zones on an
absorbing side").

A zone that spans the medium with one matching edge is, when it is the only zone, the
side-by-side or stacked layout of the straight lines, and :func:`spanning_layout` gives
the medium that form (docs/zones.md, "Zones that span the medium"). Beside other zones
(a near-surface layer of automata across the medium and a deeper zone under it) it stays
a zone and runs through the zone engine, its matching edge and the other zones' edges
all matching lines: the line form holds one line. Where a spanning zone's matching edge
meets a side of the medium the engine does what it does at any zone's edge there (the
zone's automata take the side's condition, free, fixed, roller or absorbing with the
grid's strip, or a plane wave's load; the grid's nodes on the edge take the grid's own
condition of the side; docs/zones.md, "Where a spanning edge meets a side of the
medium", and :mod:`parmca.coupling.zone`).

Zones on a fixed side, and hexagonal zones on a roller vertical side, are built but
scatter there at first order in ``d``: :func:`zone_side_warnings` says so to
``parmca check`` and ``parmca run`` (docs/zones.md, "Zones on the sides of the medium")."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .settings import CaseError, setting


@dataclass(frozen=True)
class Zone:
    """A rectangle of the medium given to the second region kind (``medium.stacking =
    "zones"``): automata inside the grid (``regions = ["grid", "mca"]``) or a grid inside
    the automata (``["mca", "grid"]``). Its edges are matching lines
    (:mod:`parmca.coupling.zone`) and must lie on grid lines."""

    x_min: float = setting(0.0, unit="m", doc="left edge")
    x_max: float = setting(0.0, unit="m", doc="right edge")
    z_min: float = setting(0.0, unit="m", doc="bottom edge")
    z_max: float = setting(0.0, unit="m", doc="top edge (0: at the free surface)")

    def check(self, where: str) -> None:
        if not self.x_max > self.x_min:
            raise CaseError(f"{where}.x_max = {self.x_max:g} m must be greater than x_min = {self.x_min:g} m")
        if not self.z_max > self.z_min:
            raise CaseError(f"{where}.z_max = {self.z_max:g} m must be greater than z_min = {self.z_min:g} m")

    def contains(self, x, z, tol: float = 0.0, closed=()):
        """Points inside the rectangle: farther than ``tol`` from its edges, or within
        ``tol`` of the edges named in ``closed`` (sides of the medium, which are no
        matching lines)."""
        def side(name, inner, outer):
            return outer if name in closed else inner
        return (side("left", x > self.x_min + tol, x >= self.x_min - tol)
                & side("right", x < self.x_max - tol, x <= self.x_max + tol)
                & side("bottom", z > self.z_min + tol, z >= self.z_min - tol)
                & side("top", z < self.z_max - tol, z <= self.z_max + tol))


def check_medium_zones(medium, where: str) -> None:
    """The zones of a medium with ``stacking = "zones"`` (:meth:`parmca.case.schema.Medium.check`)."""
    if sorted(medium.regions) != ["grid", "mca"]:
        raise CaseError(f"{where}.stacking = 'zones' needs {where}.regions = ['grid', 'mca'] (automata zones "
                        f"inside a grid background) or ['mca', 'grid'] (grid zones inside automata), got "
                        f"{list(medium.regions)}")
    if medium.matching_lines:
        raise CaseError(f"{where}.matching_lines = {list(medium.matching_lines)}: with stacking = 'zones' the "
                        f"matching lines are the edges of {where}.zones; leave matching_lines out")
    if not medium.zones:
        raise CaseError(f"{where}.zones is empty: stacking = 'zones' needs at least one [[medium.zones]] table "
                        f"(x_min, x_max, z_min, z_max of a rectangle of automata)")
    tol = 1e-9 * max(1.0, abs(medium.x_min), abs(medium.x_max), medium.depth)
    for k, zn in enumerate(medium.zones):
        if not (zn.x_min >= medium.x_min - tol and zn.x_max <= medium.x_max + tol
                and zn.z_min >= -medium.depth - tol and zn.z_max <= tol):
            raise CaseError(f"{where}.zones[{k}] = x [{zn.x_min:g}, {zn.x_max:g}] m, z [{zn.z_min:g}, "
                            f"{zn.z_max:g}] m leaves the medium x [{medium.x_min:g}, {medium.x_max:g}] m, "
                            f"z [{-medium.depth:g}, 0] m")
        _check_spanning(medium, k, where)
    for k, a in enumerate(medium.zones):
        for j, b in enumerate(medium.zones[:k]):
            if a.x_min < b.x_max - tol and b.x_min < a.x_max - tol and a.z_min < b.z_max - tol \
                    and b.z_min < a.z_max - tol:
                raise CaseError(f"{where}.zones[{j}] (x [{b.x_min:g}, {b.x_max:g}] m, z [{b.z_min:g}, "
                                f"{b.z_max:g}] m) and {where}.zones[{k}] (x [{a.x_min:g}, {a.x_max:g}] m, "
                                f"z [{a.z_min:g}, {a.z_max:g}] m) overlap; zones may not overlap")
    # rectangles that do not overlap cover the medium where their areas add up to its own
    area = sum((zn.x_max - zn.x_min) * (zn.z_max - zn.z_min) for zn in medium.zones)
    if len(medium.zones) > 1 and area >= (medium.x_max - medium.x_min) * medium.depth * (1 - 1e-9):
        raise CaseError(f"{where}.zones{list(range(len(medium.zones)))} together cover the whole medium: a medium "
                        f"of one region kind is medium.regions = ['{medium.regions[1]}'] with no zones (and no "
                        f"stacking)")


def touching(a: Zone, b: Zone, tol: float = 0.0):
    """How two rectangles that do not overlap touch: ``"edge"`` where they share a
    stretch of an edge (of positive length), ``"corner"`` where they meet at one corner
    point only, ``None`` where they lie apart."""
    if zone_gap(a, b) > tol:
        return None
    along_x = min(a.x_max, b.x_max) - max(a.x_min, b.x_min)  # the overlap of their extents
    along_z = min(a.z_max, b.z_max) - max(a.z_min, b.z_min)
    return "edge" if max(along_x, along_z) > tol else "corner"


def bodies(medium) -> list:
    """The bodies of the zones (of automata, or of grid for grid zones inside automata):
    lists of zone indices (ascending, the lists by their first zone) joined by shared
    stretches of edges (:func:`touching`); rectangles that meet at a corner point only are
    two bodies here (two grid zones meeting there share the grid's node at the point,
    docs/zone-edges.md, "Touching grid zones")."""
    tol = 1e-9 * max(1.0, abs(medium.x_min), abs(medium.x_max), medium.depth)
    zs = medium.zones
    label = list(range(len(zs)))

    def root(k):
        while label[k] != k:
            k = label[k]
        return k

    for k in range(len(zs)):
        for j in range(k):
            if touching(zs[k], zs[j], tol) == "edge":
                a, b = root(k), root(j)
                label[max(a, b)] = min(a, b)
    out: dict = {}
    for k in range(len(zs)):
        out.setdefault(root(k), []).append(k)
    return [out[r] for r in sorted(out)]


def shared_stretches(medium, k: int) -> dict:
    """``{side: [(j, length), ...]}``: the stretches of zone ``k``'s edges that it shares
    with other zones ``j`` (:func:`touching` along an edge), by side of zone ``k``."""
    tol = 1e-9 * max(1.0, abs(medium.x_min), abs(medium.x_max), medium.depth)
    a = medium.zones[k]
    out: dict = {"left": [], "right": [], "bottom": [], "top": []}
    for j, b in enumerate(medium.zones):
        if j == k or touching(a, b, tol) != "edge":
            continue
        along_x = min(a.x_max, b.x_max) - max(a.x_min, b.x_min)
        along_z = min(a.z_max, b.z_max) - max(a.z_min, b.z_min)
        if along_z > tol:
            out["left" if abs(b.x_max - a.x_min) <= tol else "right"].append((j, along_z))
        else:
            out["bottom" if abs(b.z_max - a.z_min) <= tol else "top"].append((j, along_x))
    return out


def in_union(medium, x, z, tol: float = 0.0):
    """Points (arrays) inside the union of the zones, farther than ``tol`` from its
    outline: a point on a stretch of edge that two zones share lies inside (their
    automata are one body there), one on the outline (a zone's matching edge, a
    re-entrant corner, a corner point where two zones meet) does not. A point on a side
    of the medium counts as inside where the union reaches that side beside it (the side
    is no matching line).

    The test: all four points ``(x +- tol, z +- tol)``, pulled back into the medium,
    lie strictly inside one zone or another. For zones a grid zone apart it is
    :meth:`Zone.contains` with the medium's sides closed."""
    x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
    e = max(float(tol), 1e-12 * max(1.0, abs(medium.x_min), abs(medium.x_max), medium.depth))
    out = np.ones(x.shape, dtype=bool)
    for sx in (-e, e):
        for sz in (-e, e):
            px = np.clip(x + sx, medium.x_min + e / 2, medium.x_max - e / 2)
            pz = np.clip(z + sz, -medium.depth + e / 2, -e / 2)
            out &= in_zones(medium, px, pz)
    return out


def _spans(medium, k: int) -> tuple[bool, bool]:
    """Whether zone ``k`` spans the medium from its left to its right side (across) and
    from the free surface to the bottom (down)."""
    on = zone_sides(medium, k)
    return on["left"] and on["right"], on["top"] and on["bottom"]


def _check_spanning(medium, k: int, where: str) -> None:
    """A zone that spans the medium, left by :func:`spanning_layout` (which turns one that
    is the only zone and has one matching edge into the line layout) and refused here
    where it covers the whole medium (a medium of one region kind). A layer across the
    medium (two matching edges) and a zone with one matching edge beside other zones stay
    zones: the zone engine takes their edges as any zone's."""
    zn = medium.zones[k]
    across, down = _spans(medium, k)
    box = f"{where}.zones[{k}] = x [{zn.x_min:g}, {zn.x_max:g}] m, z [{zn.z_min:g}, {zn.z_max:g}] m"
    if across and down:
        raise CaseError(f"{box} covers the whole medium: a medium of one region kind is medium.regions = "
                        f"['{medium.regions[1]}'] with no zones (and no stacking)")


def spanning_layout(medium) -> dict | None:
    """The line layout (``stacking``, ``regions``, ``matching_lines``, ``zones``) of a
    medium whose one zone spans it with one matching edge, ``None`` for any other medium.

    Such a zone is a region side by side with the background (it touches the top and the
    bottom and one of the left and right sides: ``stacking = "x"``) or stacked on it (the
    left and the right side and one of the top and bottom: ``stacking = "z"``), and its
    matching edge is the matching line. :class:`parmca.case.schema.Medium` takes this
    layout in its place, so the case runs through the straight lines'
    engine (:mod:`parmca.coupling.line`, :mod:`parmca.coupling.horizontal`) and is the
    same case as its line form (equal settings, the same results bit for bit, hexagonal
    packing and the lines' sub-steps included). A zone that spans the medium with two
    matching edges (a layer across it), and one with one matching edge beside other
    zones, stay zones (the zone engine; on one such zone alone it gives the line engine's
    results to round-off, but where the matching edge lies in an absorbing side's strip,
    docs/zones.md); one that covers it is refused by :func:`check_medium_zones`.
    """
    if medium.stacking != "zones" or len(medium.zones) != 1 or medium.matching_lines \
            or sorted(medium.regions) != ["grid", "mca"]:
        return None
    zn = medium.zones[0]
    tol = 1e-9 * max(1.0, abs(medium.x_min), abs(medium.x_max), medium.depth)
    if not (medium.x_max > medium.x_min and medium.depth > 0 and zn.x_max > zn.x_min and zn.z_max > zn.z_min
            and zn.x_min >= medium.x_min - tol and zn.x_max <= medium.x_max + tol
            and zn.z_min >= -medium.depth - tol and zn.z_max <= tol):
        return None  # check_medium_zones names what is wrong
    on = zone_sides(medium, 0)
    background, kind = medium.regions
    if on["left"] and on["right"] and on["top"] != on["bottom"]:
        # stacked: regions from the top down, the line at the zone's lower or upper edge
        regions, line = ((kind, background), zn.z_min) if on["top"] else ((background, kind), zn.z_max)
        return {"stacking": "z", "regions": regions, "matching_lines": (float(line),), "zones": ()}
    if on["top"] and on["bottom"] and on["left"] != on["right"]:
        # side by side: regions from left to right
        regions, line = ((kind, background), zn.x_max) if on["left"] else ((background, kind), zn.x_min)
        return {"stacking": "x", "regions": regions, "matching_lines": (float(line),), "zones": ()}
    return None


def zone_gap(a: Zone, b: Zone) -> float:
    """The distance (m) between two rectangles that do not overlap: the larger of their
    gaps along x and along z (0 where they touch)."""
    return max(a.x_min - b.x_max, b.x_min - a.x_max, a.z_min - b.z_max, b.z_min - a.z_max, 0.0)


def bounding_box(medium) -> tuple[float, float, float, float]:
    """(x_min, x_max, z_min, z_max) of the smallest rectangle holding every zone: the
    extent of the automata's packing, whose sites outside the zones hold no automaton
    (:attr:`parmca.mca.MCASpec.present`)."""
    zs = medium.zones
    return (min(z.x_min for z in zs), max(z.x_max for z in zs), min(z.z_min for z in zs),
            max(z.z_max for z in zs))


def box_sides(medium) -> dict:
    """Which sides of the zones' bounding box (:func:`bounding_box`) lie on the medium's
    sides (``True``); the others hold only matching edges. For one zone,
    :func:`zone_sides`."""
    x0, x1, z0, z1 = bounding_box(medium)
    tol = 1e-9 * max(1.0, abs(medium.x_min), abs(medium.x_max), medium.depth)
    return {"left": abs(x0 - medium.x_min) < tol, "right": abs(x1 - medium.x_max) < tol,
            "bottom": abs(z0 + medium.depth) < tol, "top": abs(z1) < tol}


def in_zones(medium, x, z):
    """Whether points (arrays) lie strictly inside one of the zones: the automata's
    centres that hold an automaton (they lie d/2 or more inside their zone's edges)."""
    x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
    out = np.zeros(x.shape, dtype=bool)
    for zn in medium.zones:
        out |= zn.contains(x, z)
    return out


def zone_of(medium, x, z):
    """Index of the zone holding each point strictly inside (-1: none)."""
    x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
    out = np.full(x.shape, -1, dtype=np.int64)
    for k, zn in enumerate(medium.zones):
        out[zn.contains(x, z)] = k
    return out


def zone_sides(medium, k: int = 0) -> dict:
    """Which sides of zone ``k`` lie on the medium's sides (``True``) rather than
    inside the background (``False``: a matching line)."""
    zn = medium.zones[k]
    tol = 1e-9 * max(1.0, abs(medium.x_min), abs(medium.x_max), medium.depth)
    return {"left": abs(zn.x_min - medium.x_min) < tol, "right": abs(zn.x_max - medium.x_max) < tol,
            "bottom": abs(zn.z_min + medium.depth) < tol, "top": abs(zn.z_max) < tol}


def check_case_zones(case):
    """What the zone coupling (:mod:`parmca.coupling.zone`) needs of a zone."""
    m = case.medium
    dx, d = case.grid.dx, case.mca.d
    if case.mca.packing == "hex":
        from .zone_rows import check_hex_rows

        check_hex_rows(case)
    for k, zn in enumerate(m.zones):
        key = f"medium.zones[{k}]"
        for name, value, origin in (("x_min", zn.x_min, m.x_min), ("x_max", zn.x_max, m.x_min),
                                    ("z_min", zn.z_min, 0.0), ("z_max", zn.z_max, 0.0)):
            n = (value - origin) / dx
            if abs(n - round(n)) > 1e-6 * max(1.0, abs(n)):
                raise CaseError(f"{key}.{name} = {value:g} m must lie on a grid line (a whole number of "
                                f"grid.dx = {dx:g} m from {'medium.x_min' if name[0] == 'x' else 'the surface'});"
                                f" nearest: {origin + round(n) * dx:g} m")
        if m.regions[0] == "mca":
            _check_grid_zone(case, k, zn, key)
        for j, other in enumerate(m.zones[:k]):
            gap = zone_gap(zn, other)
            if gap >= dx * (1 - 1e-9):
                continue
            how = touching(zn, other, 1e-9 * dx)
            if how is None:
                raise CaseError(f"medium.zones[{j}] and {key} lie {gap:g} m apart, closer than one grid zone "
                                f"(grid.dx = {dx:g} m): every edge of a zone is a matching line with material "
                                f"grid beyond it; leave at least one grid zone between two zones, or let them "
                                f"touch (one body of {'grid' if m.regions[0] == 'mca' else 'automata'})")
        for j, src in enumerate(case.sources):
            if src.kind == "plane_wave" and m.zone_sides(k)[src.side] and case.mca.surface_load == "extrapolated" \
                    and m.regions[0] == "grid":
                thick = zn.x_max - zn.x_min if src.side in ("left", "right") else zn.z_max - zn.z_min
                short = _short_of_three_layers(m, zn, src.side, d) if thick < 3 * d * (1 - 1e-9) else None
                if short is not None:
                    raise CaseError(f"sources[{j}] is a plane wave on the {src.side} side, which {key} touches, and "
                                    f"mca.surface_load = 'extrapolated' puts its load on the zone's three outer "
                                    f"layers of automata; {key} is {thick:g} m thick across that side, fewer than "
                                    f"3 automata of mca.d = {d:g} m, and no zone it touches makes up the rest "
                                    f"at {short}: make it thicker or use mca.surface_load = 'centre'")


def _short_of_three_layers(medium, zn: Zone, side: str, d: float):
    """Where the three outer layers of automata along ``side`` (a side of the medium that
    zone ``zn`` lies on) are not all held across the zone's stretch of it, counting the
    zones it touches (one body): ``"x = ... m"`` or ``"z = ... m"`` of the first line
    across the side that misses one, or ``None``."""
    if side in ("top", "bottom"):
        along = zn.x_min + (np.arange(int(round((zn.x_max - zn.x_min) / d))) + 0.5) * d
        level = (np.arange(3) + 0.5) * d
        across = -medium.depth + level if side == "bottom" else -level
        x, z = np.meshgrid(along, across, indexing="ij")
    else:
        along = zn.z_min + (np.arange(int(round((zn.z_max - zn.z_min) / d))) + 0.5) * d
        level = (np.arange(3) + 0.5) * d
        across = medium.x_min + level if side == "left" else medium.x_max - level
        z, x = np.meshgrid(along, across, indexing="ij")
    held = in_zones(medium, x, z).all(axis=1)
    if held.all():
        return None
    first = along[np.flatnonzero(~held)[0]]
    return f"{'x' if side in ('top', 'bottom') else 'z'} = {first:g} m"


def _check_grid_zone(case, k: int, zn: Zone, key: str) -> None:
    """What a grid zone inside automata (``medium.regions = ["mca", "grid"]``) needs
    beyond an automata zone's checks: no part of it where the automata
    alone are damped or driven (their sponge, ``boundaries.mca_absorbing = "sponge"``,
    and a prescribed-velocity layer), which the grid would not follow; and with
    ``mca.surface_load = "extrapolated"`` none within the three outer layers of automata
    along a plane wave's side unless it touches that side (the automata's load there
    needs all three). Free, fixed, roller and absorbing sides and the free surface are the
    grid's own boundary conditions on the zone's stretch of the side; in the automata's
    strip (the default ``mca_absorbing``) the grid takes the automata's strip factors
    (docs/zone-edges.md, "Grid zones on an absorbing side"); on a plane wave's
    side the grid's side nodes take the traction over its stretch, the automata over
    theirs (docs/zone-edges.md, "Grid zones on the sides of the medium"). (Its edges lie on grid lines, a
    whole number of ``grid.dx`` from ``medium.x_min`` and from the surface, and
    ``grid.dx`` is a whole multiple of ``mca.d`` (:meth:`parmca.case.schema.Case.check`),
    so they lie on the automata's cell boundaries too: the medium's packing is laid from
    ``medium.x_min`` and the surface.)"""
    m = case.medium
    gap = {"left": zn.x_min - m.x_min, "right": m.x_max - zn.x_max, "bottom": zn.z_min + m.depth, "top": -zn.z_max}
    d = case.mca.d
    for j, src in enumerate(case.sources):
        # a zone on the side takes the traction on its nodes there; the automata's
        # extrapolated load needs their three outer layers wherever they take it
        g = gap[src.side] if src.kind == "plane_wave" else 0.0
        if case.mca.surface_load == "extrapolated" and 1e-9 * d < g < 3 * d * (1 - 1e-9):
            raise CaseError(f"sources[{j}] is a plane wave on the {src.side} side, and {key} (a grid zone inside "
                            f"automata) lies {g:g} m from it, within the three outer layers of automata that "
                            f"mca.surface_load = 'extrapolated' loads (mca.d = {d:g} m): let the zone touch that "
                            f"side, move it at least {3 * d:g} m from it, or use mca.surface_load = 'centre'")
    w = case.boundaries.absorbing_width
    if case.boundaries.mca_absorbing == "sponge":
        # the automata's sponge (its own rate profile, implicit) has no grid form; the
        # strip (the default) is the grid's Cerjan strip and reaches into the zone
        for side, kind in case.boundaries.as_dict().items():
            if kind == "absorbing" and gap[side] < w * (1 - 1e-9):
                where = "touches" if gap[side] < 1e-9 * w else f"lies {gap[side]:g} m from"
                raise CaseError(f"{key} {where} the absorbing {side} side, inside the automata's "
                                f"sponge (boundaries.mca_absorbing = 'sponge', boundaries.absorbing_width = {w:g} m), "
                                f"which does not damp a grid zone: use boundaries.mca_absorbing = 'strip' (the "
                                f"grid's Cerjan strip, continued into the zone), or move the zone at least {w:g} m "
                                f"from that side")
    for j, load in enumerate(case.loads):
        if gap[load.side] < load.thickness * (1 - 1e-9):
            raise CaseError(f"{key} lies {gap[load.side]:g} m from the {load.side} side, inside the layer of "
                            f"loads[{j}] (thickness {load.thickness:g} m), which drives automata only: move the "
                            f"zone out of the layer")


def zone_side_warnings(case) -> list[str]:
    """What ``parmca check`` and ``parmca run`` warn of where zones reach the medium's sides
    (docs/zones.md, "Zones on the sides of the medium"; both scatter at first order in
    ``d`` where the side passes between automata and grid):

    * a **fixed** side (any packing): the automata hold their outer layer, half an
      automaton inside the side, where the grid holds its side nodes on it;
    * a **roller vertical** side with **hexagonal** automata, and a **free** one without
      ``mca.surface_correction``: the rows carry vertical load over their width less
      ``d/2`` (``2N - 1`` slanted pairs cross each gap between rows of ``N``), where the
      grid carries it to the side itself (on a free side the correction stiffens the
      end pairs to carry it, parmca/mca/surface.py).

    Empty for other stackings."""
    m = case.medium
    if m.stacking != "zones":
        return []
    held, rows = set(), set()
    for k in range(len(m.zones)):
        on = m.zone_sides(k)
        for side in ("left", "right", "bottom", "top"):
            kind = getattr(case.boundaries, side, None) if on[side] else None
            if kind == "fixed":
                held.add(k)
            elif (side in ("left", "right") and case.mca.packing == "hex"
                  and (kind == "roller" or (kind == "free" and not case.mca.surface_correction))):
                rows.add(k)
    out = []
    if held:
        out.append(f"zone(s) {', '.join(map(str, sorted(held)))} reach a fixed side: the automata hold their outer "
                   f"layer, d/2 inside it, the grid its side nodes on it, and the side scatters at first order in d "
                   f"where it passes from automata to grid (docs/zones.md, 'Zones on the sides of the medium')")
    if rows:
        out.append(f"zone(s) {', '.join(map(str, sorted(rows)))} reach a roller (or, without "
                   f"mca.surface_correction, a free) vertical side with hexagonal automata: where the side passes "
                   f"from automata to grid it scatters at first order in d (docs/zones.md, 'Zones on the sides of "
                   f"the medium'); end the zone a grid zone short of the side or take square automata")
    return out
