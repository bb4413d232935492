"""Reflection from an absorbing side of pure automata: the grid's Cerjan strip continued
into the automata (``boundaries.mca_absorbing = "strip"``, the default) against the grid
itself and against the automata's old sponge (``"sponge"``).

The column of ``inclusion-plane-p-sides-grid`` (a plane P wave of 10 Hz pushed into the
free top, roller sides, leaving through the absorbing bottom with a 100 m strip, 20
zones of 5 m), narrowed to 20 m (4 columns: the roller sides keep a square column 1D) and
sampled at x = 0, 150 m and 30 m above the strip (z = -300, -420 m). Reflection = the run
minus the same column 600 m deeper, whose bottom sends nothing back to the receivers
within the 0.6 s, normalised L2 over both receivers against the deeper run (the
measure of docs/zones.md, "Zones on the sides of the medium").

Measured on the 400 m column of the case (docs/physics.md, section 3; AMD EPYC VM), at
150 m / 30 m above the strip:

========================  =================  =================  ==================
strip width               grid               square automata    hex automata
========================  =================  =================  ==================
50 m, strip               0.54% / 0.50%      0.74% / 0.68%      1.33% / 2.11%
100 m, strip              0.207% / 0.194%    0.202% / 0.187%    0.80% / 1.57%
150 m, strip              0.001% / 0.001%    0.001% / 0.001%    1.10% / 2.15%
100 m, sponge                                51.7% / 42.0%      51.4% / 42.0%
========================  =================  =================  ==================

The narrow column gives the same figures for the grid and square automata (1D); the hex
packing between rollers is not 1D (its x velocity 5% of the trace in the wide column),
and its residual there, 1-2% at every strip width, is the slow part of its field; in the
narrow column it is 1.7 times the grid's.
"""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.run import simulate

BASE = "inclusion-plane-p-sides-grid"
NARROW = ("medium.x_min=-10.0", "medium.x_max=10.0", "receiver_lines=[]",
          'receivers=[{name = "across", x = 0.0, z = -300.0}, {name = "near", x = 0.0, z = -420.0}]')

_runs: dict = {}


def _trace(over):
    key = tuple(over)
    if key not in _runs:
        _runs[key] = simulate(load_case(BASE, key), MPI.COMM_SELF).trace.copy()
    return _runs[key]


def reflection(region, packing="square", absorbing="strip"):
    """Normalised L2 of the run minus the 600 m deeper run, over both receivers."""
    over = (*NARROW, f'medium.regions=["{region}"]', f"mca.packing={packing}", "mca.d=5.0",
            f"boundaries.mca_absorbing={absorbing}")
    a = _trace(over + ("medium.depth=600.0",))
    b = _trace(over + ("medium.depth=1200.0",))
    return float(np.sqrt(np.sum((a - b) ** 2) / np.sum(b ** 2)))


@pytest.mark.parametrize("packing, factor", [("square", 1.25), ("hex", 2.0)])
def test_automata_strip_reflects_as_the_grid(packing, factor):
    """The automata's strip reflects within ``factor`` of the grid's at the same width
    (100 m: 20 grid zones, 20 automata). Measured in the narrow column: grid 0.200%,
    square 0.195% (0.97 times), hex 0.337% (1.7 times); the old sponge 47% / 39%.
    Square: the half-mass outer layer and the strip's form are the grid's, so 1.25 leaves
    room for the automata's discreteness only (with the whole mass under the dashpots
    0.68% in the wide column, 3.4 times). Hex: the task's bound of twice the grid's
    (the hexagons' slow modes that the strip damps less: in the wide column 4-8 times).
    The old sponge, for the record, must reflect more than 10 times the strip (it
    reflects 240 times), so that this test tells them apart."""
    grid = reflection("grid")
    mca = reflection("mca", packing)
    assert grid < 0.003, f"the grid's own reflection {grid:.4%}"
    assert mca < factor * grid, f"{packing} automata {mca:.4%} against the grid's {grid:.4%}"
    if packing == "square":
        sponge = reflection("mca", packing, "sponge")
        assert sponge > 10 * mca, f"sponge {sponge:.4%}, strip {mca:.4%}"
