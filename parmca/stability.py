"""Stability rules and lattice constants that the case schema and the solvers share.

This module imports nothing but :mod:`math` and numpy, so that reading and checking a
case (:mod:`parmca.case.schema`, ``parmca check``) does not compile the numba kernels,
and so that each rule exists once: the schema, :class:`parmca.grid.GridSpec` and
:class:`parmca.mca.MCASolver` all call the functions below.

Grid (Wilkins' scheme, square zones)
    ``dt = courant * dx / vp_max`` with ``courant <= courant_limit(alpha, kappa)``:
    1 for the lumped mass (two-zone mode ``omega = 2 vp / dx``), ``1 / sqrt(1 + 2 alpha
    / 3)`` for the corrected mass of blend ``alpha`` (the symbol of ``M_L^-1 (M_L -
    M_C)`` is 2/3 for that mode), and the explicit hourglass viscosity ``kappa`` needs
    ``4 kappa C (1 + 8 alpha / 9) < 2``.  Derivation and checks:
    :attr:`parmca.grid.GridSpec.courant_limit`, tests/physics/test_grid_dispersion.py.
Automata
    ``dt = courant * 2 / omega_max`` with ``omega_max^2 = DT_SAFETY max(C_r vs^2, C_t
    vp^2) / d^2`` (:data:`DT_RULE` per packing; derivation at
    :meth:`parmca.mca.MCASolver.stable_dt`, check: tests/physics/test_mca_energy.py).
    The corrected mass of blend ``alpha`` (``mca.mass = "corrected"``; by default each
    automaton's :func:`rayleigh_blend`, the largest counts) raises the translational bound
    by ``1 + 4 alpha / 3`` and adds a shear bound (:data:`DT_RULE_SHEAR`; derivation in
    docs/mca-dispersion.md); a surface blend multiplies it by :func:`surface_blend_factor`.
Hexagonal packing
    Rows lie :func:`hex_row_spacing` ``= sqrt(3)/2 d`` apart.
"""
from __future__ import annotations

import math

import numpy as np

#: rows of the hexagonal packing are HEX_ROW * d apart
HEX_ROW = math.sqrt(3.0) / 2.0

#: (C_r, C_t) of the automata's time-step rule, per packing (see :func:`mca_dt`); the
#: hexagonal C_t covers the free vertical sides' ``alpha = 2`` (parmca/mca/surface.py):
#: their translational maximum ``omega^2 d^2 / vp^2`` reaches 2.31 (12 x 12 block, vp/vs
#: 4; 2.29 on 8 x 8) under the rule's 1.1 x 2.15 = 2.37 (C_t was 2.0 with alpha capped
#: at 1.2, whose blocks reached 1.6-2.3)
DT_RULE = {"square": (24.0, 2.5), "hex": (28.8, 2.15)}
#: safety factor on omega_max^2 for the coupling of rotational and translational modes
DT_SAFETY = 1.1
#: C_s of the corrected mass's rule: the translational maximum's shear bound
#: ``omega^2 d^2 / vs^2`` (16 square, at the zone corner; 11.9 hex), see
#: docs/mca-dispersion.md
DT_RULE_SHEAR = {"square": 16.0, "hex": 12.0}
#: the packings' mass blends where no speeds are given (the analysis' default): about the
#: Rayleigh blends at Poisson's ratios 0.25-0.3 (square 0.373-0.352, hexagonal 0.552-0.520);
#: the solvers take each automaton's :func:`rayleigh_blend`
DEFAULT_MASS_BLEND = {"square": 0.36, "hex": 0.535}
#: Poisson's ratios of :data:`RAYLEIGH_BLEND`'s nodes
RAYLEIGH_BLEND_NU = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45)
#: the blend that removes the Rayleigh wave's ``(k d)^2`` phase error (leapfrog at
#: courant 0.8 included: the zero of the phase error at 40 automata per wavelength,
#: docs/mca-dispersion.md, section 3) at the Poisson's ratios :data:`RAYLEIGH_BLEND_NU`
RAYLEIGH_BLEND = {"square": (0.4026, 0.4084, 0.4081, 0.4019, 0.3901, 0.3732, 0.3521, 0.3267, 0.2974, 0.2780),
                  "hex": (0.6403, 0.6334, 0.6206, 0.6024, 0.5792, 0.5517, 0.5204, 0.4858, 0.4485, 0.4136)}
#: the surface blends ``alpha_s`` (``mca.surface_blend``) that suit Lamb's problem at 23
#: automata per S wavelength, Poisson's ratios 0.25-0.3 (docs/mca-dispersion.md, section 6b)
SURFACE_MASS_BLEND = {"square": 2.0, "hex": 0.5}
#: the largest surface blend the schema and :class:`parmca.mca.MCASpec` accept
SURFACE_BLEND_MAX = 4.0
#: ``(a1, s1, s2)`` of the surface blend's factor on ``omega_max^2`` (:func:`mca_dt`):
#: ``1 + s1 min(alpha_s, a1) + s2 max(alpha_s - a1, 0)``, a bound on the Bloch slab's
#: fastest mode (the top row's along-row motion at ``k d = pi``) over Poisson's ratios
#: 0.1-0.45 and mass blends 0.15-1 (docs/mca-dispersion.md, section 4; checked against the
#: eigenvalues of ``W K`` in tests/physics/test_mca_surface_blend.py)
SURFACE_BLEND_RULE = {"square": (1.0, 0.031, 0.25), "hex": (2.0, 0.0, 0.15)}


def hex_row_spacing(d: float) -> float:
    """Distance between the rows of hexagonal automata of size ``d`` (m)."""
    return HEX_ROW * d


def grid_courant_limit(blend: float, hourglass: float) -> float:
    """Largest stable Courant number ``vp dt / dx`` of the grid on square zones, for the
    hourglass stiffness of the case schema (``hourglass_stiffness <= 1``; the general
    rule, with a stiffer hourglass control, is :attr:`parmca.grid.GridSpec.courant_limit`).

    Parameters
    ----------
    blend : float
        Mass blend ``alpha`` in effect (0 for the lumped mass).
    hourglass : float
        Viscous hourglass coefficient ``kappa``.
    """
    limit = 1.0 / math.sqrt(1.0 + 2.0 * blend / 3.0)
    if hourglass > 0:
        limit = min(limit, 0.5 / (hourglass * (1.0 + 8.0 * blend / 9.0)))
    return limit


def poisson_ratio(vp, vs):
    """Poisson's ratio of P and S speeds (scalars or arrays)."""
    r2 = (np.asarray(vp, float) / np.asarray(vs, float)) ** 2
    return (r2 - 2.0) / (2.0 * (r2 - 1.0))


def rayleigh_blend(packing: str, nu):
    """The packing's Rayleigh blend (:data:`RAYLEIGH_BLEND`, interpolated linearly) at
    Poisson's ratio ``nu`` (scalar or array; outside 0-0.45 the end values)."""
    return np.interp(nu, RAYLEIGH_BLEND_NU, RAYLEIGH_BLEND[packing])


def automata_blends(packing: str, mass: str, mass_blend, vp, vs) -> np.ndarray:
    """The mass blend ``alpha`` of automata of speeds ``vp``, ``vs`` (arrays): 0 for
    ``mass = "lumped"``, else ``mass_blend`` or, when it is None, each automaton's
    :func:`rayleigh_blend` of its Poisson's ratio."""
    shape = np.broadcast(np.asarray(vp), np.asarray(vs)).shape
    if mass != "corrected":
        return np.zeros(shape)
    if mass_blend is not None:
        return np.full(shape, float(mass_blend))
    return np.asarray(rayleigh_blend(packing, poisson_ratio(vp, vs)), float).reshape(shape)


def mca_mass_blend(packing: str, mass: str, mass_blend=None, vp=None, vs=None) -> float:
    """The automata's largest mass blend ``alpha`` (:func:`automata_blends`) over the
    speeds ``vp``, ``vs`` (scalars or arrays); without speeds and ``mass_blend`` None,
    the packing's :data:`DEFAULT_MASS_BLEND` (its blend at Poisson's ratios 0.25-0.3)."""
    if mass != "corrected":
        return 0.0
    if mass_blend is None and vp is None:
        return float(DEFAULT_MASS_BLEND[packing])
    return float(np.max(automata_blends(packing, mass, mass_blend, vp, vs)))


def surface_blend_factor(packing: str, surface_blend: float) -> float:
    """Factor (>= 1) of the surface blend ``alpha_s`` on the automata's ``omega_max^2``
    (:data:`SURFACE_BLEND_RULE`): the in-row pairs of the top row couple more inertia
    along the row, which raises the top row's fastest mode above the bulk's."""
    a1, s1, s2 = SURFACE_BLEND_RULE[packing]
    return 1.0 + s1 * min(surface_blend, a1) + s2 * max(surface_blend - a1, 0.0)


def mca_dt(packing: str, d: float, vp, vs, courant: float, blend: float = 0.0,
           surface_blend: float = 0.0) -> float:
    """Stable step ``courant * 2 / omega_max`` of automata of size ``d`` (m) for speeds
    ``vp``, ``vs`` (m/s, scalars or arrays: the fastest counts).

    With the corrected mass of blend ``alpha > 0`` (:mod:`parmca.mca.inertia`) the
    translational maximum grows by at most ``1 + 4 alpha/3`` (the largest symbol of the
    mass Laplacian): ``omega_max^2 = DT_SAFETY max(C_r vs^2, (1 + 4 alpha/3) max(C_t vp^2,
    C_s vs^2)) / d^2``; the rotational mode is unchanged (rotations keep their lumped
    inertia). ``blend = 0``: the lumped rule. A surface blend ``alpha_s > 0``
    (``mca.surface_blend``) multiplies ``omega_max^2`` by :func:`surface_blend_factor`.

    Raises
    ------
    ValueError
        For a packing other than ``"square"`` or ``"hex"``.
    """
    if packing not in DT_RULE:
        raise ValueError(f"packing = {packing!r}; allowed: {', '.join(map(repr, DT_RULE))}")
    cr, ct = DT_RULE[packing]
    vs = np.asarray(vs, float)
    vp = np.asarray(vp, float)
    if blend:
        tr = (1.0 + 4.0 * blend / 3.0) * np.maximum(ct * vp ** 2, DT_RULE_SHEAR[packing] * vs ** 2)
        w2 = DT_SAFETY * np.maximum(cr * vs ** 2, tr) / d ** 2
    else:
        w2 = DT_SAFETY * np.maximum(cr * vs ** 2, ct * vp ** 2) / d ** 2
    if surface_blend:
        w2 = w2 * surface_blend_factor(packing, surface_blend)
    return float(courant * 2.0 / np.sqrt(np.max(w2)))
