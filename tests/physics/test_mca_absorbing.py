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


#: the same column on its side: pushed into the free left side of a 20 m high strip
#: between a roller top and bottom (4 rows), leaving through the absorbing right side
#: (the hexagonal packing's columns), sampled 300 m and 420 m from the left
SIDEWAYS = ("medium.x_min=0.0", "medium.depth=20.0", "boundaries.left=free", "boundaries.right=absorbing",
            "boundaries.top=roller", "boundaries.bottom=roller", "sources.0.side=left", "receiver_lines=[]",
            'receivers=[{name = "across", x = 300.0, z = -10.0}, {name = "near", x = 420.0, z = -10.0}]')
LENGTH = {"bottom": ("medium.depth=600.0", "medium.depth=1200.0"),
          "right": ("medium.x_max=600.0", "medium.x_max=1200.0")}


def reflection(region, packing="square", absorbing="strip", side="bottom"):
    """Normalised L2 of the run minus the 600 m longer run, over both receivers."""
    over = (*(NARROW if side == "bottom" else SIDEWAYS), f'medium.regions=["{region}"]', f"mca.packing={packing}",
            "mca.d=5.0", f"boundaries.mca_absorbing={absorbing}")
    a = _trace(over + (LENGTH[side][0],))
    b = _trace(over + (LENGTH[side][1],))
    return float(np.sqrt(np.sum((a - b) ** 2) / np.sum(b ** 2)))


@pytest.mark.parametrize("side", ["bottom", "right"], ids=["rows", "columns"])
@pytest.mark.parametrize("packing, factor", [("square", 1.25), ("hex", 2.0)])
def test_automata_strip_reflects_as_the_grid(packing, factor, side):
    """The automata's strip reflects within ``factor`` of the grid's at the same width
    (100 m: 20 grid zones, 20 automata), through the bottom (the packing's rows) and
    through the right side (its columns; the hexagonal columns' outer sites alternate
    d/4 and 3d/4 from the side). Measured: grid 0.200% / 0.200%, square 0.195% / 0.195%
    (0.97 times), hex 0.337% / 0.375% (1.7 / 1.9 times); the old sponge 47% / 39% (rows)
    and 41% (hex columns). Square: the half-mass outer layer and the strip's form are the
    grid's, so 1.25 leaves room for the automata's discreteness only (with the whole mass
    under the dashpots 0.68% in the wide column, 3.4 times). Hex: the task's bound of
    twice the grid's (the hexagons' slow modes, which the strip damps less: in the wide
    column 4-8 times; with the whole mass 0.62% / 0.75%, 3.1 / 3.8 times). The old sponge
    must reflect more than 10 times the strip (it reflects 240 times), so that this test
    tells them apart."""
    grid = reflection("grid", side=side)
    mca = reflection("mca", packing, side=side)
    assert grid < 0.003, f"the grid's own reflection {grid:.4%}"
    assert mca < factor * grid, f"{packing} automata {mca:.4%} against the grid's {grid:.4%} ({side})"
    if packing == "square" and side == "bottom":
        sponge = reflection("mca", packing, "sponge")
        assert sponge > 10 * mca, f"sponge {sponge:.4%}, strip {mca:.4%}"


#: plane-p-grid-to-mca-horizontal made small: automata z [-100, 0] over a grid, the
#: absorbing top 50 m wide
SMALL_LINE = ("medium.x_min=-20.0", "medium.x_max=20.0", "medium.depth=200.0", "medium.matching_lines=[-100.0]",
              "boundaries.absorbing_width=50.0", "receivers=[]")


@pytest.mark.parametrize("over, pitch, root", [
    ((), 5.0, 1),
    (("mca.d=2.5",), 5.0, 2),
    (('medium.regions=["mca"]', "medium.matching_lines=[]", "mca.d=2.5"), 2.5, 1),
], ids=["line", "line-substeps", "pure-automata"])
def test_automata_take_the_grids_strip_factors(over, pitch, root):
    """The factors at the automata: the grid's Cerjan profile ``exp(-(a (w - j))^2)``,
    ``j`` pitches from the absorbing top, ``w = 50 m / pitch`` (the grid's pitch at a
    line, to the power ``1/m`` at ``m`` sub-steps; ``mca.d`` in pure automata), none
    below the strip; the top row with half its mass. ``"sponge"``: no strip, the whole
    mass, the sponge's rates."""
    from parmca.model import Model
    case = load_case("plane-p-grid-to-mca-horizontal", SMALL_LINE + over)
    a = Model(case, MPI.COMM_SELF).solvers["mca"]
    z = a.position[:, 1]
    i, f = a._strip_auts
    assert np.all(z[i] > -50.0) and np.sum(z > -50.0) == i.size
    j = -z[i] / pitch
    w = 50.0 / pitch
    assert np.allclose(f, np.exp(-(0.015 * (w - j)) ** 2) ** (1.0 / root), rtol=0, atol=1e-15)
    top = z > -case.mca.d
    rho, area = 2500.0, case.mca.d ** 2
    assert np.allclose(a.mass[top], 0.5 * rho * area) and np.allclose(a.mass[~top], rho * area)
    s = Model(load_case("plane-p-grid-to-mca-horizontal", SMALL_LINE + over + ("boundaries.mca_absorbing=sponge",)),
              MPI.COMM_SELF).solvers["mca"]
    assert s._strip_auts is None and np.allclose(s.mass, rho * area)
    assert np.all(s._eta[s.position[:, 1] > -45.0, 1] > 0)
