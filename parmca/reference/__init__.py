"""Analytic reference solutions for the physics tests of parmca.

All functions use SI units.  See :mod:`parmca.reference.lamb` for Lamb's
problem (vertical line load on a plane-strain half-space) and
:mod:`parmca.reference.waves` for wave speeds, wavelets and the misfit used by
the physics tests.
"""

from .lamb import (
    head_wave_time,
    lamb_arrival_times,
    lamb_surface_velocity,
    lamb_velocity,
    rayleigh_line_load_amplitudes,
)
from .waves import (
    lame_from_velocities,
    normalised_l2_misfit,
    poisson_ratio,
    rayleigh_eigenfunction,
    rayleigh_speed,
    ricker,
    sin2_pulse,
    wave_speeds,
)

__all__ = [
    "wave_speeds",
    "lame_from_velocities",
    "poisson_ratio",
    "rayleigh_speed",
    "rayleigh_eigenfunction",
    "ricker",
    "sin2_pulse",
    "normalised_l2_misfit",
    "lamb_surface_velocity",
    "lamb_velocity",
    "lamb_arrival_times",
    "head_wave_time",
    "rayleigh_line_load_amplitudes",
]
