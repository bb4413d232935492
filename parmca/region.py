"""What a region solver offers the rest of parmca: the one interface both solvers keep.

:class:`parmca.grid.GridSolver` (the continuum) and :class:`parmca.mca.MCASolver` (the
automata) are driven by the time loop (:mod:`parmca.stepper`), assembled by the model
(:mod:`parmca.model`), sampled by the receivers (:mod:`parmca.receivers`) and
checkpointed (:mod:`parmca.output.checkpoint`) through the methods of
:class:`RegionSolver` only, under the same names and with the same meaning.  A new
region kind conforms to it; ``tests/unit/test_region_protocol.py`` checks that both
solvers do, signatures included.

The matching lines (:mod:`parmca.coupling`) need more of each side than this (the
grid's node arrays, the automata's kinematics and contact slots); those are the
solvers' documented public attributes, named in each coupling's docstring.

Time levels (leapfrog): positions and stresses at integer steps ``t_n``, velocities at
half steps ``t_{n+1/2}``.  One step from ``t`` is ``compute_forces(t)``,
``advance_velocity(dt)``, ``advance_position(dt)``, ``update_internal(dt)`` (what
:meth:`RegionSolver.step` does, possibly fused); a coupling acts between the phases.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class RegionSolver(Protocol):
    """The interface of a region solver (collective calls are marked so)."""

    def compute_forces(self, t: float) -> None:
        """Forces at ``t_n = t`` from the state at ``t_n``: internal, sources, boundaries."""

    def advance_velocity(self, dt: float) -> None:
        """Velocities ``v^{n-1/2} -> v^{n+1/2}`` from the forces of :meth:`compute_forces`."""

    def advance_position(self, dt: float) -> None:
        """Positions ``x^n -> x^{n+1}`` with ``v^{n+1/2}``."""

    def update_internal(self, dt: float) -> None:
        """The internal state at ``t_{n+1}`` (grid: zone stresses; automata: pair state),
        including the halo (ghost) exchange it needs (collective)."""

    def step(self, dt: float, t: float) -> None:
        """The four phases from ``t`` in one call (collective); the same bits as calling
        them one by one."""

    def stable_dt(self, courant: float) -> float:
        """The stable time step for the Courant factor ``courant`` (collective)."""

    def sample_velocity(self, points) -> tuple[np.ndarray, np.ndarray]:
        """``(values (n, 2), owned (n,))``: velocities at the reference points ``(n, 2)``
        at the current half step; each point is owned by at most one rank of the region,
        ``values`` is NaN where ``owned`` is false (not collective)."""

    def energies(self) -> dict:
        """Global energies (J/m) by name, with ``"total"`` their sum (collective)."""

    def momentum(self) -> np.ndarray:
        """Global linear momentum (kg m/s per m), shape (2,) (collective)."""

    def applied_source_force(self, t: float) -> np.ndarray:
        """Total force (N/m) of each source at ``t``, forces first, then plane waves,
        shape (nsrc, 2); the same on every rank of the region (no communication)."""

    def snapshot(self) -> dict:
        """This rank's owned fields for the output file (arrays by name)."""

    def get_state(self) -> dict:
        """This rank's state for a checkpoint: arrays and numbers by name."""

    def set_state(self, state: dict) -> None:
        """Continue bit for bit from a :meth:`get_state` dict (collective)."""
