"""Validated description of a Wilkins grid region: mesh, material, boundaries, sources.

All quantities are SI: metres, seconds, kilograms, pascals; forces are per unit
thickness (N/m) because the scheme is 2D plane strain.

Coordinates: ``x`` to the right, ``z`` UP; the top edge ``z = z0 + nz*dx`` is the
free surface of a half-space model.  Zone ``(i, k)`` covers
``[x0 + i dx, x0 + (i+1) dx] x [z0 + k dx, z0 + (k+1) dx]``; node ``(i, k)`` sits at
``(x0 + i dx, z0 + k dx)``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..stability import grid_courant_limit

from ..loads import SIDES
BOUNDARY_KINDS = ("free", "fixed", "roller", "absorbing")

#: Default hourglass coefficient (dimensionless, see :class:`GridSpec`).
DEFAULT_HOURGLASS = 0.1
#: Default elastic hourglass stiffness, as a fraction of that of the fully integrated
#: bilinear element (see :class:`GridSpec`).
DEFAULT_HOURGLASS_STIFFNESS = 1.0
#: Default Cerjan sponge coefficient ``a`` (per zone): damping factor
#: ``exp(-(a (w - j))^2)`` at the ``j``-th zone of a ``w``-zone strip.
DEFAULT_ABSORBING_STRENGTH = 0.015
#: Node mass treatments (see :class:`GridSpec`).
MASS_KINDS = ("lumped", "corrected")
#: Kinematics of the grid (see :class:`GridSpec`).
KINEMATICS = ("large", "small")
#: Storage precisions of the grid's wave state (see :class:`GridSpec`).
PRECISIONS = ("double", "single")
#: Default blend ``alpha`` of the dispersion-corrected mass (see :class:`GridSpec`): the
#: best for Lamb's problem at courant 0.5 (tests/physics/test_grid_lamb.py).
DEFAULT_MASS_BLEND = 0.275


def _field(name, value, shape):
    """Broadcast a scalar or (nx, nz) array to a float64 array of ``shape``."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        return np.full(shape, float(arr))
    if arr.shape != shape:
        raise ValueError(f"GridSpec.{name}: expected a scalar or an array of shape {shape} (nx, nz), "
                         f"got shape {arr.shape}")
    return np.ascontiguousarray(arr)


@dataclass(frozen=True)
class GridSpec:
    """Mesh, material and boundary settings of a Wilkins plane-strain grid.

    Parameters
    ----------
    nx, nz : int
        Number of square zones along x and z (at least 2 each).
    dx : float
        Zone pitch in m (> 0).
    x0, z0 : float
        Position of node (0, 0), the lower-left corner, in m.
    rho, vp, vs : float or ndarray (nx, nz)
        Density (kg/m^3, > 0), P and S speeds (m/s).  ``0 <= vs < vp sqrt(3)/2``
        is required: the bulk modulus ``K = rho (vp^2 - 4/3 vs^2)`` must be > 0, so
        Poisson's ratio ``nu = (vp^2 - 2 vs^2) / (2 (vp^2 - vs^2))`` lies in
        ``(-1, 0.5]`` (``vs = 0``, ``nu = 0.5``: an inviscid fluid).
    yield_stress : float or ndarray (nx, nz)
        Von Mises yield stress ``Y`` in Pa (``> 0``; ``np.inf`` = elastic).
    boundaries : dict
        Side (``"left", "right", "bottom", "top"``) -> kind.  Kinds:
        ``"free"`` zero traction; ``"fixed"`` both velocity components zero;
        ``"roller"`` normal component zero, tangential free (also a symmetry
        plane); ``"absorbing"`` Lysmer-Kuhlemeyer dashpots on the edge nodes plus a
        Cerjan damping strip of ``absorbing_width`` zones.  Missing sides are
        ``"free"`` except ``bottom``, ``left`` and ``right`` which default to
        ``"absorbing"`` (a half-space with a free top surface).
    absorbing_width : int
        Width in zones of the Cerjan damping strip (0 = dashpots only).
    absorbing_strength : float
        Cerjan coefficient ``a``: node velocities ``j`` zones from the edge of a strip
        of width ``w`` are multiplied every step by ``exp(-(a (w - j))^2)``, zone
        stresses likewise at their centres (Cerjan et al. 1985 use ``a = 0.015`` for
        ``w = 20``).  With the time-centred dashpots, measured reflection at 20 zones per
        P wavelength: 0.24% at normal incidence, 1.1% at 45 degrees.
    viscosity_quadratic, viscosity_linear : float
        Artificial viscosity coefficients ``c0`` and ``c1`` (dimensionless, >= 0, 0 =
        off): in compression (``div v < 0``) ``q = rho (c0^2 A div^2 - c1 c_p sqrt(A)
        div)``, ``A`` the zone area.  Typical shock values are 2 and 0.1; keep them 0
        for elastic-wave runs.
    hourglass : float
        Flanagan-Belytschko viscous hourglass coefficient ``kappa`` (dimensionless,
        ``0 <= kappa <= 1``, default 0.1): generalised hourglass force
        ``Q = -(kappa / 4) rho c_p sqrt(A) q`` with ``q`` the zone's hourglass
        velocity.  The checkerboard (hourglass) mode decays by ``4 kappa C`` per step
        at Courant number ``C``; linear velocity fields are not affected.
    hourglass_stiffness : float
        Elastic hourglass control (Flanagan & Belytschko 1981, stiffness form), as a
        fraction ``s`` (``0 <= s <= 2``, default 1) of the hourglass stiffness of the
        fully (2x2) integrated bilinear square, ``K_hg = s (lambda + 3 G) / 12`` per
        unit thickness: ``Q_s`` grows by ``-dt K_hg q``, so the bilinear
        (bending-like) part of a deformation stores the energy the exact bilinear
        element gives it instead of none.  It matters for surface waves: on Lamb's
        problem at 20 zones per S wavelength and 5 wavelengths the misfit falls from
        0.82 (s = 0) to 0.33 (s = 1).
    mass : {"lumped", "corrected"}
        Node mass treatment.  ``"lumped"`` (Wilkins, the default): a quarter of each
        adjacent zone's mass, diagonal.  ``"corrected"``: the dispersion-corrected
        blend ``M = M_L - alpha (M_L - M_C)`` of the lumped and the consistent
        (bilinear) mass matrices (Marfurt 1984, Geophysics 49; Krenk 2001, CMAME 191),
        applied explicitly with one Neumann term of its inverse, ``a = M_L^-1 F + alpha
        M_L^-1 (M_L - M_C) M_L^-1 F`` (error ``O((k h)^4)``); ``M_L - M_C`` is
        assembled zone by zone from the initial geometry, so boundaries need nothing
        and momentum is exact (its rows sum to zero).  Along the grid axes the lumped
        mass makes waves slow by ``(k h)^2 / 24``, the consistent mass fast by ``(k
        h)^2 / 24`` and leapfrog fast by ``C^2 (k h)^2 / 24`` (``C = c dt / dx`` of the
        wave): the blend errs by ``(2 alpha - 1 + C^2) (k h)^2 / 24``, so ``alpha =
        (1 - C^2) / 2`` makes body waves fourth order
        (0.46 for S, 0.375 for P at courant 0.5; tests/physics/test_grid_waves.py).
        The Rayleigh wave wants less, 0.25-0.275 (tests/physics/test_grid_dispersion.py),
        and Lamb's problem at courant 0.5 is best at 0.275 (misfit 0.33 -> 0.032 at 20
        zones per S wavelength, 5 wavelengths out; tests/physics/test_grid_lamb.py).
        Costs one more halo message per step and 12% (1 rank) to 18% (2 ranks)
        more time per step at 2000 x 2000 zones (BENCHMARKS.md); the stability limit drops to ``courant <= 1 / sqrt(1 + 2
        alpha / 3)`` (:attr:`courant_limit`).
    mass_blend : float
        The blend ``alpha`` of ``mass = "corrected"`` (dimensionless, ``0 <= alpha <=
        1``, default 0.275; ignored when ``mass = "lumped"``).
    kinematics : {"large", "small"}
        ``"large"`` (the default): Wilkins' Lagrangian update, with the mesh moving,
        the gradients on the half-step geometry, the Jaumann rotation of the stress and
        the von Mises return; needed for plasticity and large motion.  ``"small"``:
        small-strain (geometrically linear) elasticity on the initial mesh, the "small
        strain mode" of FLAC (Itasca, FLAC manual, "small-strain" option): node
        positions are not updated, the strain-rate and force operators of the square
        zone are constants, and the stress update has no division and no square root.
        It solves the linearised equations of the same scheme; the difference from
        ``"large"`` is of the order of the strains (tests/physics/test_grid_smallstrain.py).
        Elastic only: a finite ``yield_stress`` is refused.  The stable step is that
        of ``"large"`` on the initial mesh (the same linear operator).
    void : ndarray of bool (nx, nz) or None
        Zones that are not part of the grid (a hole where an automata zone lies, or
        the automata between grid zones that share one grid over their bounding box,
        :mod:`parmca.coupling.zone`): no mass, no stiffness, no stress. The nodes
        inside a hole (all four zones around them void) keep a zero velocity; the
        nodes on its edge carry the mass of the zones outside and take the forces of a
        coupling. ``None`` (the default): every zone is material.
    strip_frame : dict or None
        The Cerjan strip of a larger medium this grid lies in (a grid zone inside
        automata on or near an absorbing side, :mod:`parmca.coupling.zone`; the grid of
        a line layout whose line lies in an absorbing side's strip,
        :func:`parmca.strips.line_grid_strip`): keys
        ``boundaries`` (the medium's side -> kind), ``x_min``, ``x_max``, ``z_min``,
        ``z_max`` (its extent, m), ``pitch`` (m) and ``width`` (pitches). The strip
        factors of the nodes and the zones are then
        :func:`parmca.grid.boundaries.cerjan_factors` of that medium at their positions
        (node, zone centre), with ``absorbing_strength``, in place of the strip along
        the grid's own absorbing sides, and ``absorbing_width`` is unused; the dashpots
        stay on the grid's own absorbing sides. ``None`` (the default): the strip of
        the grid's own sides.
    precision : {"double", "single"}
        Storage of the wave state, the node velocities and the zone stresses (the
        arrays the step streams through memory).  ``"double"`` (the default): float64.
        ``"single"``: float32 storage with float64 arithmetic (every value is widened
        when loaded and rounded once when stored), so a step streams about half the
        bytes; the material constants, masses, boundary tables and the nodal force of
        the phase path stay float64.  Only with ``kinematics = "small"``: the
        Lagrangian update adds displacements to the node coordinates, and float32
        coordinates of a grid kilometres wide resolve no better than ~0.1 mm
        (``2^-24`` of the coordinate), far more than the displacement of a seismic
        wave.  Results are as independent of the decomposition as in double precision;
        the difference from ``"double"`` is of the order of float32's round-off, ``6e-8``
        relative per step (tests/physics/test_grid_precision.py).
    """

    nx: int
    nz: int
    dx: float
    x0: float = 0.0
    z0: float = 0.0
    rho: object = 2500.0
    vp: object = 4000.0
    vs: object = 2310.0
    yield_stress: object = np.inf
    boundaries: dict = field(default_factory=dict)
    absorbing_width: int = 20
    absorbing_strength: float = DEFAULT_ABSORBING_STRENGTH
    viscosity_quadratic: float = 0.0
    viscosity_linear: float = 0.0
    hourglass: float = DEFAULT_HOURGLASS
    hourglass_stiffness: float = DEFAULT_HOURGLASS_STIFFNESS
    mass: str = "lumped"
    mass_blend: float = DEFAULT_MASS_BLEND
    kinematics: str = "large"
    precision: str = "double"
    void: object = None
    strip_frame: object = None

    def __post_init__(self):
        for name in ("nx", "nz"):
            v = getattr(self, name)
            if int(v) != v or v < 2:
                raise ValueError(f"GridSpec.{name} = {v!r}: must be an integer >= 2")
            object.__setattr__(self, name, int(v))
        if not (np.isfinite(self.dx) and self.dx > 0):
            raise ValueError(f"GridSpec.dx = {self.dx!r}: must be a finite length > 0 (m)")
        shape = (self.nx, self.nz)
        rho = _field("rho", self.rho, shape)
        vp = _field("vp", self.vp, shape)
        vs = _field("vs", self.vs, shape)
        ys = _field("yield_stress", self.yield_stress, shape)
        if not np.all(np.isfinite(rho) & (rho > 0)):
            raise ValueError("GridSpec.rho: density must be finite and > 0 (kg/m^3) in every zone")
        if not np.all(np.isfinite(vp) & (vp > 0)):
            raise ValueError("GridSpec.vp: P speed must be finite and > 0 (m/s) in every zone")
        if not np.all(np.isfinite(vs) & (vs >= 0)):
            raise ValueError("GridSpec.vs: S speed must be finite and >= 0 (m/s) in every zone")
        bad_nu = vs >= vp * (np.sqrt(3.0) / 2.0)
        if np.any(bad_nu):
            bad = tuple(np.argwhere(bad_nu)[0])
            raise ValueError(
                f"GridSpec.vs: need vs < vp*sqrt(3)/2 so that the bulk modulus K = rho (vp^2 - 4/3 vs^2) is "
                f"> 0 and Poisson's ratio lies in (-1, 0.5]; zone {bad} has vp = {vp[bad]}, vs = {vs[bad]} "
                f"(nu = {(vp[bad]**2 - 2*vs[bad]**2) / (2*(vp[bad]**2 - vs[bad]**2)):.3f})")
        if np.any(~(ys > 0)):
            raise ValueError("GridSpec.yield_stress: must be > 0 (Pa) or np.inf (elastic) in every zone")
        if self.void is not None:
            void = np.asarray(self.void)
            if void.shape != shape or void.dtype != bool:
                raise ValueError(f"GridSpec.void: expected a boolean array of shape {shape} (nx, nz), got "
                                 f"{void.dtype} {void.shape}")
            if void.all():
                raise ValueError("GridSpec.void: every zone is void")
            object.__setattr__(self, "void", np.ascontiguousarray(void))
        object.__setattr__(self, "rho", rho)
        object.__setattr__(self, "vp", vp)
        object.__setattr__(self, "vs", vs)
        object.__setattr__(self, "yield_stress", ys)
        bnd = {"left": "absorbing", "right": "absorbing", "bottom": "absorbing", "top": "free"}
        for side, kind in dict(self.boundaries).items():
            if side not in SIDES:
                raise ValueError(f"GridSpec.boundaries: unknown side {side!r}; allowed: {', '.join(SIDES)}")
            if kind not in BOUNDARY_KINDS:
                raise ValueError(f"GridSpec.boundaries[{side!r}] = {kind!r}; allowed: {', '.join(BOUNDARY_KINDS)}")
            bnd[side] = kind
        object.__setattr__(self, "boundaries", bnd)
        w = self.absorbing_width
        if int(w) != w or w < 0:
            raise ValueError(f"GridSpec.absorbing_width = {w!r}: must be an integer >= 0 (zones)")
        object.__setattr__(self, "absorbing_width", int(w))
        if self.strip_frame is not None:
            self._check_strip_frame()
        for n_zones, pair in ((self.nx, ("left", "right")), (self.nz, ("bottom", "top"))):
            n_abs = sum(bnd[p] == "absorbing" for p in pair)
            if self.strip_frame is None and n_abs and n_abs * self.absorbing_width > n_zones:
                raise ValueError(f"GridSpec.absorbing_width = {w}: the damping strips on {' and '.join(pair)} "
                                 f"would overlap or exceed the grid ({self.nx} x {self.nz} zones)")
        if not (np.isfinite(self.absorbing_strength) and self.absorbing_strength >= 0):
            raise ValueError(f"GridSpec.absorbing_strength = {self.absorbing_strength!r}: must be finite and >= 0")
        for name in ("viscosity_quadratic", "viscosity_linear"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"GridSpec.{name} = {v!r}: must be finite and >= 0 (0 = off)")
        if not (np.isfinite(self.hourglass) and 0 <= self.hourglass <= 1):
            raise ValueError(f"GridSpec.hourglass = {self.hourglass!r}: must lie in [0, 1]")
        if not (np.isfinite(self.hourglass_stiffness) and 0 <= self.hourglass_stiffness <= 2):
            raise ValueError(f"GridSpec.hourglass_stiffness = {self.hourglass_stiffness!r}: must lie in [0, 2]")
        if self.mass not in MASS_KINDS:
            raise ValueError(f"GridSpec.mass = {self.mass!r}; allowed: {', '.join(MASS_KINDS)}")
        if not (np.isfinite(self.mass_blend) and 0 <= self.mass_blend <= 1):
            raise ValueError(f"GridSpec.mass_blend = {self.mass_blend!r}: must lie in [0, 1]")
        if self.kinematics not in KINEMATICS:
            raise ValueError(f"GridSpec.kinematics = {self.kinematics!r}; allowed: {', '.join(KINEMATICS)}")
        if self.kinematics == "small" and np.any(np.isfinite(ys)):
            bad = tuple(int(v) for v in np.argwhere(np.isfinite(ys))[0])
            raise ValueError(f"GridSpec.kinematics = 'small' is elastic only, but zone {bad} has a finite "
                             f"yield_stress = {ys[bad]:g} Pa; use kinematics = 'large' for plasticity")
        if self.precision not in PRECISIONS:
            raise ValueError(f"GridSpec.precision = {self.precision!r}; allowed: {', '.join(PRECISIONS)}")
        if self.precision == "single" and self.kinematics != "small":
            raise ValueError(f"GridSpec.precision = 'single' needs kinematics = 'small' (got "
                             f"{self.kinematics!r}): the Lagrangian update moves the node coordinates, which "
                             f"float32 cannot resolve to the size of a wave's displacement")

    def _check_strip_frame(self):
        f = self.strip_frame
        keys = ("boundaries", "x_min", "x_max", "z_min", "z_max", "pitch", "width")
        if not isinstance(f, dict) or sorted(f) != sorted(keys):
            raise ValueError(f"GridSpec.strip_frame: expected a dict with the keys {', '.join(keys)}, got {f!r}")
        for side, kind in dict(f["boundaries"]).items():
            if side not in SIDES or kind not in BOUNDARY_KINDS:
                raise ValueError(f"GridSpec.strip_frame['boundaries']: {side!r} -> {kind!r} is not a side and a "
                                 f"boundary kind ({', '.join(SIDES)}; {', '.join(BOUNDARY_KINDS)})")
        if not (f["x_max"] > f["x_min"] and f["z_max"] > f["z_min"]):
            raise ValueError(f"GridSpec.strip_frame: the medium's extent x [{f['x_min']}, {f['x_max']}], "
                             f"z [{f['z_min']}, {f['z_max']}] is empty")
        eps = 1e-9 * max(1.0, abs(f["x_min"]), abs(f["x_max"]), abs(f["z_min"]), abs(f["z_max"]))
        if (self.x0 < f["x_min"] - eps or self.x1 > f["x_max"] + eps or self.z0 < f["z_min"] - eps
                or self.z1 > f["z_max"] + eps):
            raise ValueError(f"GridSpec.strip_frame: the grid x [{self.x0}, {self.x1}], z [{self.z0}, {self.z1}] "
                             f"leaves the medium x [{f['x_min']}, {f['x_max']}], z [{f['z_min']}, {f['z_max']}]")
        if not (np.isfinite(f["pitch"]) and f["pitch"] > 0) or int(f["width"]) != f["width"] or f["width"] < 0:
            raise ValueError(f"GridSpec.strip_frame: pitch = {f['pitch']!r} must be > 0 (m) and width = "
                             f"{f['width']!r} an integer >= 0 (pitches)")

    @property
    def dtype(self):
        """numpy dtype of the wave state: float64 (``"double"``) or float32 (``"single"``)."""
        return np.float32 if self.precision == "single" else np.float64

    @property
    def blend(self) -> float:
        """The mass blend in effect: ``mass_blend`` for ``"corrected"``, 0 for ``"lumped"``."""
        return float(self.mass_blend) if self.mass == "corrected" else 0.0

    @property
    def courant_limit(self) -> float:
        """Largest stable Courant number ``c_p dt / dx`` on square zones.

        Lumped mass: 1, set by the two-zone mode ``omega = 2 c_p / dx`` (odd along
        one axis, even along the other).  The corrected mass multiplies ``omega^2`` of a
        mode by ``1 + alpha B`` with ``B = 1 - (2 + cos kx dx)(2 + cos kz dx) / 9``
        the symbol of ``M_L^-1 (M_L - M_C)``: ``B = 2/3`` for that mode, so the limit
        is ``1 / sqrt(1 + 2 alpha / 3)`` (0.866 at alpha = 0.5).  The checkerboard
        (``B = 8/9``) is held by the hourglass stiffness alone, ``omega^2 = (4/3) s (K
        + 7 G / 3) (1 + 8 alpha / 9) / (rho dx^2)``, which stays below the two-zone
        mode for ``hourglass_stiffness s <= 1`` but can pass it for larger ``s`` (also
        with the lumped mass, at low Poisson ratio); the explicit hourglass viscosity
        needs ``4 kappa C (1 + 8 alpha / 9) < 2``.  The smallest of the three, over
        the zones.  Checked against the maximum frequency over the Brillouin zone of the
        kernels' own stencil (tests/physics/test_grid_dispersion.py) and with random
        fields (tests/physics/test_grid_waves.py: stable at 0.98 of it, unstable at
        1.05).
        """
        limit = grid_courant_limit(self.blend, self.hourglass)
        if self.hourglass_stiffness > 0:
            k, g = self.bulk_modulus, self.shear_modulus
            x = (4.0 / 3.0 * self.hourglass_stiffness * (k + 7.0 / 3.0 * g) / (self.rho * self.vp ** 2)
                 * (1.0 + 8.0 * self.blend / 9.0))
            limit = min(limit, float(np.min(2.0 / np.sqrt(x))))
        return limit

    # -- derived material ----------------------------------------------------------
    @property
    def shear_modulus(self) -> np.ndarray:
        """G = rho vs^2 (Pa), shape (nx, nz)."""
        return self.rho * self.vs ** 2

    @property
    def bulk_modulus(self) -> np.ndarray:
        """K = rho (vp^2 - 4/3 vs^2) (Pa), shape (nx, nz)."""
        return self.rho * (self.vp ** 2 - 4.0 / 3.0 * self.vs ** 2)

    @property
    def poisson_ratio(self) -> np.ndarray:
        return (self.vp ** 2 - 2 * self.vs ** 2) / (2 * (self.vp ** 2 - self.vs ** 2))

    @property
    def x1(self) -> float:
        """Right edge x0 + nx dx."""
        return self.x0 + self.nx * self.dx

    @property
    def z1(self) -> float:
        """Top edge z0 + nz dx."""
        return self.z0 + self.nz * self.dx
