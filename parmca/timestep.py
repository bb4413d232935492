"""The time step of a case: each region's stable step, the sub-steps, the common step.

Numba-free (``parmca check`` uses it); the rules themselves are in
:mod:`parmca.stability`.
"""
from __future__ import annotations

import math

from .case import CaseError
from .case.velocity_model import medium_speeds
from .stability import mca_dt, mca_mass_blend


def region_dts(case) -> dict:
    """The stable step of each region of the case, ``{name: dt}``.

    Grid: ``grid.courant * dx / vp_max`` (Courant condition of Wilkins' scheme, see
    :meth:`parmca.grid.GridSolver.stable_dt`); MCA: ``mca.courant * 2 / omega_max``
    with the translational and rotational modes of the automata
    (:func:`parmca.stability.mca_dt`, with the mass blend :func:`mca_blend`). Both use
    the fastest material of the case, with a model file its fastest sample in the medium
    (:func:`parmca.case.velocity_model.medium_speeds`).
    """
    vp, vs = medium_speeds(case)
    out = {}
    if "grid" in case.medium.regions:
        out["grid"] = case.grid.courant * case.grid.dx / vp.max()
    if "mca" in case.medium.regions:
        out["mca"] = mca_dt(case.mca.packing, case.mca.d, vp, vs, case.mca.courant, mca_blend(case, (vp, vs)),
                           case.mca.surface_blend)
    return out


def mca_blend(case, speeds=None) -> float:
    """The automata's largest mass blend (0: lumped; ``mca.mass_blend = 0``: the packing's
    Rayleigh blend of each material's Poisson's ratio, :func:`parmca.stability.rayleigh_blend`,
    over every material and model sample of the medium, as the step takes the fastest;
    ``speeds``: their ``(vp, vs)`` when the caller has them)."""
    vp, vs = medium_speeds(case) if speeds is None else speeds
    return mca_mass_blend(case.mca.packing, case.mca.mass, case.mca.mass_blend or None, vp, vs)


def substeps(case) -> int:
    """MCA sub-steps per grid step (:meth:`parmca.case.schema.Case.substeps`)."""
    return case.substeps()


def stable_dt(case) -> float:
    """The stable (grid) step of the case: the smallest of the regions' stable steps, the
    automata's counted ``substeps(case)`` times (:func:`region_dts`)."""
    dts = region_dts(case)
    m = substeps(case)
    return min(dt * (m if name == "mca" else 1) for name, dt in dts.items())


def time_step(case) -> tuple[float, int]:
    """(dt, number of steps) for the case, with the user's ``time.dt`` checked against stability.

    With sub-steps ``dt`` is the grid's step; the automata advance by ``dt / substeps(case)``.
    """
    dt = stable_dt(case)
    if case.time.dt > 0:
        if case.time.dt > dt * (1 + 1e-12):
            raise CaseError(f"time.dt = {case.time.dt:g} s is unstable: the stable step is {dt:.4g} s "
                            f"(Courant factors grid.courant / mca.courant, mca.substeps = {substeps(case)}); "
                            f"set time.dt <= {dt:.4g} or 0 for automatic")
        dt = case.time.dt
    n = int(math.ceil(case.time.duration / dt - 1e-9))
    return case.time.duration / n, n
