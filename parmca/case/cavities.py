"""Pressurised cavities (``[[sources]] kind = "cavity"``): where a case may put them
(the load itself is :class:`parmca.loads.Cavity`; docs/cavities.md)."""
from __future__ import annotations

import math

import numpy as np

from .settings import CaseError


def check_source_radius(src, where: str) -> None:
    """A cavity has a radius, other sources none (:meth:`parmca.case.schema.Source.check`)."""
    if src.kind == "cavity" and not src.radius > 0:
        raise CaseError(f"{where}.radius = {src.radius:g} m: a cavity needs a radius > 0 (m)")
    if src.kind != "cavity" and src.radius != 0:
        raise CaseError(f"{where}.radius = {src.radius:g} m is for kind = 'cavity' only (kind = {src.kind!r})")


def check_case_cavities(case) -> None:
    """Cavities (``kind = 'cavity'``) lie in the automata, two automata or more from
    any side, matching line, grid zone and other cavity, so that their walls are
    free faces of intact automata; no receiver lies inside one
    (:meth:`parmca.case.schema.Case.check`)."""
    m = case.medium
    cavities = [(k, s) for k, s in enumerate(case.sources) if s.kind == "cavity"]
    if not cavities:
        return
    if "mca" not in m.regions:
        raise CaseError(f"sources[{cavities[0][0]}] is a cavity, a hole in the automata, but medium.regions = "
                        f"{list(m.regions)} has none; put it in an automata region or zone")
    margin = 2.0 * case.mca.d
    mca = m.regions.index("mca")
    for k, s in cavities:
        where = f"sources[{k}] (cavity at ({s.x:g}, {s.z:g}) m, radius {s.radius:g} m)"
        if s.radius < 2.0 * case.mca.d:
            raise CaseError(f"{where}: the radius must be at least 2 mca.d = {2.0 * case.mca.d:g} m, so "
                            f"that its wall is a ring of automata")
        r = s.radius + margin
        if not (s.x - r >= m.x_min and s.x + r <= m.x_max and s.z - r >= -m.depth and s.z + r <= 0.0):
            raise CaseError(f"{where} comes closer than 2 mca.d = {margin:g} m to a side of the medium "
                            f"x in [{m.x_min:g}, {m.x_max:g}] m, z in [{-m.depth:g}, 0] m")
        # the disc and a ring 2 d wide around it, sampled finer than d
        n_ang = max(64, int(8 * math.pi * r / case.mca.d))
        ang = np.linspace(0.0, 2.0 * math.pi, n_ang, endpoint=False)
        rad = np.linspace(0.0, r, max(2, int(2 * r / case.mca.d) + 1))
        px = s.x + np.outer(rad, np.cos(ang)).ravel()
        pz = s.z + np.outer(rad, np.sin(ang)).ravel()
        if not np.all(m.region_at(px, pz) == mca):
            raise CaseError(f"{where} comes closer than 2 mca.d = {margin:g} m to the grid (a matching line "
                            f"or a zone's edge); a cavity lies in the automata, with a margin of intact "
                            f"automata around it")
        for j, o in cavities:
            if j < k and math.hypot(s.x - o.x, s.z - o.z) < s.radius + o.radius + margin:
                raise CaseError(f"{where} and sources[{j}] (cavity at ({o.x:g}, {o.z:g}) m, radius "
                                f"{o.radius:g} m) are closer than 2 mca.d = {margin:g} m; cavities may not "
                                f"overlap or touch")
        names, pts = case.receiver_points()
        inside = np.hypot(pts[:, 0] - s.x, pts[:, 1] - s.z) < s.radius + 0.5 * case.mca.d
        if inside.any():
            i = int(np.flatnonzero(inside)[0])
            raise CaseError(f"receiver {names[i]} at ({pts[i, 0]:g}, {pts[i, 1]:g}) m lies inside {where} "
                            f"(or within d/2 of its wall), where no automaton is")
