"""Automata zones inside the grid: the rectangles of ``medium.stacking = "zones"`` and
what a case needs of them (the coupling itself is :mod:`parmca.coupling.zone`)."""
from __future__ import annotations

from dataclasses import dataclass

from .settings import CaseError, setting


@dataclass(frozen=True)
class Zone:
    """A rectangle of the medium given to the second region kind (``medium.stacking =
    "zones"``): automata inside the grid. Its edges are matching lines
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
    if list(medium.regions) != ["grid", "mca"]:
        raise CaseError(f"{where}.stacking = 'zones' needs {where}.regions = ['grid', 'mca'] (automata zones "
                        f"inside a grid background), got {list(medium.regions)}; a grid zone inside automata "
                        f"is not built yet")
    if medium.matching_lines:
        raise CaseError(f"{where}.matching_lines = {list(medium.matching_lines)}: with stacking = 'zones' the "
                        f"matching lines are the edges of {where}.zones; leave matching_lines out")
    if len(medium.zones) != 1:
        raise CaseError(f"{where}.zones has {len(medium.zones)} zone(s); this version couples exactly one "
                        f"automata zone to the grid (give one [[medium.zones]] table)")
    tol = 1e-9 * max(1.0, abs(medium.x_min), abs(medium.x_max), medium.depth)
    for k, zn in enumerate(medium.zones):
        if not (zn.x_min >= medium.x_min - tol and zn.x_max <= medium.x_max + tol
                and zn.z_min >= -medium.depth - tol and zn.z_max <= tol):
            raise CaseError(f"{where}.zones[{k}] = x [{zn.x_min:g}, {zn.x_max:g}] m, z [{zn.z_min:g}, "
                            f"{zn.z_max:g}] m leaves the medium x [{medium.x_min:g}, {medium.x_max:g}] m, "
                            f"z [{-medium.depth:g}, 0] m")
        if (abs(zn.x_min - medium.x_min) < tol and abs(zn.x_max - medium.x_max) < tol) or \
                (abs(zn.z_max) < tol and abs(zn.z_min + medium.depth) < tol):
            raise CaseError(f"{where}.zones[{k}] spans the medium from side to side; use stacking 'x' or "
                            f"'z' with matching_lines for regions side by side or stacked")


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
    for k, zn in enumerate(m.zones):
        key = f"medium.zones[{k}]"
        for name, value, origin in (("x_min", zn.x_min, m.x_min), ("x_max", zn.x_max, m.x_min),
                                    ("z_min", zn.z_min, 0.0), ("z_max", zn.z_max, 0.0)):
            n = (value - origin) / dx
            if abs(n - round(n)) > 1e-6 * max(1.0, abs(n)):
                raise CaseError(f"{key}.{name} = {value:g} m must lie on a grid line (a whole number of "
                                f"grid.dx = {dx:g} m from {'medium.x_min' if name[0] == 'x' else 'the surface'});"
                                f" nearest: {origin + round(n) * dx:g} m")
        if case.mca.packing != "square":
            raise CaseError(f"{key}: automata zones are built for mca.packing = 'square' only; hexagonal rows "
                            f"(sqrt(3)/2 d apart) cannot meet both a lower and an upper grid line")
        for side, on in m.zone_sides(k).items():
            if on and getattr(case.boundaries, side) == "absorbing":
                raise CaseError(f"{key} touches the {side} side of the medium, which is absorbing "
                                f"(boundaries.{side}); keep zones off absorbing sides (the damping strip "
                                f"would cross the matching line) or make that side free, fixed or roller")
        for j, src in enumerate(case.sources):
            if src.kind == "plane_wave" and m.zone_sides(k)[src.side]:
                raise CaseError(f"sources[{j}] is a plane wave on the {src.side} side, which {key} touches; "
                                f"a plane wave enters through the background grid only")
    if case.substeps() > 1:
        raise CaseError(f"mca.substeps = {case.mca.substeps}: automata zones take one common step with the "
                        f"grid (mca.substeps = 1, the default for zones); sub-steps around a zone's edges "
                        f"are not built yet")
