"""Zones under waves from a point source: every angle of incidence, P and S.

The plane-wave tests of tests/physics/test_coupling_zone.py and test_coupling_zone_hex.py
meet the zone's edges at normal incidence (or grazing, on the side edges). A point force
below and to the left of the zone, pointing up and to the right (``inclusion-plane-p``'s
medium and receiver lines, the force at (-250, -750) m, Ricker 10 Hz), radiates P and S
waves (the force's S lobe is the stronger) that reach the bottom and left edges and the
corner between them at every angle from 20 to 70 degrees, and the other edges after
crossing the zone. Reference: the same medium all in grid (automata zones) or all in
automata (grid zones), the same step. The scattered field, normalised L2 over each
receiver line as for the plane waves, measured (AMD EPYC VM) behind / beside / before:

* square automata zone, 5 m: 0.22% / 0.31% / 0.096%; both pitches 2.5 m: 0.053% / 0.078% /
  0.024%, 4.0 times less on every line: second order, the two discretisations'
  difference at the edges (as for the plane waves);
* hexagonal automata zone (z [-600, -405] m), 5 m: 0.21% / 0.29% / 0.13%;
* square grid zone inside automata, 5 m: 0.21% / 0.30% / 0.096%; hexagonal (z [-585,
  -390] m, 8e-4 s): 0.24% / 0.22% / 0.13%.

Zones on the sides of the medium (``inclusion-plane-p-sides``' column, roller sides, its
plane wave replaced by a point force at (-120, -300) m): the zone across the absorbing
bottom (x [-50, 50] m, z [-600, -450] m, inside the 100 m strip), the force pointing
down and to the right, P and S reaching the strip and the zone's edges obliquely,
against the column all in grid: 0.088% / 0.23% on the lines at -300 m and -420 m; the
zone on the free top (z [-150, 0] m), the force pointing up and to the right: 0.25% /
0.31%; the bottom zone given to a grid inside automata (it takes the automata's strip),
against the column all in automata: 0.098% / 0.23%.
"""
import numpy as np
import pytest

from tests.physics.coupling_helpers import line_misfits
from tests.physics.test_coupling_zone import _traces

SOURCE = ("sources=[{kind = 'force', x = -250.0, z = -750.0, direction = [0.7071067811865476, 0.7071067811865476], "
          "magnitude = 1.0e6, time_function = 'ricker', frequency = 10.0}]",)
HEX = "mca.packing=hex"


def _scattered(name, reference, extra=(), reference_extra=()):
    names, got = _traces(name, SOURCE + tuple(extra))[:2]
    ref = _traces(reference, SOURCE + tuple(reference_extra))[1]
    assert np.abs(ref).max() > 0
    return line_misfits(names, got, ref)


@pytest.mark.parametrize("name, reference, extra, reference_extra", [
    ("inclusion-plane-p", "inclusion-plane-p-grid", ("time.dt=0.0004",), ("time.dt=0.0004",)),
    ("inclusion-plane-p", "inclusion-plane-p-grid",
     ("time.dt=0.0004", HEX, "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -405.0}]"),
     ("time.dt=0.0004",)),
    ("inclusion-grid-plane-p", "inclusion-grid-plane-p-mca", (), ()),
    ("inclusion-grid-plane-p", "inclusion-grid-plane-p-mca",
     (HEX, "time.dt=0.0008", "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -585.0, z_max = -390.0}]"),
     (HEX, "time.dt=0.0008"))], ids=["square-zone", "hex-zone", "square-grid-zone", "hex-grid-zone"])
def test_zone_is_invisible_to_a_point_source(name, reference, extra, reference_extra):
    """Below 0.5% on every receiver line at 5 m (module docstring: 0.31% at most)."""
    err = _scattered(name, reference, extra, reference_extra)
    assert max(err.values()) < 0.005, f"scattered field / direct field, per receiver line: {err}"


def test_point_source_scattering_converges_at_second_order():
    """The square automata zone with both pitches halved (2.5 m): the scattered field falls
    by more than 3 on every line (measured 4.0: second order)."""
    coarse = _scattered("inclusion-plane-p", "inclusion-plane-p-grid", ("time.dt=0.0004",), ("time.dt=0.0004",))
    fine_over = ("time.dt=0.0004", "grid.dx=2.5", "mca.d=2.5")
    fine = _scattered("inclusion-plane-p", "inclusion-plane-p-grid", fine_over, fine_over[:2])
    for line in coarse:
        assert coarse[line] / fine[line] > 3.0, f"{line}: {coarse[line]:.4%} -> {fine[line]:.4%}"


BOTTOM = "{x_min = -50.0, x_max = 50.0, z_min = -600.0, z_max = -450.0}"
TOP = "{x_min = -50.0, x_max = 50.0, z_min = -150.0, z_max = 0.0}"
DOWN, UP = "[0.7071067811865476, -0.7071067811865476]", "[0.7071067811865476, 0.7071067811865476]"


@pytest.mark.parametrize("zone, direction, grid_zone", [(BOTTOM, DOWN, False), (TOP, UP, False), (BOTTOM, DOWN, True)],
                         ids=["across-the-absorbing-bottom", "at-the-free-top", "grid-zone-across-the-absorbing-bottom"])
def test_zone_on_a_side_is_invisible_to_a_point_source(zone, direction, grid_zone):
    """Below 0.5% on both lines (module docstring: 0.31% at most): the automata zone
    continues the absorbing side's strip, and carries the free surface, for oblique P and
    S waves as for the plane P wave at normal incidence (tests/physics/
    test_coupling_zone.py); so does a grid zone inside automata take the automata's
    strip."""
    source = (f"sources=[{{kind = 'force', x = -120.0, z = -300.0, direction = {direction}, magnitude = 1.0e6, "
              "time_function = 'ricker', frequency = 10.0}]", "time.dt=0.0004")
    if grid_zone:
        names, got = _traces("inclusion-plane-p-sides", source + ("medium.regions=['mca', 'grid']",
                                                                  f"medium.zones=[{zone}]"))[:2]
        ref = _traces("inclusion-plane-p-sides", source + ("medium.regions=['mca']", "medium.stacking=x",
                                                           "medium.zones=[]"))[1]
    else:
        names, got = _traces("inclusion-plane-p-sides", source + (f"medium.zones=[{zone}]",))[:2]
        ref = _traces("inclusion-plane-p-sides-grid", source)[1]
    assert np.abs(ref).max() > 0
    err = line_misfits(names, got, ref, ("across", "near"))
    assert max(err.values()) < 0.005, f"scattered field / direct field, per receiver line: {err}"
