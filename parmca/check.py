"""``parmca check``: validate a case and print the numbers a user should see before running."""
from __future__ import annotations

from .case.zones import shared_stretches
from .case.velocity_model import describe as describe_model, medium_speeds
from .geometry import mca_bounds, region_extents
from .layout import Layout
from .stability import HEX_ROW, automata_blends, surface_blend_factor
from .timestep import region_dts, substeps, time_step
from .sources import dominant_frequency

#: Measured memory per item, arrays of the solvers included (see BENCHMARKS.md).
BYTES_PER_ZONE = 145  # 137 + the stored 1 / m per node (8 B) of the grid kernels
#: Extra per zone with ``grid.mass = "corrected"``: zone masses (8 B) and F/m per node (16 B).
BYTES_PER_ZONE_CORRECTED = 24
#: Less per zone with ``grid.precision = "single"``: node state 32 -> 16 B and zone state
#: 96 -> 48 B in float32, plus 16 B of float64 reference coordinates.
BYTES_PER_ZONE_SINGLE_SAVED = 48
BYTES_PER_AUTOMATON = 600


def block_settings(case) -> dict:
    """The case's forced or automatic block shapes per region (:class:`parmca.layout.Layout`)."""
    return {"grid": case.layout.grid_blocks, "mca": case.layout.mca_blocks}


def layout_for(case, ranks: int) -> Layout:
    """The layout the case would get on ``ranks`` ranks (no communicators made)."""
    return Layout(None, region_extents(case), case.layout.placement, size=ranks, block_settings=block_settings(case),
                  nested=case.medium.stacking == "zones")


def mca_inertia(case) -> str:
    """The automata's inertia in words: lumped, or the corrected mass's blends over the
    medium's materials (each automaton's Rayleigh blend of its Poisson's ratio unless
    ``mca.mass_blend`` is set) and the surface blend with its step factor."""
    m = case.mca
    if m.mass != "corrected":
        return "lumped (m = rho A)"
    vp, vs = medium_speeds(case)
    a = automata_blends(m.packing, m.mass, m.mass_blend or None, vp, vs)
    what = f"blend {m.mass_blend:g}" if m.mass_blend else "each automaton's Rayleigh blend of its Poisson's ratio"
    span = f"{a.min():.3f}" if a.min() == a.max() else f"{a.min():.3f}-{a.max():.3f}"
    text = f"corrected ({what}: {span} over the medium's materials"
    if m.surface_blend:
        f = surface_blend_factor(m.packing, m.surface_blend) ** -0.5
        text += f"; surface blend {m.surface_blend:g} on a free top's top row, step x{f:.3f}"
    return text + ")"


def _sites_in(case, zn) -> int:
    """The packing's sites inside zone ``zn`` (its columns times the rows whose centre
    lies inside it; hexagonal rows as :func:`parmca.geometry.mca_bounds` lays them)."""
    import numpy as np

    from .mca.packing import geometry

    d = case.mca.d
    z0, z1 = mca_bounds(case)
    rows = z1 - 0.5 * d - np.arange(max(0, int((z1 - z0) / geometry(case.mca.packing, d).row_spacing) + 1)) \
        * geometry(case.mca.packing, d).row_spacing
    return int(round((zn.x_max - zn.x_min) / d)) * int(np.count_nonzero((rows > zn.z_min) & (rows < zn.z_max)))


def check_report(case, comm, ranks=None) -> str:
    """The text printed by ``parmca check`` (raises CaseError/LayoutError when invalid)."""
    ranks = ranks or comm.Get_size()
    dt, n_steps = time_step(case)
    lay = layout_for(case, ranks)
    lines = [f"case {case.case.name}: {case.case.description}", "valid."]
    lines.append(f"time step        dt = {dt:.6g} s ({n_steps} steps to t = {case.time.duration:g} s)")
    if "grid" in case.medium.regions:
        g = case.grid
        mass = f"corrected (blend {g.mass_blend:g})" if g.mass == "corrected" else "lumped"
        lines.append(f"grid stability   courant {g.courant:g}, stable up to {g.courant_limit:.4g} "
                     f"({mass} mass, hourglass {g.hourglass:g})")
        kin = ("small strain: initial mesh, elastic" if g.kinematics == "small"
               else "large: Lagrangian, moving mesh")
        lines.append(f"grid kinematics  {g.kinematics} ({kin})")
        prec = ("float32 storage of velocities and stresses, float64 arithmetic" if g.precision == "single"
                else "float64")
        lines.append(f"grid precision   {g.precision} ({prec})")
    if "mca" in case.medium.regions:
        lines.append(f"mca inertia      {mca_inertia(case)}")
    ns = substeps(case)
    limits = ", ".join(f"{name} {v:.4g} s" for name, v in region_dts(case).items())
    lines.append(f"stable steps     {limits} (Courant factors included)")
    if ns > 1:
        where = ("the grid nodes of the zones' edges and the ring outside them" if case.medium.stacking == "zones"
                 else "the grid's two node columns at the matching line")
        lines.append(f"sub-steps        {ns} automaton steps of {dt / ns:.6g} s per grid step (with {where})")
    if case.model.file:
        lines.append("model            " + describe_model(case).replace("\n", "\n                 "))
    vs_min = float(medium_speeds(case)[1].min())
    freqs = [dominant_frequency(s) for s in case.sources]
    items, mem = 0, 0
    for r in lay.regions:
        if r.name == "grid":
            size, what = case.grid.dx, "zones"
            n = r.columns * int(r.items_per_column)
            mem += n * (BYTES_PER_ZONE + (BYTES_PER_ZONE_CORRECTED if case.grid.mass == "corrected" else 0)
                        - (BYTES_PER_ZONE_SINGLE_SAVED if case.grid.precision == "single" else 0))
        else:
            size, what = case.mca.d, "automata"
            n = r.columns * int(r.items_per_column)
            if case.medium.stacking == "zones" and case.medium.regions[0] == "mca":
                # the medium's packing, its sites inside the grid zones empty
                n -= sum(_sites_in(case, zn) for zn in case.medium.zones)
                what = (f"automata (a packing of {r.columns} x {int(r.items_per_column)} sites, empty in the "
                        f"grid zones)")
            elif case.medium.stacking == "zones" and len(case.medium.zones) > 1:
                # one packing over the zones' bounding box, automata only inside the zones
                n = sum(_sites_in(case, zn) for zn in case.medium.zones)
                what = (f"automata in {len(case.medium.zones)} zones (one packing of {r.columns} x "
                        f"{int(r.items_per_column)} sites over their bounding box)")
            mem += n * BYTES_PER_AUTOMATON
        items += n * (ns if r.name == "mca" else 1)
        extra = ""
        if freqs:
            lam = vs_min / max(freqs)
            spacing = size if r.name == "grid" or case.mca.packing == "square" else size * HEX_ROW
            extra = f", {lam / spacing:.1f} cells per S wavelength at {max(freqs):g} Hz"
        count = f"{n}" if what.startswith("automata ") else f"{r.columns} x {int(r.items_per_column)} = {n}"
        lines.append(f"{r.name:16s} {count} {what}, size {size:g} m{extra}")
    if case.medium.spanning_zone is not None:
        m, zn = case.medium, case.medium.spanning_zone
        lines.append(f"zone 0           x [{zn.x_min:g}, {zn.x_max:g}] m, z [{zn.z_min:g}, {zn.z_max:g}] m spans the "
                     f"medium with one matching edge: read as stacking '{m.stacking}', regions {list(m.regions)}, "
                     f"matching_lines = {list(m.matching_lines)} (docs/zones.md)")
    if case.medium.stacking == "zones":
        m = case.medium
        for k, zn in enumerate(m.zones):
            on = m.zone_sides(k)
            kinds = {side: f"on the {getattr(case.boundaries, side)} side" if on[side] else "matching line"
                     for side in ("left", "right", "bottom", "top")}
            for side, shared in shared_stretches(m, k).items():
                if shared:  # a stretch inside one body: of automata (pairs, no grid) or of grid (no automata)
                    kinds[side] += "".join(f", {length:g} m shared with zone {j}" for j, length in shared)
            edges = ", ".join(f"{side} {kind}" for side, kind in kinds.items())
            if m.regions[0] == "mca":
                empty = _sites_in(case, zn)
                lines.append(f"zone {k}           grid in x [{zn.x_min:g}, {zn.x_max:g}] m, z [{zn.z_min:g}, "
                             f"{zn.z_max:g}] m ({empty} automaton sites empty); edges: {edges}")
                continue
            void = int(round((zn.x_max - zn.x_min) / case.grid.dx)) * int(round((zn.z_max - zn.z_min) / case.grid.dx))
            lines.append(f"zone {k}           automata in x [{zn.x_min:g}, {zn.x_max:g}] m, z [{zn.z_min:g}, "
                         f"{zn.z_max:g}] m ({void} grid zones void); edges: {edges}")
        if case.mca.packing == "hex":
            from .case.zone_rows import HEX_EDGE_FIT, misfits, row_phase

            fits = ", ".join(f"zone {k} {side} {e:+.3g} m" for k, side, _, e in misfits(m, case.mca.d))
            lines.append(f"hex rows         one phase (a row at z = {row_phase(m, case.mca.d):.4g} m, rows "
                         f"{HEX_ROW * case.mca.d:.4g} m apart); the rows next to the horizontal matching edges lie "
                         f"off half a row by: {fits or 'none'} (limit {HEX_EDGE_FIT * case.grid.dx:.3g} m, "
                         f"docs/zones.md)")
        from .case.zones import zone_side_warnings

        lines.extend(f"warning          {w}" for w in zone_side_warnings(case))
        # the pairs of ranks that share a stretch of a zone edge (parmca/coupling/zone.py)
        from .coupling.zone import ZonePartners, zone_contacts

        grid_ext = next(r for r in lay.regions if r.name == "grid")
        mca_ext = next(r for r in lay.regions if r.name == "mca")
        zc = zone_contacts(case, grid_ext, mca_ext)
        if case.mca.packing == "hex" and len(zc.gid):
            from .coupling.corner_fit import inner_corners, load_misfit

            # the patch test's loads away from the medium's sides (no uniform stress is a
            # solution at a free side)
            nx = grid_ext.x_min + zc.node_column * case.grid.dx
            nz = grid_ext.z_min + zc.node_row * case.grid.dx
            rim = 2.0 * case.grid.dx
            inner = (nx > m.x_min + rim) & (nx < m.x_max - rim) & (nz > -m.depth + rim) & (nz < -rim)
            miss = load_misfit(case, grid_ext, zc)[inner]
            lines.append(f"hex corners      {len(inner_corners(case, grid_ext))} inside the medium or on a free side, "
                         f"their contacts' weights fitted to the patch test; a uniform stress's loads on the edges' "
                         f"nodes (two grid zones or more from the medium's sides) off by at most "
                         f"{miss.max(initial=0.0):.2g} of one contact's force (parmca/coupling/corner_fit.py)")
        lines.extend(ZonePartners(zc, lay).describe())
    if freqs and vs_min / max(freqs) / min(case.grid.dx, case.mca.d) < 10:
        lines.append("warning          fewer than 10 cells per S wavelength: expect visible dispersion")
    nrec = len(case.receiver_points()[0])
    lines.append(f"receivers        {nrec}")
    lines.append(f"memory estimate  {mem / 2**20:.1f} MiB in total, {mem / ranks / 2**20:.1f} MiB per rank")
    lines.append("layout           " + lay.describe(every_rank=True).replace("\n", "\n                 "))
    work = n_steps * items  # automata counted once per sub-step
    lines.append(f"work             {work:.3g} item-steps")
    return "\n".join(lines)
