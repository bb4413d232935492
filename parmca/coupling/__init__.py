"""Matching lines between the continuum grid and the movable cellular automata."""
from .contacts import ContactSet, lattice_directions
from .line import MatchingLineCoupling, build_couplings

__all__ = ["ContactSet", "MatchingLineCoupling", "build_couplings", "lattice_directions"]
