"""Hexagonal automata in zones (``mca.packing = "hex"``, :mod:`parmca.case.zone_rows`,
docs/zones.md "Hexagonal packing in zones").

Hexagonal rows lie ``sqrt(3)/2 d`` apart, so a zone's top and bottom edges, both on grid
lines, cannot both lie exactly half a row from the rows next to them; the rows are laid
with one phase (centred in a zone inside the medium, from the surface where automata
reach it) and every horizontal matching edge must find its row within ``0.025 grid.dx``
of half a row (the misfit ``e``). The side edges meet rows that alternate a quarter
cell over and short of them, as at the straight vertical line; their contacts' weights
are averaged over two rows (parmca/coupling/zone.py, "Packing").

References: the same medium all in grid (an invisible zone), Newton's third law
(momentum), the patch test (exact on the automata and the edges away from the corners,
the top and bottom edges to their misfit; the corners' error and how it falls with
``d / dx``), and Lamb's analytic solution on the grid outside a surface zone.

Invisible zone: ``inclusion-plane-p`` / ``-s`` with hexagonal automata, the zone's
height one that holds a whole number of rows (P: z [-600, -405] m, 45 rows of 5 m but
for 0.14 m, or 90 of 2.5 m; S at 2.5 m: z [-510, -300] m, 97 rows but for 0.03 m),
against the same medium all in grid at the same step. Measured (AMD EPYC VM), behind /
beside / before (in brackets with the side contacts' weights at their points, as before
the two-row window):

* P, 5 m, d = 5 m: 0.13% / 0.15% / 0.25% (0.56% / 0.34% / 0.24%; square zone of 200 m:
  0.28% / 0.16% / 0.20%);
* P, 5 m, d = 2.5 m: 0.16% / 0.11% / 0.19% (0.15% / 0.10% / 0.19%; square: 0.14% / 0.08% /
  0.12%); with two sub-steps (grid 8e-4 s, automata 4e-4 s) 0.23% / 0.10% / 0.12%
  (square: 0.20% / 0.09% / 0.10%);
* S, 2.5 m, d = 2.5 m, 4e-4 s: 0.41% / 0.20% / 0.08% (0.23% / 0.20% / 0.08%; square:
  0.49% / 0.16% / 0.09%): the window's smoothing over two rows is second order, and the
  S case's remainder is the top and bottom edges' (the square zone's).

The 200 m zone (46.19 rows, refused now) left a 0.8 m layer missing and reflected
0.94% (P, d = 5 m) and 1.16% (d = 2.5 m) back ("before"), whatever ``d``: the reflection
goes with the misfit's layer, which the fit rule bounds.
"""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.case.zone_rows import HEX_EDGE_FIT, misfits
from parmca.mca.records import ST_XX, ST_XZ, ST_ZZ
from parmca.model import Model
from tests.physics.coupling_helpers import line_misfits, momentum_change
from tests.physics.test_coupling_zone import (BLOCK, _block_material, _traces, _uniform_strain_rate_steps,
                                              scattered)

HEX = "mca.packing=hex"
P_ZONE = "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -405.0}]"
S_ZONE = "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -510.0, z_max = -300.0}]"


@pytest.mark.parametrize("name, overrides, dt", [
    ("inclusion-plane-p", (HEX, P_ZONE), 4e-4),
    ("inclusion-plane-p", (HEX, P_ZONE, "mca.d=2.5"), 4e-4),
    ("inclusion-plane-p", (HEX, P_ZONE, "mca.d=2.5", "mca.substeps=2"), 8e-4),
    ("inclusion-plane-s", (HEX, S_ZONE), 4e-4),
], ids=["P-equal-size", "P-half-pitch", "P-half-pitch-substeps", "S-equal-size"])
def test_hex_zone_is_invisible(name, overrides, dt):
    """Below 1% on every receiver line (module docstring); the P runs share the square
    zone tests' grid references at 4e-4 s and 8e-4 s, the S run takes 4e-4 s (below the hexagonal
    automata's 4.10e-4 s and the grid's 4.17e-4 s)."""
    err = scattered(name, overrides, dt)
    assert max(err.values()) < 0.01, f"scattered field / incident, per receiver line: {err}"


#: hexagonal zones in the closed block of tests/physics/test_coupling_zone.py (200 m x
#: 200 m, 5 m grid, free sides), each height one that fits the rows for its ``d``:
#: inside (65 m: 15 rows of 5 m but for 0.05 m, 30 of 2.5 m), at the surface (its bottom
#: where the rows from the surface put one half a row above it), one of each (the surface
#: fixes the rows, the inner zone's edges at heights that fit them), and grid zones inside
#: hexagonal automata (the medium's rows, from the surface)
HEX_ZONES = {"inside": "{x_min = -50.0, x_max = 40.0, z_min = -125.0, z_max = -60.0}",
             "at-surface": "{x_min = -50.0, x_max = 40.0, z_min = -100.0, z_max = 0.0}",
             "two": "{x_min = -50.0, x_max = -5.0, z_min = -165.0, z_max = -100.0}, "
                    "{x_min = 0.0, x_max = 40.0, z_min = -100.0, z_max = 0.0}",
             "grid-inside": "{x_min = -50.0, x_max = 40.0, z_min = -100.0, z_max = -35.0}",
             # an L of two touching rectangles, each 65 m high (15 rows of 5 m but for 0.05 m;
             # one phase fits the edges at -60, -125 and -190 m)
             "L": "{x_min = -50.0, x_max = 40.0, z_min = -125.0, z_max = -60.0}, "
                  "{x_min = -50.0, x_max = -10.0, z_min = -190.0, z_max = -125.0}",
             "grid-inside-half": "{x_min = -50.0, x_max = 40.0, z_min = -115.0, z_max = -50.0}",
             # on the free left side: its end pairs and contacts stiffened, its corners with
             # the side fitted (tests/physics/test_coupling_zone_hex_side.py)
             "on-side": "{x_min = -100.0, x_max = 40.0, z_min = -165.0, z_max = -100.0}",
             "grid-on-side": "{x_min = -100.0, x_max = 40.0, z_min = -165.0, z_max = -100.0}"}


def _hex_block(zone, d, kinematics="large", substeps=1):
    grid = ('medium.regions=["mca", "grid"]',) if zone.startswith("grid") else ()
    case = load_case("inclusion-plane-p", BLOCK + grid + (HEX, f"medium.zones=[{HEX_ZONES[zone]}]", f"mca.d={d}",
                                                          f"grid.kinematics={kinematics}", f"mca.substeps={substeps}"))
    return Model(case, MPI.COMM_SELF)


@pytest.mark.parametrize("zone, d, substeps", [("inside", 5.0, 1), ("at-surface", 5.0, 1), ("two", 5.0, 1),
                                               ("inside", 2.5, 2), ("grid-inside", 5.0, 1), ("L", 5.0, 1),
                                               ("grid-inside-half", 2.5, 2), ("on-side", 5.0, 1),
                                               ("grid-on-side", 5.0, 1)])
def test_hex_zone_keeps_momentum(zone, d, substeps):
    """Random velocities on a closed block with hexagonal zones, 120+ steps: the total
    momentum stays what it was to round-off (measured 7e-17 of the scale for the zone
    inside; 1e-15 for the grid zone). Every contact force acts once on its automaton and
    oppositely on its grid nodes with weights summing to one, whatever the contact
    point's misfit from the edge (the weights then extrapolate a little), the side
    edges' two-row windows and the corners included; also with two sub-steps, and for an
    L-shaped body of two touching rectangles (pairs across the shared stretch), and for
    a zone and a grid zone on the free left side (their stiffened end pairs and contacts
    act on pair forces only)."""
    dp, scale, steps = momentum_change(_hex_block(zone, d, substeps=substeps))
    assert steps >= 120
    assert np.all(np.abs(dp) < 1e-12 * scale), f"momentum change {dp} of scale {scale:.3g}"


#: the uniform strain rate of the patch tests (tests/physics/test_coupling_zone.py)
STRAIN_RATE = np.array([[2.0e-4, 0.7e-4], [0.7e-4, -1.1e-4]])


def _contact_scale(dt, d):
    """The velocity change one unbalanced contact gives an automaton of size ``d`` in a
    step once the stress of three steps has built up (rho 2500, vp 3000)."""
    stress = 2500.0 * 3000.0 ** 2 * np.abs(STRAIN_RATE).max() * 3 * dt
    return stress * d / (2500.0 * d * d) * dt


def _edge_classes(model, x):
    """Masks over the grid's owned nodes ``x`` (flattened): on a horizontal edge of the
    zone at least two grid zones from its corners, on a side edge likewise, and within
    two grid zones of a corner (the corners included)."""
    zn = model.case.medium.zones[0]
    dx = model.case.grid.dx
    tol = 1e-6
    on_x = (np.abs(x[:, 0] - zn.x_min) < tol) | (np.abs(x[:, 0] - zn.x_max) < tol)
    on_z = (np.abs(x[:, 1] - zn.z_min) < tol) | (np.abs(x[:, 1] - zn.z_max) < tol)
    in_x = (x[:, 0] > zn.x_min - tol) & (x[:, 0] < zn.x_max + tol)
    in_z = (x[:, 1] > zn.z_min - tol) & (x[:, 1] < zn.z_max + tol)
    mid_x = (x[:, 0] > zn.x_min + 2 * dx + tol) & (x[:, 0] < zn.x_max - 2 * dx - tol)
    mid_z = (x[:, 1] > zn.z_min + 2 * dx + tol) & (x[:, 1] < zn.z_max - 2 * dx - tol)
    top_bottom, sides = on_z & mid_x, on_x & mid_z
    return top_bottom, sides, ((on_x & in_z) | (on_z & in_x)) & ~top_bottom & ~sides


def _hex_patch(zone, d):
    """The largest velocity change, in units of one contact's (:func:`tests.physics.
    test_coupling_zone.test_patch_test_across_edges_and_corners`), after the first step
    of stress: of the automata, of the nodes of the top and bottom edges and of the side
    edges two grid zones or more from the corners, of the nodes within two grid zones of
    a corner; and the largest misfit over ``grid.dx``."""
    model = _hex_block(zone, d, kinematics="small")
    g, a = model.solvers["grid"], model.solvers["mca"]
    x, st, v0_grid, v0_mca, x_mca = _uniform_strain_rate_steps(model, STRAIN_RATE, steps=2)
    o = g.owned_node_slice
    xs = x[o].reshape(-1, 2)
    dv_grid = np.abs(np.asarray(g.node_velocity)[o] - v0_grid[o]).reshape(-1, 2).max(axis=1)
    dv_mca = np.abs(np.asarray(a.velocity) - v0_mca).max(axis=1)
    m, dx = model.case.medium, model.case.grid.dx
    away = (x_mca[:, 0] > m.x_min + 4 * dx) & (x_mca[:, 0] < m.x_max - 4 * dx) & (x_mca[:, 1] > -m.depth + 4 * dx) \
        & (x_mca[:, 1] < -4 * dx)
    scale = _contact_scale(st.dt, d)
    top_bottom, sides, corners = _edge_classes(model, xs)
    e = max(abs(f[3]) for f in misfits(m, d))
    return (dv_mca[away].max() / scale, dv_grid[top_bottom].max() / scale, dv_grid[sides].max() / scale,
            dv_grid[corners].max() / scale, e / dx)


@pytest.mark.parametrize("zone, half", [("inside", "inside"), ("grid-inside", "grid-inside-half")],
                         ids=["automata-zone", "grid-zone"])
def test_hex_patch_test(zone, half):
    """A uniform strain rate given to every node and automaton (small-strain grid), after
    the first step of stress (two steps), in units of one contact's force, for an
    automata zone and a grid zone at d = dx and dx / 2:

    * the automata do not accelerate (round-off, 2e-8 and 4e-8 measured; bound 1e-6):
      every lattice slot is a pair or a contact of length ``d/2`` whose far end moves with
      the grid's (linear) field, so ``sum q S n n / A = I`` holds as in the interior; the
      corners' fitted weights keep that linear exactness (parmca/coupling/corner_fit.py);
    * every edge node, the corners' included, is off by less than the rows' misfit over
      the pitch, ``max |e| / dx`` (a contact point ``e`` off the edge puts ``e / dx`` of
      its reaction on the next node row; ``e / dx`` 0.0048 for the automata zone, 0.014
      and 0.017 for the grid zone). Measured (top and bottom edges two grid zones or
      more from the corners / side edges likewise / within two grid zones of a corner):
      automata zone 0.0028 / 0.0037 / 0.0018 at d = dx, 6.4e-4 / 3.9e-4 / 8.7e-4 at dx /
      2; grid zone 0.0046 / 0.0031 / 0.012 and 0.0016 / 6.6e-4 / 0.0092. The side edges
      away from the corners' fits are exact (their two-row windows, parmca/coupling/
      row_window.py; :func:`test_hex_vertical_line_patch_test`); the nodes within the fits'
      reach share the misfit's error, which no weights that reproduce a linear field can
      remove.
    * Before the corners' weights were fitted (the windows shrinking at the corners), the
      nodes within two grid zones of a corner were off by 0.074 (automata zone) and 0.21
      (grid zone) at d = dx, 0.0068 and 0.036 at dx / 2: ten times the bound.
    """
    for got, d in ((_hex_patch(zone, 5.0), 5.0), (_hex_patch(half, 2.5), 2.5)):
        mca, top_bottom, sides, corners, e_dx = got
        assert e_dx <= HEX_EDGE_FIT * (1 + 1e-9)
        assert mca < 1e-6, f"d = {d}: automata accelerate: {mca:.3g}"
        for where, err in (("top and bottom edges", top_bottom), ("side edges", sides), ("corners", corners)):
            assert err < e_dx, f"d = {d}: {where} {err:.3g}, misfit / dx {e_dx:.3g}"


def test_hex_lamb_zone_grid_side():
    """Lamb's problem with the load inside a 300 m x 165 m hexagonal surface zone
    (``lamb-zone`` on its window, 5 m; the zone's bottom where the rows from the surface
    put one half a row above it): on the grid 300-500 m from the load the misfit
    against the analytic solution is below 4%, as for the square zone (3.0-3.2%):
    measured 2.8%, 2.6%, 2.3% (the pure grid 1.4-1.8%). The hexagonal zone is not
    mirror-symmetric about the load (its rows alternate a quarter cell), so no symmetry
    is asserted."""
    from tests.physics.test_coupling_zone import lamb_zone_and_grid

    zone = "medium.zones=[{x_min = -150.0, x_max = 150.0, z_min = -165.0, z_max = 0.0}]"
    _, _, rows = lamb_zone_and_grid((HEX, zone), reference_drop=("medium.zones",))
    assert max(rows[xr][0] for xr in (300.0, 400.0, 500.0)) < 0.04, f"misfits (zone, grid, zone-grid): {rows}"


@pytest.mark.parametrize("d", [5.0, 2.5], ids=["equal-size", "half-pitch"])
def test_hex_vertical_line_patch_test(d):
    """The straight vertical line of hexagonal rows (``plane-p-grid-to-mca`` as a closed
    200 m x 100 m block, free sides, the line at x = 0) takes the same two-row windows
    as the zones' side edges (parmca/coupling/row_window.py): after the first step of a
    uniform strain rate the automata and the line's nodes four grid zones or more from
    the free top and bottom do not accelerate (bound 1e-6 of one contact's force;
    measured round-off). With the weights at the contact points the line's nodes were
    off by 0.084 (d = dx) and 0.0058 (d = dx / 2), measured now 9e-9 and 2e-9. One
    common step (with the line's default two sub-steps at dx / 2 the nodes next to the
    line, a step ahead of the rest within a grid step, are off by 2.5e-4 after two steps,
    with or without the windows)."""
    from tests.physics.test_coupling_conservation import FREE_BLOCK

    case = load_case("plane-p-grid-to-mca", FREE_BLOCK + (HEX, f"mca.d={d}", "grid.kinematics=small",
                                                          "mca.substeps=1"))
    model = Model(case, MPI.COMM_SELF)
    g, a = model.solvers["grid"], model.solvers["mca"]
    x, st, v0_grid, v0_mca, x_mca = _uniform_strain_rate_steps(model, STRAIN_RATE, steps=2)
    dx, m = case.grid.dx, case.medium
    o = g.owned_node_slice
    xs = x[o].reshape(-1, 2)
    dv_grid = np.abs(np.asarray(g.node_velocity)[o] - v0_grid[o]).reshape(-1, 2).max(axis=1)
    line = (np.abs(xs[:, 0] - m.matching_lines[0]) < 1e-6) & (xs[:, 1] > -m.depth + 4 * dx) & (xs[:, 1] < -4 * dx)
    away = (x_mca[:, 0] < m.x_max - 4 * dx) & (x_mca[:, 1] > -m.depth + 4 * dx) & (x_mca[:, 1] < -4 * dx)
    dv_mca = np.abs(np.asarray(a.velocity) - v0_mca).max(axis=1)[away]
    scale = _contact_scale(st.dt, d)
    assert line.sum() >= 11 and len(dv_mca) > 0
    assert dv_grid[line].max() < 1e-6 * scale, f"the line's nodes accelerate: {dv_grid[line].max() / scale:.3g}"
    assert dv_mca.max() < 1e-6 * scale, f"automata accelerate: {dv_mca.max() / scale:.3g}"


def test_hex_grid_zone_is_invisible():
    """A grid zone inside hexagonal automata (``inclusion-grid-plane-p``, P at 5 m, the
    zone z [-585, -390] m where the rows from the surface fit both its edges: the top
    0.046 m, the bottom 0.098 m off) against the same medium all in hexagonal automata,
    both at 8e-4 s (below both stable steps): below 0.5%, measured 0.12% / 0.12% / 0.24%
    behind / beside / before (the square grid zone of 200 m: 0.27% / 0.16% / 0.20%)."""
    common = (HEX, "time.dt=0.0008")
    zone = "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -585.0, z_max = -390.0}]"
    names, got = _traces("inclusion-grid-plane-p", common + (zone,))[:2]
    ref = _traces("inclusion-grid-plane-p-mca", common)[1]
    assert np.abs(ref).max() > 0
    err = line_misfits(names, got, ref)
    assert max(err.values()) < 0.005, f"scattered field / incident, per receiver line: {err}"


#: the 195 m zone of :data:`P_ZONE` as two halves touching along x = 0, and an L-shaped
#: body of two touching rectangles (edges at -455, -520 and -585 m, 65 m apart: 15.01 rows
#: each, one phase fits them all to 0.07 m)
P_HALVES = ("medium.zones=[{x_min = -100.0, x_max = 0.0, z_min = -600.0, z_max = -405.0}, "
            "{x_min = 0.0, x_max = 100.0, z_min = -600.0, z_max = -405.0}]")
P_L = ("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -520.0, z_max = -455.0}, "
       "{x_min = -100.0, x_max = 40.0, z_min = -585.0, z_max = -520.0}]")


def test_touching_hex_zones():
    """Touching hexagonal zones are one body: the 195 m zone as two halves touching along
    their whole edge gives the one zone's traces bit for bit (the rows' phase, the pairs
    across the shared stretch and the contacts on the outline are the same), and an
    L-shaped body scatters a plane P wave (5 m) less than 0.5% on every line (measured
    0.085% / 0.15% / 0.23%; the square L 0.24% / 0.13% / 0.19%)."""
    one = _traces("inclusion-plane-p", (HEX, P_ZONE, "time.dt=0.0004"))[1]
    halves = _traces("inclusion-plane-p", (HEX, P_HALVES, "time.dt=0.0004"))[1]
    assert np.abs(one).max() > 0 and np.array_equal(one, halves)
    err = scattered("inclusion-plane-p", (HEX, P_L), 4e-4)
    assert max(err.values()) < 0.005, f"scattered field / incident, per receiver line: {err}"


def _surface_row_mean_stress(name, extra, dt):
    """Peak |mean stress| over 0.1 s of the top-row automata within 4 m of x = +-100 m
    (the corners of ``impact-hybrid``'s zone) and of those 4-12 m inside it, under the
    elastic impact (tests/physics/zone_vs_automata.py)."""
    from parmca.stepper import Stepper
    from tests.physics.zone_vs_automata import ELASTIC, WINDOW

    case = load_case(name, WINDOW + ELASTIC + tuple(extra) + (f"time.dt={dt!r}", "time.duration=0.1"))
    model = Model(case, MPI.COMM_SELF)
    st = Stepper(model, progress_interval=1e9)
    m = model.solvers["mca"]
    snap = m.snapshot()
    x, z = snap["x"], snap["z"]
    top = np.isfinite(z) & (z > np.nanmax(z) - 1e-6)
    corner = np.flatnonzero(top & (np.abs(x) > 96.0) & (np.abs(x) < 100.0))
    near = np.flatnonzero(top & (np.abs(x) > 88.0) & (np.abs(x) <= 96.0))
    peak_c, peak_n = np.zeros(len(corner)), np.zeros(len(near))
    while st.step < st.n_steps:
        st.advance()
        p = np.abs(m.snapshot()["mean_stress"])
        peak_c, peak_n = np.maximum(peak_c, p[corner]), np.maximum(peak_n, p[near])
    return x[corner], peak_c, x[near], peak_n


def test_hex_surface_zone_corner_takes_its_rows_stress():
    """The top-row automata at the corners of a hexagonal surface zone (``impact-hybrid``'s
    zone, its bottom at -92 m to fit the rows; elastic rock, 0.1 s, the Rayleigh wave
    crossing the corners) against the same automata all in automata: peak mean stress
    of the two top-row automata nearest each corner within 8% (measured 3.3-5.7%; the
    square zone's corrected corners 3%), and of those 4-12 m inside within 4% (measured
    3.1% at the first, 1.1% or less beyond). The row's pairs are stiffer by the membrane
    factor; the corner automaton's in-row contact to the grid takes it too
    (parmca/coupling/contacts.py ``membrane_contacts``): without it the automata at the
    edges came out 12% and 15% high, which under fracture breaks their pairs early."""
    from parmca.timestep import time_step
    from tests.physics.zone_vs_automata import WINDOW

    zone = (HEX, "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -92.0, z_max = 0.0}]")
    dt, _ = time_step(load_case("impact-hybrid", WINDOW + zone))
    xc, hyb_c, xn, hyb_n = _surface_row_mean_stress("impact-hybrid", zone, dt)
    xc2, mca_c, xn2, mca_n = _surface_row_mean_stress("impact-mca", (HEX,), dt)
    assert len(xc) == 4 and np.array_equal(xc, xc2) and np.array_equal(xn, xn2)
    assert np.abs(hyb_c / mca_c - 1).max() < 0.08, f"corners: {hyb_c / mca_c} at x = {xc}"
    assert np.abs(hyb_n / mca_n - 1).max() < 0.04, f"inside: {hyb_n / mca_n} at x = {xn}"


@pytest.mark.parametrize("grid_zone", [False, True], ids=["automata-zone", "grid-zone"])
@pytest.mark.parametrize("vs", [1732.0508, 1500.0, 1000.0], ids=["nu-0.25", "nu-0.33", "nu-0.44"])
def test_hex_surface_corner_under_a_traction_free_strain(grid_zone, vs):
    """A hexagonal zone at the free surface (90 m x 100 m in the closed block, its bottom
    half a row from the rows fixed by the surface), or a grid zone there inside hexagonal
    automata, under the uniform strain rate that leaves the surface unloaded (``e (x x -
    kappa z z)``, parmca/mca/surface.py), after the first step of stress, for Poisson's
    ratios 0.25, 0.33 and 0.44 (vp 3000 m/s): where the zone's side edge meets the
    surface, the surface row's end automaton has a contact towards the grid beside it
    and is corrected as its row is (``alpha`` for the volumetric strain, ``C`` for the
    averaged stress, its contacts' share of the stress mapped by ``C`` too).

    * No automaton accelerates (bound 1e-6 of one contact's force; measured 1e-8), and
      every automaton's averaged stress is the continuum's ``sigma_xx`` (bound 1e-6 of
      it; measured 6e-8 to 2e-7). Left uncorrected (as before) the end automaton
      accelerated by 0.012 and 0.050 of one contact's force at nu 0.33 and 0.44 and
      reported a stress off by 0.035 and 0.27 of ``sigma_xx`` (exact at nu = 1/4, where
      the row's ``alpha`` is 1); corrected but with its slanted contact's stress unmapped
      it was off by 0.072 at every nu.
    * The grid's node where the edge meets the surface is not exact: 0.124, 0.104 and
      0.055 of one contact's force (bound 0.15). Under this state the contacts near the
      surface carry ``sigma_xx`` over the rows' height, ``sqrt(3)/2 d`` per row, and the
      top row lies ``d/2`` below the surface: the strip between, ``d (1/2 - sqrt(3)/4)``
      (0.33 m at d = 5 m), carries nothing, and the node misses its force, 0.116 of a
      contact's (parmca/coupling/corner_fit.py: no weights can move a net force). The
      hexagonal automata's surface lies that much below the grid's.
    """
    zone = "medium.zones=[{x_min = -50.0, x_max = 40.0, z_min = -100.0, z_max = 0.0}]"
    grid = ('medium.regions=["mca", "grid"]',) if grid_zone else ()
    case = load_case("inclusion-plane-p", BLOCK + grid + (HEX, zone, "mca.d=5.0", "grid.kinematics=small",
                                                          f"materials.rock.vs={vs}"))
    model = Model(case, MPI.COMM_SELF)
    g, a = model.solvers["grid"], model.solvers["mca"]
    rho, vp, kap = _block_material(vs=vs)
    e = 2.0e-4
    x, st, v0_grid, v0_mca, x_mca = _uniform_strain_rate_steps(model, np.diag([e, -kap * e]), steps=2)
    dx, m = case.grid.dx, case.medium

    def away(p):  # four grid zones from every side but the surface
        return (p[..., 0] > m.x_min + 4 * dx) & (p[..., 0] < m.x_max - 4 * dx) & (p[..., 1] > -m.depth + 4 * dx)
    o = g.owned_node_slice
    sel = away(x[o]) & ~g.hole_nodes[o]
    dv_grid = np.abs(np.asarray(g.node_velocity)[o] - v0_grid[o]).max(axis=-1)[sel]
    am = away(x_mca)
    dv_mca = np.abs(np.asarray(a.velocity) - v0_mca).max(axis=1)[am]
    scale = _contact_scale(st.dt, 5.0)
    stress = np.asarray(a.stress_state)[:, [ST_XX, ST_ZZ, ST_XZ]][am]
    sxx = np.median(stress[:, 0])
    assert abs(sxx) > 0 and np.any(np.abs(x_mca[am][:, 1] + 2.5) < 1e-6)  # the surface row is checked
    err = np.abs(stress - np.array([sxx, 0.0, 0.0])).max() / abs(sxx)
    assert dv_mca.max() < 1e-6 * scale, f"automata accelerate: {dv_mca.max() / scale:.3g}"
    assert err < 1e-6, f"an automaton's averaged stress is off by {err:.3g} of sigma_xx"
    assert dv_grid.max() < 0.15 * scale, f"grid nodes: {dv_grid.max() / scale:.3g}"


#: :data:`tests.physics.test_coupling_zone.LAMB_WINDOW` cut to what the receivers 200-400 m
#: from the load need (1200 m x 350 m with the 150 m strips, 0.42 s)
SURFACE_GRID_ZONE_WINDOW = ("medium.x_min=-600.0", "medium.x_max=600.0", "medium.depth=350.0", "time.duration=0.42",
                            'receiver_lines=[{name = "surface", x_start = -400.0, x_end = 400.0, z_start = 0.0, '
                            'z_end = 0.0, count = 9}]')


def _grid_zone_and_automata(extra, z_min):
    """Surface traces of ``lamb-grid-zone`` on :data:`SURFACE_GRID_ZONE_WINDOW` with
    hexagonal automata and a 300 m grid zone down to ``z_min``, and of the same problem
    all in hexagonal automata at the same step (receivers 200-400 m from the load, on
    the automata)."""
    from parmca.timestep import time_step

    zone = f"medium.zones=[{{x_min = -150.0, x_max = 150.0, z_min = {z_min}, z_max = 0.0}}]"
    over = SURFACE_GRID_ZONE_WINDOW + tuple(extra) + (HEX, zone)
    case = load_case("lamb-grid-zone", over)
    dt, _ = time_step(case)
    got = _traces("lamb-grid-zone", over)[1]
    alone = _traces("lamb-mca-square", SURFACE_GRID_ZONE_WINDOW + tuple(extra) + (HEX, f"time.dt={dt!r}",
                                                                                 "mca.surface_blend=0"))[1]
    far = np.flatnonzero(case.receiver_points()[1][:, 0] >= 200.0)
    return got[far], alone[far]


def test_hex_surface_grid_zone_converges_to_the_automata():
    """Lamb's load in a grid zone at the surface of hexagonal automata (300 m wide, its
    bottom half a row above a row laid from the surface: 165 m at 5 m, 162.5 m at 2.5 m),
    against the same problem all in hexagonal automata: their difference on the automata
    200-400 m from the load (normalised L2 per receiver) falls at second order, 4.8-5.0% at
    5 m to 1.2-1.3% at 2.5 m (ratio 3.8-4.0; asserted above 3, and below 2% at 2.5 m; on
    the full window of ``LAMB_WINDOW`` the same to 0.01%, and 5.2% / 1.3% at 500 m). It
    is the Rayleigh wave's passage from the grid into hexagonal rows, which leaves it 3.6%
    too strong at 5 m and 1.1% at 2.5 m (docs/zones.md, "Hexagonal packing in zones"; the
    straight vertical line does the same), and the grid's better near field. About 27 CPU s."""
    from parmca.reference import normalised_l2_misfit

    coarse = [normalised_l2_misfit(a, b) for a, b in zip(*_grid_zone_and_automata((), -165.0))]
    fine = [normalised_l2_misfit(a, b) for a, b in zip(*_grid_zone_and_automata(("grid.dx=2.5", "mca.d=2.5"), -162.5))]
    assert len(coarse) == 3
    for c, f in zip(coarse, fine):
        assert f < 0.02 and c / f > 3.0, f"grid zone against all automata: {c:.4f} at 5 m, {f:.4f} at 2.5 m"


@pytest.mark.parametrize("zone", ["L", "grid-inside", "on-side"])
def test_hex_fitted_corners_are_stable_and_keep_energy(zone):
    """The corners' fitted weights reach -0.24 and ``sum_j w^2`` 1.45 (the L's re-entrant
    corner at d = dx; 1.16 for the grid zone), where a contact's bilinear weights give at
    most 1: random velocities on every node and automaton of the closed block, no
    hourglass viscosity, 3000 steps (the protocol of tests/physics/test_coupling_zone.py's
    energy tests). The energy stays within 5% of its value after 100 steps: measured 2.3-2.8%
    (L) and 2.6-2.7% (grid zone), 2.3% and 1.9% with the windows alone, the fluctuation of
    the energy measure at the highest frequencies; by hand over 12000 steps 3.0% and 2.4%,
    no growth. Also the zone on the free left side, whose corners with the side are
    fitted and whose end pairs and contacts there are stiffer (parmca/mca/surface.py):
    2.4%. Momentum: round-off."""
    from tests.physics.test_coupling_zone import _energy_drift

    grid = ('medium.regions=["mca", "grid"]',) if zone.startswith("grid") else ()
    case = load_case("inclusion-plane-p", BLOCK + grid + (HEX, f"medium.zones=[{HEX_ZONES[zone]}]", "mca.d=5.0",
                                                          "grid.hourglass=0.0", "time.duration=3.0"))
    dev, dp = _energy_drift(case)
    print(f"{zone}: energy within {dev:.2%}, momentum {dp:.2g}")
    assert dev < 0.05, f"energy deviates by {dev:.3%} over 3000 steps"
    assert dp < 1e-12, f"momentum changes by {dp:.3g} of sum m|v|"
