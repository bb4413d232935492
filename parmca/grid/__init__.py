"""Continuum region: Wilkins' explicit Lagrangian finite differences in 2D plane strain.

Modules: :mod:`.spec` (validated settings), :mod:`.kernels` (the fused sweep and
diagnostics, and the namespace of all kernels: :mod:`.node_kernels`,
:mod:`.zone_kernels`, :mod:`.mass_kernels`; numba options in :mod:`.jit`),
:mod:`.boundaries` (walls, damping strips, dashpots), :mod:`.sources` (nodal load
weights), :mod:`.solver` (:class:`GridSolver`), :mod:`.fpu` (flush-to-zero).
"""
from ..loads import Force, PlaneWave
from .solver import GridSolver, serial_strip
from .spec import GridSpec

__all__ = ["GridSpec", "GridSolver", "Force", "PlaneWave", "serial_strip"]
