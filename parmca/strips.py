"""The absorbing strips of a case's regions, one Cerjan profile across them.

The grid's Cerjan strip (:mod:`parmca.grid.boundaries`) is the medium's: the automata
beside a grid continue it (:func:`mca_strip`), a grid zone inside automata takes the
automata's (:func:`grid_zone_strip`), and the grid of a line layout whose matching line
lies inside an absorbing side's strip takes the medium's beyond the line
(:func:`line_grid_strip`), so that a wave meets one profile whichever region it is in
(docs/zones.md, docs/physics.md section 3). :class:`parmca.model.Model` builds its
solvers with them.
"""
from __future__ import annotations

from .geometry import region_boundaries
from .grid.boundaries import cerjan_factors
from .grid.spec import DEFAULT_ABSORBING_STRENGTH


def mca_strip(case, substeps):
    """The automata's absorbing strip (:attr:`parmca.mca.MCASpec.strip`), or None (no
    absorbing side, or ``boundaries.mca_absorbing = "sponge"``: the automata's sponge).

    The grid's Cerjan strip (:func:`parmca.grid.boundaries.cerjan_factors`, strength
    :data:`parmca.grid.spec.DEFAULT_ABSORBING_STRENGTH`, ``boundaries.absorbing_width``
    in zones of the pitch): with a grid (zones, lines) the grid's own, of pitch
    ``grid.dx`` and per grid step, so that the automata continue it across the matching
    edges (docs/zones.md); with sub-steps, the factor of one the grid's to the power
    ``1/m``, as the grid's sub-stepped nodes and zones take it. Pure automata (and
    automata around grid zones) have no grid step: the strip of a grid of pitch
    ``mca.d``, per automata step (whose step at ``d`` is 0.98-1.08 times the grid's
    at ``dx = d``, so the strip damps per unit time as that grid's does;
    docs/physics.md). Automata zones inside a grid always take it (the sponge beside
    the grid's strip reflects 20%)."""
    c = case
    b = c.boundaries.as_dict()
    m = c.medium
    zones_in_grid = m.stacking == "zones" and m.regions[0] == "grid"
    if zones_in_grid:
        if "absorbing" not in b.values():
            return None
    elif "absorbing" not in region_boundaries(c, "mca").values() or c.boundaries.mca_absorbing == "sponge":
        return None
    pitch = c.grid.dx if "grid" in m.regions and not (m.stacking == "zones" and m.regions[0] == "mca") \
        else c.mca.d
    width = int(round(c.boundaries.absorbing_width / pitch))  # as the grid's (Model._build_grid)
    strip = lambda x, z: cerjan_factors(  # noqa: E731
        x, z, b, m.x_min, m.x_max, -m.depth, 0.0, pitch, width, DEFAULT_ABSORBING_STRENGTH)
    if substeps > 1 and "grid" in m.regions:
        # the automata's step is a sub-step: the factor of one, the grid's per step
        # to the power 1/m, as the grid's sub-stepped nodes and zones take it
        # (GridSolver.subcycle_rectangles)
        per_step, root = strip, 1.0 / substeps
        strip = lambda x, z: per_step(x, z) ** root  # noqa: E731
    return strip


def grid_zone_strip(case):
    """The automata's strip continued into grid zones inside them
    (:attr:`parmca.grid.GridSpec.strip_frame`), or None (not grid zones, or no
    absorbing side of the medium, or the automata's sponge).

    Grid zones inside automata take the automata's strip (:func:`mca_strip`: the
    medium's Cerjan strip of pitch ``mca.d``, ``boundaries.absorbing_width`` in
    automata, per common step) at their nodes and zone centres, so the strip damps
    the two regions of a stretch of side, and the edges running into it, as one
    profile (docs/zones.md, "Grid zones on an absorbing side"). The automata's
    sponge (``boundaries.mca_absorbing = "sponge"``) has no grid form; such zones are
    refused (:func:`parmca.case.zones.check_case_zones`)."""
    c, m = case, case.medium
    b = c.boundaries.as_dict()
    if not (m.stacking == "zones" and m.regions[0] == "mca") or "absorbing" not in b.values() \
            or c.boundaries.mca_absorbing == "sponge":
        return None
    d = c.mca.d
    return {"boundaries": b, "x_min": m.x_min, "x_max": m.x_max, "z_min": -m.depth, "z_max": 0.0,
            "pitch": d, "width": int(round(c.boundaries.absorbing_width / d))}


def line_grid_strip(case, ext):
    """The medium's strip for the grid of a line layout (stacking x or z) whose matching
    line lies inside the strip of an absorbing side parallel to it, or None.

    The grid region ends at the line, a coupled side (free in
    :func:`parmca.geometry.region_boundaries`), so a strip along its own sides would
    stop there: the medium's strip from that absorbing side, of which the automata
    beyond the line take their part (:func:`mca_strip`, pitch ``grid.dx``), would
    be cut to the automata's thickness. With the medium's frame
    (:attr:`parmca.grid.GridSpec.strip_frame`, pitch ``grid.dx``) the grid takes the
    rest of it, as the grid of the same medium written as a zone does
    (docs/zones.md, "Zones that span the medium"). Layouts whose line lies outside
    every such strip keep the grid's own strip, bit for bit."""
    c, m = case, case.medium
    if m.stacking not in ("x", "z") or set(m.regions) != {"grid", "mca"}:
        return None
    b, own = c.boundaries.as_dict(), region_boundaries(c, "grid")
    dx, w = c.grid.dx, c.boundaries.absorbing_width
    x1 = ext.x_min + ext.columns * dx
    z1 = ext.z_min + int(ext.items_per_column) * dx
    gap = {"left": ext.x_min - m.x_min, "right": m.x_max - x1, "bottom": ext.z_min + m.depth, "top": -z1}
    if not any(b[s] == "absorbing" and own[s] != "absorbing" and gap[s] < w * (1 - 1e-9) for s in b):
        return None
    return {"boundaries": b, "x_min": m.x_min, "x_max": m.x_max, "z_min": -m.depth, "z_max": 0.0,
            "pitch": dx, "width": int(round(w / dx))}
