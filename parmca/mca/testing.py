"""Serial set-up of an MCA solver (used by :mod:`.examples`, the benchmarks and the tests)."""
from __future__ import annotations

from mpi4py import MPI

from ..layout import Layout, RegionExtent
from .solver import MCASolver
from .spec import MCASpec


def strip_for(spec: MCASpec, comm=MPI.COMM_SELF):
    """The StripDecomposition of ``spec``'s automaton columns over ``comm``."""
    return Layout(comm, [RegionExtent("mca", spec.ncols, spec.nrows, spec.x0, spec.x1)]).strip("mca")


def make_solver(spec: MCASpec, comm=MPI.COMM_SELF, **kw) -> MCASolver:
    """An :class:`MCASolver` of ``spec`` over ``comm`` (serial by default); ``kw`` go to it."""
    return MCASolver(spec, strip_for(spec, comm), **kw)
