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
    The corrected mass of blend ``alpha`` (``mca.mass = "corrected"``) raises the
    translational bound by ``1 + 4 alpha / 3`` and adds a shear bound
    (:data:`DT_RULE_SHEAR`; derivation in docs/mca-dispersion.md).
Hexagonal packing
    Rows lie :func:`hex_row_spacing` ``= sqrt(3)/2 d`` apart.
"""
from __future__ import annotations

import math

import numpy as np

#: rows of the hexagonal packing are HEX_ROW * d apart
HEX_ROW = math.sqrt(3.0) / 2.0

#: (C_r, C_t) of the automata's time-step rule, per packing (see :func:`mca_dt`)
DT_RULE = {"square": (24.0, 2.5), "hex": (28.8, 2.0)}
#: safety factor on omega_max^2 for the coupling of rotational and translational modes
DT_SAFETY = 1.1
#: C_s of the corrected mass's rule: the translational maximum's shear bound
#: ``omega^2 d^2 / vs^2`` (16 square, at the zone corner; 11.9 hex), see
#: docs/mca-dispersion.md
DT_RULE_SHEAR = {"square": 16.0, "hex": 12.0}
#: the automata's default mass blends: the Rayleigh-wave blends of docs/mca-dispersion.md
#: at Poisson's ratios 0.25-0.3 (square 0.373-0.352, hexagonal 0.552-0.520)
DEFAULT_MASS_BLEND = {"square": 0.36, "hex": 0.535}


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


def mca_mass_blend(packing: str, mass: str, mass_blend=None) -> float:
    """The automata's mass blend ``alpha`` in effect: 0 for ``mass = "lumped"``, else
    ``mass_blend`` or, when it is None, the packing's :data:`DEFAULT_MASS_BLEND`."""
    if mass != "corrected":
        return 0.0
    return float(DEFAULT_MASS_BLEND[packing] if mass_blend is None else mass_blend)


def mca_dt(packing: str, d: float, vp, vs, courant: float, blend: float = 0.0) -> float:
    """Stable step ``courant * 2 / omega_max`` of automata of size ``d`` (m) for speeds
    ``vp``, ``vs`` (m/s, scalars or arrays: the fastest counts).

    With the corrected mass of blend ``alpha > 0`` (:mod:`parmca.mca.inertia`) the
    translational maximum grows by at most ``1 + 4 alpha/3`` (the largest symbol of the
    mass Laplacian): ``omega_max^2 = DT_SAFETY max(C_r vs^2, (1 + 4 alpha/3) max(C_t vp^2,
    C_s vs^2)) / d^2``; the rotational mode is unchanged (rotations keep their lumped
    inertia). ``blend = 0``: the lumped rule.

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
    return float(courant * 2.0 / np.sqrt(np.max(w2)))
