"""Matching lines between the continuum grid and the movable cellular automata.

Modules: :mod:`.contacts` (the contacts that replace the automata's missing pairs at a
line, shared by both orientations), :mod:`.line` (vertical lines), :mod:`.horizontal`
(horizontal lines), :mod:`.zone` (the edges of an automata zone inside the grid),
:mod:`.kernels` (numba kernels of the contacts).
"""
from ..layout import HorizontalMatchingLine
from .contacts import ContactSet, lattice_directions
from .horizontal import HorizontalLineCoupling
from .line import MatchingLineCoupling
from .zone import ZoneCoupling


def build_couplings(model) -> list:
    """One coupling per matching line of the model's layout: :class:`MatchingLineCoupling`
    for a vertical line, :class:`HorizontalLineCoupling` for a horizontal one; one
    :class:`ZoneCoupling` for all the automata zones (``medium.stacking = "zones"``:
    the automata hold one coupling, and one set of contacts serves every zone)."""
    if model.case.medium.stacking == "zones":
        return [ZoneCoupling(model)]
    return [HorizontalLineCoupling(model, line, k) if isinstance(line, HorizontalMatchingLine)
            else MatchingLineCoupling(model, line, k) for k, line in enumerate(model.layout.matching_lines)]


__all__ = ["ContactSet", "HorizontalLineCoupling", "MatchingLineCoupling", "ZoneCoupling", "build_couplings",
           "lattice_directions"]
