"""Matching lines between the continuum grid and the movable cellular automata."""
from .line import MatchingLineCoupling, build_couplings, lattice_directions

__all__ = ["MatchingLineCoupling", "build_couplings", "lattice_directions"]
