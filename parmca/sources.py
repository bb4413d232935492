"""Source time functions and the translation of case sources into solver loads.

A source's applied load is ``magnitude * direction * stf(t)``; ``stf`` is one of the
dimensionless time functions below. Forces are per unit thickness (N/m).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RickerSource:
    """Ricker wavelet ``(1 - 2 a) exp(-a)``, ``a = (pi f0 (t - t0))^2``; peak 1 at ``t0``."""

    f0: float
    t0: float

    def __call__(self, t):
        a = (math.pi * self.f0 * (np.asarray(t, dtype=float) - self.t0)) ** 2
        return (1.0 - 2.0 * a) * np.exp(-a)


@dataclass(frozen=True)
class GaussianSource:
    """Gaussian pulse ``exp(-a)``, ``a = (pi f0 (t - t0))^2``; peak 1 at ``t0``."""

    f0: float
    t0: float

    def __call__(self, t):
        return np.exp(-(math.pi * self.f0 * (np.asarray(t, dtype=float) - self.t0)) ** 2)


@dataclass(frozen=True)
class Sin2Source:
    """``sin^2(pi t / T)`` for ``0 <= t <= T``, else 0: a smooth pulse of duration ``T``."""

    duration: float

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        inside = (t >= 0.0) & (t <= self.duration)
        return np.where(inside, np.sin(math.pi * t / self.duration) ** 2, 0.0)


@dataclass(frozen=True)
class StepSource:
    """A step smoothed over a rise time ``T``: ``sin^2(pi t / 2T)`` up to ``T``, then 1."""

    rise_time: float

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        ramp = np.sin(0.5 * math.pi * np.clip(t / self.rise_time, 0.0, 1.0)) ** 2
        return np.where(t < 0.0, 0.0, ramp)


class LastValue:
    """A time function ``stf`` that keeps its last value: ``stf(t)`` once per ``t`` when the
    same scalar ``t`` is asked for several times in a row (the same object is returned,
    so callers must not write into it; arrays of times are evaluated every time).

    Parameters
    ----------
    stf : callable
        ``t -> factor``.
    """

    def __init__(self, stf):
        self.stf = stf.stf if isinstance(stf, LastValue) else stf  # never two layers
        self._t = None
        self._value = None

    def __call__(self, t):
        if np.ndim(t) != 0:
            return self.stf(t)
        if self._t is None or t != self._t:
            self._value = self.stf(t)
            self._t = t
        return self._value


def time_function(src):
    """The time function of a case ``Source`` (``parmca.case.schema.Source``)."""
    delay = src.delay if src.delay >= 0.0 else 1.2 / src.frequency
    if src.time_function == "ricker":
        return RickerSource(src.frequency, delay)
    if src.time_function == "gaussian":
        return GaussianSource(src.frequency, delay)
    if src.time_function == "sin2":
        return Sin2Source(src.duration)
    if src.time_function == "step":
        return StepSource(src.duration)
    raise ValueError(f"unknown time function {src.time_function!r}")


def dominant_frequency(src) -> float:
    """Frequency used for cells-per-wavelength estimates."""
    if src.time_function in ("ricker", "gaussian"):
        return src.frequency
    return 1.0 / src.duration
