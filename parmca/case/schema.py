"""The case schema: every setting of a parmca run, with its unit, default and range.

Units are SI throughout: metres, seconds, kilograms, pascals; forces are per unit
thickness (N/m) because the model is 2D plane strain. Coordinates: x to the right,
z up; the free surface of a half-space is z = 0 and the medium occupies
``-depth <= z <= 0``.

Physics settings (medium, materials, regions, sources) are kept apart from run-time
knobs (``[output]``, ``[layout]``, ``[run]``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..stability import grid_courant_limit
from .material import Material
from .settings import CaseError, setting
from .cavities import check_case_cavities, check_source_radius
from .lines import check_hex_rows_above_line
from .zones import Zone, bounding_box, check_case_zones, check_medium_zones, in_union, spanning_layout, zone_sides
from .velocity_model import INTERPOLATIONS, check_model, medium_speeds

SIDES = ("left", "right", "bottom", "top")
BOUNDARY_KINDS = ("free", "fixed", "roller", "absorbing")
REGION_KINDS = ("grid", "mca")
TIME_FUNCTIONS = ("ricker", "sin2", "step", "gaussian")


@dataclass(frozen=True)
class CaseInfo:
    """What the case is."""

    name: str = setting("unnamed", doc="short name of the case")
    description: str = setting("", doc="one line shown by 'parmca cases'")


@dataclass(frozen=True)
class Medium:
    """Geometry of the medium and its regions (left to right, top to bottom, or zones).

    One zone spanning the medium with one matching edge is the side-by-side or stacked
    layout, and the medium holds it in that line form (:func:`parmca.case.zones.spanning_layout`);
    a layer across it (two matching edges), and a spanning zone beside other zones, stay
    zones (docs/zones.md)."""

    x_min: float = setting(-1000.0, unit="m", doc="left edge")
    x_max: float = setting(1000.0, unit="m", doc="right edge")
    depth: float = setting(1000.0, unit="m", doc="the medium spans -depth <= z <= 0", gt=0.0)
    regions: tuple[str, ...] = setting(("grid",), doc="region kinds in the order of 'stacking': 'grid' and/or 'mca'")
    stacking: str = setting("x", doc="'x': regions from left to right, vertical matching lines at x = "
                            "matching_lines; 'z': regions from the top down, horizontal matching lines at "
                            "z = matching_lines (negative, decreasing); 'zones': regions[0] is the background "
                            "and regions[1] fills the rectangles [[medium.zones]], whose edges are the "
                            "matching lines; one zone spanning the medium with one matching edge is read "
                            "as the 'x' or 'z' layout (docs/zones.md)", choices=("x", "z", "zones"))
    matching_lines: tuple[float, ...] = setting((), unit="m",
                                                doc="x (stacking 'x') or z (stacking 'z') of the matching line "
                                                    "between consecutive regions")
    material: str = setting("rock", doc="material of the whole medium (inclusions may override)")
    zones: tuple[Zone, ...] = setting((), doc="stacking 'zones': the rectangles of regions[1] "
                                      "(x_min, x_max, z_min, z_max), any number, at least one grid zone "
                                      "apart or touching (one body); a zone from side to side with one "
                                      "matching edge is, when it is the only one, the matching line of "
                                      "stacking 'x' or 'z'")

    def __post_init__(self):
        # One description: a zone that spans the medium with one matching edge is the
        # side-by-side or stacked layout, and the medium holds it in that form (the
        # matching lines' engine; parmca.case.zones.spanning_layout, docs/zones.md)
        layout = spanning_layout(self)
        if layout:
            object.__setattr__(self, "_spanning_zone", self.zones[0])  # for parmca check; not a setting
        for name, value in (layout or {}).items():
            object.__setattr__(self, name, value)

    @property
    def spanning_zone(self) -> Zone | None:
        """The zone this medium was given as when it holds that zone in its line form
        (``None`` otherwise; equal media compare equal whichever way they were written)."""
        return getattr(self, "_spanning_zone", None)

    def check(self, where: str) -> None:
        if not self.x_max > self.x_min:
            raise CaseError(f"{where}.x_max = {self.x_max:g} m must be greater than x_min = {self.x_min:g} m")
        if not self.regions:
            raise CaseError(f"{where}.regions is empty; give 'grid', 'mca' or both")
        for k, r in enumerate(self.regions):
            if r not in REGION_KINDS:
                raise CaseError(f"{where}.regions[{k}] = {r!r}; allowed: {', '.join(REGION_KINDS)}")
        if len(set(self.regions)) != len(self.regions):
            raise CaseError(f"{where}.regions = {list(self.regions)}: each region kind may appear once")
        if self.stacking == "zones":
            check_medium_zones(self, where)
            return
        if self.zones:
            raise CaseError(f"{where}.zones needs {where}.stacking = 'zones' (got {self.stacking!r})")
        if len(self.matching_lines) != len(self.regions) - 1:
            raise CaseError(f"{where}.matching_lines needs {len(self.regions) - 1} value(s) for "
                            f"{len(self.regions)} region(s), got {len(self.matching_lines)}")
        if self.stacking == "x":
            edges = (self.x_min, *self.matching_lines, self.x_max)
            if any(not b > a for a, b in zip(edges[:-1], edges[1:])):
                raise CaseError(f"{where}.matching_lines = {list(self.matching_lines)} must lie strictly between "
                                f"x_min = {self.x_min:g} and x_max = {self.x_max:g}, increasing")
        else:
            edges = (0.0, *self.matching_lines, -self.depth)
            if any(not b < a for a, b in zip(edges[:-1], edges[1:])):
                raise CaseError(f"{where}.matching_lines = {list(self.matching_lines)} must lie strictly between "
                                f"z = 0 and z = -depth = {-self.depth:g} (stacking 'z'), decreasing")

    def zone_sides(self, k: int = 0) -> dict:
        """Which sides of zone ``k`` lie on the medium's sides (:func:`parmca.case.zones.zone_sides`)."""
        return zone_sides(self, k)

    def region_extent(self, name: str) -> tuple[float, float]:
        """(x_min, x_max) of region ``name``."""
        if self.stacking == "zones":
            return (self.x_min, self.x_max) if name == self.regions[0] else bounding_box(self)[:2]
        if self.stacking == "z":
            return self.x_min, self.x_max
        k = self.regions.index(name)
        edges = (self.x_min, *self.matching_lines, self.x_max)
        return edges[k], edges[k + 1]

    def region_depths(self, name: str) -> tuple[float, float]:
        """(z_min, z_max) of region ``name``."""
        if self.stacking == "zones":
            return (-self.depth, 0.0) if name == self.regions[0] else bounding_box(self)[2:]
        if self.stacking == "x":
            return -self.depth, 0.0
        k = self.regions.index(name)
        edges = (0.0, *self.matching_lines, -self.depth)
        return edges[k + 1], edges[k]

    def region_at(self, x, z):
        """Index into :attr:`regions` of the region holding points (x, z) (arrays); a point
        on a matching line belongs to the grid (a zone's edge on a side of the medium is
        no matching line: a point there belongs to the zone)."""
        x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
        if len(self.regions) == 1:
            return np.zeros(x.shape, dtype=np.int64)
        if self.stacking == "zones":
            # the edges of a zone go to the grid, as a matching line does: an automata
            # zone holds its inside only, a grid zone its edges too
            tol = 1e-9 * max(1.0, abs(self.x_min), abs(self.x_max), self.depth)
            if self.regions[1] == "grid":
                inside = np.zeros(x.shape, dtype=bool)
                for zn in self.zones:
                    inside |= zn.contains(x, z, tol, closed=["left", "right", "bottom", "top"])
            else:
                # automata zones: the inside of their union (a stretch of edge two zones
                # share lies inside one body of automata, the grid's nodes there are void)
                inside = in_union(self, x, z, tol)
            return np.where(inside, 1, 0).astype(np.int64)  # regions[1] is the zones' kind
        coord = x if self.stacking == "x" else -z
        line = self.matching_lines[0] if self.stacking == "x" else -self.matching_lines[0]
        first = coord < line
        on = np.isclose(coord, line, rtol=0.0, atol=1e-9 * max(1.0, abs(line)))
        grid = self.regions.index("grid")
        return np.where(on, grid, np.where(first, 0, 1)).astype(np.int64)


@dataclass(frozen=True)
class GridSettings:
    """Continuum region: Wilkins' explicit Lagrangian finite differences."""

    dx: float = setting(10.0, unit="m", doc="grid pitch (square zones)", gt=0.0)
    courant: float = setting(0.5, doc="Courant number: dt = courant * dx / vp_max (stable up to 1 with the "
                             "lumped mass, 1/sqrt(1 + 2 mass_blend/3) with the corrected one)", gt=0.0, le=1.0)
    hourglass: float = setting(0.05, doc="hourglass control coefficient (dimensionless)", ge=0.0, le=1.0)
    viscosity_linear: float = setting(0.0, doc="linear artificial viscosity coefficient (0: off)", ge=0.0)
    viscosity_quadratic: float = setting(0.0, doc="quadratic artificial viscosity coefficient (0: off)", ge=0.0)
    mass: str = setting("lumped", doc="node mass: 'lumped' (Wilkins) or 'corrected' (blend of lumped and "
                        "consistent mass, 4th-order phase; stable for courant <= 1/sqrt(1 + 2 mass_blend/3))",
                        choices=("lumped", "corrected"))
    mass_blend: float = setting(0.275, doc="blend alpha of mass = 'corrected' (dimensionless; 0.275 best for "
                                "Rayleigh waves at courant 0.5, (1 - C^2)/2 for body waves of Courant number C "
                                "along the grid axes)", ge=0.0, le=1.0)
    kinematics: str = setting("large", doc="'large': Wilkins' Lagrangian update (moving mesh, Jaumann rotation, "
                              "plasticity); 'small': small-strain elasticity on the initial mesh, the same waves "
                              "to well below the discretisation error and about twice as fast; elastic only",
                              choices=("large", "small"))
    precision: str = setting("double", doc="storage of the wave state (node velocities, zone stresses): "
                             "'double' (float64) or 'single' (float32 storage, float64 arithmetic: half the "
                             "bytes per step, traces within ~1e-6 of double); 'single' needs kinematics = "
                             "'small' and a medium without automata", choices=("double", "single"))

    @property
    def courant_limit(self) -> float:
        """Largest stable ``courant`` (:func:`parmca.stability.grid_courant_limit`)."""
        return grid_courant_limit(self.mass_blend if self.mass == "corrected" else 0.0, self.hourglass)

    def check(self, where: str) -> None:
        limit = self.courant_limit
        if self.courant > limit * (1.0 + 1e-12):
            raise CaseError(f"{where}.courant = {self.courant:g} exceeds the stability limit {limit:.4g} of "
                            f"{where}.mass = {self.mass!r}, {where}.mass_blend = {self.mass_blend:g}, "
                            f"{where}.hourglass = {self.hourglass:g}; lower {where}.courant to <= {limit:.4g}")


@dataclass(frozen=True)
class MCASettings:
    """Discrete region: movable cellular automata."""

    d: float = setting(10.0, unit="m", doc="automaton size", gt=0.0)
    packing: str = setting("square", doc="packing of the automata", choices=("square", "hex"))
    courant: float = setting(0.8, doc="fraction of the automata's stability limit 2/omega_max "
                             "(translational and rotational modes)", gt=0.0, le=1.0)
    substeps: int = setting(0, doc="MCA steps per grid step in a hybrid medium (0: the size ratio grid.dx / mca.d at "
                            "matching lines, 1 for zones; 1: one common step, the automata's; n > 1: the automata "
                            "and the grid nodes at the lines or the zones' edges take n steps of dt / n, the rest "
                            "of the grid dt; needs grid.mass = 'lumped')", ge=0, le=64)
    surface_correction: bool = setting(True, doc="free-surface correction of the automata with missing lattice "
                                       "slots (exact for uniform traction-free states; makes the Rayleigh wave's "
                                       "phase error second order in d); false: the plain MCA pair sums")
    mass: str = setting("lumped", doc="translational inertia of the automata: 'lumped' (m = rho A) or 'corrected' "
                        "(dispersion-corrected inverse mass over the linked pairs, Rayleigh phase error of 4th order "
                        "in d at the packing's blend; docs/mca-dispersion.md)", choices=("lumped", "corrected"))
    mass_blend: float = setting(0.0, doc="blend alpha of mass = 'corrected' (dimensionless); 0: each automaton's "
                                "Rayleigh blend of the packing at its Poisson's ratio (square 0.373 / 0.352, hex "
                                "0.552 / 0.520 at 0.25 / 0.3; docs/mca-dispersion.md, section 3)", ge=0.0, le=1.0)
    surface_load: str = setting("centre", doc="line loads on the top row of the automata: 'centre' (on the top "
                                "automata's centres, half a row spacing below the surface) or 'extrapolated' (on the "
                                "three top rows, extrapolated to the surface and spread along the rows: the Rayleigh "
                                "wave's vertical response within 1 %; docs/mca-dispersion.md, section 6); with "
                                "square packing 'extrapolated' also puts a plane wave's traction on the three outer "
                                "layers of its side with the same shares (an automata zone on the side: 0.3 % "
                                "scattered field instead of 1.3 %; docs/zones.md)",
                                choices=("centre", "extrapolated"))
    surface_blend: float = setting(0.0, doc="with mass = 'corrected': blend added along the row to the mass "
                                   "Laplacian of the in-row pairs of a free top's top row (0: none; square 2, hex 0.5: "
                                   "Lamb's problem within 5 % at 23 automata per S wavelength; no help at 50 and more; "
                                   "the square's step 12 % shorter; docs/mca-dispersion.md, section 6b)",
                                   ge=0.0, le=4.0)

    def check(self, where: str) -> None:
        if self.surface_blend and self.mass != "corrected":
            raise CaseError(f"{where}.surface_blend = {self.surface_blend:g} needs {where}.mass = 'corrected' (it "
                            f"adds to the corrected mass's blend); {where}.mass = {self.mass!r}: set "
                            f"{where}.mass = 'corrected' or {where}.surface_blend = 0")


@dataclass(frozen=True)
class Boundaries:
    """Boundary conditions per side of the medium."""

    left: str = setting("absorbing", choices=BOUNDARY_KINDS)
    right: str = setting("absorbing", choices=BOUNDARY_KINDS)
    bottom: str = setting("absorbing", choices=BOUNDARY_KINDS)
    top: str = setting("free", choices=BOUNDARY_KINDS)
    absorbing_width: float = setting(200.0, unit="m", doc="width of the damping strip at absorbing sides", ge=0.0)
    mca_absorbing: str = setting("strip", doc="the automata's damping at absorbing sides: 'strip' (the grid's Cerjan "
                                 "strip, outer layer at half mass: reflects as the grid's; docs/physics.md) or "
                                 "'sponge' (the former one: 25-67% of a plane P wave back); zones in a grid: 'strip'",
                                 choices=("strip", "sponge"))

    def as_dict(self) -> dict:
        return {s: getattr(self, s) for s in SIDES}


@dataclass(frozen=True)
class Source:
    """A load: a force over a width of a surface, or a plane wave over a whole side."""

    kind: str = setting("force", doc="'force' (line load), 'plane_wave' (traction over a whole side) or "
                        "'cavity' (a circular hole in the automata whose wall carries a pressure: a blast "
                        "hole; docs/cavities.md)", choices=("force", "plane_wave", "cavity"))
    x: float = setting(0.0, unit="m", doc="position of a force, centre of a cavity")
    z: float = setting(0.0, unit="m", doc="position of a force (0: on the free surface), centre of a cavity")
    radius: float = setting(0.0, unit="m", doc="radius of a cavity: the automata whose centres lie inside "
                            "are removed", ge=0.0)
    width: float = setting(0.0, unit="m", doc="width over which a force is spread (0: one node)", ge=0.0)
    direction: tuple[float, ...] = setting((0.0, -1.0), doc="unit vector (x, z) of the force")
    side: str = setting("left", doc="side a plane wave enters from", choices=SIDES)
    component: str = setting("normal", doc="plane wave: 'normal' (P, positive pushes into the medium) or "
                             "'tangential' (S, along +z on left/right sides, +x on top/bottom)",
                             choices=("normal", "tangential"))
    magnitude: float = setting(1.0e6, unit="N/m", doc="peak force per unit thickness (plane wave: traction in "
                               "Pa; cavity: pressure on its wall in Pa, positive pushes the wall out)")
    time_function: str = setting("ricker", doc="time history", choices=TIME_FUNCTIONS)
    frequency: float = setting(10.0, unit="Hz", doc="peak frequency (ricker, gaussian)", gt=0.0)
    duration: float = setting(0.1, unit="s", doc="pulse duration (sin2) or rise time (step)", gt=0.0)
    delay: float = setting(-1.0, unit="s", doc="time of the pulse centre (ricker, gaussian); < 0: 1.2/frequency")

    def check(self, where: str) -> None:
        if len(self.direction) != 2:
            raise CaseError(f"{where}.direction must have 2 components (x, z), got {list(self.direction)}")
        check_source_radius(self, where)
        n = math.hypot(*self.direction)
        if not abs(n - 1.0) < 1e-6:
            raise CaseError(f"{where}.direction = {list(self.direction)} must be a unit vector (length {n:.4g})")


@dataclass(frozen=True)
class Load:
    """A prescribed velocity on a layer of the automata along one side (grips, pistons)."""

    kind: str = setting("velocity", doc="'velocity': the layer moves at the given velocity", choices=("velocity",))
    side: str = setting("left", doc="side of the medium whose layer is driven", choices=SIDES)
    thickness: float = setting(1.0, unit="m", doc="thickness of the driven layer, measured from the side", gt=0.0)
    velocity: tuple[float, ...] = setting((0.0, 0.0), unit="m/s", doc="(vx, vz) once fully applied")
    rise_time: float = setting(0.0, unit="s", doc="smooth sin^2 ramp from 0 to the full velocity (0: at once)",
                               ge=0.0)

    def check(self, where: str) -> None:
        if len(self.velocity) != 2:
            raise CaseError(f"{where}.velocity must have 2 components (vx, vz), got {list(self.velocity)}")


@dataclass(frozen=True)
class Receiver:
    """A receiver point recording particle velocity."""

    name: str = setting("r", doc="label stored in /receivers/name")
    x: float = setting(0.0, unit="m")
    z: float = setting(0.0, unit="m")


@dataclass(frozen=True)
class ReceiverLine:
    """A line of equally spaced receivers (names PREFIX000, PREFIX001, ...)."""

    name: str = setting("line", doc="name prefix")
    x_start: float = setting(0.0, unit="m")
    x_end: float = setting(0.0, unit="m")
    z_start: float = setting(0.0, unit="m")
    z_end: float = setting(0.0, unit="m")
    count: int = setting(11, doc="number of receivers", ge=1)


@dataclass(frozen=True)
class Inclusion:
    """A part of the medium made of another material (layers, lenses, inclusions)."""

    shape: str = setting("rectangle", choices=("rectangle", "circle"))
    material: str = setting("rock", doc="name of a [materials.NAME] table")
    x_min: float = setting(0.0, unit="m", doc="rectangle")
    x_max: float = setting(0.0, unit="m", doc="rectangle")
    z_min: float = setting(0.0, unit="m", doc="rectangle")
    z_max: float = setting(0.0, unit="m", doc="rectangle")
    x: float = setting(0.0, unit="m", doc="circle centre")
    z: float = setting(0.0, unit="m", doc="circle centre")
    radius: float = setting(0.0, unit="m", doc="circle radius", ge=0.0)


@dataclass(frozen=True)
class ModelSettings:
    """A heterogeneous medium from a gridded model file (docs/models.md)."""

    file: str = setting("", doc="HDF5 (.h5, .hdf5) or .npz file: axes x, z (m), fields vp, vs, rho (and optionally "
                        "yield_stress, sigma_c, sigma_t, friction) of shape (len(x), len(z)); relative to the case "
                        "file's folder; replaces medium.material where it has a field, [[inclusions]] override it "
                        "(empty: no model)")
    interpolation: str = setting("linear", doc="sampling at zone and automaton centres: 'linear' (bilinear, for "
                                 "smooth models) or 'nearest' (the nearest sample, keeps sharp interfaces)",
                                 choices=INTERPOLATIONS)


@dataclass(frozen=True)
class TimeSettings:
    """How long to run."""

    duration: float = setting(1.0, unit="s", doc="simulated time", gt=0.0)
    dt: float = setting(0.0, unit="s", doc="time step (0: the stable step from the Courant factors)", ge=0.0)


@dataclass(frozen=True)
class OutputSettings:
    """What to write and how often (run-time knob, no physics)."""

    snapshot_interval: float = setting(0.0, unit="s", doc="time between field snapshots (0: 10 snapshots)", ge=0.0)
    receiver_interval: float = setting(0.0, unit="s", doc="time between receiver samples (0: every step)", ge=0.0)
    progress_interval: float = setting(5.0, unit="s", doc="wall time between progress lines", gt=0.0)
    checkpoint_interval: int = setting(0, doc="steps between checkpoints (0: only on SIGTERM/SIGUSR1)", ge=0)


@dataclass(frozen=True)
class LayoutSettings:
    """How regions are placed on ranks (run-time knob, no physics)."""

    placement: str = setting("auto", doc="'shared': every rank holds a strip of each region; "
                             "'split': one rank group per region; 'auto': split if balanced within 5%",
                             choices=("auto", "shared", "split"))
    grid_blocks: tuple[int, ...] = setting((), doc="[px, pz]: cut the grid into px x pz blocks (columns x rows); "
                                           "[0, 0]: the px x pz with the smallest halo; "
                                           "empty: strips [ranks, 1] (docs/decomposition.md)")
    mca_blocks: tuple[int, ...] = setting((), doc="[px, pz]: cut the automata into px x pz blocks (alone, at "
                                          "matching lines or as zones inside the grid, over the zones' "
                                          "bounding box); [0, 0]: the px x pz with the smallest halo; empty: strips "
                                          "(docs/decomposition.md)")

    def check(self, where: str) -> None:
        for name in ("grid_blocks", "mca_blocks"):
            value = getattr(self, name)
            key = f"{where}.{name}" if where else name
            if value and (len(value) != 2 or min(value) < 0 or (0 in value and value != (0, 0))):
                raise CaseError(f"{key} = {list(value)}: give two integers [px, pz] >= 1, [0, 0] to choose "
                                f"them from the halo perimeter, or leave it out for strips")


@dataclass(frozen=True)
class Case:
    """A complete parmca case."""

    case: CaseInfo = field(default_factory=CaseInfo)
    medium: Medium = field(default_factory=Medium)
    model: ModelSettings = field(default_factory=ModelSettings)
    grid: GridSettings = field(default_factory=GridSettings)
    mca: MCASettings = field(default_factory=MCASettings)
    boundaries: Boundaries = field(default_factory=Boundaries)
    time: TimeSettings = field(default_factory=TimeSettings)
    output: OutputSettings = field(default_factory=OutputSettings)
    layout: LayoutSettings = field(default_factory=LayoutSettings)
    materials: dict[str, Material] = field(default_factory=lambda: {"rock": Material()})
    sources: tuple[Source, ...] = ()
    receivers: tuple[Receiver, ...] = ()
    receiver_lines: tuple[ReceiverLine, ...] = ()
    inclusions: tuple[Inclusion, ...] = ()
    loads: tuple[Load, ...] = ()

    def check(self, where: str = "") -> None:
        m = self.medium
        if m.material not in self.materials:
            raise CaseError(f"medium.material = {m.material!r} has no [materials.{m.material}] table "
                            f"(defined: {', '.join(self.materials) or 'none'})")
        for k, inc in enumerate(self.inclusions):
            if inc.material not in self.materials:
                raise CaseError(f"inclusions[{k}].material = {inc.material!r} has no [materials.{inc.material}] "
                                f"table (defined: {', '.join(self.materials)})")
        if "mca" in m.regions:
            for name, mat in self.materials.items():
                if mat.poisson_ratio < 0.0:
                    raise CaseError(f"materials.{name}: Poisson ratio {mat.poisson_ratio:.3f} (vp/vs = "
                                    f"{mat.vp / mat.vs:.4f}); the many-body automata model needs 0 <= nu < 0.5, "
                                    f"i.e. vp >= sqrt(2) vs = {math.sqrt(2) * mat.vs:.1f} m/s")
        if m.stacking == "zones":
            check_case_zones(self)
        if "grid" in m.regions:
            self._check_cells("grid.dx", self.grid.dx, "grid")
        if "mca" in m.regions:
            # hexagonal rows are sqrt(3)/2 d apart: on a horizontal line the height counts rows (below)
            self._check_cells("mca.d", self.mca.d, "mca",
                              width_only=m.stacking == "z" and self.mca.packing == "hex" and len(m.regions) > 1)
        if m.stacking == "z" and len(m.regions) > 1 and m.regions[0] == "mca" and self.mca.packing == "hex":
            check_hex_rows_above_line(self)
        if "grid" in m.regions and self.grid.kinematics == "small":
            self._check_small_strain()
        if "grid" in m.regions and self.grid.precision == "single":
            self._check_single_precision()
        if self.grid.mass == "corrected":
            ns = self.substeps()
            if ns > 1:
                at_zones = "(the zones' edges) " if m.stacking == "zones" else ""
                raise CaseError(f"grid.mass = 'corrected' cannot take sub-steps at the matching line "
                                f"{at_zones}"
                                f"(mca.substeps = {self.mca.substeps}, grid.dx / mca.d = "
                                f"{self.grid.dx / self.mca.d:g}: {ns} sub-steps): the corrected mass ties each "
                                f"node's acceleration to its neighbours', across the sub-stepped edge; use "
                                f"grid.mass = 'lumped', or mca.substeps = 1 (one common step)")
        if "grid" in m.regions and "mca" in m.regions:
            ratio = self.grid.dx / self.mca.d
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise CaseError(f"grid.dx / mca.d = {ratio:g}: the grid pitch must be a whole multiple of the "
                                f"automaton size so that automata line up with grid nodes on the matching line")
        for k, s in enumerate(self.sources):
            if s.kind == "force":
                self._check_inside(f"sources[{k}]", s.x, s.z)
        check_case_cavities(self)
        for k, load in enumerate(self.loads):
            ends = {"left": m.regions[0], "right": m.regions[-1]} if m.stacking == "x" else \
                {"top": m.regions[0], "bottom": m.regions[-1]}
            regions = ends.get(load.side) and (ends[load.side],) or m.regions
            if any(r != "mca" for r in regions):
                raise CaseError(f"loads[{k}]: prescribed velocities drive automata only, and the {load.side} side "
                                f"of this medium touches the grid; use a fixed or roller boundary there")
        for k, r in enumerate(self.receivers):
            self._check_inside(f"receivers[{k}] ({r.name})", r.x, r.z)
        for k, line in enumerate(self.receiver_lines):
            self._check_inside(f"receiver_lines[{k}] ({line.name}) start", line.x_start, line.z_start)
            self._check_inside(f"receiver_lines[{k}] ({line.name}) end", line.x_end, line.z_end)
        if self.model.file:
            check_model(self)

    def _check_small_strain(self):
        """``grid.kinematics = 'small'`` holds only for an elastic grid next to automata
        that cannot break (broken automata move the matching line by more than a small
        strain), or around automata zones (``stacking = 'zones'``): a zone's edges are
        where its damage must not reach (rank 0 warns once it does, docs/zones.md), and
        while the zone holds it the edges move with intact rock, whose strain is bounded
        by its strength over its stiffness (sigma_c / (rho vp^2), 2e-3 for impact-hybrid's
        rock), where the small-strain update errs by the order of the strain."""
        m = self.medium
        used = {m.material, *(inc.material for inc in self.inclusions)}
        for name in sorted(used):
            if math.isfinite(self.materials[name].yield_stress):
                raise CaseError(f"grid.kinematics = 'small' is elastic only, but materials.{name}.yield_stress = "
                                f"{self.materials[name].yield_stress:g} Pa; use grid.kinematics = 'large' for "
                                f"plasticity")
            if "mca" in m.regions and m.stacking != "zones" and math.isfinite(self.materials[name].sigma_c):
                raise CaseError(f"grid.kinematics = 'small' assumes small motion of the matching line, but "
                                f"materials.{name} is breakable (sigma_c = {self.materials[name].sigma_c:g} Pa) "
                                f"and the automata next to the grid can break; use grid.kinematics = 'large'")

    def _check_single_precision(self):
        """``grid.precision = 'single'``: the small-strain path only (float32 coordinates
        cannot carry a wave's displacement), and no automata: the matching line's
        contacts and the automata are float64 and were not verified against a float32
        grid, and in a hybrid run the automata's step dominates the cost, so the grid's
        half of the bytes would buy little."""
        if self.grid.kinematics != "small":
            raise CaseError(f"grid.precision = 'single' needs grid.kinematics = 'small' (got "
                            f"{self.grid.kinematics!r}): the Lagrangian update moves the node coordinates, which "
                            f"float32 cannot resolve to the size of a wave's displacement; use grid.precision = "
                            f"'double' or grid.kinematics = 'small'")
        if "mca" in self.medium.regions:
            raise CaseError("grid.precision = 'single' is for media without automata (medium.regions = "
                            f"{list(self.medium.regions)}): the matching line couples a float64 automaton "
                            "region; use grid.precision = 'double'")

    def _check_cells(self, key, size, region, width_only=False):
        m = self.medium
        (x0, x1), (z0, z1) = m.region_extent(region), m.region_depths(region)
        for what, length in (("width", x1 - x0), ("height", z1 - z0))[:1 if width_only else 2]:
            n = length / size
            if abs(n - round(n)) > 1e-6 * max(1.0, n):
                raise CaseError(f"{key} = {size:g} m does not divide the region {what} {length:g} m "
                                f"into whole cells ({n:.4g})")
            if round(n) < 2:
                raise CaseError(f"{key} = {size:g} m leaves fewer than 2 cells across the region {what} {length:g} m")

    def _check_inside(self, what, x, z):
        m = self.medium
        tol = 1e-9 * max(abs(m.x_min), abs(m.x_max), m.depth)
        if not (m.x_min - tol <= x <= m.x_max + tol and -m.depth - tol <= z <= tol):
            raise CaseError(f"{what} at (x, z) = ({x:g}, {z:g}) m lies outside the medium "
                            f"x in [{m.x_min:g}, {m.x_max:g}] m, z in [{-m.depth:g}, 0] m")

    # -- derived quantities ------------------------------------------------------
    def substeps(self) -> int:
        """MCA sub-steps per grid step: ``mca.substeps``, or the size ratio ``dx / d`` when 0
        (the paper: automata smaller than the pitch take several steps); 1 without both
        regions."""
        if not ("grid" in self.medium.regions and "mca" in self.medium.regions):
            return 1
        if self.medium.stacking == "zones":
            return self.mca.substeps or 1
        return self.mca.substeps or max(1, int(round(self.grid.dx / self.mca.d)))

    def receiver_points(self):
        """All receivers as (names, positions (n, 2)) in input order."""
        names = [r.name for r in self.receivers]
        pts = [(r.x, r.z) for r in self.receivers]
        for line in self.receiver_lines:
            for k in range(line.count):
                f = k / (line.count - 1) if line.count > 1 else 0.0
                names.append(f"{line.name}{k:03d}")
                pts.append((line.x_start + f * (line.x_end - line.x_start),
                            line.z_start + f * (line.z_end - line.z_start)))
        return names, np.array(pts, dtype=float).reshape(-1, 2)

    def material_at(self, x, z):
        """Index into :meth:`material_list` of the material at points (x, z) (arrays)."""
        names = list(self.materials)
        idx = np.full(np.broadcast(x, z).shape, names.index(self.medium.material), dtype=np.int64)
        for inc in self.inclusions:
            if inc.shape == "rectangle":
                inside = (x >= inc.x_min) & (x <= inc.x_max) & (z >= inc.z_min) & (z <= inc.z_max)
            else:
                inside = (x - inc.x) ** 2 + (z - inc.z) ** 2 <= inc.radius ** 2
            idx = np.where(inside, names.index(inc.material), idx)
        return idx

    def material_list(self) -> list:
        return list(self.materials.values())

    @property
    def vp_max(self) -> float:
        """The fastest P-wave speed of the case: of every material, or with a model
        (``[model]``) of the inclusions' materials and every model sample the medium
        draws on (the model replaces ``medium.material``'s speeds)."""
        return float(np.max(medium_speeds(self)[0]))
