"""Loads that both regions take, in one vocabulary: a line force and a plane-wave traction.

The case's ``[[sources]]`` (:class:`parmca.case.schema.Source`) become these objects in
:mod:`parmca.model`; each region solver spreads them over its own nodes or automata
(:mod:`parmca.grid.sources` for the grid, :class:`parmca.mca.MCASolver` for the
automata), and that placement is the only thing that differs between the regions.

Coordinates: x to the right, z up; the free surface of a half-space is the top side.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

SIDES = ("left", "right", "bottom", "top")
#: plane-wave traction components: "normal" pushes into the medium for a positive
#: magnitude (a P wave); "tangential" acts along +z on the left and right sides and
#: along +x on the bottom and top (an S wave)
COMPONENTS = ("normal", "tangential")

#: (axis, sign) of the traction of each (side, component)
_TRACTION = {("left", "normal"): ("x", 1.0), ("right", "normal"): ("x", -1.0),
             ("bottom", "normal"): ("z", 1.0), ("top", "normal"): ("z", -1.0),
             ("left", "tangential"): ("z", 1.0), ("right", "tangential"): ("z", 1.0),
             ("bottom", "tangential"): ("x", 1.0), ("top", "tangential"): ("x", 1.0)}


def _check_stf(owner: str, stf) -> None:
    if not callable(stf):
        raise ValueError(f"{owner}.stf must be a callable t -> dimensionless factor, got {type(stf).__name__}")


@dataclass(frozen=True)
class Force:
    """A line load (per unit thickness) ``magnitude * stf(t) * direction``.

    Parameters
    ----------
    x, z : float
        Point of application (m).  The grid loads the node row nearest to ``z``, the
        automata the row of automata whose centres are nearest to ``z``.
    width : float
        Width (m) along x over which the load is spread (0: a point load).  Grid: each
        node of the row gets the integral of its hat function over ``[x - width/2, x +
        width/2]``; automata: hat weights ``max(0, 1 - |x_i - x| / h)``, ``h = max(width/2,
        d)``.  Both normalised to sum to 1.
    direction : (2,) sequence
        Direction ``(dx, dz)`` of the load, any non-zero vector (normalised here); ``(0,
        -1)`` pushes down.
    magnitude : float
        Total force in N/m.
    stf : callable
        Source time function ``t -> factor`` (dimensionless).
    """

    x: float
    z: float
    width: float = 0.0
    direction: tuple = (0.0, -1.0)
    magnitude: float = 1.0
    stf: Callable = None

    def __post_init__(self):
        d = np.asarray(self.direction, dtype=float)
        if d.shape != (2,) or not np.all(np.isfinite(d)) or not np.hypot(*d) > 0:
            raise ValueError(f"Force.direction = {self.direction!r}: must be a non-zero finite 2-vector (dx, dz)")
        n = math.hypot(float(d[0]), float(d[1]))
        object.__setattr__(self, "direction", (float(d[0]) / n, float(d[1]) / n))
        if not (np.isfinite(self.width) and self.width >= 0):
            raise ValueError(f"Force.width = {self.width!r}: must be finite and >= 0 (m)")
        if not np.isfinite(self.magnitude):
            raise ValueError(f"Force.magnitude = {self.magnitude!r}: must be finite (N/m)")
        _check_stf("Force", self.stf)


@dataclass(frozen=True)
class PlaneWave:
    """A uniform traction ``magnitude * stf(t)`` (Pa) over a whole side: a plane P or S wave.

    Parameters
    ----------
    side : {"left", "right", "bottom", "top"}
    component : {"normal", "tangential"}
        ``"normal"`` pushes into the medium for a positive magnitude (compression, a P
        wave); ``"tangential"`` acts along +z on the left and right sides, along +x on the
        bottom and top (an S wave).
    magnitude : float
        Traction in Pa (N/m per m of side).  A grid node of the side gets ``magnitude *
        stf(t) * L`` with ``L`` its tributary edge length; an automaton of the side layer
        the traction times its boundary length.
    stf : callable
        ``t -> factor`` (dimensionless).
    """

    side: str
    component: str = "normal"
    magnitude: float = 1.0
    stf: Callable = None

    def __post_init__(self):
        if self.side not in SIDES:
            raise ValueError(f"PlaneWave.side = {self.side!r}; allowed: {', '.join(SIDES)}")
        if self.component not in COMPONENTS:
            raise ValueError(f"PlaneWave.component = {self.component!r}; allowed: {', '.join(COMPONENTS)}")
        if not np.isfinite(self.magnitude):
            raise ValueError(f"PlaneWave.magnitude = {self.magnitude!r}: must be finite (Pa)")
        _check_stf("PlaneWave", self.stf)

    def traction_axis(self) -> tuple[str, float]:
        """``(axis, sign)``: the traction acts along ``axis`` ("x" or "z") with ``sign``."""
        return _TRACTION[self.side, self.component]

    def direction(self) -> np.ndarray:
        """Unit vector ``(dx, dz)`` of the traction for a positive magnitude."""
        axis, sign = self.traction_axis()
        return np.array([sign, 0.0] if axis == "x" else [0.0, sign])


@dataclass(frozen=True)
class Cavity:
    """A circular hole in the automata whose wall carries a pressure ``magnitude *
    stf(t)`` (Pa): a blast hole, a pressurised borehole (docs/cavities.md).

    Parameters
    ----------
    x, z : float
        Centre (m).
    radius : float
        Radius (m): the lattice sites whose centres lie closer than ``radius`` to the
        centre hold no automaton.
    magnitude : float
        Pressure (Pa); positive pushes the wall away from the hole.  Each automaton of the
        wall gets ``magnitude * stf(t) * L n`` summed over its faces towards the hole: ``L``
        the face length of its cell (``d`` square, ``d / sqrt 3`` hexagonal) and ``n`` the
        unit vector from the hole's site to it. The faces close around the hole, so the
        net force is zero to round-off.
    stf : callable
        ``t -> factor`` (dimensionless).
    """

    x: float
    z: float
    radius: float
    magnitude: float = 1.0
    stf: Callable = None

    def __post_init__(self):
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"Cavity.radius = {self.radius!r}: must be finite and > 0 (m)")
        if not np.isfinite(self.magnitude):
            raise ValueError(f"Cavity.magnitude = {self.magnitude!r}: must be finite (Pa)")
        _check_stf("Cavity", self.stf)

    def contains(self, x, z):
        """Whether points (arrays) lie inside the hole (closer than ``radius`` to its centre)."""
        x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
        return (x - self.x) ** 2 + (z - self.z) ** 2 < self.radius ** 2
