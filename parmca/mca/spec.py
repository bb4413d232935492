"""Validated description of an MCA region: packing, extent, materials, boundaries, loads.

SI units throughout: metres, seconds, kg/m^3, Pa; forces per unit thickness (N/m).
Sign convention: stresses are TENSION POSITIVE; ``sigma_c`` and ``sigma_t`` are positive
magnitudes of the compressive and tensile strength.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Union

import numpy as np

from ..stability import SURFACE_BLEND_MAX, mca_mass_blend
from .packing import PACKINGS, n_columns, n_rows

Material = Union[float, Callable]
from ..case.schema import MCASettings
from ..loads import SIDES
BOUNDARY_KINDS = ("free", "fixed", "roller", "absorbing")
#: translational inertia treatments (see MCASpec.mass)
MASS_KINDS = ("lumped", "corrected")
MATERIAL_FIELDS = ("rho", "vp", "vs", "yield_stress", "sigma_c", "sigma_t", "friction")


def evaluate_material(value, x, z, name):
    """Evaluate a scalar or a callable ``(x, z) -> value`` at the centres ``x, z``.

    A callable is called once with the coordinate arrays (it should broadcast); if it
    returns a scalar or the wrong shape it is applied point by point.
    """
    x = np.asarray(x, float)
    z = np.asarray(z, float)
    if callable(value):
        try:
            out = np.asarray(value(x, z), dtype=float)
            if out.shape != x.shape:
                out = np.broadcast_to(out, x.shape).astype(float)
        except Exception:
            out = np.array([float(value(a, b)) for a, b in zip(x, z)], dtype=float)
    else:
        out = np.full(x.shape, float(value))
    return out


def poisson_ratio(vp, vs):
    """Plane-strain (3D) Poisson ratio from the wave speeds."""
    vp = np.asarray(vp, float)
    vs = np.asarray(vs, float)
    return (vp ** 2 - 2 * vs ** 2) / (2 * (vp ** 2 - vs ** 2))


@dataclass(frozen=True)
class MCASpec:
    """An MCA region.

    Parameters
    ----------
    packing : {"square", "hex"}
    d : float
        Automaton size (m); see :mod:`parmca.mca.packing` for where the centres are.
    x0, x1, z0, z1 : float
        Region extent (m); ``(x1 - x0)/d`` must be an integer (the number of columns).
        The top edge ``z1`` is the free surface (top row centres at ``z1 - d/2``).
    rho, vp, vs : float or callable (x, z) -> value
        Density (kg/m^3), P and S speeds (m/s). The many-body model represents
        Poisson ratios ``0 <= nu < 0.5`` (``D = 1 - 2G/(3K) = 3 nu/(1+nu)`` in [0, 1)),
        i.e. ``vp/vs >= sqrt(2)``.
    yield_stress : float or callable
        von Mises yield stress (Pa); ``inf`` = elastic.
    sigma_c, sigma_t : float or callable
        Compressive / tensile strength (Pa, positive) of the Drucker-Prager pair
        criterion; ``sigma_c = inf`` switches fracture off; ``sigma_t = inf`` with a
        finite ``sigma_c`` means no tensile failure (a = 0).
    friction : float or callable
        Coulomb coefficient of unlinked pairs (>= 0).
    boundaries : dict side -> kind
        side in left/right/top/bottom, kind in free/fixed/roller/absorbing (default
        free). ``fixed`` holds the side's outer layer of automata; ``roller`` holds only
        its velocity normal to the side (tangential motion and rotation free): a plane
        of symmetry through the centres of that layer, like the grid's roller on its
        boundary nodes (:meth:`MCASolver.advance_velocity`).
    absorbing_width : float
        Width (m) of the sponge along absorbing sides (0: dashpots only); unused with
        ``strip``.
    absorbing_reflection : float
        Target round-trip amplitude reflection of the sponge (sets its strength). The
        sponge reflects far more than that (25-67% of a plane P wave at 5 m, 50-200 m wide,
        where the strip reflects 0.001-0.7% on square, 0.8-2.2% on hex packing:
        docs/physics.md, tests/physics/test_mca_absorbing.py); it is
        kept for ``boundaries.mca_absorbing = "sponge"`` and for solvers built by hand.
    strip : callable (x, z) -> factors, or None
        An absorbing strip given as a factor per step (``0 < f <= 1``, 1 outside it) at
        any point, in place of the sponge of ``absorbing_width``: the form of the grid's
        Cerjan strip (:func:`parmca.grid.boundaries.cerjan_factors`), which the hybrid model
        gives the automata of every case (``boundaries.mca_absorbing = "strip"``, the
        default: pure automata that of a grid of pitch ``d``, automata beside a grid the
        grid's own, continued across the matching lines; docs/physics.md, docs/zones.md). Every step
        multiplies the velocity and spin of each automaton by the factor at its lattice
        site after their update, and each pair's stresses by the factor at the midpoint
        of its two sites and each automaton's mean stress by its own after theirs, as the
        grid multiplies its node velocities and zone stresses. The outer layer of each
        absorbing side keeps its Lysmer dashpots and has half its translational mass (a
        quarter at a corner of two), as the grid's edge nodes carry half a zone: with the
        whole mass, a dashpot at the layer's centres, half an automaton in from the side,
        reflects at first order in ``d`` (docs/zones.md). Phases only (:meth:`MCASolver.step`
        takes no fused pass). None: the sponge.
    skin : float
        Neighbour-search skin as a fraction of ``d``: pairs are searched within
        ``d (1 + skin)``, the search (and migration) is redone when an automaton has
        moved more than ``skin d / 2`` since the last one.
    surface_correction : bool
        Free-surface correction of the automata with missing lattice slots on free and
        absorbing sides (volumetric strain factor, averaged stress and, on hexagonal
        rows, the in-plane force of the missing slots; see
        :mod:`parmca.mca.surface`). It is exact for uniform traction-free states and
        makes the Rayleigh wave's phase error second order in ``d`` (without it, first
        order on both packings). False gives the plain pair sums of the MCA model of
        the literature. The default is the case setting's (``mca.surface_correction``,
        :class:`parmca.case.schema.MCASettings`), true.
    coupled_sides : tuple of str
        Sides on a matching line (their slots are filled by the coupling's contacts):
        the free-surface correction leaves them alone. Set by the hybrid model.
    mass : {"lumped", "corrected"}
        Translational inertia. ``"lumped"`` (the default): ``m = rho A`` per automaton.
        ``"corrected"``: the dispersion-corrected inverse mass ``M^-1 + alpha M^-1 L M^-1``
        of :mod:`parmca.mca.inertia` (``L`` the mass Laplacian of the linked pairs),
        which removes the Rayleigh wave's (k d)^2 phase error at the packing's blend
        (docs/mca-dispersion.md); momentum stays exact, broken pairs couple no inertia.
    mass_blend : float or None
        The blend ``alpha`` of ``mass = "corrected"`` (``0 <= alpha <= 1``); None: each
        automaton's Rayleigh blend of the packing at its Poisson's ratio
        (:func:`parmca.stability.rayleigh_blend`: square 0.373, hex 0.552 at 0.25; 0.352,
        0.520 at 0.3), the blend that makes the Rayleigh wave's phase error fourth order
        in its material. Ignored with ``mass = "lumped"``.
    present : callable (x, z) -> bool array, or None
        Which sites of the packing hold an automaton, from their initial centres (None:
        all). Several automata zones inside a grid share one packing over their bounding
        box, and its sites outside the zones are empty (docs/zones.md); automata around
        grid zones cover the medium, and their sites inside the zones are empty. Global
        ids keep their lattice numbering, with gaps.
    surface_load : {"centre", "extrapolated"}
        Line loads (:class:`parmca.loads.Force`) on the top row of the region.
        ``"centre"`` (the default): on the top automata's centres, half a row spacing
        below the material surface. ``"extrapolated"``: on the three top rows with the
        weights 15/8, -5/4, 3/8 of the quadratic extrapolation of their centres to the
        surface, each row's share spread as ``(1 - 2a, a, a)`` over the automata at
        ``0, -d, +d`` (``a`` = :data:`parmca.mca.loads.SURFACE_LOAD_SPREAD`); the total
        force is the load. It takes out the first-order load term and the top row's
        own second-order error of the Rayleigh wave's vertical response
        (docs/mca-dispersion.md, section 6). Loads below the top row are unchanged.
    surface_blend : float
        With ``mass = "corrected"``: ``alpha_s`` added, along the row only, to the mass
        Laplacian's blend of the in-row pairs of the top row of a free top (not on a
        matching line), :mod:`parmca.mca.inertia`. 0 (the default): none. The values
        :data:`parmca.stability.SURFACE_MASS_BLEND` (square 2, hex 0.5) put the Rayleigh
        wave's upper band on time at about 23 automata per S wavelength (and lower the
        square's top-row vx error by a fifth; no help at 46 and more: docs/mca-dispersion.md,
        section 6b); the step shrinks where the top row's fastest mode needs it
        (:func:`parmca.stability.mca_dt`).
    """

    packing: str = "hex"
    d: float = 1.0
    x0: float = 0.0
    x1: float = 100.0
    z0: float = -50.0
    z1: float = 0.0
    rho: Material = 2500.0
    vp: Material = 3000.0
    vs: Material = 1732.0508
    yield_stress: Material = math.inf
    sigma_c: Material = math.inf
    sigma_t: Material = math.inf
    friction: Material = 0.3
    boundaries: dict = field(default_factory=dict)
    absorbing_width: float = 0.0
    absorbing_reflection: float = 1e-3
    strip: object = None
    skin: float = 0.25
    surface_correction: bool = MCASettings.surface_correction
    coupled_sides: tuple = ()
    mass: str = MCASettings.mass
    mass_blend: float | None = None
    present: object = None
    surface_load: str = MCASettings.surface_load
    surface_blend: float = MCASettings.surface_blend

    def __post_init__(self):
        if self.packing not in PACKINGS:
            raise ValueError(f"MCASpec.packing = {self.packing!r}; allowed: 'square', 'hex'")
        if not (self.d > 0 and math.isfinite(self.d)):
            raise ValueError(f"MCASpec.d = {self.d!r}; must be a positive finite length (m)")
        if not self.x1 > self.x0:
            raise ValueError(f"MCASpec.x1 = {self.x1} must be > x0 = {self.x0}")
        if not self.z1 > self.z0:
            raise ValueError(f"MCASpec.z1 = {self.z1} must be > z0 = {self.z0}")
        try:
            n_columns(self.d, self.x0, self.x1)
        except ValueError as e:
            raise ValueError(f"MCASpec.x0/x1/d: {e}") from None
        if n_rows(self.packing, self.d, self.z0, self.z1) < 1:
            raise ValueError(f"MCASpec.z0/z1: z1 - z0 = {self.z1 - self.z0} holds no row of automata of size d = {self.d}")
        bad = set(self.boundaries) - set(SIDES)
        if bad:
            raise ValueError(f"MCASpec.boundaries has unknown side(s) {sorted(bad)}; allowed: {', '.join(SIDES)}")
        bad = set(self.coupled_sides) - set(SIDES)
        if bad:
            raise ValueError(f"MCASpec.coupled_sides has unknown side(s) {sorted(bad)}; allowed: {', '.join(SIDES)}")
        for s, k in self.boundaries.items():
            if k not in BOUNDARY_KINDS:
                raise ValueError(f"MCASpec.boundaries[{s!r}] = {k!r}; allowed: {', '.join(BOUNDARY_KINDS)}")
        if not (self.absorbing_width >= 0 and math.isfinite(self.absorbing_width)):
            raise ValueError(f"MCASpec.absorbing_width = {self.absorbing_width}; must be >= 0 (m)")
        if self.strip is None and 0 < self.absorbing_width < self.d:
            raise ValueError(f"MCASpec.absorbing_width = {self.absorbing_width} is narrower than one automaton "
                             f"(d = {self.d}); use 0 (dashpots only) or at least d")
        if not (0 < self.absorbing_reflection < 1):
            raise ValueError(f"MCASpec.absorbing_reflection = {self.absorbing_reflection}; allowed: 0 < R < 1")
        if self.strip is not None and not callable(self.strip):
            raise ValueError(f"MCASpec.strip = {self.strip!r}; must be None (the sponge) or a callable "
                             f"(x, z) -> damping factors per step")
        if not (0.05 <= self.skin <= 0.5):
            raise ValueError(f"MCASpec.skin = {self.skin}; allowed: 0.05 .. 0.5 (fraction of d)")
        if self.surface_load not in ("centre", "extrapolated"):
            raise ValueError(f"MCASpec.surface_load = {self.surface_load!r}; allowed: 'centre', 'extrapolated'")
        if self.mass not in MASS_KINDS:
            raise ValueError(f"MCASpec.mass = {self.mass!r}; allowed: {', '.join(repr(k) for k in MASS_KINDS)}")
        if not (isinstance(self.surface_blend, (int, float)) and math.isfinite(self.surface_blend)
                and 0 <= self.surface_blend <= SURFACE_BLEND_MAX):
            raise ValueError(f"MCASpec.surface_blend = {self.surface_blend!r}; allowed: a number in "
                             f"[0, {SURFACE_BLEND_MAX:g}]")
        if self.surface_blend and self.mass != "corrected":
            raise ValueError(f"MCASpec.surface_blend = {self.surface_blend!r} needs mass = 'corrected' "
                             f"(it adds to the corrected mass's blend); mass = {self.mass!r}")
        if self.mass_blend is not None and not (isinstance(self.mass_blend, (int, float))
                                                and math.isfinite(self.mass_blend) and 0 <= self.mass_blend <= 1):
            raise ValueError(f"MCASpec.mass_blend = {self.mass_blend!r}; allowed: None (the packing's Rayleigh "
                             f"blend) or a number in [0, 1]")
        for name in MATERIAL_FIELDS:
            v = getattr(self, name)
            if not callable(v):
                try:
                    float(v)
                except (TypeError, ValueError):
                    raise ValueError(f"MCASpec.{name} = {v!r}; must be a number or a callable (x, z) -> value") from None
        if not any(callable(getattr(self, n)) for n in MATERIAL_FIELDS):
            self.check_materials(np.array([0.5 * (self.x0 + self.x1)]), np.array([self.z1]),
                                 *(np.array([float(getattr(self, n))]) for n in MATERIAL_FIELDS))

    @staticmethod
    def check_materials(x, z, rho, vp, vs, yield_stress, sigma_c, sigma_t, friction):
        """Raise ValueError naming the field if any automaton's material is not allowed."""
        def first_bad(mask):
            k = int(np.argmax(mask))
            return f" (first at x = {x[k]:g}, z = {z[k]:g})"
        if np.any(~(rho > 0) | ~np.isfinite(rho)):
            raise ValueError("MCASpec.rho must be > 0 and finite" + first_bad(~(rho > 0) | ~np.isfinite(rho)))
        if np.any(~(vs > 0) | ~np.isfinite(vs)):
            raise ValueError("MCASpec.vs must be > 0 and finite" + first_bad(~(vs > 0)))
        bad = ~(vp >= math.sqrt(2.0) * vs * (1 - 1e-12)) | ~np.isfinite(vp)
        if np.any(bad):
            k = int(np.argmax(bad))
            nu = poisson_ratio(vp[k], vs[k])
            raise ValueError(f"MCASpec.vp/vs = {vp[k] / vs[k]:.6g} gives Poisson ratio {nu:.4g}; the many-body MCA "
                             f"model represents 0 <= nu < 0.5 (D = 3 nu/(1+nu) in [0, 1)), i.e. vp/vs >= sqrt(2)"
                             + first_bad(bad))
        if np.any(~(yield_stress > 0)):
            raise ValueError("MCASpec.yield_stress must be > 0 (inf = elastic)" + first_bad(~(yield_stress > 0)))
        if np.any(~(sigma_c > 0)):
            raise ValueError("MCASpec.sigma_c must be > 0 (inf = no fracture)" + first_bad(~(sigma_c > 0)))
        if np.any(~(sigma_t > 0)):
            raise ValueError("MCASpec.sigma_t must be > 0 (inf = no tensile failure)" + first_bad(~(sigma_t > 0)))
        if np.any(~(friction >= 0) | ~np.isfinite(friction)):
            raise ValueError("MCASpec.friction must be >= 0 and finite" + first_bad(~(friction >= 0)))

    @property
    def ncols(self) -> int:
        return n_columns(self.d, self.x0, self.x1)

    @property
    def nrows(self) -> int:
        return n_rows(self.packing, self.d, self.z0, self.z1)

    def boundary(self, side: str) -> str:
        return self.boundaries.get(side, "free")

    @property
    def blend(self) -> float:
        """The mass blend in effect: 0 for ``"lumped"``, else ``mass_blend`` or, with
        ``vp`` and ``vs`` numbers, the packing's Rayleigh blend at their Poisson's ratio
        (:func:`parmca.stability.rayleigh_blend`); with material fields the solver takes
        each automaton's (:func:`parmca.mca.inertia.automaton_blends`) and this is the
        packing's :data:`parmca.stability.DEFAULT_MASS_BLEND`."""
        uniform = all(isinstance(v, (int, float)) for v in (self.vp, self.vs))
        return mca_mass_blend(self.packing, self.mass, self.mass_blend,
                              *((self.vp, self.vs) if uniform else (None, None)))


