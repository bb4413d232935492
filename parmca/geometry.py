"""Where the regions of a case lie: extents, the automata's packing bounds, materials.

Numba-free helpers that turn the medium of a validated case (:mod:`parmca.case.schema`)
into the geometry that the layout (:mod:`parmca.layout`), the model
(:mod:`parmca.model`) and the matching lines (:mod:`parmca.coupling`) share, so that
none of them imports another for it.
"""
from __future__ import annotations

import numpy as np

from .case.velocity_model import velocity_model
from .case.zone_rows import top_row
from .case.zones import box_sides
from .layout import RegionExtent
from .mca.migration import ghost_depth
from .mca.packing import n_rows
from .mca.spec import MCASpec
from .stability import HEX_ROW


def mca_bounds(case) -> tuple[float, float]:
    """(z0, z1) of the automata's packing (:class:`parmca.mca.MCASpec`): the region's extent,
    widened by ``d/2 - sqrt(3)/4 d`` on the side of a horizontal matching line for
    hexagonal automata. The packing keeps rows whose centre lies at least ``d/2`` inside
    (the apothem), but a hexagonal row fills a band of only ``sqrt(3)/2 d``: the row next
    to the line must lie half a row from it, so that its pairs' contact points across
    the line lie on the line. Below the line the rows are laid from it (``z1`` raised);
    above it they are laid from the surface, and the layer height makes them fit
    (:meth:`parmca.case.schema.Case.check`)."""
    z0, z1 = case.medium.region_depths("mca")
    m = case.medium
    if m.stacking == "zones" and m.regions[0] == "grid" and case.mca.packing == "hex":
        return hex_zone_bounds(case, z0, z1)
    if m.stacking == "z" and len(m.regions) > 1 and case.mca.packing == "hex":
        shift = 0.5 * case.mca.d * (1.0 - HEX_ROW)
        if m.regions[-1] == "mca":
            z1 += shift
        else:
            z0 -= shift
    return z0, z1


def hex_zone_bounds(case, z0: float, z1: float) -> tuple[float, float]:
    """:func:`mca_bounds` for hexagonal automata zones: the packing's top raised or
    lowered to put its rows where :mod:`parmca.case.zone_rows` places them, its bottom
    lowered so that the row half a row above the lowest matching edge (give or take its
    misfit) is kept and the one below it not (a row keeps ``d/2`` of its own below it
    otherwise); a zone on the medium's bottom keeps the packing's own rule there."""
    d = case.mca.d
    z1 = top_row(case.medium, d, z1) + 0.5 * d
    if z0 > -case.medium.depth + 1e-9 * max(1.0, case.medium.depth):
        z0 -= 0.5 * d * (1.0 - HEX_ROW) + 0.5 * HEX_ROW * d * (1 - 1e-9)
    return z0, z1


def mca_rows(case) -> int:
    """Automaton rows across the height of the automata region for the case's packing."""
    return n_rows(case.mca.packing, case.mca.d, *mca_bounds(case))


def region_extents(case) -> list:
    """The :class:`RegionExtent` of every region of the case, in the order of the case."""
    out = []
    for name in case.medium.regions:
        x0, x1 = case.medium.region_extent(name)
        z0, z1 = case.medium.region_depths(name)
        if name == "grid":
            dx = case.grid.dx
            out.append(RegionExtent("grid", int(round((x1 - x0) / dx)), int(round((z1 - z0) / dx)), x0, x1,
                                    z_min=z0, z_max=z1))
        else:
            d = case.mca.d
            out.append(RegionExtent("mca", int(round((x1 - x0) / d)), mca_rows(case), x0, x1, case.substeps(),
                                    z_min=z0, z_max=z1, halo_depth=ghost_depth(case.mca.packing, MCASpec.skin)))
    return out


def material_field(case, key: str):
    """Property ``key`` (``rho``, ``vp``, ``vs``, ``yield_stress``, ...) of the medium as a
    function of position: ``f(x, z)`` for arrays of points.

    The one place both solvers and the matching lines take materials from (zone centres,
    automaton centres). Precedence: an ``[[inclusions]]`` entry where it lies (the last
    one listed wins), else the model file (``[model]``, :mod:`parmca.case.velocity_model`,
    sampled with ``model.interpolation``) where it has the field, else
    ``medium.material`` (docs/models.md).
    """
    table = np.array([getattr(m, key) for m in case.material_list()])
    vm = velocity_model(case)
    if vm is None:
        return lambda x, z: table[case.material_at(np.asarray(x), np.asarray(z))]
    background = getattr(case.materials[case.medium.material], key)

    def field(x, z):
        x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
        if key in vm.fields:
            base = vm.sample(key, x, z, case.model.interpolation)
        else:
            base = np.full(x.shape, background)
        return np.where(inside_inclusions(case, x, z), table[case.material_at(x, z)], base)
    return field


def inside_inclusions(case, x, z):
    """Whether points (x, z) (arrays) lie in any of the case's ``[[inclusions]]``, by the
    rule of :meth:`parmca.case.schema.Case.material_at` (boundaries included)."""
    out = np.zeros(np.broadcast(x, z).shape, dtype=bool)
    for inc in case.inclusions:
        if inc.shape == "rectangle":
            out |= (x >= inc.x_min) & (x <= inc.x_max) & (z >= inc.z_min) & (z <= inc.z_max)
        else:
            out |= (x - inc.x) ** 2 + (z - inc.z) ** 2 <= inc.radius ** 2
    return out


def region_boundaries(case, name: str) -> dict:
    """Boundary kinds of a region's sides; a side on a matching line is left free (the
    coupling supplies the forces there)."""
    b = case.boundaries.as_dict()
    for side in coupled_sides(case, name):
        b[side] = "free"
    return b


def coupled_sides(case, name: str) -> tuple:
    """The sides of region ``name`` that lie on a matching line."""
    regions = case.medium.regions
    if case.medium.stacking == "zones":
        # the sides of the zones' bounding box inside the background; the background's own
        # sides are the medium's
        if name == regions[0]:
            return ()
        return tuple(s for s, on_medium in box_sides(case.medium).items() if not on_medium)
    k = regions.index(name)
    first, last = ("left", "right") if case.medium.stacking == "x" else ("top", "bottom")
    return tuple(s for s, on in ((first, k > 0), (last, k < len(regions) - 1)) if on)
