"""Where hexagonal rows lie in zones (:mod:`parmca.case.zone_rows`): the phase rule, the
fit check and its suggestions, and the packing the model lays from them."""
import math
import re

import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import CaseError, load_case
from parmca.case.zone_rows import HEX_EDGE_FIT, misfits, row_phase
from parmca.check import check_report
from parmca.model import Model

HEX = "mca.packing=hex"


def _zones(*boxes):
    return "medium.zones=[" + ", ".join(f"{{x_min = {a}, x_max = {b}, z_min = {c}, z_max = {e}}}"
                                        for a, b, c, e in boxes) + "]"


def test_one_zone_has_its_rows_centred():
    """A zone inside the medium: the misfits of its top and bottom edges are equal and
    opposite, half of what its height misses a whole number of rows by."""
    case = load_case("inclusion-plane-p", (HEX, _zones((-100.0, 100.0, -600.0, -405.0))))
    s = math.sqrt(3.0) / 2 * 5.0
    (_, top, _, e_top), (_, bottom, _, e_bottom) = misfits(case.medium, 5.0)
    assert (top, bottom) == ("top", "bottom")
    assert e_top == pytest.approx(-e_bottom, abs=1e-12)
    assert abs(e_top) == pytest.approx(0.5 * abs(195.0 - 45 * s), abs=1e-12)


def test_the_phase_is_the_least_largest_misfit():
    """Three zones inside the medium (edges 65 m, 15.01 rows of 5 m, apart: a phase fits
    them all to within the tolerance): no phase on a fine scan over one row does better than the
    chosen one."""
    case = load_case("inclusion-plane-p", (HEX, _zones((-300.0, -200.0, -650.0, -585.0),
                                                       (-100.0, 20.0, -520.0, -455.0),
                                                       (100.0, 200.0, -715.0, -650.0))))
    d = 5.0
    s = math.sqrt(3.0) / 2 * d
    best = max(abs(m[3]) for m in misfits(case.medium, d))
    targets = [z - s / 2 if side == "top" else z + s / 2 for _, side, z, _ in misfits(case.medium, d)]
    for p in np.linspace(0.0, s, 2001):
        worst = max(abs((p - t + s / 2) % s - s / 2) for t in targets)
        assert worst >= best - 1e-12
    assert best <= HEX_EDGE_FIT * case.grid.dx


@pytest.mark.parametrize("over", [(_zones((-100.0, 100.0, -100.0, 0.0)),),
                                  ('medium.regions=["mca", "grid"]', _zones((-100.0, 100.0, -100.0, -35.0)))],
                         ids=["automata-at-surface", "grid-zone"])
def test_the_surface_fixes_the_phase(over):
    """Automata at the free surface (a zone on it, or the automata around grid zones):
    the top row lies ``d/2`` below the surface, as in a medium all of automata."""
    case = load_case("inclusion-plane-p", (HEX,) + over)
    assert row_phase(case.medium, case.mca.d) == -0.5 * case.mca.d


@pytest.mark.parametrize("regions, box, edge", [
    ((), (-100.0, 100.0, -600.0, -400.0), "top"),
    ((), (-100.0, 100.0, -150.0, 0.0), "bottom"),
    (('medium.regions=["mca", "grid"]',), (-100.0, 100.0, -600.0, -400.0), "top")],
    ids=["zone-inside", "zone-at-surface", "grid-zone"])
def test_a_misfit_names_the_edge_and_what_fits(regions, box, edge):
    """A horizontal edge whose row misses half a row by more than the tolerance: the error
    names the zone, the edge, the misfit and the heights (a zone inside the medium: its
    rows centred) or the edge positions (rows fixed by the surface) that fit; with
    either suggestion taken that edge fits."""
    with pytest.raises(CaseError) as err:
        load_case("inclusion-plane-p", (HEX, _zones(box)) + regions)
    msg = str(err.value)
    assert f"medium.zones[0]: with mca.packing = 'hex' the row next to its {edge} edge" in msg and "m off" in msg
    x0, x1, z0, z1 = box
    if "heights that hold a whole number" in msg:
        values = [float(v) for v in re.findall(r"(\d+(?:\.\d+)?) m \(\d+\.\d+ rows\)", msg)]
        boxes = [(x0, x1, z1 - h, z1) for h in values]
    else:
        values = [float(v) for v in re.findall(r"(-?\d+(?:\.\d+)?) m", msg.split("edge heights that fit: ")[1])]
        boxes = [(x0, x1, v, z1) if edge == "bottom" else (x0, x1, z0, v) for v in values]
    assert len(boxes) == 2
    for b in boxes:
        try:
            load_case("inclusion-plane-p", (HEX, _zones(b)) + regions)
        except CaseError as e:  # the other edge may still miss: not this one
            assert f"its {edge} edge" not in str(e), (b, str(e))


def test_the_packing_puts_the_rows_where_the_rule_says():
    """The model's automata of a hexagonal zone: its top row half a row below the top
    edge and its bottom row half a row above the bottom edge, each give or take its
    misfit; 45 rows in the 195 m zone; and ``parmca check`` counts the automata it holds
    (two zones: one packing over their bounding box) and prints each edge's misfit."""
    over = (HEX, "grid.dx=5.0", _zones((-100.0, 100.0, -600.0, -405.0)))
    case = load_case("inclusion-plane-p", over)
    a = Model(case, MPI.COMM_SELF).solvers["mca"]
    z = np.unique(np.round(a.position[:a.n_own, 1], 9))
    s = math.sqrt(3.0) / 2 * 5.0
    (_, _, _, e_top), (_, _, _, e_bottom) = misfits(case.medium, 5.0)
    assert len(z) == 45
    assert z.max() == pytest.approx(-405.0 - s / 2 + e_top, abs=1e-9)
    assert z.min() == pytest.approx(-600.0 + s / 2 + e_bottom, abs=1e-9)
    two = load_case("inclusion-plane-p", (HEX, _zones((-100.0, 20.0, -650.0, -520.0), (40.0, 100.0, -520.0, -390.0))))
    n = Model(two, MPI.COMM_SELF).solvers["mca"].n_own
    assert n == 24 * 30 + 12 * 30  # 120 m and 60 m wide, 130 m high: 30 rows of 4.33 m but for 0.1 m
    report = check_report(two, None, ranks=1)
    assert f"{n} automata in 2 zones" in report
    # and it says where the rows lie and how far each edge's row is off
    line = next(ln for ln in report.splitlines() if ln.startswith("hex rows"))
    for k, side, _, e in misfits(two.medium, 5.0):
        assert f"zone {k} {side} {e:+.3g} m" in line
    assert "limit 0.125 m" in line
    # and how well the corners' fitted weights pass the patch test (two zones: eight corners)
    corners = next(ln for ln in report.splitlines() if ln.startswith("hex corners"))
    assert corners.startswith("hex corners      8 inside the medium")
    assert float(corners.split("off by at most ")[1].split()[0]) < 0.03



#: the start of the warning of a hexagonal zone on a roller or uncorrected free side
ROLLER_OR = "roller (or, without mca.surface_correction, a free) vertical side"


@pytest.mark.parametrize("regions, box, packing, side, warned", [
    ('["grid", "mca"]', (200.0, 400.0, -600.0, -405.0), HEX, "free", None),
    ('["mca", "grid"]', (-400.0, -200.0, -585.0, -390.0), HEX, "free", None),
    ('["grid", "mca"]', (200.0, 400.0, -600.0, -405.0), HEX + " mca.surface_correction=false", "free", ROLLER_OR),
    ('["grid", "mca"]', (200.0, 400.0, -600.0, -405.0), HEX, "roller", ROLLER_OR),
    ('["grid", "mca"]', (200.0, 400.0, -600.0, -405.0), HEX, "fixed", "fixed side"),
    ('["grid", "mca"]', (200.0, 400.0, -600.0, -400.0), "mca.packing=square", "fixed", "fixed side"),
    ('["grid", "mca"]', (200.0, 400.0, -600.0, -405.0), HEX, "absorbing", None),
    ('["grid", "mca"]', (195.0, 395.0, -600.0, -405.0), HEX, "free", None),
    ('["grid", "mca"]', (200.0, 400.0, -600.0, -400.0), "mca.packing=square", "free", None),
    ('["grid", "mca"]', (200.0, 400.0, -600.0, -400.0), "mca.packing=square", "roller", None),
], ids=["hex-free", "hex-grid-zone-free", "hex-free-uncorrected", "hex-roller",
        "hex-fixed", "square-fixed", "hex-absorbing",
        "hex-a-grid-zone-short", "square-free", "square-roller"])
def test_check_warns_of_zones_on_sides_that_scatter(regions, box, packing, side, warned):
    """``parmca check`` warns where a zone of either kind reaches a side of the medium
    that it scatters from at first order in ``d`` (docs/zones.md, "Zones on the sides of
    the medium"): a fixed side (the automata hold their outer layer, half an automaton in)
    and, with hexagonal automata, a roller vertical side, or a free one without
    ``mca.surface_correction`` (the rows carry vertical load over their width less
    ``d/2``; with the correction the free side's end pairs carry the rest). Measured
    (``python benchmarks/zone_sides.py --short``) with the plane P wave of
    ``inclusion-plane-p`` rising along a 200 m x 65 m automata zone on its right side,
    against the medium all in grid, behind / beside / before, 5 m -> 2.5 m: hexagonal,
    free 0.18% / 0.24% / 0.34% -> 0.058% / 0.053% / 0.097% (with plain end pairs 1.85% /
    0.60% / 0.77% -> 0.89% / 0.32% / 0.38%), roller 1.04% / 0.90% / 0.89% ->
    0.52% / 0.47% / 0.45%, fixed 0.64% / 1.84% / 0.87%; square, fixed 0.64% / 1.63% /
    0.80% -> 0.28% / 0.75% / 0.36%, roller 0.13% / 0.11% / 0.34% and free 0.13% / 0.19% /
    0.31% (the square rows carry the load to the side, and a roller's plane of symmetry
    half an automaton in changes nothing for a wave uniform along the side); the
    hexagonal zone 5 m short of a free side 0.072% / 0.22% / 0.32% -> 0.025% / 0.056% /
    0.094% (second order). Absorbing sides are not warned of (the strip damps there)."""
    sides = "left" if box[0] == -400.0 else "right"
    case = load_case("inclusion-plane-p", tuple(packing.split()) + (f"medium.regions={regions}", _zones(box),
                                                                    f"boundaries.{sides}={side}"))
    lines = [ln for ln in check_report(case, None, ranks=1).splitlines() if ln.startswith("warning")]
    lines = [ln for ln in lines if "side" in ln]
    if warned is None:
        assert lines == []
    else:
        assert len(lines) == 1 and lines[0].startswith(f"warning          zone(s) 0 reach a {warned}"), lines


def test_run_warns_of_a_hexagonal_zone_on_a_roller_side(tmp_path, caplog):
    """``parmca run`` says the same once (rank 0), before the first step."""
    import logging

    from parmca.case.zones import zone_side_warnings
    from parmca.run import run_case

    over = [HEX, _zones((200.0, 400.0, -600.0, -405.0)), "time.duration=0.0008", "medium.depth=700.0",
            "output.snapshot_interval=1.0", "boundaries.right=roller"]
    with caplog.at_level(logging.WARNING, logger="parmca"):
        assert run_case("inclusion-plane-p", over, MPI.COMM_SELF, out=tmp_path / "run") == 0
    said = [r.getMessage() for r in caplog.records if "vertical side" in r.getMessage()]
    assert said == zone_side_warnings(load_case("inclusion-plane-p", over))
    assert said[0].startswith(f"zone(s) 0 reach a {ROLLER_OR} with hexagonal automata")
