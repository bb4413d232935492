"""Movable cellular automata (MCA), 2D plane strain: spec, packings and the solver.

>>> from mpi4py import MPI
>>> from parmca.layout import Layout, RegionExtent
>>> from parmca.mca import MCASpec, MCASolver
>>> spec = MCASpec(packing="hex", d=1.0, x0=0, x1=40, z0=-20, z1=0)
>>> strip = Layout(MPI.COMM_SELF, [RegionExtent("mca", spec.ncols, spec.nrows, spec.x0, spec.x1)]).strip("mca")
>>> solver = MCASolver(spec, strip)
"""
from . import packing
from .packing import PackingGeometry, centres, geometry, n_columns, n_rows
from .solver import MCASolver
from ..loads import Force, PlaneWave
from .spec import MCASpec, poisson_ratio

__all__ = ["MCASpec", "MCASolver", "Force", "PlaneWave", "packing", "geometry", "centres", "PackingGeometry",
           "n_columns", "n_rows", "poisson_ratio"]
