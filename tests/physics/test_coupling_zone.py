"""An automata zone inside the grid (``medium.stacking = "zones"``, :mod:`parmca.coupling.zone`).

References: the same medium all in grid (an invisible zone), Newton's third law
(momentum), the patch test (a uniform strain rate stays uniform across the zone's
edges and corners), and with sub-steps energy conservation (no growth: stability).
Touching zones (one body of several rectangles): an invisible L-shaped body against
the same grid reference, compared with the square's figure; the square as two halves
touching along their whole edge, bit for bit the one rectangle (traces, and a closed
block's whole state, and with pairs breaking across the shared edges); momentum and the
patch test at the re-entrant corner and at a corner point where two rectangles meet.
Touching grid zones inside automata (one grid body): the same, the L-shaped grid body
against the same medium all in automata, the grid square as two halves.
Zones on the sides of the medium (``inclusion-plane-p-sides``): the same medium all in
grid, and the same column deeper, whose bottom sends nothing back within the run (the
reflection of an absorbing side that a zone crosses). Grid zones inside automata on the
sides of the medium: momentum, the patch test where an edge meets a free or roller side
(the free-surface correction of the automaton beside it), the energy with fixed sides,
a plane P wave past a grid zone on a free side against the all-automata run, and
Lamb's problem with the load in a grid zone at the surface (``lamb-grid-zone``) against
the analytic solution and the pure automata. Grid zones inside automata on an absorbing
side: the reflection of that side against the all-automata column's (both against the
column 600 m deeper), a wave running along it past grid zones in its strip against the
all-automata block, and the energy once the source has stopped (it only falls).

Invisible zone (built-in ``inclusion-plane-p``/``-s`` against ``inclusion-plane-p-grid``/
``-s-grid``): the same material inside and out, a plane wave rising from the bottom
crosses a 200 m square zone. The scattered field, zone run minus grid run, normalised
L2 over each receiver line (both components, the whole trace: 41 receivers 100 m above
the zone, 31 beside it 50 m from its edge, 41 100 m below it; the "behind" and "before"
lines run 100 m past the zone's corners), is below 1%. Measured (AMD EPYC VM, this
version), behind / beside / before:

* P, 5 m (60 cells per P wavelength), d = 5 m: 0.28% / 0.16% / 0.20%;
  d = 2.5 m (half the pitch, one common step): 0.14% / 0.08% / 0.12%;
  the same with two sub-steps (grid 8e-4 s, automata 4e-4 s): 0.20% / 0.09% / 0.10%;
* S, 2.5 m (69 cells per S wavelength), d = 2.5 m: 0.49% / 0.16% / 0.09%;
  d = 1.25 m (half the pitch, ``PARMCA_TEST_FULL=1``): 0.48% / 0.13% / 0.07%; with two
  sub-steps 0.51% / 0.15% / 0.06%.

Where the residual comes from: the grid's side of the edges. On the S case at 5 m it is
1.53% behind the zone with d = 5 m and 1.47% with d = 2.5 m (the automata's own
dispersion barely matters), and 0.38% when both pitches halve: second order in the grid
pitch, the transmission error of a straight horizontal line crossed twice (1.1% for one
square-packed S crossing at 5 m, tests/physics/test_coupling_horizontal.py). The S case
therefore runs at 2.5 m.
"""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.model import Model
from parmca.run import simulate
from parmca.stepper import Stepper
from tests.physics.coupling_helpers import (energy_and_momentum_drift, line_misfits, momentum_change,
                                           randomise_velocities)
from tests.sizes import full_only

_runs: dict = {}


def _traces(name, overrides=()):
    key = (name, tuple(overrides))
    if key not in _runs:
        case = load_case(name, overrides)
        st = simulate(case, MPI.COMM_SELF)
        names, _ = case.receiver_points()
        _runs[key] = (np.array(names), st.trace.copy(), st.trace_time.copy(), st.source_force.copy())
    return _runs[key]


def scattered(name, overrides=(), dt=None):
    """Normalised L2 of the zone run minus the all-grid run, per receiver line."""
    common = (f"time.dt={dt!r}",) if dt else ()
    names, zone = _traces(name, tuple(overrides) + common)[:2]
    grid = _traces(f"{name}-grid", common)[1]
    return line_misfits(names, zone, grid)


@pytest.mark.parametrize("name, overrides, dt", [
    ("inclusion-plane-p", (), 4e-4),
    ("inclusion-plane-p", ("mca.d=2.5",), 4e-4),
    ("inclusion-plane-p", ("mca.d=2.5", "mca.substeps=2"), 8e-4),
    ("inclusion-plane-s", (), None),
], ids=["P-equal-size", "P-half-pitch", "P-half-pitch-substeps", "S-equal-size"])
def test_zone_is_invisible(name, overrides, dt):
    """The P runs with one common step share one grid reference at the half-pitch run's
    step (4e-4 s, below both stable steps); the S run and its reference take the
    automata's stable step. With two sub-steps the half-pitch automata take 4e-4 s and
    the grid, its zones' edges apart, 8e-4 s (Courant 0.48), as does its reference."""
    err = scattered(name, overrides, dt)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


#: two zones in the footprint of inclusion-plane-p's one, 20 m (four grid zones) apart
TWO_ZONES = ("medium.zones=[{x_min = -100.0, x_max = -10.0, z_min = -600.0, z_max = -400.0}, "
             "{x_min = 10.0, x_max = 100.0, z_min = -600.0, z_max = -400.0}]",)


def test_two_zones_are_invisible():
    """Two automata zones (90 m x 200 m each, 20 m of grid between them) in the place of
    ``inclusion-plane-p``'s one, P at 5 m, against the same grid reference: the scattered
    field stays below 1% (measured 0.25% / 0.16% / 0.19%, where the one zone gives
    0.28% / 0.16% / 0.20%): the two facing edges and their four corners, with a grid
    column pair between them, scatter no more than the one zone's edges."""
    err = scattered("inclusion-plane-p", TWO_ZONES, 4e-4)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


#: an L-shaped body in the footprint of inclusion-plane-p's zone: the upper half of the
#: square and the lower left quarter, sharing 100 m of an edge (re-entrant corner at
#: (0, -500) m); the same length of outline as the square (800 m)
L_ZONE = ("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -500.0, z_max = -400.0}, "
          "{x_min = -100.0, x_max = 0.0, z_min = -600.0, z_max = -500.0}]",)
#: inclusion-plane-p's square as its two halves, touching along their whole edge x = 0
HALVES = ("medium.zones=[{x_min = -100.0, x_max = 0.0, z_min = -600.0, z_max = -400.0}, "
          "{x_min = 0.0, x_max = 100.0, z_min = -600.0, z_max = -400.0}]",)


#: the L of :data:`L_ZONE` in ``inclusion-plane-s``'s square (z [-500, -300] m)
L_ZONE_S = ("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -400.0, z_max = -300.0}, "
            "{x_min = -100.0, x_max = 0.0, z_min = -500.0, z_max = -400.0}]",)


@pytest.mark.parametrize("name, overrides, dt, bound", [
    ("inclusion-plane-p", L_ZONE, 4e-4, 0.005),
    pytest.param("inclusion-plane-p", L_ZONE + ("mca.d=2.5", "mca.substeps=2"), 8e-4, 0.005, marks=full_only),
    pytest.param("inclusion-plane-s", L_ZONE_S, None, 0.01, marks=full_only),
], ids=["P-equal-size", "P-half-pitch-substeps", "S-equal-size"])
def test_l_shaped_body_is_invisible(name, overrides, dt, bound):
    """An L-shaped automata body of two touching rectangles (:data:`L_ZONE`), P at 5 m, the
    same grid reference as the square zone: the automata pair across the shared
    stretch, the grid's node at the re-entrant corner (convex for the grid) takes the
    contacts of both edges. Measured 0.24% / 0.13% / 0.19% behind / beside / before, where
    the square of the same outline length gives 0.28% / 0.16% / 0.20%
    (test_zone_is_invisible[P-equal-size]). Bound 0.5% on every line, half the square's
    1%: the L's outline is as long and as straight as the square's, so it should scatter
    as little; a free face along the shared stretch (pairs missing there) or a wrong
    contact at the re-entrant corner scatters far more (a free face inside the medium:
    tens of per cent, docs/zones.md).

    With ``PARMCA_TEST_FULL=1`` also automata of half the pitch with two sub-steps (the
    two zones' sub-stepped node rectangles merged; 0.18% / 0.090% / 0.11%, the square
    0.20% / 0.094% / 0.10%), and S at 2.5 m (0.39% / 0.075% / 0.076%, the square
    0.49% / 0.16% / 0.087%; bound 1%, the square's)."""
    err = scattered(name, overrides, dt)
    assert max(err.values()) < bound, f"scattered field / incident, per receiver line: {err}"


def test_two_halves_are_the_one_rectangle():
    """The square zone of ``inclusion-plane-p`` given as its two halves touching along
    their whole edge (:data:`HALVES`): the same automata (one packing over the same box),
    the same pairs (those across the shared edge are found by the same search), the same
    void grid and hole, the same contacts in the same order, so the receiver traces are
    those of the one rectangle bit for bit (measured: equal). Reuses the square's run of
    test_zone_is_invisible[P-equal-size] (one module, one worker)."""
    one = _traces("inclusion-plane-p", ("time.dt=0.0004",))[1]
    two = _traces("inclusion-plane-p", HALVES + ("time.dt=0.0004",))[1]
    assert np.abs(one).max() > 0
    assert np.array_equal(one, two), f"largest difference {np.abs(one - two).max():.3g} of {np.abs(one).max():.3g}"


#: impact-hybrid at 4 m (two cracks run from the load's edges at x = -50 and 50 m down
#: and outwards, to x = -74 and 74 m at z = -30 m, from 0.03 s on) with its zone as touching
#: rectangles whose shared edges the cracks cross: x = 56 m, z = -12 m, and both (three
#: rectangles, meeting at (56, -12) m, a grid node inside the body)
FRACTURE = ("grid.dx=4", "mca.d=4", "time.duration=0.07")
FRACTURE_SPLITS = {
    "columns": ("medium.zones=[{x_min = -100.0, x_max = 56.0, z_min = -80.0, z_max = 0.0}, "
                "{x_min = 56.0, x_max = 100.0, z_min = -80.0, z_max = 0.0}]",),
    "rows": ("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -12.0, z_max = 0.0}, "
             "{x_min = -100.0, x_max = 100.0, z_min = -80.0, z_max = -12.0}]",),
    "three": ("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -12.0, z_max = 0.0}, "
              "{x_min = -100.0, x_max = 56.0, z_min = -80.0, z_max = -12.0}, "
              "{x_min = 56.0, x_max = 100.0, z_min = -80.0, z_max = -12.0}]",)}


def _fracture(overrides=()):
    st = simulate(load_case("impact-hybrid", FRACTURE + tuple(overrides)), MPI.COMM_SELF)
    a = st.model.solvers["mca"]
    return st.trace.copy(), np.array(a.position[:a.n_own]), a.broken_pairs(), a


def test_pairs_break_across_a_shared_stretch_as_inside_one_zone():
    """Breakable automata (``impact-hybrid`` at 4 m, 0.07 s) in one zone and in the same
    rectangle as touching rectangles (:data:`FRACTURE_SPLITS`) whose shared edges the
    cracks cross: the pairs across a shared stretch are ordinary pairs, so the same 40
    pairs break at the same steps (among them pairs across x = 56 m and across
    z = -12 m), and the traces and the automata's positions are the one zone's bit for
    bit (measured: equal)."""
    trace, pos, broken, a = _fracture()
    # the sites of the broken pairs' automata (gid = column * rows + row, rows from the top)
    col, row = np.divmod(broken[:, :2], a.nrows)
    x, z = -100.0 + (col + 0.5) * 4.0, -(row + 0.5) * 4.0
    assert np.any((x[:, 0] < 56.0) != (x[:, 1] < 56.0)) and np.any((z[:, 0] < -12.0) != (z[:, 1] < -12.0))
    for name, over in FRACTURE_SPLITS.items():
        t2, p2, b2, _ = _fracture(over)
        assert np.array_equal(b2, broken), f"{name}: other broken pairs"
        assert np.array_equal(t2, trace) and np.array_equal(p2, pos), f"{name}: the traces or positions differ"
#: zones that span the medium with two matching edges (layers across it), in the place of
#: inclusion-plane-p's square: across it between its free left and right sides, and down
#: it from the absorbing top to the bottom the plane wave enters through
LAYERS = {"across": ("medium.zones=[{x_min = -400.0, x_max = 400.0, z_min = -600.0, z_max = -400.0}]",),
          "down": ("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -1000.0, z_max = 0.0}]",
                   "mca.surface_load=extrapolated")}


@pytest.mark.parametrize("layer", ["across", pytest.param("down", marks=full_only)])
def test_a_layer_across_the_medium_is_invisible(layer):
    """A zone that spans the medium with two matching edges (grid, automata, grid: no line
    layout holds it, the zone engine does; a zone with one matching edge is the line
    layout, tests/unit/test_zones.py), P at 5 m, against the same grid reference as the
    square zone, common step 4e-4 s: the scattered field stays below 1%. Measured
    behind / beside / before: across (200 m high, its ends on the free sides)
    0.41% / 0.44% / 0.29% (with d = 2.5 m 0.27% / 0.61% / 0.16%: the "beside" line runs
    inside the layer, where the automata's own dispersion is measured against the
    grid's); down (200 m wide, through the top's absorbing strip, the plane wave's
    traction on its bottom side with ``mca.surface_load = "extrapolated"``)
    0.74% / 0.39% / 0.39% (0.79% / 0.80% / 0.93% with the load on the outer layer's
    centres, the entry side's first-order error, docs/zones.md). "down" (3 CPU s) runs
    with ``PARMCA_TEST_FULL=1``: its entry and absorbing sides are those of the side
    tests below."""
    assert load_case("inclusion-plane-p", LAYERS[layer]).medium.stacking == "zones"
    err = scattered("inclusion-plane-p", LAYERS[layer], 4e-4)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


#: a near-surface layer of automata across inclusion-plane-p's medium (one matching edge,
#: z = -200 m, its ends on the free left and right sides; along the absorbing top, its
#: 150 m strip inside the layer), and the medium's square zone
SURFACE_LAYER = "{x_min = -400.0, x_max = 400.0, z_min = -200.0, z_max = 0.0}"
SQUARE = "{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -400.0}"


def _as_zone(case, regions):
    """``case``, whose medium holds its one spanning zone in the line form
    (:func:`parmca.case.zones.spanning_layout`), with that zone put back as a zone of the
    background ``regions[0]``: the same case through the zone engine (a test's device; no
    case file asks for it)."""
    m = case.medium
    assert m.spanning_zone is not None
    for name, value in dict(stacking="zones", regions=tuple(regions), matching_lines=(),
                            zones=(m.spanning_zone,)).items():
        object.__setattr__(m, name, value)
    return case


def _zone_engine_traces(name, overrides, regions):
    key = (name, tuple(overrides), "zone engine")
    if key not in _runs:
        case = _as_zone(load_case(name, overrides), regions)
        _runs[key] = (None, simulate(case, MPI.COMM_SELF).trace.copy())
    return _runs[key]


def test_a_surface_layer_beside_a_zone_is_the_two_scatterers():
    """A layer of automata across the medium with one matching edge (:data:`SURFACE_LAYER`)
    beside another zone (:data:`SQUARE`, 200 m below it) runs through the zone engine,
    both zones' edges matching lines. P at 5 m, common step 4e-4 s, against the same
    grid reference as the square: measured behind / beside / before 0.33% / 0.19% /
    0.20%, where the square alone scatters 0.28% / 0.16% / 0.20% and the layer alone (its
    line form) 0.21% / 0.09% / 0.0002% (the "behind" and "beside" lines see the layer's
    edge twice, the wave back from the absorbing top). The medium is linear and the two
    scatterers 200 m apart, so the two-zone run's scattered field is the sum of the two
    one-zone runs' up to the product of their errors (a wave scattered by one and again
    by the other, some 1e-5 of the incident): measured 1.1e-5 / 3.0e-6 / 6e-8 of the
    all-grid trace's L2. The bound, 1e-4, is about a tenth of the smaller single-zone
    figure on the "behind" and "beside" lines (the layer's 8.6e-4 beside), so a layer or
    square that the two-zone run lost or built otherwise fails it, where the 0.5% bound
    on the scattered field itself (1.5 times the largest figure) would not see a lost
    layer.

    And the layer alone through the zone engine (its line form's medium given back its
    one zone: :func:`_as_zone`) against its line form:
    the same traces to round-off (measured 1.5e-15 of the peak; the contacts' bilinear
    weights, docs/zones.md)."""
    common = ("time.dt=0.0004",)
    names, grid = _traces("inclusion-plane-p-grid", common)[:2]
    both = _traces("inclusion-plane-p", (f"medium.zones=[{SURFACE_LAYER}, {SQUARE}]",) + common)[1]
    square = _traces("inclusion-plane-p", common)[1]
    layer = _traces("inclusion-plane-p", (f"medium.zones=[{SURFACE_LAYER}]",) + common)[1]
    assert load_case("inclusion-plane-p", (f"medium.zones=[{SURFACE_LAYER}, {SQUARE}]",)).medium.stacking == "zones"
    assert load_case("inclusion-plane-p", (f"medium.zones=[{SURFACE_LAYER}]",)).medium.stacking == "z"
    for line in ("behind", "beside", "before"):
        sel = np.char.startswith(names, line)
        norm = np.sqrt(np.sum(grid[sel] ** 2))
        err = np.sqrt(np.sum((both[sel] - grid[sel]) ** 2)) / norm
        rest = np.sqrt(np.sum((both[sel] - square[sel] - layer[sel] + grid[sel]) ** 2)) / norm
        assert err < 0.005, f"{line}: scattered field / incident {err:.3g}"
        assert rest < 1e-4, f"{line}: two-zone scattered field minus the one-zone ones {rest:.3g} of the incident"
    zone = _zone_engine_traces("inclusion-plane-p", (f"medium.zones=[{SURFACE_LAYER}]",) + common, ("grid", "mca"))[1]
    assert np.abs(zone - layer).max() < 1e-13 * np.abs(layer).max()


def test_a_matching_line_inside_an_absorbing_strip_keeps_the_whole_strip():
    """A surface layer of automata 50 m thick under the absorbing top's 150 m strip: its
    matching line lies inside the strip. The line form's grid ends at the line (a
    coupled side), so a strip along its own sides would stop there and the medium's
    strip would be cut to the automata's 50 m; it takes the medium's strip instead
    (:func:`parmca.strips.line_grid_strip`), as the grid of the zone form does. The two
    forms then give the same traces to round-off (measured 1.0e-15 of the peak at 5 m;
    3e-3 before the fix, where the line form scattered 0.060% off the strip's cut).
    Run at 10 m (grid and automata), to keep it cheap: 7e-16 with the medium's strip,
    2.9e-4 of the peak with the strip cut (once the wave is back from the top, after
    0.3 s), so the bound, 1e-13, sees any cut of the strip."""
    over = ("medium.zones=[{x_min = -400.0, x_max = 400.0, z_min = -50.0, z_max = 0.0}]", "grid.dx=10.0",
            "mca.d=10.0")
    case = load_case("inclusion-plane-p", over)
    assert case.medium.stacking == "z"
    line = simulate(case, MPI.COMM_SELF).trace.copy()
    zone = simulate(_as_zone(load_case("inclusion-plane-p", over), ("grid", "mca")), MPI.COMM_SELF).trace
    assert np.abs(zone - line).max() < 1e-13 * np.abs(zone).max()


#: a zone hanging from :data:`SURFACE_LAYER`, touching it along x [-100, 100] m at
#: z = -200 m and reaching down over the square: one T-shaped body across the medium
HANGING = "{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -200.0}"
#: :data:`SURFACE_LAYER` as its two halves, touching along x = 0: a body across the medium
LAYER_HALVES = ("{x_min = -400.0, x_max = 0.0, z_min = -200.0, z_max = 0.0}, "
                "{x_min = 0.0, x_max = 400.0, z_min = -200.0, z_max = 0.0}")


def test_a_body_across_the_medium_is_invisible():
    """A T-shaped body of automata across the medium (:data:`SURFACE_LAYER` and
    :data:`HANGING` under it: its outline meets the free left and right sides, two
    re-entrant corners at (-100, -200) m and (100, -200) m, the "behind" line running
    inside the hanging zone), P at 5 m, common step 4e-4 s, against the same grid
    reference: measured behind / beside / before 0.41% / 0.14% / 0.17% (the layer and
    the square apart: 0.33% / 0.19% / 0.20%); the bound 1%, as for every zone of this
    medium (a body that lost its shared stretch, a missing pair each, fails it)."""
    err = scattered("inclusion-plane-p", (f"medium.zones=[{SURFACE_LAYER}, {HANGING}]",), 4e-4)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


@full_only
def test_the_surface_layer_as_two_halves_is_its_line_form():
    """:data:`SURFACE_LAYER` as two touching halves (one body across the medium, the zone
    engine) against the one rectangle's line form: the same traces to round-off (measured
    1.5e-15 of the peak, as the one rectangle through the zone engine: the halves are
    that rectangle bit for bit, :func:`test_two_halves_keep_the_one_rectangles_state`).
    1.6 CPU s, with ``PARMCA_TEST_FULL=1``."""
    common = ("time.dt=0.0004",)
    layer = _traces("inclusion-plane-p", (f"medium.zones=[{SURFACE_LAYER}]",) + common)[1]
    halves = _traces("inclusion-plane-p", (f"medium.zones=[{LAYER_HALVES}]",) + common)[1]
    assert np.abs(halves - layer).max() < 1e-13 * np.abs(layer).max()


#: a zone down the right side (one matching edge, x = 200 m, meeting the absorbing top and
#: the bottom the plane wave enters through, which loads its stretch) beside the square
SIDE_ZONE = "{x_min = 200.0, x_max = 400.0, z_min = -1000.0, z_max = 0.0}"


@full_only
def test_a_spanning_zone_on_the_plane_waves_side_beside_a_zone_is_invisible():
    """:data:`SIDE_ZONE` and :data:`SQUARE` (the zone engine), ``mca.surface_load =
    "extrapolated"``, against the same grid reference: measured behind / beside / before
    0.45% / 0.44% / 0.27% (with the load on the outer layer's centres 0.48% / 0.89% /
    0.97%, the entry side's first-order error, docs/zones.md); bound 1%. 2.2 CPU s, with
    ``PARMCA_TEST_FULL=1`` (the entry side's load on a zone is the side tests' below)."""
    err = scattered("inclusion-plane-p", (f"medium.zones=[{SIDE_ZONE}, {SQUARE}]", "mca.surface_load=extrapolated"),
                    4e-4)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


def test_grid_zone_is_invisible():
    """A grid zone inside automata (``inclusion-grid-plane-p``: the 200 m square of
    ``inclusion-plane-p`` given to a 5 m grid in a medium of 5 m automata, the same
    material) against the same medium all in automata (``-mca``, the same step), P at
    5 m. The scattered field, normalised L2 per receiver line as above, is below 0.5%:
    measured 0.27% / 0.16% / 0.20% behind / beside / before (the automata zone inside the
    grid: 0.28% / 0.16% / 0.20%). It is the two discretisations' difference inside and
    along the zone, second order: 0.14% / 0.08% / 0.12% with automata of 2.5 m and
    0.070% / 0.041% / 0.050% with both pitches at 2.5 m (step 4e-4 s). The bound is
    twice the largest line's; a contact missing at a corner or a wrong weight breaks the
    patch test (below) by order one."""
    names, zone = _traces("inclusion-grid-plane-p")[:2]
    ref = _traces("inclusion-grid-plane-p-mca")[1]
    err = line_misfits(names, zone, ref)
    assert np.abs(ref).max() > 0
    assert max(err.values()) < 0.005, f"scattered field / incident, per receiver line: {err}"


def _grid_scattered(overrides=()):
    """Normalised L2 of ``inclusion-grid-plane-p`` (with ``overrides``) minus the same
    medium all in automata, per receiver line."""
    names, got = _traces("inclusion-grid-plane-p", tuple(overrides))[:2]
    ref = _traces("inclusion-grid-plane-p-mca")[1]
    assert np.abs(ref).max() > 0
    return line_misfits(names, got, ref)


def test_l_shaped_grid_body_is_invisible():
    """An L-shaped grid body of two touching grid zones inside automata (:data:`L_ZONE`
    given to the grid: the upper half of ``inclusion-grid-plane-p``'s square and its lower
    left quarter, 100 m of edge shared, the re-entrant corner of the grid at (0, -500) m),
    P at 5 m, against the same medium all in automata: one grid over the body's bounding
    box, void in its notch; the grid's node at the re-entrant corner touches automata on
    two sides, the automaton in the notch has contacts on two sides. Measured
    0.23% / 0.12% / 0.19% behind / beside / before, where the square of the same outline
    length gives 0.27% / 0.16% / 0.20% (:func:`test_grid_zone_is_invisible`). Bound 0.5%
    on every line, the square's: the L's outline is as long and as straight as the
    square's, so it should scatter as little; a free face along the shared stretch or a
    wrong contact at the re-entrant corner scatters far more (one contact's weights
    moved off its edge there breaks the patch test by 0.4 of one contact's force,
    :func:`test_patch_test_across_edges_and_corners`). About 3 CPU s (the reference is
    shared)."""
    err = _grid_scattered(L_ZONE)
    assert max(err.values()) < 0.005, f"scattered field / incident, per receiver line: {err}"


def test_grid_zone_with_substeps_is_invisible():
    """``inclusion-grid-plane-p`` with a 10 m grid in its 5 m automata (``mca.d = grid.dx / 2``)
    and two sub-steps: the grid at 1.6e-3 s (the node rings along the zone's edges at the
    automata's 8e-4 s, the rest of the zone at the whole step) against the same medium all
    in 5 m automata at 8e-4 s (the reference of :func:`test_grid_zone_is_invisible`, shared),
    linearly interpolated in time to the zone run's samples (the two steps differ by 0.2%,
    the durations being fitted; the interpolation's own error is below 0.05%: 0.19% at twice
    the spacing). Measured 0.32% / 0.28% / 0.37% behind / beside / before; one common step
    at the same pitches (8e-4 s) gives 0.57% / 0.31% / 0.47%, the 5 m grid 0.27% / 0.16% /
    0.20%. Bound 0.75%, twice the largest line's, so the sub-steps scatter no more than
    the common step at the same pitches; with the grid's rings left at the whole step (the
    automata sub-stepped alone) 82% / 61% / 74%. About 1.3 CPU s beyond the shared
    reference."""
    names, got, t, _ = _traces("inclusion-grid-plane-p", ("grid.dx=10.0", "mca.substeps=2", "time.dt=0.0016"))
    _, ref, rt, _ = _traces("inclusion-grid-plane-p-mca")
    assert np.abs(ref).max() > 0 and t[-1] <= rt[-1] * (1 + 1e-12)
    # (receivers, samples, components): the reference at the zone run's sample times
    ref = np.stack([[np.interp(t, rt, r[:, c]) for c in range(r.shape[1])] for r in ref]).transpose(0, 2, 1)
    err = line_misfits(names, got, ref)
    assert max(err.values()) < 0.0075, f"scattered field / incident, per receiver line: {err}"


#: inclusion-grid-plane-p at 10 m (both regions; the grid's stable step 1.67e-3 s)
GRID_10M = ("grid.dx=10.0", "mca.d=10.0", "time.dt=1.6e-3")


def test_two_touching_grid_halves_are_the_one_grid_zone():
    """``inclusion-grid-plane-p``'s square grid zone as its two halves touching along their
    whole edge x = 0 (:data:`HALVES`), at 10 m: one grid over the same box with no void
    zone, the nodes on the shared edge interior nodes of it, the same empty automata
    sites and the same contacts in the same order, so the receiver traces are those of
    the one rectangle bit for bit (measured: equal; at 5 m too, by hand). A node of the
    shared edge left out of the grid, or a contact made on it, changes them at once.
    About 1 CPU s."""
    one = _traces("inclusion-grid-plane-p", GRID_10M)[1]
    two = _traces("inclusion-grid-plane-p", HALVES + GRID_10M)[1]
    assert np.abs(one).max() > 0
    assert np.array_equal(one, two), f"largest difference {np.abs(one - two).max():.3g} of {np.abs(one).max():.3g}"


#: receiver lines over, beside and under a grid zone on the free left side of
#: ``inclusion-grid-plane-p`` (x [-400, -200] m, z [-600, -400] m), 100 m past its corner
GRID_LEFT_RECEIVERS = ('receiver_lines=[{name = "behind", x_start = -400.0, x_end = -100.0, z_start = -300.0, '
                       'z_end = -300.0, count = 31}, {name = "beside", x_start = -150.0, x_end = -150.0, '
                       'z_start = -650.0, z_end = -350.0, count = 31}, {name = "before", x_start = -400.0, '
                       'x_end = -100.0, z_start = -700.0, z_end = -700.0, count = 31}]',)


def _grid_zone_scattered(zone, overrides=(), reference_overrides=()):
    names, got = _traces("inclusion-grid-plane-p", (f"medium.zones=[{zone}]",) + tuple(overrides))[:2]
    ref = _traces("inclusion-grid-plane-p-mca", tuple(reference_overrides))[1]
    assert np.abs(ref).max() > 0
    return line_misfits(names, got, ref)


def test_grid_zone_on_a_free_side_is_invisible():
    """The grid zone of ``inclusion-grid-plane-p`` moved onto the free right side
    (x [200, 400] m, z [-600, -400] m: its right edge is the side, its top and bottom
    edges meet it), the plane P wave rising past it along the side, against the same
    medium all in automata (the reference of :func:`test_grid_zone_is_invisible`, its
    receivers: the "beside" line 50 m from the zone's left edge, the others reaching its
    corners): measured 0.13% / 0.20% / 0.077% behind / beside / before, below the bound
    of 0.5% of the zone inside the medium. A wrong condition on the grid's side nodes
    (held instead of free) or a missing contact where an edge meets the side is a
    reflection of order one. About 2.5 CPU s (the reference is shared)."""
    err = _grid_zone_scattered("{x_min = 200.0, x_max = 400.0, z_min = -600.0, z_max = -400.0}")
    assert max(err.values()) < 0.005, f"scattered field / incident, per receiver line: {err}"


@full_only
def test_grid_zone_on_a_free_side_converges():
    """The same on the free left side with receiver lines over, beside and under the
    zone (:data:`GRID_LEFT_RECEIVERS`; about 30 CPU s): 0.34% / 0.20% / 0.22% at 5 m and
    0.087% / 0.050% / 0.055% with both pitches at 2.5 m (step 4e-4 s), second order as the
    zone inside the medium (0.27% -> 0.070% behind)."""
    zone = "{x_min = -400.0, x_max = -200.0, z_min = -600.0, z_max = -400.0}"
    coarse = _grid_zone_scattered(zone, GRID_LEFT_RECEIVERS, GRID_LEFT_RECEIVERS)
    fine_over = ("grid.dx=2.5", "mca.d=2.5", "time.dt=0.0004")
    fine = _grid_zone_scattered(zone, GRID_LEFT_RECEIVERS + fine_over, GRID_LEFT_RECEIVERS + fine_over)
    assert max(coarse.values()) < 0.007, f"5 m: {coarse}"
    for line in coarse:
        assert coarse[line] / fine[line] > 3.0, f"{line}: {coarse[line]:.4%} -> {fine[line]:.4%}"


@full_only
def test_grid_zone_is_invisible_s():
    """A plane S wave (``inclusion-plane-s`` at 2.5 m, its zone given to the grid inside
    automata) against the same medium all in automata, both at 4e-4 s (about 21 CPU s):
    below 1%, measured 0.50% / 0.15% / 0.087% behind / beside / before (at 5 m 1.98% /
    0.61% / 0.34%: second order, as for the automata zone's 1.53% / 0.49%)."""
    over = ("time.dt=0.0004", "medium.regions=['mca', 'grid']")
    names, zone = _traces("inclusion-plane-s", over)[:2]
    ref = _traces("inclusion-plane-s", ("time.dt=0.0004", "medium.regions=['mca']", "medium.stacking=x",
                                        "medium.zones=[]"))[1]
    err = line_misfits(names, zone, ref)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


@full_only
@pytest.mark.parametrize("substeps, dt", [(1, 2e-4), (2, 4e-4)], ids=["common-step", "substeps"])
def test_zone_is_invisible_s_half_pitch(substeps, dt):
    """The S case with automata of half the grid pitch (1.25 m in a 2.5 m grid, 16 000
    automata): one common step of 2e-4 s for both runs, about 2 CPU minutes; or two
    sub-steps, the grid and its reference at 4e-4 s: 0.51% / 0.15% / 0.06% (the common
    step 0.48% / 0.13% / 0.07%), 11 CPU s."""
    err = scattered("inclusion-plane-s", ("mca.d=1.25", f"mca.substeps={substeps}"), dt)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


# -- zones on the sides of the medium: the absorbing exit side, the plane wave's entry side
#: the two zones of inclusion-plane-p-sides, each alone: on the absorbing bottom (exit) and
#: on the top the wave is pushed into (entry); "deep": the exit zone reaching the bottom of
#: the column 600 m deeper
SIDE_ZONES = {"exit": "{x_min = -50.0, x_max = 50.0, z_min = -600.0, z_max = -450.0}",
              "entry": "{x_min = -50.0, x_max = 50.0, z_min = -150.0, z_max = 0.0}",
              "deep": "{x_min = -50.0, x_max = 50.0, z_min = -1200.0, z_max = -450.0}"}


def _sides(zone=None, depth=600.0, extra=()):
    over = (f"medium.depth={depth}",) + ((f"medium.zones=[{SIDE_ZONES[zone]}]", *extra) if zone else ())
    names, trace = _traces("inclusion-plane-p-sides" + ("" if zone else "-grid"), over)[:2]
    return names, trace


#: the side zones as touching rectangles: the exit zone as halves touching at x = 0
#: (a shared point on the absorbing bottom), the entry zone as a 10 m strip along the top
#: (two automata: its three outer layers need the zone below it) over the rest, and as two
#: parts touching at x = 10 m
SIDE_SPLITS = {"exit": ("exit", "{x_min = -50.0, x_max = 0.0, z_min = -600.0, z_max = -450.0}, "
                                "{x_min = 0.0, x_max = 50.0, z_min = -600.0, z_max = -450.0}"),
               "entry-strip": ("entry", "{x_min = -50.0, x_max = 50.0, z_min = -10.0, z_max = 0.0}, "
                                        "{x_min = -50.0, x_max = 50.0, z_min = -150.0, z_max = -10.0}"),
               "entry-parts": ("entry", "{x_min = -50.0, x_max = 10.0, z_min = -150.0, z_max = 0.0}, "
                                        "{x_min = 10.0, x_max = 50.0, z_min = -150.0, z_max = 0.0}")}


@pytest.mark.parametrize("split", list(SIDE_SPLITS))
def test_touching_zones_on_the_sides_are_the_one_zone(split):
    """A zone on the absorbing side (its automata in the grid's Cerjan strip, the side's
    dashpots and half masses) or on the side a plane wave enters through (the load on
    its three outer layers, ``surface_load = "extrapolated"``) given as touching
    rectangles (:data:`SIDE_SPLITS`): the traces are the one zone's bit for bit (measured:
    equal). Reuses the one zone's runs of the two side tests below (0.3-0.4 CPU s each)."""
    zone, zones = SIDE_SPLITS[split]
    one = _sides(zone)[1]
    two = _traces("inclusion-plane-p-sides", ("medium.depth=600.0", f"medium.zones=[{zones}]"))[1]
    assert np.abs(one).max() > 0
    assert np.array_equal(one, two), f"largest difference {np.abs(one - two).max():.3g} of {np.abs(one).max():.3g}"


def _norm_l2(names, a, b, ref):
    out = {}
    for line in ("across", "near"):
        sel = np.char.startswith(names, line)
        out[line] = float(np.sqrt(np.sum((a[sel] - b[sel]) ** 2) / np.sum(ref[sel] ** 2)))
    return out


def _reflections(runs, extra):
    """The reflection off the absorbing bottom per receiver line, of the medium without a
    zone and of the one with the zone across the side (``runs``: :func:`_sides` or
    :func:`_grid_sides`): each run minus the same medium 600 m deeper (no reflection in
    the window), over the deeper medium's incident wave without a zone."""
    names, ref = runs(extra=extra)[:2]
    ref_deep = runs(depth=1200.0, extra=extra)[1]
    zone = runs("exit", extra=extra)[1]
    zone_deep = runs("deep", depth=1200.0, extra=extra)[1]
    return _norm_l2(names, ref, ref_deep, ref_deep), _norm_l2(names, zone, zone_deep, ref_deep)


@pytest.mark.parametrize("extra", [(), pytest.param(("mca.d=2.5", "mca.substeps=2"), marks=full_only)],
                         ids=["common-step", "substeps"])
def test_zone_across_an_absorbing_side_reflects_no_more_than_the_grid(extra):
    """A plane P wave (``inclusion-plane-p-sides``: 10 Hz, 5 m, roller sides) leaves through
    the absorbing bottom (dashpots and a 100 m Cerjan strip, 20 grid zones), which a 100 m x
    150 m zone crosses. The reflection is each run minus the same column 600 m deeper,
    whose bottom's reflection reaches no receiver within the 0.6 s (for the zone run, the
    deeper column holds the zone reaching its bottom: the same zone and edges over the
    receivers' window, so the difference is what the side sends back), normalised L2 over
    the 41 receivers 150 m and 30 m above the zone against the deeper grid run. With the
    zone it is no larger than all in grid: measured (AMD EPYC VM) 0.193% / 0.182% against
    the grid's 0.207% / 0.194%.

    What it takes (docs/zones.md): the automata damped as the grid's strip damps, their
    velocities and their pair, mean and contact stresses times the grid's Cerjan factor at
    their sites after each update (velocities alone: 11.7%; the automata's own sponge of the
    same width: 20%), and the side's outer layer of automata with the grid's half-node
    mass under its dashpots (with its whole mass 0.335% / 0.335%, the Lysmer dashpot at
    the layer's centres reflecting at first order in d). With automata of half the pitch
    and two sub-steps (``PARMCA_TEST_FULL=1``): 0.183% / 0.174% (with the grid's whole
    strip factor at every sub-step 0.59% / 0.76%)."""
    r_grid, r_zone = _reflections(_sides, extra)
    assert max(r_grid.values()) < 0.003, f"the grid's own reflection: {r_grid}"
    for line in r_grid:
        assert r_zone[line] <= r_grid[line], f"reflected / incident, zone {r_zone}, grid {r_grid}"


@pytest.mark.parametrize("extra", [(), pytest.param(("mca.d=2.5", "mca.substeps=2"), marks=full_only)],
                         ids=["common-step", "substeps"])
def test_plane_wave_enters_through_a_zone_on_its_side(extra):
    """The plane P wave of ``inclusion-plane-p-sides`` is pushed into the top, which a
    100 m x 150 m zone touches: the grid's side nodes outside it and the zone's automata
    (its three top rows, ``mca.surface_load = "extrapolated"``) carry the traction over
    their own stretches of the side. The scattered field against the same column all in
    grid, 150 m and 270 m below the zone (normalised L2, as the invisible-zone tests), is
    below 1%: measured 0.29% / 0.28%. (With the load on the top row's centres, half an
    automaton below the side, 1.28% / 0.91%: first order in d, 0.65% at d = 2.5 m.) With
    automata of half the pitch and two sub-steps (``PARMCA_TEST_FULL=1``): 0.16% / 0.15%."""
    names, grid = _sides()
    zone = _sides("entry", extra=extra)[1]
    err = _norm_l2(names, zone, grid, grid)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


#: inclusion-plane-p-sides turned on its side: a 600 m x 400 m block, the plane P wave
#: pushed into the left side runs along the absorbing bottom (roller top, absorbing right)
ALONG = ("medium.x_min=-300.0", "medium.x_max=300.0", "medium.depth=400.0", "boundaries.left=free",
         "boundaries.right=absorbing", "boundaries.top=roller", "boundaries.bottom=absorbing",
         'sources=[{kind = "plane_wave", side = "left", component = "normal", magnitude = 1.0e6, '
         'time_function = "ricker", frequency = 10.0}]',
         'receiver_lines=[{name = "behind", x_start = 150.0, x_end = 150.0, z_start = -400.0, z_end = 0.0, '
         'count = 41}, {name = "above", x_start = -200.0, x_end = 200.0, z_start = -200.0, z_end = -200.0, '
         'count = 41}]', "time.duration=0.35")


@pytest.mark.parametrize("extra", [(), ("mca.d=2.5", "mca.substeps=2")], ids=["common-step", "substeps"])
def test_wave_along_an_absorbing_side_meets_one_strip(extra):
    """The plane P wave runs along the absorbing bottom (its 100 m strip damping the
    wave's lower part as it goes), which a 100 m x 150 m zone crosses. The scattered field
    against the same block all in grid, on the 41 receivers of a vertical line 100 m past
    the zone (from the bottom to the top) and a horizontal one 50 m above it (normalised
    L2), is below 0.3%: measured 0.071% / 0.069%, less than the zone scatters with a free
    bottom (0.17%). With the automata's own sponge of the same width beside the grid's
    strip (a zone's automata taking the side's pure-automata absorber) it is 4.2% / 7.1%:
    two absorbers of different strength side by side scatter the wave between them.

    With automata of half the pitch and two sub-steps (the grid at its own step, as its
    reference): 0.130% / 0.097%, the automata's strip factor being that of one sub-step
    (the grid's per step to the power 1/2, as the grid's sub-stepped nodes take it); with
    the grid's whole factor at every sub-step, 2.0% / 1.9%."""
    names, grid = _traces("inclusion-plane-p-sides-grid", ALONG)[:2]
    zone = _traces("inclusion-plane-p-sides", ALONG + (
        "medium.zones=[{x_min = -50.0, x_max = 50.0, z_min = -400.0, z_max = -250.0}]",) + extra)[1]
    err = line_misfits(names, zone, grid, ("behind", "above"))
    assert max(err.values()) < 0.003, f"scattered field / incident, per receiver line: {err}"


# -- grid zones inside automata on an absorbing side: the mirror of the three tests above
#: the column of inclusion-plane-p-sides in automata (the entry zone left out), at the
#: grid zone's step (the grid's stable step at 5 m is 8.3e-4 s, the automata's 9.0e-4 s)
GRID_IN_MCA = ("medium.regions=['mca', 'grid']", "time.dt=0.0008")
MCA_ALONE = ("medium.regions=['mca']", "medium.stacking=x", "medium.zones=[]", "time.dt=0.0008")


def _grid_sides(zone=None, depth=600.0, extra=()):
    over = (f"medium.depth={depth}",) + (GRID_IN_MCA + (f"medium.zones=[{SIDE_ZONES[zone]}]",) if zone
                                         else MCA_ALONE) + tuple(extra)
    return _traces("inclusion-plane-p-sides", over)[:2]


@pytest.mark.parametrize("extra", [(), pytest.param(("mca.d=2.5", "time.dt=0.0004"), marks=full_only)],
                         ids=["equal-pitch", "half-pitch"])
def test_grid_zone_across_an_absorbing_side_reflects_as_the_automata(extra):
    """The mirror of :func:`test_zone_across_an_absorbing_side_reflects_no_more_than_the_grid`:
    the column in automata of 5 m, its absorbing bottom (the automata's strip, the grid's
    Cerjan strip of 20 automata, and the outer layer's dashpots and half masses) crossed
    by the 100 m x 150 m zone given to a grid of 5 m, which takes the automata's strip at
    its nodes and zone centres and the side's dashpots on its stretch
    (:attr:`parmca.grid.GridSpec.strip_frame`). The reflection, each run minus the same
    column 600 m deeper (the zone reaching its bottom), normalised L2 over the receivers
    150 m and 30 m above the zone against the deeper automata run: measured 0.154% /
    0.145% with the grid zone against the automata's 0.147% / 0.136%, asserted within
    1.25 times the automata's (the grid's discretisation in the strip adds 5-6%). Without
    the strip in the grid zone it is 2.4% / 2.8%, without its dashpots 3.3% / 3.9%. About
    5 CPU s.

    With automata of half the grid's pitch (``PARMCA_TEST_FULL=1``, 4e-4 s, about 28 CPU
    s) the automata's strip (40 automata of 2.5 m) reflects 1e-6 and the grid zone
    0.013% / 0.016%, asserted below 0.05%; with the grid's own strip along its bottom (10
    grid zones of 5 m, another profile beside the automata's) it was 1.39% / 1.42%."""
    r_mca, r_zone = _reflections(_grid_sides, extra)
    assert max(r_mca.values()) < 0.003, f"the automata's own reflection: {r_mca}"
    for line in r_mca:
        bound = 1.25 * r_mca[line] if not extra else 5e-4
        assert r_zone[line] <= bound, f"reflected / incident, grid zone {r_zone}, automata {r_mca}"


def test_plane_wave_enters_through_a_grid_zone_on_its_side():
    """The mirror of :func:`test_plane_wave_enters_through_a_zone_on_its_side`: the plane P
    wave pushed into the top of the column in automata, which the 100 m x 150 m zone given
    to a grid touches; the grid's side nodes carry the traction over its stretch, the
    automata's three top rows (``surface_load = "extrapolated"``) over the rest. Against
    the same column all in automata (the reference of the test above), 150 m and 270 m
    below the zone: below 1%, measured 0.284% / 0.279% (the automata zone in the grid:
    0.29% / 0.28%); with the automata's load on their top row's centres, half an automaton
    below the side, 1.27% / 0.90% (the automata zone's 1.28% / 0.91%). With a second grid
    zone on the top, in its corner with the roller right side (x [100, 200] m, 100 m
    deep), 0.36% / 0.34%. About 1 CPU s."""
    names, mca = _grid_sides()
    zone = _grid_sides("entry")[1]
    err = _norm_l2(names, zone, mca, mca)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


def _energy_and_traces(over):
    """The traces of a run and its total energy (J/m) every snapshot interval."""
    case = load_case("inclusion-plane-p-sides", over)
    model = Model(case, MPI.COMM_SELF)
    st = Stepper(model, progress_interval=1e9)
    energy = []
    st.write_snapshot = lambda: energy.append((st.step * st.dt, sum(model.energy_terms().values())))
    st.run()
    return np.array(case.receiver_points()[0]), st.trace.copy(), np.array(energy)


#: a grid zone across the absorbing bottom of the ALONG block (its vertical edges run
#: into the strip) and one inside the strip 10 m above it, in automata
GRID_ALONG = ALONG + ("time.dt=0.0008", "output.snapshot_interval=0.008")
GRID_ALONG_ZONES = ("medium.zones=[{x_min = -50.0, x_max = 50.0, z_min = -400.0, z_max = -250.0}, "
                    "{x_min = -200.0, x_max = -150.0, z_min = -390.0, z_max = -330.0}]",)


def test_wave_along_an_absorbing_side_past_grid_zones_in_its_strip():
    """The plane P wave of :data:`ALONG` runs along the absorbing bottom of automata past two
    grid zones: one across the side (its vertical edges run into the strip, their contacts
    and nodes damped by the one profile) and one inside the strip 10 m above the side.
    Against the same block all in automata, on the receivers of
    :func:`test_wave_along_an_absorbing_side_meets_one_strip`: measured 0.072% / 0.077%
    (the across zone alone 0.069% / 0.068%; the automata zone inside the grid 0.071% /
    0.069%), asserted below 0.3%; with the grid zones undamped 4.1% / 5.4%.

    The strip and the dashpots only take energy: once the source has stopped (the
    Ricker's 1.2 / f after its peak, 0.24 s) the total energy of both runs falls at every
    snapshot (8 ms), by 2.9% of its peak or more each time; and from the peak on the zone
    run's is within 0.5% of the all-automata run's (measured 0.22%; undamped grid zones
    1.4%). About 1 CPU s."""
    names, ref, e_ref = _energy_and_traces(GRID_ALONG + MCA_ALONE[:3])
    _, got, e_got = _energy_and_traces(GRID_ALONG + GRID_IN_MCA[:1] + GRID_ALONG_ZONES)
    err = line_misfits(names, got, ref, ("behind", "above"))
    assert max(err.values()) < 0.003, f"scattered field / incident, per receiver line: {err}"
    assert np.array_equal(e_got[:, 0], e_ref[:, 0])
    late = e_got[:, 0] >= 0.25 - 1e-9
    assert late.sum() >= 10
    for e in (e_got, e_ref):
        assert np.all(np.diff(e[late, 1]) < 0), f"energy after the source: {e[late, 1]}"
    peak = np.argmax(e_ref[:, 1])
    rel = np.abs(e_got[peak:, 1] / e_ref[peak:, 1] - 1.0)
    assert rel.max() < 0.005, f"energy, grid zones against all automata: {rel.max():.2e}"


# -- a closed block with a zone: momentum and the patch test ---------------------------
BLOCK = ("medium.x_min=-100.0", "medium.x_max=100.0", "medium.depth=200.0", "boundaries.left=free",
         "boundaries.right=free", "boundaries.bottom=free", "boundaries.top=free", "sources=[]",
         "receiver_lines=[]", "grid.dx=5.0", "time.duration=0.1")
ZONES = {"inside": ("medium.zones=[{x_min = -50.0, x_max = 40.0, z_min = -150.0, z_max = -60.0}]",),
         "at-surface": ("medium.zones=[{x_min = -50.0, x_max = 40.0, z_min = -100.0, z_max = 0.0}]",),
         # one inside, one at the surface, one grid zone apart, of different materials
         "two": ("medium.zones=[{x_min = -50.0, x_max = -5.0, z_min = -150.0, z_max = -60.0}, "
                 "{x_min = 0.0, x_max = 40.0, z_min = -100.0, z_max = 0.0}]",
                 "materials.soft={rho = 2000.0, vp = 2000.0, vs = 1000.0}",
                 "inclusions=[{shape = 'rectangle', x_min = 0.0, x_max = 40.0, z_min = -100.0, z_max = 0.0, "
                 "material = 'soft'}]"),
         # the same four grid zones apart: with sub-steps their node rings stay apart, and
         # the node column halfway between them is the boundary of both
         "two-apart": ("medium.zones=[{x_min = -50.0, x_max = -20.0, z_min = -150.0, z_max = -60.0}, "
                       "{x_min = 0.0, x_max = 40.0, z_min = -100.0, z_max = 0.0}]",
                       "materials.soft={rho = 2000.0, vp = 2000.0, vs = 1000.0}",
                       "inclusions=[{shape = 'rectangle', x_min = 0.0, x_max = 40.0, z_min = -100.0, "
                       "z_max = 0.0, material = 'soft'}]"),
         # one L-shaped body of two rectangles sharing 40 m of an edge (a re-entrant corner
         # at (-10, -110) m); the same with the lower one of another material
         "L": ("medium.zones=[{x_min = -50.0, x_max = 40.0, z_min = -110.0, z_max = -60.0}, "
               "{x_min = -50.0, x_max = -10.0, z_min = -150.0, z_max = -110.0}]",),
         "L-two": ("medium.zones=[{x_min = -50.0, x_max = 40.0, z_min = -110.0, z_max = -60.0}, "
                   "{x_min = -50.0, x_max = -10.0, z_min = -150.0, z_max = -110.0}]",
                   "materials.soft={rho = 2000.0, vp = 2000.0, vs = 1000.0}",
                   "inclusions=[{shape = 'rectangle', x_min = -50.0, x_max = -10.0, z_min = -150.0, "
                   "z_max = -110.0, material = 'soft'}]"),
         # two rectangles meeting at one corner point, (-5, -105) m: two bodies
         "corner": ("medium.zones=[{x_min = -50.0, x_max = -5.0, z_min = -150.0, z_max = -105.0}, "
                    "{x_min = -5.0, x_max = 40.0, z_min = -105.0, z_max = -60.0}]",),
         # "inside" as two halves touching along their whole edge x = -5 m
         "halves": ("medium.zones=[{x_min = -50.0, x_max = -5.0, z_min = -150.0, z_max = -60.0}, "
                    "{x_min = -5.0, x_max = 40.0, z_min = -150.0, z_max = -60.0}]",),
         # "at-surface" as its two halves, touching along x = -5 m up to the free surface
         "at-surface-halves": ("medium.zones=[{x_min = -50.0, x_max = -5.0, z_min = -100.0, z_max = 0.0}, "
                               "{x_min = -5.0, x_max = 40.0, z_min = -100.0, z_max = 0.0}]",),
         # grid zones inside automata: the automata-zone rectangle, and two of different
         # materials one grid zone apart (one grid over their bounding box, void between them)
         "grid-inside": ('medium.regions=["mca", "grid"]',
                         "medium.zones=[{x_min = -50.0, x_max = 40.0, z_min = -150.0, z_max = -60.0}]"),
         "grid-two": ('medium.regions=["mca", "grid"]',
                      "medium.zones=[{x_min = -50.0, x_max = -5.0, z_min = -150.0, z_max = -60.0}, "
                      "{x_min = 0.0, x_max = 40.0, z_min = -100.0, z_max = -20.0}]",
                      "materials.soft={rho = 2000.0, vp = 2000.0, vs = 1000.0}",
                      "inclusions=[{shape = 'rectangle', x_min = 0.0, x_max = 40.0, z_min = -100.0, z_max = -20.0, "
                      "material = 'soft'}]"),
         # touching grid zones inside automata, one grid body: the L of "L" (re-entrant
         # corner of the grid at (-10, -110) m); the same with the lower one of another
         # material; two grid rectangles meeting at a corner point (-5, -105) m; and
         # "grid-inside" as two halves touching along x = -5 m
         "grid-L": ('medium.regions=["mca", "grid"]',
                    "medium.zones=[{x_min = -50.0, x_max = 40.0, z_min = -110.0, z_max = -60.0}, "
                    "{x_min = -50.0, x_max = -10.0, z_min = -150.0, z_max = -110.0}]"),
         "grid-L-two": ('medium.regions=["mca", "grid"]',
                        "medium.zones=[{x_min = -50.0, x_max = 40.0, z_min = -110.0, z_max = -60.0}, "
                        "{x_min = -50.0, x_max = -10.0, z_min = -150.0, z_max = -110.0}]",
                        "materials.soft={rho = 2000.0, vp = 2000.0, vs = 1000.0}",
                        "inclusions=[{shape = 'rectangle', x_min = -50.0, x_max = -10.0, z_min = -150.0, "
                        "z_max = -110.0, material = 'soft'}]"),
         "grid-corner-point": ('medium.regions=["mca", "grid"]',
                         "medium.zones=[{x_min = -50.0, x_max = -5.0, z_min = -150.0, z_max = -105.0}, "
                         "{x_min = -5.0, x_max = 40.0, z_min = -105.0, z_max = -60.0}]"),
         # an L of grid zones at the free surface, its notch open to it (re-entrant corner
         # at (-10, -50) m; the first zone's right edge meets the surface at (-10, 0) m)
         "grid-L-at-surface": ('medium.regions=["mca", "grid"]',
                               "medium.zones=[{x_min = -50.0, x_max = -10.0, z_min = -90.0, z_max = 0.0}, "
                               "{x_min = -10.0, x_max = 40.0, z_min = -90.0, z_max = -50.0}]"),
         "grid-halves": ('medium.regions=["mca", "grid"]',
                         "medium.zones=[{x_min = -50.0, x_max = -5.0, z_min = -150.0, z_max = -60.0}, "
                         "{x_min = -5.0, x_max = 40.0, z_min = -150.0, z_max = -60.0}]"),
         # grid zones on the sides of the medium: at the free surface; one at the surface
         # and a softer one on the right side (one grid over their bounding box, which
         # touches the top and the right side); one in the bottom right corner of the medium
         "grid-at-surface": ('medium.regions=["mca", "grid"]',
                             "medium.zones=[{x_min = -50.0, x_max = 40.0, z_min = -100.0, z_max = 0.0}]"),
         "grid-sides": ('medium.regions=["mca", "grid"]',
                        "medium.zones=[{x_min = -50.0, x_max = -5.0, z_min = -60.0, z_max = 0.0}, "
                        "{x_min = 0.0, x_max = 100.0, z_min = -150.0, z_max = -90.0}]",
                        "materials.soft={rho = 2000.0, vp = 2000.0, vs = 1000.0}",
                        "inclusions=[{shape = 'rectangle', x_min = 0.0, x_max = 100.0, z_min = -150.0, "
                        "z_max = -90.0, material = 'soft'}]"),
         # a near-surface layer across the block (one matching edge, z = -30 m, from the
         # free left side to the free right one) and a zone under it: the zone engine
         "surface-layer": ("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -30.0, z_max = 0.0}, "
                           "{x_min = -50.0, x_max = 40.0, z_min = -150.0, z_max = -60.0}]",),
         "grid-surface-layer": ('medium.regions=["mca", "grid"]',
                                "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -30.0, z_max = 0.0}, "
                                "{x_min = -50.0, x_max = 40.0, z_min = -150.0, z_max = -60.0}]"),
         # the layer of "surface-layer" with a zone hanging from it (touching it along
         # x [-50, 40] m at z = -30 m): one T-shaped body across the block
         "surface-body": ("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -30.0, z_max = 0.0}, "
                          "{x_min = -50.0, x_max = 40.0, z_min = -90.0, z_max = -30.0}]",),
         "grid-surface-body": ('medium.regions=["mca", "grid"]',
                               "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -30.0, z_max = 0.0}, "
                               "{x_min = -50.0, x_max = 40.0, z_min = -90.0, z_max = -30.0}]"),
         "grid-corner": ('medium.regions=["mca", "grid"]',
                         "medium.zones=[{x_min = 50.0, x_max = 100.0, z_min = -200.0, z_max = -150.0}]"),
         # a grid layer across the block (two matching edges, from the free left side to the
         # free right one)
         "grid-layer": ('medium.regions=["mca", "grid"]',
                        "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -120.0, z_max = -80.0}]"),
         # one in the bottom left corner of fixed left and bottom sides, one at the surface
         "grid-fixed": ('medium.regions=["mca", "grid"]', "boundaries.left=fixed", "boundaries.bottom=fixed",
                        "medium.zones=[{x_min = -100.0, x_max = -40.0, z_min = -200.0, z_max = -120.0}, "
                        "{x_min = 0.0, x_max = 50.0, z_min = -60.0, z_max = 0.0}]"),
         # on the left side, free or roller (patch test)
         "grid-left": ('medium.regions=["mca", "grid"]',
                       "medium.zones=[{x_min = -100.0, x_max = -40.0, z_min = -150.0, z_max = -60.0}]"),
         "grid-left-roller": ('medium.regions=["mca", "grid"]', "boundaries.left=roller",
                              "medium.zones=[{x_min = -100.0, x_max = -40.0, z_min = -150.0, z_max = -60.0}]")}


def _block(zone, d, mass="lumped", kinematics="large", substeps=1):
    case = load_case("inclusion-plane-p", BLOCK + ZONES[zone] + (f"mca.d={d}", f"grid.mass={mass}",
                                                                f"grid.kinematics={kinematics}",
                                                                f"mca.substeps={substeps}"))
    return Model(case, MPI.COMM_SELF)


@pytest.mark.parametrize("zone, d, mass, substeps, kinematics", [
    ("inside", 5.0, "lumped", 1, "large"), ("at-surface", 2.5, "lumped", 1, "large"),
    ("inside", 5.0, "corrected", 1, "large"), ("two", 2.5, "lumped", 1, "large"),
    ("inside", 2.5, "lumped", 2, "large"), ("at-surface", 1.25, "lumped", 4, "large"),
    ("two", 2.5, "lumped", 2, "large"), ("two-apart", 2.5, "lumped", 2, "large"),
    ("two-apart", 2.5, "lumped", 2, "small"), ("grid-inside", 5.0, "lumped", 1, "large"),
    ("grid-two", 2.5, "lumped", 1, "large"), ("L-two", 5.0, "lumped", 1, "large"),
    ("L-two", 2.5, "lumped", 2, "large"), ("corner", 2.5, "lumped", 1, "large"),
    ("grid-at-surface", 5.0, "lumped", 1, "large"), ("grid-sides", 2.5, "lumped", 1, "large"),
    ("grid-corner", 5.0, "corrected", 1, "large"), ("grid-layer", 5.0, "lumped", 1, "large"),
    ("grid-L-two", 5.0, "lumped", 1, "large"), ("grid-corner-point", 2.5, "lumped", 1, "large"),
    ("grid-L-at-surface", 2.5, "lumped", 1, "large"), ("surface-layer", 5.0, "lumped", 1, "large"),
    ("grid-surface-layer", 5.0, "lumped", 1, "large"), ("surface-body", 2.5, "lumped", 1, "large"),
    ("grid-surface-body", 2.5, "lumped", 1, "large"), ("surface-body", 2.5, "lumped", 2, "large"),
    ("grid-inside", 2.5, "lumped", 2, "large"), ("grid-two", 2.5, "lumped", 2, "large")])
def test_momentum_is_conserved_to_round_off(zone, d, mass, substeps, kinematics):
    """Random velocities on every material node and automaton of a closed block (free
    sides) with a zone inside it or at its surface, corners included, or with two zones
    of different materials one grid zone apart (one inside, one at the surface; the grid
    column between them touches the contacts of both): the total momentum stays what it
    was to round-off over 120+ steps.

    Also with sub-steps (automata of half or a quarter of the pitch, 2 or 4 per grid
    step): the sub-stepped node ring of each zone meets the rest of the grid through its
    boundary ring, which takes every zone's impulse at that zone's own sub-step; two
    zones one grid zone apart share one sub-stepped rectangle, four apart each has its
    own, with one boundary node column between them; also on the grid's small-strain
    path (no node moves). Without the boundary's impulses at the later sub-steps the
    change is some 1% of the scale.

    The same for a grid zone inside automata, and two of different materials one grid
    zone apart (the automata column between them has contacts on both sides; measured
    7e-16 and 1.4e-16 of the scale; one common step).

    And for touching zones: an L-shaped body of two rectangles of different materials
    (pairs across the shared stretch, the re-entrant corner's grid node taking contacts of
    both edges), with one common step and with two sub-steps (the two zones' node
    rectangles overlap and are merged), and two rectangles meeting at a corner point
    (measured 2e-17, 4e-17 and 3e-17 of the scale).

    And for grid zones on the sides of the medium (free sides): one at the free surface,
    one at the surface with a softer one on the right side (d = dx / 2), one in the
    bottom right corner of the medium with the grid's corrected mass; the grid's nodes on
    the medium's sides take its own free boundary, the automata beside a matching edge
    that meets a side are free-surface corrected as their row: measured 6e-16, 5e-17 and
    3e-15 of the scale; a grid layer across the block, from the free left side to the
    free right one: 2e-15).

    And for touching grid zones inside automata, one grid body: an L of two grid zones of
    different materials (the grid's node at its re-entrant corner touching automata on
    two sides, the automaton in the notch with contacts on two sides; the shared
    stretch's nodes interior nodes of the one grid), and two grid zones meeting at a
    corner point, d = dx / 2, and an L at the free surface, its notch open to it
    (measured 8e-16, 2e-16 and 6e-16 of the scale).

    And for a zone that spans the block with one matching edge beside another zone (a
    near-surface layer from the free left side to the free right one, its matching edge
    meeting both, and a zone under it: the zone engine), of automata in the grid and of
    grid in automata (measured 3e-17 and 5e-17 of the scale); and the layer with a zone
    hanging from it, one T-shaped body across the block (d = dx / 2, automata and grid:
    measured 3e-17 and 2e-16 of the scale; the automata with two sub-steps, their
    sub-stepped node rectangles merged into one across the block: 5e-17).

    And grid zones inside automata with two sub-steps (d = dx / 2), one zone and two one
    grid zone apart: each zone's two node rings along its edges take the sub-steps, the
    ring inside them is their boundary, the rest of the zone takes the whole step
    (measured 2.7e-16 and 4.7e-16 of the scale)."""
    dp, scale, steps = momentum_change(_block(zone, d, mass, kinematics, substeps=substeps))
    assert steps >= 120
    assert np.all(np.abs(dp) < 1e-12 * scale), f"momentum change {dp} of scale {scale:.3g}"


@pytest.mark.parametrize("zone, d, substeps, mass", [("inside", 5.0, 1, "lumped"), ("inside", 2.5, 2, "lumped"),
                                                     ("at-surface", 2.5, 1, "corrected"),
                                                     ("grid-inside", 2.5, 1, "lumped")],
                         ids=["common-step", "substeps", "at-surface-corrected-mass", "grid-zone"])
def test_two_halves_keep_the_one_rectangles_state(zone, d, substeps, mass):
    """The closed block's zone (``inside``) and the same rectangle as two halves touching
    along their whole edge x = -5 m, random velocities (the same draws: the same nodes and
    automata in the same order), 120+ steps, also with two sub-steps, and for the zone at
    the free surface with the grid's corrected mass (the shared edge reaching the
    surface, its surface automata free-surface corrected as one row): every node's and
    automaton's position and velocity, and the automata's spins, are the same bit for
    bit (measured: equal). A pair missing across the shared edge, a contact left on it
    or a node of it not in the hole changes them at once.

    Also a grid zone inside automata (``grid-inside``) as two touching grid halves, one
    grid body (d = dx / 2): the nodes on the shared edge are interior nodes of the one
    grid, no contact is made there."""
    out = []
    for name in (zone, {"inside": "halves", "at-surface": "at-surface-halves", "grid-inside": "grid-halves"}[zone]):
        model = _block(name, d, mass=mass, substeps=substeps)
        momentum_change(model)
        g, a = model.solvers["grid"], model.solvers["mca"]
        o = g.owned_node_slice
        out.append([np.array(g.node_position)[o], np.array(g.node_velocity)[o], a.position[:a.n_own].copy(),
                    a.velocity[:a.n_own].copy(), a.omega[:a.n_own].copy()])
    assert np.abs(out[0][3]).max() > 0
    for name, one, two in zip(("node positions", "node velocities", "automata positions", "automata velocities",
                               "automata spins"), *out):
        assert np.array_equal(one, two), f"{name} differ: {np.abs(one - two).max():.3g}"


def test_grid_zone_substeps_are_stable_and_keep_energy_and_momentum():
    """:func:`test_substeps_are_stable_and_keep_energy_and_momentum` for grid zones inside
    automata: two grid zones of different materials one grid zone apart (``grid-two``),
    automata of half the pitch with two sub-steps, random velocities, no hourglass
    viscosity, 3000 grid steps (about 4.5 CPU s). The energy stays within 5% of its value
    after 100 steps: measured 0.28% (one zone, ``grid-inside``: 0.38%); over 12000 steps by
    hand 0.32%, no growth (with the grid's rings left at the whole step the energy grows
    97-fold). Momentum: 1.7e-15 of ``sum m |v|``."""
    case = load_case("inclusion-plane-p", BLOCK + ZONES["grid-two"] + (
        "mca.d=2.5", "mca.substeps=2", "grid.hourglass=0.0", "time.duration=3.0"))
    dev, dp = _energy_drift(case, substeps=2, grid_substeps=2)
    assert dev < 0.05, f"energy deviates by {dev:.3%} over 3000 steps"
    assert dp < 1e-12, f"momentum changes by {dp:.3g} of sum m|v|"


def test_substeps_are_stable_and_keep_energy_and_momentum():
    """Two zones four grid zones apart (one inside, one softer at the surface), automata of
    half the pitch with two sub-steps, random velocities on every node and automaton, no
    damping at all (hourglass viscosity 0), 3000 grid steps: the protocol of the straight
    lines' test (tests/physics/test_coupling_conservation.py), since a multi-time-step
    scheme can be weakly unstable where the coarse step resonates with fast modes.

    Reference: energy and momentum conservation. The energy (grid kinetic + strain,
    automata kinetic + rotational + stored, contacts) stays within 5% of its value after
    100 steps: measured 1.0% (one zone inside: 1.1%; at the surface with 4 sub-steps:
    0.9%; the common step 3.4%, the fluctuation of the energy measure for a field at the
    highest frequencies). Over 24000 steps by hand the largest deviation per eighth stays
    at 1.0-1.4% (the zone inside, 2 sub-steps; at the surface with 4 the same over 48000
    steps), no growth. Momentum: 1.5e-16 of ``sum m |v|``."""
    case = load_case("inclusion-plane-p", BLOCK + ZONES["two-apart"] + (
        "mca.d=2.5", "mca.substeps=2", "grid.hourglass=0.0", "time.duration=3.0"))
    # finite energy terms checked inside: the hole's void zones store nothing
    dev, dp = _energy_drift(case, substeps=2)
    assert dev < 0.05, f"energy deviates by {dev:.3%} over 3000 steps"
    assert dp < 1e-12, f"momentum changes by {dp:.3g} of sum m|v|"


def _energy_drift(case, substeps=None, grid_substeps=None, **kw):
    """Random velocities on every node and automaton of ``case``, then the largest energy
    deviation and the momentum change of :func:`energy_and_momentum_drift` (its ``kw``),
    the model's (and the grid's) sub-steps checked first where given."""
    model = Model(case, MPI.COMM_SELF)
    assert substeps is None or model.substeps == substeps
    assert grid_substeps is None or model.solvers["grid"].substeps == grid_substeps
    randomise_velocities(model)
    model.track_energy(True)
    model.track_energy = lambda on: None  # the stepper would evaluate it at snapshots only
    return energy_and_momentum_drift(model, Stepper(model, progress_interval=1e9), **kw)


def _assert_energy_kept(case):
    """Random velocities, no damping: the energy over 1000 steps (after 100) within 5%."""
    dev, _ = _energy_drift(case, steps=1000)
    assert dev < 0.05, f"energy deviates by {dev:.3%} over 1000 steps"


def test_grid_zones_on_fixed_sides_keep_the_energy():
    """Grid zones inside automata on fixed sides (one in the corner of a fixed left and a
    fixed bottom side, one at the free surface), random velocities on every node and
    automaton, no damping (hourglass viscosity 0), 1000 steps after 100: a fixed side
    does no work, so the energy (grid kinetic + strain, automata kinetic + rotational +
    stored, contacts) stays what it was, within the fluctuation of the energy measure for
    a field at the highest frequencies (:func:`test_substeps_are_stable_and_keep_energy_and_momentum`:
    5%). Measured 1.8% over 3000 steps (free sides: 1.4%; the automata zone's common step
    3.4%), no growth. The fixed sides take momentum (their reactions), so it is not
    checked here; the patch test cannot be either (the grid holds its side's nodes, the
    automata their outer layer's centres half a cell in: no uniform strain rate meets
    both)."""
    case = load_case("inclusion-plane-p", BLOCK + ZONES["grid-fixed"] + ("mca.d=5.0", "grid.hourglass=0.0",
                                                                       "time.duration=3.0"))
    _assert_energy_kept(case)


@pytest.mark.parametrize("zone", ["surface-layer", "grid-surface-body"])
def test_spanning_zones_between_fixed_sides_keep_the_energy(zone):
    """A zone with one matching edge across the block beside another zone
    (``surface-layer``), and a grid body across it (``grid-surface-body``, a grid layer
    with a grid zone hanging from it, in automata), their matching edges meeting a fixed
    left and a fixed right side: random velocities, no damping, 1000 steps after 100, the
    energy within the 5% of :func:`test_grid_zones_on_fixed_sides_keep_the_energy`
    (measured 2.4% and 1.2%; with free sides 2.6% and 1.5%): the fixed sides do no work
    where a matching edge meets them."""
    case = load_case("inclusion-plane-p", BLOCK + ZONES[zone] + ("boundaries.left=fixed", "boundaries.right=fixed",
                                                               "mca.d=5.0", "grid.hourglass=0.0", "time.duration=3.0"))
    _assert_energy_kept(case)


def _block_material(rho=2500.0, vp=3000.0, vs=1732.0508):
    """``(rho, vp, kappa)`` of the block's material, ``kappa = lambda / (lambda + 2 G)``
    the strain across a free side that leaves it unloaded under a strain along it."""
    G = rho * vs ** 2
    lam = rho * vp ** 2 - 2 * G
    return rho, vp, lam / (lam + 2 * G)


def _uniform_strain_rate_steps(model, L, steps=3):
    """Give both regions the velocity field ``v = L x`` (the grid's hole at rest, no spins)
    and take ``steps`` steps; returns the grid's initial node positions, the stepper, the
    grid's and the automata's initial velocities and the automata's initial positions."""
    g, a = model.solvers["grid"], model.solvers["mca"]
    x = np.asarray(g.node_position).copy()
    v = x @ L.T
    v[g.hole_nodes] = 0.0
    g.node_velocity[...] = v
    a.velocity[:] = a.position @ L.T
    a.omega[:] = 0.0
    a.exchange_ghosts()
    v0_grid, v0_mca, x_mca = np.array(g.node_velocity), np.array(a.velocity), np.array(a.position)
    st = Stepper(model, progress_interval=1e9)
    for _ in range(steps):
        st.advance()
    return x, st, v0_grid, v0_mca, x_mca


@pytest.mark.parametrize("zone, d", [("inside", 5.0), ("inside", 2.5), ("grid-inside", 5.0), ("grid-inside", 2.5),
                                     ("L", 5.0), ("L", 2.5), ("corner", 5.0), ("grid-L", 5.0), ("grid-L", 2.5),
                                     ("grid-corner-point", 5.0)],
                         ids=["equal-size", "half-pitch", "grid-zone-equal-size", "grid-zone-half-pitch",
                              "L-equal-size", "L-half-pitch", "corner-point", "grid-L-equal-size",
                              "grid-L-half-pitch", "grid-corner-point"])
def test_patch_test_across_edges_and_corners(zone, d):
    """A uniform strain rate ``v = L x`` (symmetric L, no spin) given to every node and
    automaton stays uniform once the stresses have built up (three steps): no node and
    no automaton away from the block's free sides accelerates, the zone's edges and its
    four corners included.

    Scale: the velocity change one unbalanced contact would give an automaton in a step
    (its traction over the automaton's mass), 7.5e-4 m/s here. Floor: the automata's pair
    geometry comes from positions about 100 m from the origin, whose round-off (eps
    |x|, 2e-14 m) is 1e-8 of the step's displacement; measured 2e-8 (grid nodes) and 6e-8
    (automata) of the scale. The grid takes the small-strain path: the Lagrangian update's
    geometric terms (of the order of the strain, 5e-7) are not what this test is about.
    Bound 1e-6: a contact missing at a corner, or one weight wrong, gives order 1.

    A grid zone inside automata (the same rectangle): its corners are convex for the grid
    (a corner node collects the half segments of two edges' contacts) and concave for the
    automata (the automaton diagonal to a grid corner keeps its four pairs; its two
    neighbours have one contact each), parmca/coupling/zone.py. Measured 3e-8 / 9e-9
    (grid nodes, at the corners among them) and 6e-8 / 7e-8 (automata) of the scale.

    Touching automata zones: an L-shaped body (``L``), whose re-entrant corner at
    (-10, -110) m is that same corner geometry (convex for the grid, concave for the
    automata) and whose shared stretch is pairs; measured 3e-8 / 9e-9 at the grid's
    nodes, the largest at the re-entrant corner's node itself (d = 5 m), and 5e-8 / 6e-8
    at the automata; swapping the weights of one contact beside that corner gives 1.3.
    Two rectangles meeting at a corner point (``corner``: the node there collects the
    half segments of four edges): 2e-8 (grid; 3e-10 at that node) and 5e-8 (automata).

    Touching grid zones inside automata, one grid body (``grid-L``, the L's rectangles
    given to the grid): its re-entrant corner at (-10, -110) m is concave for the grid
    (the node there touches three material zones and automata on two sides, and gets the
    contacts of both edges' faces) and convex for the automata (the automaton in the
    notch has contacts on two sides, its other two slots pairs); the nodes on the shared
    stretch are interior nodes. Measured 3e-8 / 1e-8 at the grid's nodes (6e-9 / 2e-9 at
    the re-entrant node) and 6e-8 / 7e-8 at the automata; with the weights of one of the
    notch automaton's contacts moved to the far side of its grid zone 0.37 (grid) and 0.51
    (automata). Two grid zones meeting at a corner point (``grid-corner-point``: the node
    there between two material zones diagonal to each other, the two automata beside it
    with two contacts each): 3e-8 (grid; 5e-10 at that node) and 6e-8 (automata)."""
    model = _block(zone, d, kinematics="small")
    g, a = model.solvers["grid"], model.solvers["mca"]
    L = np.array([[2.0e-4, 0.7e-4], [0.7e-4, -1.1e-4]])
    x, st, v0_grid, v0_mca, x_mca = _uniform_strain_rate_steps(model, L)
    dx = model.case.grid.dx
    m = model.case.medium
    away = lambda p: ((p[..., 0] > m.x_min + 4 * dx) & (p[..., 0] < m.x_max - 4 * dx)  # noqa: E731
                      & (p[..., 1] > -m.depth + 4 * dx) & (p[..., 1] < -4 * dx))
    o = g.owned_node_slice
    sel = away(x[o]) & ~g.hole_nodes[o]
    dv_grid = np.abs(np.asarray(g.node_velocity)[o] - v0_grid[o])[sel]
    dv_mca = np.abs(np.asarray(a.velocity) - v0_mca)[away(x_mca)]
    rho, vp = 2500.0, 3000.0
    stress = rho * vp ** 2 * np.abs(L).max() * 3 * st.dt
    scale = stress * d / (rho * d * d) * st.dt
    if zone.startswith("grid"):
        # the automata fill the block: those four grid zones or more from its free sides
        # (the zone's edges and corners among them); every material node of the grid: the
        # zone's 19 x 19, the L's bar 19 x 11 and leg 9 x 8 below the shared row, the two
        # corner-point zones' 10 x 10 each but the point
        nodes = {"grid-inside": 19 * 19, "grid-L": 19 * 11 + 9 * 8, "grid-corner-point": 2 * 10 * 10 - 1}[zone]
        assert len(dv_mca) > 0.5 * len(x_mca) and dv_grid.size == 2 * nodes
    else:
        assert len(dv_mca) == len(x_mca) and dv_grid.size > 1000
    if zone in ("L", "corner", "grid-L", "grid-corner-point"):
        # the re-entrant corner's node, or the corner point's, is material and checked
        px, pz = (-10.0, -110.0) if zone.endswith("L") else (-5.0, -105.0)
        at = (np.abs(x[o][..., 0] - px) < 1e-6) & (np.abs(x[o][..., 1] - pz) < 1e-6)
        assert at.sum() == 1 and sel[at].all()
    assert dv_grid.max() < 1e-6 * scale, f"grid nodes accelerate: {dv_grid.max():.3g} (scale {scale:.3g})"
    assert dv_mca.max() < 1e-6 * scale, f"automata accelerate: {dv_mca.max():.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("zone, d", [("inside", 5.0), ("inside", 2.5), ("grid-inside", 5.0)],
                         ids=["equal-size", "half-pitch", "grid-zone"])
def test_breakable_automata_read_their_stress_at_the_edges(zone, d):
    """The patch test's uniform strain rate with breakable automata (strong enough never to
    break: the path of the strength criteria, which read the averaged stress the stress
    update leaves): after three steps every automaton eight grid zones or more from the
    block's free sides (which this strain loads: their disturbance reaches 2e-4 of the
    stress four grid zones in) reports the same averaged stress, the zone's edges and
    corners included, to 1e-6 of it (measured 2e-8 to 7e-8, the floor of the patch
    test). The contacts add their share before the criteria read it (the coupling's
    ``on_stress``); before, it came only with the next step's forces, and the automata
    beside the grid were off by half the largest component (their pairs' share alone,
    ``sigma_yy`` from the mean stress too large by the rest): an impact zone of
    hexagonal automata broke 64 pairs along its edges where the pure automata broke none
    (docs/zones.md)."""
    case = load_case("inclusion-plane-p", BLOCK + ZONES[zone] + (f"mca.d={d}", "grid.kinematics=small",
                                                               "materials.rock.sigma_c=1e30",
                                                               "materials.rock.sigma_t=1e29"))
    model = Model(case, MPI.COMM_SELF)
    a = model.solvers["mca"]
    assert a._fracture
    L = np.array([[2.0e-4, 0.7e-4], [0.7e-4, -1.1e-4]])
    _uniform_strain_rate_steps(model, L)
    dx = model.case.grid.dx
    m = model.case.medium
    p = a.position
    away = ((p[:, 0] > m.x_min + 8 * dx) & (p[:, 0] < m.x_max - 8 * dx) & (p[:, 1] > -m.depth + 8 * dx)
            & (p[:, 1] < -8 * dx))
    sig = a.stress_state[:a.n_own][away][:, :4]  # xx, zz, xz, yy
    ref = np.median(sig, axis=0)
    assert away.sum() > 100 and np.abs(ref).min() > 0.1 * np.abs(ref).max()
    err = np.abs(sig - ref).max(axis=0) / np.abs(ref).max()
    print(f"{zone}: averaged stress (xx, zz, xz, yy) within {err} of the largest component")
    assert err.max() < 1e-6, f"averaged stress (xx, zz, xz, yy) off by {err} of the largest component"


#: grid zones on a side: the side it touches (included in the check) and the uniform
#: strain rate the side leaves unloaded (``e``, ``kappa = lambda / (lambda + 2 G)``)
SIDE_PATCH = {"grid-at-surface": "top", "grid-left": "left", "grid-left-roller": "left",
              "grid-L-at-surface": "top"}


@pytest.mark.parametrize("zone, d", [("grid-at-surface", 5.0), ("grid-at-surface", 2.5), ("grid-left", 5.0),
                                     ("grid-left-roller", 5.0), ("grid-L-at-surface", 5.0)])
def test_patch_test_where_a_grid_zone_meets_a_side(zone, d):
    """The patch test of :func:`test_patch_test_across_edges_and_corners` for a grid zone
    inside automata that touches a side of the medium, the side's own nodes and automata
    included in the check: where a matching edge meets the side the grid's node is a
    node of its free (roller) side and the end of the edge, and the automaton beside the
    edge is one of the side's outer layer with its slot towards the edge a contact.

    A free side is unloaded by the uniform states ``eps = e (t t - kappa nu nu)`` (``nu``
    its normal, ``t`` its tangent, ``kappa = lambda / (lambda + 2 G)``), the states the
    automata's free-surface correction is calibrated on (parmca/mca/surface.py); a roller
    side (the grid's nodes on the side, the automata's centres half a cell in) by
    ``v_x = 0``, ``v_z = e z``. Measured, in units of one contact's force: at the surface
    1e-8 (grid) / 2e-8 (automata) at d = 5 m, 7e-9 / 4e-8 at 2.5 m; on the free left side
    1e-8 / 1e-8; on the roller side 2e-9 / 9e-9. Left uncorrected, as before (an
    automaton with a contact was never corrected unless in a corner of the packing), the
    surface automaton beside the zone's edge gives 0.018, its neighbour 0.023 and the
    grid's corner node 0.061 (d = 5 m): the test sees it.

    Also an L-shaped grid body at the surface (``grid-L-at-surface``: two touching grid
    zones, the notch open to the surface, its re-entrant corner inside the medium, the
    first zone's right edge meeting the surface): 2e-9 (grid; 2e-10 at the node where
    the edge meets the surface) and 9e-9 (automata); at d = 2.5 m by hand 5e-9 / 7e-8."""
    model = _block(zone, d, kinematics="small")
    g, a = model.solvers["grid"], model.solvers["mca"]
    (rho, vp, kap), e = _block_material(), 2.0e-4
    side = SIDE_PATCH[zone]
    L = (np.diag([0.0, e]) if zone.endswith("roller") else np.diag([e, -kap * e]) if side == "top"
         else np.diag([-kap * e, e]))
    x, st, v0_grid, v0_mca, x_mca = _uniform_strain_rate_steps(model, L)
    dx, m = model.case.grid.dx, model.case.medium

    def away(p):  # four grid zones from every side but the zone's
        ok = np.ones(p.shape[:-1], bool)
        for s, far in (("left", p[..., 0] > m.x_min + 4 * dx), ("right", p[..., 0] < m.x_max - 4 * dx),
                       ("bottom", p[..., 1] > -m.depth + 4 * dx), ("top", p[..., 1] < -4 * dx)):
            if s != side:
                ok &= far
        return ok
    o = g.owned_node_slice
    sel = away(x[o]) & ~g.hole_nodes[o]
    dv_grid = np.abs(np.asarray(g.node_velocity)[o] - v0_grid[o])[sel]
    dv_mca = np.abs(np.asarray(a.velocity) - v0_mca)[away(x_mca)]
    scale = rho * vp ** 2 * e * 3 * st.dt * d / (rho * d * d) * st.dt
    zn = m.zones[0]
    # the grid's node where the zone's edge meets the side, and the automaton beside it
    px, pz = (zn.x_max, 0.0) if side == "top" else (m.x_min, zn.z_max)
    at = (np.abs(x[o][..., 0] - px) < 1e-6) & (np.abs(x[o][..., 1] - pz) < 1e-6)
    assert at.sum() == 1 and sel[at].all()
    qx, qz = (px + d / 2, -d / 2) if side == "top" else (m.x_min + d / 2, pz + d / 2)
    assert np.any((np.abs(x_mca[:, 0] - qx) < 1e-6) & (np.abs(x_mca[:, 1] - qz) < 1e-6) & away(x_mca))
    assert dv_grid.max() < 1e-6 * scale, f"grid nodes accelerate: {dv_grid.max():.3g} (scale {scale:.3g})"
    assert dv_mca.max() < 1e-6 * scale, f"automata accelerate: {dv_mca.max():.3g} (scale {scale:.3g})"


# -- Lamb's problem with the load inside a surface zone ---------------------------------
#: a window of lamb-zone (2400 m x 800 m, 0.8 s): 1400 m x 450 m, 0.5 s, surface receivers
#: 200-500 m from the load, on the grid outside the 300 m zone
LAMB_WINDOW = ("medium.x_min=-700.0", "medium.x_max=700.0", "medium.depth=450.0", "time.duration=0.5",
               'receiver_lines=[{name = "surface", x_start = -500.0, x_end = 500.0, z_start = 0.0, '
               'z_end = 0.0, count = 11}]')


@pytest.mark.parametrize("zone, d", [("surface-layer", 5.0), ("surface-layer", 2.5), ("grid-surface-body", 5.0)])
def test_patch_test_where_a_spanning_edge_meets_a_side(zone, d):
    """The patch test of :func:`test_patch_test_where_a_grid_zone_meets_a_side` on the
    free left side where the matching edge z = -30 m of a layer across the block meets it
    (``surface-layer``: automata in the grid, beside a zone under it;
    ``grid-surface-body``: a grid layer in automata with a grid zone hanging from it, one
    body across the block), under the state the left side leaves unloaded, the left
    side's nodes and automata included, the top's four grid zones not (the free surface
    is loaded by that state): the grid's node at (-100, -30) m is a node of the free side
    and the end of the edge, the automaton beside it one of the side's outer layer with
    a contact towards the edge. Measured, in units of one contact's force: 3e-9 (grid;
    1e-9 at that node) / 9e-9 (automata) at d = 5 m, 1e-8 / 7e-8 at 2.5 m; the grid body
    4e-9 / 1e-8 (the T body of automata and the grid layer alone by hand: 3e-9 / 9e-9,
    3e-9 / 1e-8). With ``mca.surface_correction = false`` the grid's nodes give 0.069:
    the test sees it."""
    model = _block(zone, d, kinematics="small")
    g, a = model.solvers["grid"], model.solvers["mca"]
    (rho, vp, kap), e = _block_material(), 2.0e-4
    x, st, v0_grid, v0_mca, x_mca = _uniform_strain_rate_steps(model, np.diag([-kap * e, e]))
    dx, m = model.case.grid.dx, model.case.medium

    def away(p):  # four grid zones from every side but the left one
        return (p[..., 0] < m.x_max - 4 * dx) & (p[..., 1] > -m.depth + 4 * dx) & (p[..., 1] < -4 * dx)
    o = g.owned_node_slice
    sel = away(x[o]) & ~g.hole_nodes[o]
    dv_grid = np.abs(np.asarray(g.node_velocity)[o] - v0_grid[o])[sel]
    dv_mca = np.abs(np.asarray(a.velocity) - v0_mca)[away(x_mca)]
    scale = rho * vp ** 2 * e * 3 * st.dt * d / (rho * d * d) * st.dt
    at = (np.abs(x[o][..., 0] - m.x_min) < 1e-6) & (np.abs(x[o][..., 1] + 30.0) < 1e-6)
    assert at.sum() == 1 and sel[at].all()
    qz = -30.0 + (d / 2 if zone == "surface-layer" else -d / 2)  # in the layer, or under the grid layer
    assert np.any((np.abs(x_mca[:, 0] - m.x_min - d / 2) < 1e-6) & (np.abs(x_mca[:, 1] - qz) < 1e-6) & away(x_mca))
    assert dv_grid.max() < 1e-6 * scale, f"grid nodes accelerate: {dv_grid.max():.3g} (scale {scale:.3g})"
    assert dv_mca.max() < 1e-6 * scale, f"automata accelerate: {dv_mca.max():.3g} (scale {scale:.3g})"


def assert_mirror_symmetric(x, traces, offsets=(300.0, 400.0, 500.0)):
    """Traces at receivers ``x`` (on the surface) mirror-symmetric about x = 0: vx odd,
    vz even, to 1e-6 of each offset's peak."""
    k = {float(v): i for i, v in enumerate(x)}
    for xr in offsets:
        left, right = traces[k[-xr]], traces[k[xr]]
        scale = np.abs(right).max()
        assert np.abs(left[:, 0] + right[:, 0]).max() < 1e-6 * scale, f"vx not odd at {xr} m"
        assert np.abs(left[:, 1] - right[:, 1]).max() < 1e-6 * scale, f"vz not even at {xr} m"


def lamb_zone_and_grid(extra=(), reference_drop=()):
    """Misfits at the grid's surface receivers 200 m and more from the load: (zone run vs
    analytic, lamb-grid vs analytic, zone run vs lamb-grid) by receiver x, and the zone
    run's traces. ``lamb-grid`` takes ``extra`` but the automata's settings and the keys
    starting with ``reference_drop``."""
    from parmca.reference import lamb_surface_velocity, normalised_l2_misfit
    from parmca.timestep import time_step
    over = LAMB_WINDOW + tuple(extra)
    case = load_case("lamb-zone", over)
    dt, _ = time_step(case)
    _, zone, t, force = _traces("lamb-zone", over)
    drop = ("mca.",) + tuple(reference_drop)
    grid = _traces("lamb-grid", tuple(e for e in over if not e.startswith(drop)) + (f"time.dt={dt!r}",))[1]
    x = case.receiver_points()[1][:, 0]
    far = np.abs(x) >= 200.0
    mat = case.materials["rock"]
    vx, vz = lamb_surface_velocity(x[far], t, rho=mat.rho, vp=mat.vp, vs=mat.vs, force=1.0, stf=-force[0, :, 1])
    rows = {}
    for j, k in enumerate(np.nonzero(far)[0]):
        ref = np.stack([vx[j], vz[j]], axis=-1)
        rows[float(x[k])] = (normalised_l2_misfit(zone[k], ref), normalised_l2_misfit(grid[k], ref),
                             normalised_l2_misfit(zone[k], grid[k]))
    return x, zone, rows


def test_lamb_zone_grid_side_adds_nothing():
    """Lamb's problem with the load inside a 300 m x 150 m surface zone of automata (5 m,
    23 cells per S wavelength; grid and automata with their corrected masses), on a window
    of ``lamb-zone``. On the grid outside the zone, 300-500 m from the load:

    * the traces are mirror-symmetric about the load (vx odd, vz even) to 1e-6 of their
      peak: the zone's corners and edges treat both sides alike (the automata's sums run
      left to right over positions rounded to eps |x|, which leaves 1.1e-8);
    * their difference from ``lamb-grid`` (the same problem all in grid) does not grow with
      distance (measured 4.0%, 3.8%, 3.7% at 300, 400, 500 m): it is acquired inside the
      zone, where the waves start, and the grid outside carries it unchanged;
    * against the analytic solution (``parmca/reference/lamb.py``) their misfit is 3.0-3.2%
      where the pure grid's is 1.4-1.8%.

    Where the difference comes from: the automata's own error over the waves' first 150 m.
    It is 11.5% with the automata's lumped mass (their Rayleigh phase lag, second order in
    d) and 3.8% with the corrected mass, whose remainder, the surface rows' amplitude error
    (docs/mca-dispersion.md), is first order: 1.9% at 2.5 m (``PARMCA_TEST_FULL=1``, the
    whole case), where the zone's misfit is 1.7-2.0% against the grid's 0.4-1.0%.
    """
    x, zone, rows = lamb_zone_and_grid()
    assert_mirror_symmetric(x, zone)
    diff = [rows[xr][2] for xr in (300.0, 400.0, 500.0)]
    assert diff[1] <= 1.02 * diff[0] and diff[2] <= 1.02 * diff[1], f"difference from lamb-grid grows: {diff}"
    assert max(rows[xr][0] for xr in (300.0, 400.0, 500.0)) < 0.04, f"misfits (zone, grid, zone-grid): {rows}"


@full_only
def test_lamb_zone_difference_converges():
    """The difference from lamb-grid at 300-500 m halves when both pitches halve (5 ->
    2.5 m on the window; about 3 CPU minutes): the first-order amplitude error of the
    automata's surface rows (measured on the whole case: 3.8% -> 1.9%)."""
    coarse = lamb_zone_and_grid()[2]
    fine = lamb_zone_and_grid(("grid.dx=2.5", "mca.d=2.5"))[2]
    for xr in (300.0, 400.0, 500.0):
        assert coarse[xr][2] / fine[xr][2] > 1.8, f"x = {xr}: {coarse[xr][2]:.4f} -> {fine[xr][2]:.4f}"


def test_lamb_grid_zone_does_as_well_as_the_automata():
    """Lamb's problem with the load inside a 300 m x 150 m grid zone at the free surface of
    automata (``lamb-grid-zone``, the mirror of ``lamb-zone``: 5 m, both regions with
    their corrected masses), on the window of :data:`LAMB_WINDOW`; the surface
    receivers 200-500 m from the load lie on the automata, against the analytic solution
    (``parmca/reference/lamb.py``) and against ``lamb-mca-square``, the same problem all
    in automata at the same step. The zone's two vertical edges meet the free surface:
    there the grid's corner node is a node of its free surface and the end of a matching
    edge, the automaton beside it one of the surface row with a contact towards the zone.

    * mirror symmetry about the load (vx odd, vz even) to 1e-6 of the peak (measured
      1.5e-7 and below): both corners with the surface treated alike;
    * misfit against the analytic solution at each receiver no larger than the pure
      automata's: measured 5.0% / 4.7% / 5.0% / 5.6% at 200 / 300 / 400 / 500 m against
      5.9% / 5.8% / 6.3% / 7.5%. The waves start in the grid, which is the more accurate
      of the two near the load (``lamb-zone``'s automata zone adds 3.8% there); the
      difference from the pure automata, 3.0-3.4%, is that near-field error, carried by
      the automata outside. (The free-surface correction of the surface automaton beside
      each edge changes these figures by less than 0.1%: the patch test,
      :func:`test_patch_test_where_a_grid_zone_meets_a_side`, is what sees it.)

    About 5.5 CPU s (both runs)."""
    from parmca.reference import lamb_surface_velocity, normalised_l2_misfit
    from parmca.timestep import time_step
    case = load_case("lamb-grid-zone", LAMB_WINDOW)
    dt, _ = time_step(case)
    _, zone, t, force = _traces("lamb-grid-zone", LAMB_WINDOW)
    # (the automata as lamb-grid-zone has them: without lamb-mca-square's surface blend,
    # whose step is shorter than the grid zone's)
    mca = _traces("lamb-mca-square", LAMB_WINDOW + (f"time.dt={dt!r}", "mca.surface_blend=0"))[1]
    x = case.receiver_points()[1][:, 0]
    assert_mirror_symmetric(x, zone)
    mat = case.materials["rock"]
    far = np.flatnonzero(x >= 200.0)
    assert np.all(case.medium.region_at(x[far], 0.0 * x[far]) == case.medium.regions.index("mca"))
    vx, vz = lamb_surface_velocity(x[far], t, rho=mat.rho, vp=mat.vp, vs=mat.vs, force=1.0, stf=-force[0, :, 1])
    for j, i in enumerate(far):
        ref = np.stack([vx[j], vz[j]], axis=-1)
        got, alone = normalised_l2_misfit(zone[i], ref), normalised_l2_misfit(mca[i], ref)
        assert got <= alone and got < 0.06, f"x = {x[i]:g} m: grid zone {got:.4f}, all automata {alone:.4f}"


# -- strongly different components: a soft automata inclusion in a stiff grid ---------------
def soft_difference(dx):
    """Zone run minus the all-grid run of the same heterogeneous medium, per line (both at
    the grid's stable step: the soft automata's is longer)."""
    over = (f"grid.dx={dx}", f"mca.d={dx}")
    names, zone = _traces("inclusion-plane-p-soft", over)[:2]
    grid = _traces("inclusion-plane-p-soft-grid", over[:1])[1]
    return line_misfits(names, zone, grid)


@pytest.mark.parametrize("coarse, fine", [(10.0, 5.0), pytest.param(5.0, 2.5, marks=full_only)],
                         ids=["10-5m", "5-2.5m"])
def test_soft_inclusion_agrees_with_the_grid_at_second_order(coarse, fine):
    """A plane P wave crosses a 200 m square of automata 11 times softer in shear than the
    grid around them (``inclusion-plane-p-soft``; P impedance ratio 3.75, so 58% of the
    wave reflects at its lower edge), against the same heterogeneous medium all in grid
    (``inclusion-plane-p-soft-grid``). The two methods discretise the inclusion
    differently; their difference, normalised L2 per receiver line (behind / beside /
    before), is the discretisation error of both inside it and falls at second order.
    Measured: 10 m (6 cells per S wavelength inside): 5.5% / 5.3% / 5.0%; 5 m: 1.31% /
    0.97% / 1.01%; 2.5 m (``PARMCA_TEST_FULL=1``): 0.37% / 0.23% / 0.24%; ratios 4.2-5.5
    and 3.6-4.2. Asserted: every line's ratio above 3, and below 2% at 5 m (12 cells per
    S wavelength in the inclusion, 35 in the rock)."""
    a, b = soft_difference(coarse), soft_difference(fine)
    for line in a:
        assert a[line] / b[line] > 3.0, f"{line}: {a[line]:.4f} at {coarse} m -> {b[line]:.4f} at {fine} m"
    if fine == 5.0:
        assert max(b.values()) < 0.02, f"difference at 5 m: {b}"
