"""Continuum region: Wilkins' explicit Lagrangian finite differences in 2D plane strain.

Modules: :mod:`.spec` (validated settings), :mod:`.kernels` (numba node and zone
passes), :mod:`.boundaries` (walls, damping strips, dashpots), :mod:`.sources` (nodal
load weights), :mod:`.solver` (:class:`GridSolver`), :mod:`.fpu` (flush-to-zero).
"""
from .solver import GridSolver, serial_strip
from ..loads import Force, PlaneWave
from .spec import GridSpec

__all__ = ["GridSpec", "GridSolver", "Force", "PlaneWave", "serial_strip"]
