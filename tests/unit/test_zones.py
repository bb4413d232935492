"""Automata zones inside the grid: the case settings, their errors, and the geometry the
model builds from them (:mod:`parmca.case.zones`, :mod:`parmca.coupling.zone`)."""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import CaseError, load_case
from parmca.case.load import case_toml
from parmca.case.zones import bodies
from parmca.check import check_report
from parmca.model import Model
from parmca.strips import mca_strip

ZONE = "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -400.0}]"


def error_of(overrides, case="inclusion-plane-p"):
    with pytest.raises(CaseError) as exc:
        load_case(case, overrides)
    return str(exc.value)


@pytest.mark.parametrize("overrides, words", [
    (("medium.zones=[]",), "needs at least one [[medium.zones]]"),
    ((ZONE[:-1] + ", {x_min = 50.0, x_max = 200.0, z_min = -450.0, z_max = -300.0}]",),
     "medium.zones[0] (x [-100, 100] m, z [-600, -400] m) and medium.zones[1] (x [50, 200] m, z [-450, -300] m) "
     "overlap"),
    # closer than a grid zone without touching: only within the grid lines' tolerance
    ((ZONE[:-1] + ", {x_min = 100.00001, x_max = 200.0, z_min = -600.0, z_max = -400.0}]",),
     "medium.zones[0] and medium.zones[1] lie 1e-05 m apart, closer than one grid zone (grid.dx = 5 m)"),
    ((ZONE[:-1] + ", {x_min = 100.00001, x_max = 200.0, z_min = -399.99999, z_max = -300.0}]",),
     "medium.zones[0] and medium.zones[1] lie 1e-05 m apart"),
    # touching zones that together cover the medium
    (("medium.zones=[{x_min = -400.0, x_max = 0.0, z_min = -1000.0, z_max = 0.0}, "
      "{x_min = 0.0, x_max = 400.0, z_min = -1000.0, z_max = 0.0}]",),
     "medium.zones[0, 1] together cover the whole medium: a medium of one region kind is medium.regions = "
     "['mca'] with no zones"),
    (("medium.zones=[{x_min = -400.0, x_max = 400.0, z_min = -1000.0, z_max = -300.0}, "
      "{x_min = -400.0, x_max = 0.0, z_min = -300.0, z_max = 0.0}, "
      "{x_min = 0.0, x_max = 400.0, z_min = -300.0, z_max = 0.0}]",),
     "medium.zones[0, 1, 2] together cover the whole medium"),
    (("medium.matching_lines=[0.0]",), "leave matching_lines out"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -397.0}]",),
     "z_max = -397 m must lie on a grid line"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -650.0}]",), "must be greater"),
    (("medium.zones=[{x_min = -500.0, x_max = 100.0, z_min = -600.0, z_max = -400.0}]",), "leaves the medium"),
    (("medium.zones=[{x_min = -400.0, x_max = 400.0, z_min = -1000.0, z_max = 0.0}]",),
     "medium.zones[0] = x [-400, 400] m, z [-1000, 0] m covers the whole medium: a medium of one region kind is "
     "medium.regions = ['mca']"),
    (("medium.zones=[{x_min = -400.0, x_max = 400.0, z_min = -600.0, z_max = -397.0}]",),
     "z_max = -397 m must lie on a grid line"),
    (("medium.zones=[{x_min = -400.0, x_max = 400.0, z_min = -600.0, z_max = -400.0}]", "mca.packing=hex"),
     "the row next to its top edge (z = -400 m) must lie half a row"),
    (("mca.packing=hex",), "heights that hold a whole number to within 0.05 grid.dx: 195 m (45.03 rows), "
                           "225 m (51.96 rows)"),
    (("mca.substeps=2", "mca.d=2.5", "grid.mass=corrected"), "grid.mass = 'corrected' cannot take sub-steps"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -1000.0, z_max = -990.0}]",
      "mca.surface_load=extrapolated"),
     "sources[0] is a plane wave on the bottom side, which medium.zones[0] touches, and mca.surface_load = "
     "'extrapolated' puts its load on the zone's three outer layers of automata; medium.zones[0] is 10 m thick"),
    (('medium.stacking="x"',), "zones needs medium.stacking = 'zones'"),
])
def test_zone_errors_name_the_setting(overrides, words):
    assert words in error_of(overrides)


@pytest.mark.parametrize("overrides, words", [
    (('medium.regions=["mca"]',), "needs medium.regions = ['grid', 'mca'] (automata zones inside a grid "
     "background) or ['mca', 'grid'] (grid zones inside automata)"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -900.0, z_max = 0.0}]", "boundaries.mca_absorbing=sponge"),
     "medium.zones[0] touches the absorbing top side, inside the automata's sponge "
     "(boundaries.mca_absorbing = 'sponge', boundaries.absorbing_width = 150 m), which does not damp a grid zone: "
     "use boundaries.mca_absorbing = 'strip'"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -990.0, z_max = -900.0}]",
      "mca.surface_load=extrapolated"),
     "sources[0] is a plane wave on the bottom side, and medium.zones[0] (a grid zone inside automata) lies 10 m "
     "from it, within the three outer layers of automata that mca.surface_load = 'extrapolated' loads (mca.d = 5 m)"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -100.0}]",
      "boundaries.mca_absorbing=sponge"),
     "medium.zones[0] lies 100 m from the absorbing top side, inside the automata's sponge"),
    (("loads=[{side = 'bottom', thickness = 450.0, velocity = [0.0, 1.0]}]",),
     "medium.zones[0] lies 400 m from the bottom side, inside the layer of loads[0] (thickness 450 m)"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -397.5}]", "mca.d=2.5"),
     "z_max = -397.5 m must lie on a grid line"),
    (("mca.substeps=2", "mca.d=2.5", "grid.mass=corrected"), "grid.mass = 'corrected' cannot take sub-steps"),
    # touching grid zones are one grid body; closer without touching is an error
    ((ZONE[:-1] + ", {x_min = 100.00001, x_max = 200.0, z_min = -500.0, z_max = -300.0}]",),
     "medium.zones[0] and medium.zones[1] lie 1e-05 m apart, closer than one grid zone (grid.dx = 5 m): every "
     "edge of a zone is a matching line with material grid beyond it; leave at least one grid zone between two "
     "zones, or let them touch (one body of grid)"),
    (("medium.zones=[{x_min = -400.0, x_max = 0.0, z_min = -1000.0, z_max = 0.0}, "
      "{x_min = 0.0, x_max = 400.0, z_min = -1000.0, z_max = 0.0}]",),
     "medium.zones[0, 1] together cover the whole medium: a medium of one region kind is medium.regions = "
     "['grid'] with no zones"),
])
def test_grid_zone_errors_name_the_setting(overrides, words):
    """Grid zones inside automata (``inclusion-grid-plane-p``): where they may not lie."""
    assert words in error_of(overrides, case="inclusion-grid-plane-p")


#: a zone inside inclusion-plane-p's medium, and zones that span it with one matching edge
SQUARE = "{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -400.0}"
SPANNING = {"stacked": "{x_min = -400.0, x_max = 400.0, z_min = -200.0, z_max = 0.0}",  # at the surface
            "side-by-side": "{x_min = 200.0, x_max = 400.0, z_min = -1000.0, z_max = 0.0}"}  # on the right


@pytest.mark.parametrize("layout", ["stacked", "side-by-side"])
@pytest.mark.parametrize("case", ["inclusion-plane-p", "inclusion-grid-plane-p"])
def test_a_spanning_zone_beside_other_zones_stays_a_zone(layout, case):
    """A zone with one matching edge that spans the medium is the line layout when it is
    the only zone; beside other zones (before or after it) it stays a zone (the zone
    engine, its matching edge and the others' edges all matching lines), for automata
    zones in a grid and grid zones in automata."""
    alone = load_case(case, (f"medium.zones=[{SPANNING[layout]}]",)).medium
    assert alone.stacking == {"stacked": "z", "side-by-side": "x"}[layout] and alone.spanning_zone is not None
    for zones in ((SPANNING[layout], SQUARE), (SQUARE, SPANNING[layout])):
        m = load_case(case, (f"medium.zones=[{', '.join(zones)}]",)).medium
        assert m.stacking == "zones" and m.spanning_zone is None and m.matching_lines == ()
        assert len(m.zones) == 2 and m.regions == load_case(case).medium.regions


@pytest.mark.parametrize("zones", [
    # two rectangles across the medium, touching along z = -500 m, stepped
    "[{x_min = -400.0, x_max = 0.0, z_min = -600.0, z_max = -400.0}, "
    "{x_min = 0.0, x_max = 400.0, z_min = -500.0, z_max = -300.0}]",
    # a surface layer (one matching edge) and a zone hanging from it
    f"[{SPANNING['stacked']}, {{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -200.0}}]",
    # the surface layer as its two halves (a body of the one zone's line form)
    "[{x_min = -400.0, x_max = 0.0, z_min = -200.0, z_max = 0.0}, "
    "{x_min = 0.0, x_max = 400.0, z_min = -200.0, z_max = 0.0}]"], ids=["stepped", "hanging", "halves"])
@pytest.mark.parametrize("case", ["inclusion-plane-p", "inclusion-grid-plane-p"])
def test_a_body_that_spans_the_medium_is_zones(zones, case):
    """Touching rectangles that together span the medium are one body of zones, run by
    the zone engine (a body's outline meeting the sides as one rectangle's does)."""
    m = load_case(case, (f"medium.zones={zones}",)).medium
    assert m.stacking == "zones" and m.spanning_zone is None and bodies(m) == [[0, 1]]


def test_points_on_a_matching_edge_go_to_the_grid_and_on_the_surface_to_the_zone():
    m = load_case("lamb-zone").medium
    x = np.array([0.0, 0.0, -150.0, 150.0, 0.0, -151.0, -149.0, 0.0])
    z = np.array([-50.0, -150.0, -50.0, -50.0, 0.0, 0.0, 0.0, -151.0])
    grid, mca = m.regions.index("grid"), m.regions.index("mca")
    assert list(m.region_at(x, z)) == [mca, grid, grid, grid, mca, grid, mca, grid]


def test_model_has_a_hole_and_one_contact_per_missing_pair():
    """d = dx/2: the grid's hole is the zone's 40 x 40 zones, its (39 x 39) inner nodes at
    rest; every automaton on an edge has one contact per edge it touches (the four corner
    automata two), each with weights summing to one on four material nodes."""
    case = load_case("inclusion-plane-p", ("mca.d=2.5", "mca.substeps=1"))
    model = Model(case, MPI.COMM_SELF)
    g, zc = model.solvers["grid"], model.couplings[0]
    o = g.owned_node_slice
    assert g.hole_nodes[o].sum() == 39 * 39
    assert g.spec.void.sum() == 40 * 40
    per_edge = 200 / 2.5
    assert zc.nc == 4 * per_edge
    counts = np.bincount(zc.gid)
    assert np.sum(counts == 2) == 4 and np.sum(counts == 1) == 4 * (per_edge - 2)
    assert np.allclose(zc.weights.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    assert zc.weights.min() >= -1e-14


@pytest.mark.parametrize("zones, boxes", [
    # one zone: its edge nodes and the ring outside (node columns 29-51, rows 39-61 of the 10 m grid)
    ((ZONE,), [(29, 52, 39, 62)]),
    # two zones one grid zone apart: their rings overlap, one rectangle
    (("medium.zones=[{x_min = -100.0, x_max = -10.0, z_min = -600.0, z_max = -400.0}, "
      "{x_min = 0.0, x_max = 100.0, z_min = -550.0, z_max = -450.0}]",), [(29, 52, 39, 62)]),
    # four grid zones apart: two rectangles, the node column between them the boundary of both
    (("medium.zones=[{x_min = -100.0, x_max = -40.0, z_min = -600.0, z_max = -400.0}, "
      "{x_min = 0.0, x_max = 100.0, z_min = -550.0, z_max = -450.0}]",), [(29, 38, 39, 62), (39, 52, 44, 57)]),
])
def test_substeps_take_the_contacts_nodes_and_a_boundary_ring(zones, boxes):
    """With sub-steps (10 m grid, automata of 5 m, 2 sub-steps) the grid nodes of the
    zones' contacts take them: per zone its edge nodes and the node ring outside, merged
    into one rectangle where two zones' fine zones would meet; the boundary is the ring
    of nodes beyond (each of its nodes touches a fine zone), every contact's nodes are
    fine, and the nodes strictly inside the zone stay in the hole. The fine phases run
    on each rectangle less its holes' inner nodes and the void zones between them (at
    rest whichever step moves them), on each node and zone once."""
    case = load_case("inclusion-plane-p", ("grid.dx=10.0", "mca.d=5.0", "mca.substeps=2") + zones)
    model = Model(case, MPI.COMM_SELF)
    g, zc = model.solvers["grid"], model.couplings[0]
    f = g._fine
    assert f["rects"] and f["substeps"] == 2 and f["boxes"] == boxes
    fine = np.zeros((81, 101), bool)
    for i0, i1, k0, k1 in boxes:
        fine[i0:i1, k0:k1] = True
    ring = np.zeros_like(fine)
    for i0, i1, k0, k1 in boxes:
        ring[i0 - 1:i1 + 1, k0 - 1:k1 + 1] = True
    ring &= ~fine
    assert sorted(zip(f["bi"] - 1, f["bk"])) == sorted(zip(*np.nonzero(ring)))
    assert fine[zc.node_keys // 101, zc.node_keys % 101].all()
    # local column = global + 1 on one rank, for nodes and zones alike
    hole = g.hole_nodes[1:82]
    assert (fine & hole).sum() == hole.sum() > 0
    fine_zones = np.zeros((80, 100), bool)
    for i0, i1, k0, k1 in boxes:
        fine_zones[i0 - 1:i1, k0 - 1:k1] = True
    still = hole[:-1, :-1] & hole[1:, :-1] & hole[:-1, 1:] & hole[1:, 1:]
    for rects, want in ((f["node_rects"], fine & ~hole), (f["zone_rects"], fine_zones & ~still)):
        cover = np.zeros(want.shape, int)
        for (c0, c1), (r0, r1) in rects:
            cover[c0 - 1:c1 - 1, r0:r1] += 1
        assert np.array_equal(cover, want.astype(int))


def test_surface_zone_has_no_contacts_on_the_free_surface():
    model = Model(load_case("lamb-zone", ("medium.x_min=-400.0", "medium.x_max=400.0", "medium.depth=300.0",
                                          "boundaries.absorbing_width=50.0", "receiver_lines=[]")),
                  MPI.COMM_SELF)
    zc = model.couplings[0]
    assert zc.nc == 2 * 30 + 60  # the two vertical edges and the bottom, not the surface
    assert not np.any(zc.n[:, 1] > 0.5)


@pytest.mark.parametrize("correction", [True, False], ids=["corrected", "plain"])
@pytest.mark.parametrize("breakable", [True, False], ids=["breakable", "elastic"])
def test_hex_surface_contacts_take_the_rows_membrane_factor(correction, breakable):
    """The in-row contacts of a hexagonal surface zone's top corner automata are half a
    surface-row pair: stiffer by the row's membrane factor exactly where the row's pairs
    are (``mca.surface_correction``, breakable or not; parmca/mca/surface.py), plain
    otherwise (they used to take it with the correction off, and with breakable automata,
    whose rows then had plain springs)."""
    extra = ("grid.dx=4", "mca.d=4", "mca.packing=hex", f"mca.surface_correction={str(correction).lower()}")
    if not breakable:
        extra += ("materials.rock.sigma_t=inf", "materials.rock.sigma_c=inf")
    model = Model(load_case("impact-hybrid", extra), MPI.COMM_SELF)
    zc, a = model.couplings[0], model.solvers["mca"]
    along = zc.kn != zc.k
    assert along.sum() == (2 if correction else 0)  # one at each top corner
    assert (a._memb.size > 0) == correction
    if correction:
        assert np.unique(a._memb_f).size == 1  # one material
        assert np.allclose(zc.kn[along] / zc.k[along], a._memb_f[0], rtol=1e-14)
        assert np.all(np.abs(zc.n[along, 1]) < 1e-9)


def test_check_describes_the_zone():
    text = check_report(load_case("lamb-zone"), MPI.COMM_SELF, ranks=2)
    line = next(t for t in text.splitlines() if t.startswith("zone 0"))
    assert "x [-150, 150] m, z [-150, 0] m (1800 grid zones void)" in line
    assert "left matching line" in line and "top on the free side" in line


#: two zones of inclusion-plane-p's medium at 10 m, four grid zones apart, the second of
#: another material and lower than the first
TWO = ("grid.dx=10.0", "mca.d=5.0", "mca.substeps=1",
       "medium.zones=[{x_min = -100.0, x_max = 0.0, z_min = -600.0, z_max = -400.0}, "
       "{x_min = 40.0, x_max = 100.0, z_min = -550.0, z_max = -450.0}]",
       "materials.soft={rho = 2000.0, vp = 2000.0, vs = 1000.0}",
       "inclusions=[{shape = 'rectangle', x_min = 40.0, x_max = 100.0, z_min = -550.0, z_max = -450.0, "
       "material = 'soft'}]")


def test_two_zones_share_one_packing_empty_between_them():
    """One packing over the zones' bounding box (40 x 40 sites of 5 m), automata only
    inside the zones (20 x 40 and 12 x 20); the grid's hole is both rectangles; every
    edge automaton has its contacts, the facing edges included; the second zone holds
    its own material; an automaton on a facing edge has three lattice pairs (its damage
    counts no pair across the gap); each zone's four edges are watched."""
    model = Model(load_case("inclusion-plane-p", TWO), MPI.COMM_SELF)
    a, g, zc = model.solvers["mca"], model.solvers["grid"], model.couplings[0]
    assert len(model.couplings) == 1 and a.n_global == 40 * 40
    assert a.n_own == 20 * 40 + 12 * 20
    assert g.spec.void.sum() == 10 * 20 + 6 * 10
    assert list(np.bincount(zc.contact_zone)) == [2 * (20 + 40), 2 * (12 + 20)]
    assert np.allclose(zc.weights.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    x = a.position[:, 0]
    G = a._mat[:a.n_own, 0]
    assert np.allclose(G[x > 20.0], 2000.0 * 1000.0 ** 2) and np.allclose(G[x < 0.0], 2500.0 * 1732.0508 ** 2)
    from parmca.mca.surface import lattice_pairs
    pairs = lattice_pairs("square", a.ncols, a.nrows, a.gid, a._site_present)
    edge = (np.abs(x + 2.5) < 1e-9) | (np.abs(x - 42.5) < 1e-9)  # facing edges: right of 0, left of 1
    assert edge.sum() == 40 + 20 and np.all(pairs[edge & (np.abs(a.position[:, 1] + 500.0) < 40.0)] == 3)
    assert len(model.edge_watch.labels) == 8 and "right edge of automata zone 0 (x = 0 m" in model.edge_watch.labels[1]
    text = check_report(load_case("inclusion-plane-p", TWO), MPI.COMM_SELF)
    assert "1040 automata in 2 zones (one packing of 40 x 40 sites" in text
    assert sum(t.startswith("zone ") for t in text.splitlines()) == 2


@pytest.mark.parametrize("second, words", [
    ("{x_min = -50.0, x_max = 100.0, z_min = -500.0, z_max = -300.0}", "overlap"),
    ("{x_min = 0.00002, x_max = 100.0, z_min = -400.0, z_max = -300.0}",
     "medium.zones[0] and medium.zones[1] lie 2e-05 m apart, closer than one grid zone"),
])
def test_two_zones_errors(second, words):
    """Overlapping zones, and zones a sliver apart (on grid lines two zones are either
    touching, which makes them one body or, at a corner point, two bodies meeting there,
    or a grid zone apart or more; closer is possible only within the grid lines'
    tolerance)."""
    over = ("grid.dx=10.0", "mca.d=5.0",
            f"medium.zones=[{{x_min = -100.0, x_max = 0.0, z_min = -600.0, z_max = -400.0}}, {second}]")
    assert words in error_of(over)


def test_small_strain_grid_around_a_breakable_zone():
    """A small-strain grid is accepted around breakable automata zones (their edges are
    kept off the damage, with a warning), still refused next to a breakable straight
    matching line."""
    assert load_case("impact-hybrid").grid.kinematics == "small"
    load_case("impact-hybrid", ("grid.kinematics=small",))
    msg = error_of(("grid.kinematics=small", "materials.rock.sigma_c=1e8", "materials.rock.sigma_t=1e7"),
                   case="lamb-hybrid")
    assert "breakable" in msg and "grid.kinematics = 'large'" in msg


def test_a_force_near_a_zone_edge_spreads_over_held_automata_only():
    """A line load in the second zone, 2.5 m from its left edge, whose hat (half-width
    10 m) reaches across the edge into the empty sites between the zones: its weights lie
    on held automata only and sum to one, so the whole load acts."""
    force = ("sources=[{kind = 'force', x = 42.5, z = -502.5, width = 20.0, direction = [0.0, -1.0], "
             "magnitude = 1.0e6, time_function = 'ricker', frequency = 10.0}]")
    a = Model(load_case("inclusion-plane-p", TWO + (force,)), MPI.COMM_SELF).solvers["mca"]
    gids, w = a._sources[0]
    assert np.isin(gids, a.gid).all() and abs(w.sum() - 1.0) < 1e-14
    x = a.position[a.local_index(gids), 0]
    # the hat's automata: 42.5 and 47.5 m (weights 1 and 1/2 before normalising); the
    # empty site at 37.5 m (1/2) would take a third of the load
    assert sorted(x) == [42.5, 47.5] and np.allclose(sorted(w), [1 / 3, 2 / 3], rtol=0, atol=1e-14)


#: inclusion-plane-p-sides at 10 m (automata of 5 m), with two zones on the top side
#: (90 m of it), one a grid zone below it (its top row in the packing's third row) and
#: one across the absorbing bottom
SIDES = ("grid.dx=10.0", "medium.zones=[{x_min = -100.0, x_max = -50.0, z_min = -30.0, z_max = 0.0}, "
         "{x_min = 20.0, x_max = 60.0, z_min = -50.0, z_max = 0.0}, "
         "{x_min = 100.0, x_max = 150.0, z_min = -60.0, z_max = -10.0}, "
         "{x_min = -50.0, x_max = 50.0, z_min = -600.0, z_max = -450.0}]")


def test_zones_on_the_sides_share_the_load_and_the_dashpots_with_the_grid():
    """A plane wave pushed into the top: the grid's side nodes carry the traction over the
    310 m of the side outside the zones (a node at a zone's corner half a segment), the
    automata of the two zones' three top rows over their 90 m (shares 15/8, -5/4, 3/8; none
    on the zone below the side, whose top row is the packing's third), so the whole side
    carries it once. The absorbing bottom: the grid's dashpots act over the
    300 m outside the bottom zone (rho vp per metre), whose bottom row takes the grid's
    half-node mass and whose automata are damped by the grid's Cerjan factor at their
    sites (10 grid zones wide, ``exp(-(0.015 (10 - j))^2)`` ``j`` zones from the side;
    none outside the strip, above z = -500 m)."""
    model = Model(load_case("inclusion-plane-p-sides", SIDES), MPI.COMM_SELF)
    g, a = model.solvers["grid"], model.solvers["mca"]
    t = 0.12  # the Ricker's peak
    traction = 1.0e6
    fg = np.asarray(g.applied_source_force(t)).reshape(-1, 2)[0]
    fa = np.asarray(a.applied_source_force(t)).reshape(-1, 2)[0]
    assert fg[0] == 0.0 and fa[0] == 0.0
    assert np.isclose(fg[1], -traction * 310.0, rtol=1e-12) and np.isclose(fa[1], -traction * 90.0, rtol=1e-12)
    loaded = a.position[a._plane_local[0][0]]
    assert sorted(set(np.round(loaded[:, 1], 6))) == [-12.5, -7.5, -2.5] and np.all(loaded[:, 0] < 60.0)
    rho, vp = 2500.0, 3000.0
    assert np.isclose(g._dbot[:, 1].sum(), rho * vp * 300.0, rtol=1e-12)
    z = a.position[:, 1]
    bottom = np.abs(z + 597.5) < 1e-6
    assert bottom.sum() == 20 and np.allclose(a.mass[bottom], 0.5 * rho * 25.0, rtol=1e-14)  # half the mass
    assert np.allclose(a.mass[~bottom], rho * 25.0, rtol=1e-14)
    i, f = a._strip_auts
    assert i.size == 20 * 20 and np.all(z[i] < -500.0)
    j = (z[i] + 600.0) / 10.0  # grid zones from the bottom
    assert np.allclose(f, np.exp(-(0.015 * (10.0 - j)) ** 2), rtol=0, atol=1e-15)


#: inclusion-plane-p-sides turned round (automata of 5 m around grid zones of 10 m): one
#: grid zone across the absorbing bottom, one inside its 100 m strip 20 m above it
GRID_SIDES = ("medium.regions=['mca', 'grid']", "grid.dx=10.0", "time.dt=8e-4",
              "medium.zones=[{x_min = -50.0, x_max = 50.0, z_min = -600.0, z_max = -450.0}, "
              "{x_min = 100.0, x_max = 150.0, z_min = -580.0, z_max = -520.0}]")


def test_grid_zones_on_an_absorbing_side_take_the_automata_strip():
    """Grid zones inside automata on and near an absorbing side (:data:`GRID_SIDES`): the
    grid's velocity factors at its nodes and its stress factors at its zone centres are
    the automata's strip there (:func:`parmca.strips.mca_strip`: pitch ``mca.d``,
    20 automata of 5 m wide; not the grid's own strip of 10 grid zones along its bottom,
    which differs by up to 0.04 per step), also in the zone that does not touch the side;
    its Lysmer dashpots act over the bottom zone's 100 m of the side only (rho vp per
    metre), the automata's bottom layer (half mass) over the other 300 m."""
    model = Model(load_case("inclusion-plane-p-sides", GRID_SIDES), MPI.COMM_SELF)
    g, a = model.solvers["grid"], model.solvers["mca"]
    strip = mca_strip(model.case, model.substeps)
    sp = g.spec
    real = (g._gnodes >= 0) & (g._gnodes <= sp.nx)  # the node columns, no ghosts
    x = sp.x0 + g._gnodes[real] * sp.dx
    z = sp.z0 + np.arange(sp.nz + 1) * sp.dx
    X, Z = np.meshgrid(x, z, indexing="ij")
    got = g._colfac[real][:, None, :] * g._rowfac.T[None, :, :]
    for c in (0, 1):
        assert np.allclose(got[:, :, c], strip(X, Z), rtol=0, atol=1e-15)
    xc = sp.x0 + (np.arange(sp.nx) + 0.5) * sp.dx
    zc = sp.z0 + (np.arange(sp.nz) + 0.5) * sp.dx
    Xc, Zc = np.meshgrid(xc, zc, indexing="ij")
    assert g._zcolfac.shape == (sp.nx + 2,)  # zone columns -1 ... nx (ghosts at both ends)
    assert np.allclose(g._zcolfac[1:-1, None] * g._zrowfac[None, :], strip(Xc, Zc), rtol=0, atol=1e-15)
    # the grid's own strip (10 zones of 10 m) would differ: the frame is what damps it
    own = np.exp(-(0.015 * (10.0 - (Z[0] + 600.0) / 10.0)) ** 2) * ((Z[0] + 600.0) / 10.0 < 10)
    own[(Z[0] + 600.0) / 10.0 >= 10] = 1.0
    assert np.abs(got[0, :, 1] - own).max() > 0.03
    # the zone off the side, its nodes 20 to 80 m above it, is damped too: 50 m up, 10
    # automata of the 20 from the side
    i, k = np.argmin(np.abs(x - 125.0)), np.argmin(np.abs(z + 550.0))
    assert abs(got[i, k, 0] - np.exp(-(0.015 * 10.0) ** 2)) < 1e-15
    rho, vp = 2500.0, 3000.0
    assert np.isclose(g._dbot[:, 1].sum(), rho * vp * 100.0, rtol=1e-12) and g._dbot[:, 1].min() >= 0.0
    zs = a.position[:, 1]
    bottom = np.abs(zs + 597.5) < 1e-6
    assert bottom.sum() == 60 and np.allclose(a.mass[bottom], 0.5 * rho * 25.0, rtol=1e-14)


def test_grid_zones_on_the_entry_side_share_the_load_with_the_automata():
    """The plane wave pushed into the top of :data:`GRID_SIDES`' column with two grid zones
    on the top (90 m of it) and one 20 m below it (past the automata's three loaded rows):
    the grid's side nodes carry the traction over the two zones' 90 m (a node at a zone's
    corner half a segment, none over the void between the zones), the automata's three top
    rows over the other 310 m (shares 15/8, -5/4, 3/8), so the whole side carries it once."""
    zones = ("medium.zones=[{x_min = -100.0, x_max = -50.0, z_min = -30.0, z_max = 0.0}, "
             "{x_min = 20.0, x_max = 60.0, z_min = -50.0, z_max = 0.0}, "
             "{x_min = 100.0, x_max = 150.0, z_min = -60.0, z_max = -20.0}]")
    model = Model(load_case("inclusion-plane-p-sides", GRID_SIDES[:3] + (zones,)), MPI.COMM_SELF)
    g, a = model.solvers["grid"], model.solvers["mca"]
    t = 0.12  # the Ricker's peak
    fg = np.asarray(g.applied_source_force(t)).reshape(-1, 2)[0]
    fa = np.asarray(a.applied_source_force(t)).reshape(-1, 2)[0]
    assert fg[0] == 0.0 and fa[0] == 0.0
    assert np.isclose(fg[1], -1.0e6 * 90.0, rtol=1e-12) and np.isclose(fa[1], -1.0e6 * 310.0, rtol=1e-12)
    loaded = a.position[a._plane_local[0][0]]
    assert sorted(set(np.round(loaded[:, 1], 6))) == [-12.5, -7.5, -2.5]
    x = loaded[:, 0]
    assert not np.any(((x > -100) & (x < -50)) | ((x > 20) & (x < 60))) and np.any((x > 100) & (x < 150))


def test_strip_frame_errors_name_the_setting():
    """``GridSpec.strip_frame`` (set by the model for grid zones inside automata): its
    keys, kinds, extent, pitch and width are checked, and the grid must lie inside it."""
    from parmca.grid import GridSpec
    good = {"boundaries": {"bottom": "absorbing"}, "x_min": -10.0, "x_max": 10.0, "z_min": -10.0, "z_max": 0.0,
            "pitch": 1.0, "width": 4}
    GridSpec(nx=4, nz=4, dx=1.0, x0=-2.0, z0=-10.0, strip_frame=good)
    for bad, words in ((dict(good, pitch=None) | {"extra": 1}, "expected a dict with the keys"),
                       (dict(good, boundaries={"bottom": "sponge"}), "'bottom' -> 'sponge' is not a side"),
                       (dict(good, x_max=-10.0), "is empty"),
                       (dict(good, x_min=0.0), "the grid x [-2.0, 2.0], z [-10.0, -6.0] leaves the medium"),
                       (dict(good, pitch=0.0), "pitch = 0.0 must be > 0 (m)"),
                       (dict(good, width=2.5), "width = 2.5 an integer >= 0")):
        with pytest.raises(ValueError, match="GridSpec.strip_frame") as exc:
            GridSpec(nx=4, nz=4, dx=1.0, x0=-2.0, z0=-10.0, strip_frame=bad)
        assert words in str(exc.value)


def test_strip_errors_name_the_setting():
    """The automata's strip (``MCASpec.strip``, set by the model for zones) must be a
    callable giving one factor in (0, 1] per point."""
    from parmca.mca import MCASpec
    from parmca.mca.loads import strip_factors
    with pytest.raises(ValueError, match="MCASpec.strip = 3.0; must be None"):
        MCASpec(packing="square", strip=3.0)
    x = np.zeros(3)
    for bad in (lambda x, z: 1.5 + 0 * x, lambda x, z: 0 * x, lambda x, z: np.ones(2)):
        with pytest.raises(ValueError, match="MCASpec.strip must give one factor 0 < f <= 1 per point"):
            strip_factors(MCASpec(packing="square", strip=bad), x, x)
    assert np.array_equal(strip_factors(MCASpec(packing="square", strip=lambda x, z: 0.5 + 0 * x), x, x),
                          np.full(3, 0.5))


def test_grid_zone_model_holds_one_contact_per_missing_pair():
    """A grid zone inside automata (``inclusion-grid-plane-p`` with automata of half the
    pitch, 10 m grid): the grid is the zone's 20 x 20 zones, none void; the automata are
    the medium's sites outside it; every automaton beside an edge has one contact, whose
    point lies on the edge with weights summing to one on the edge's two nodes, and no
    automaton has two (the automata's corners are concave: the one diagonal to a grid
    corner has all four of its pairs). Points on the edges belong to the grid."""
    case = load_case("inclusion-grid-plane-p", ("grid.dx=10", "mca.d=5"))
    model = Model(case, MPI.COMM_SELF)
    g, a, zc = model.solvers["grid"], model.solvers["mca"], model.couplings[0]
    assert g.spec.void is None and not g.hole_nodes.any()
    assert a.n_own == 160 * 200 - 40 * 40
    assert zc.nc == 4 * 40 and np.array_equal(np.bincount(zc.gid)[zc.gid], np.ones(zc.nc, dtype=np.int64))
    x = a.position[a.local_index(zc.gid)] + 2.5 * zc.n
    on_x = np.isclose(np.abs(x[:, 0]), 100.0) & (x[:, 1] > -600.0) & (x[:, 1] < -400.0)
    on_z = (np.isclose(x[:, 1], -600.0) | np.isclose(x[:, 1], -400.0)) & (np.abs(x[:, 0]) < 100.0)
    assert np.all(on_x | on_z)
    assert np.allclose(zc.weights.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    assert np.allclose(np.sort(zc.weights, axis=1)[:, :2], 0.0, atol=1e-14)  # two nodes: the edge's
    # the damage watch's layers (one per edge, outside it) are the contacts' automata
    from parmca.coupling.zone import edge_layers
    layers = edge_layers(case, next(r for r in model.layout.regions if r.name == "mca"))
    assert [label.split(" (")[0] for label, _ in layers] == [f"{side} edge of grid zone 0" for side in
                                                             ("left", "right", "bottom", "top")]
    assert np.array_equal(np.sort(np.concatenate([g for _, g in layers])), np.sort(zc.gid))
    m = case.medium
    pts = np.array([[0.0, -500.0], [100.0, -500.0], [-100.0, -600.0], [0.0, -400.0], [101.0, -500.0],
                    [0.0, -399.0]])
    assert list(m.region_at(pts[:, 0], pts[:, 1])) == [1, 1, 1, 1, 0, 0]


#: an L-shaped body of two rectangles sharing 100 m of an edge (the re-entrant corner at
#: (0, -500) m) and a third rectangle meeting the first at its corner point (100, -400) m
TOUCHING = ("grid.dx=10.0", "mca.d=5.0",
            "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -500.0, z_max = -400.0}, "
            "{x_min = -100.0, x_max = 0.0, z_min = -600.0, z_max = -500.0}, "
            "{x_min = 100.0, x_max = 160.0, z_min = -400.0, z_max = -340.0}]")


def test_touching_grid_zones_are_one_body_of_grid():
    """Grid zones inside automata that share a stretch of an edge are one grid body (the
    mirror of :func:`test_touching_zones_are_one_body_of_automata`, the same rectangles):
    one grid over their bounding box, material in the union (the nodes on the shared
    stretch, the re-entrant corner's and the corner point's among them), void and hole
    in the rest of the box; no automaton inside the union; contacts on the union's
    outline only (the same 160 + 48 as the automata body's), each on the two nodes of
    its edge. The automaton in the notch (at the grid's re-entrant corner) has two
    contacts, the two at the corner point two each. A point on the shared stretch
    belongs to the grid, one in the notch to the automata. The damage watch leaves the
    shared stretch out (the second zone's top edge entirely), and ``parmca check``
    names it."""
    from parmca.mca.surface import lattice_pairs
    case = load_case("inclusion-plane-p", TOUCHING + ('medium.regions=["mca", "grid"]',))
    model = Model(case, MPI.COMM_SELF)
    a, g, zc = model.solvers["mca"], model.solvers["grid"], model.couplings[0]
    assert a.n_own == 160 * 200 - (40 * 20 + 20 * 20 + 12 * 12)
    assert (g.spec.nx, g.spec.nz) == (26, 26) and (~g.spec.void).sum() == 20 * 10 + 10 * 10 + 6 * 6
    # material nodes: the bar's 21 x 11, the leg's 11 x 10 below the shared row, the third
    # zone's 7 x 7 but the corner point
    assert g.hole_nodes.sum() == 27 * 27 - (21 * 11 + 11 * 10 + 7 * 7 - 1)
    xn, hole = np.asarray(g.node_position)[g.owned_node_slice], g.hole_nodes[g.owned_node_slice]
    node = lambda x, z: bool(hole[(np.abs(xn[..., 0] - x) < 1e-6) & (np.abs(xn[..., 1] - z) < 1e-6)][0])  # noqa: E731
    assert not any(node(x, z) for x, z in ((-50.0, -500.0), (0.0, -500.0), (100.0, -400.0), (50.0, -500.0)))
    assert node(50.0, -550.0) and node(130.0, -450.0)
    assert zc.nc == 160 + 48 and np.allclose(zc.weights.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    assert np.allclose(np.sort(zc.weights, axis=1)[:, :2], 0.0, atol=1e-14)  # two nodes: the edge's
    pos = a.position[:a.n_own]
    at = lambda x, z: int(np.flatnonzero((np.abs(pos[:, 0] - x) < 1e-9)  # noqa: E731
                                         & (np.abs(pos[:, 1] - z) < 1e-9))[0])
    pairs = lattice_pairs("square", a.ncols, a.nrows, a.gid, a._site_present)
    contacts = np.bincount(zc.gid, minlength=a.n_global)
    for x, z, p, c in ((2.5, -502.5, 2, 2), (97.5, -397.5, 2, 2), (102.5, -402.5, 2, 2), (-2.5, -602.5, 3, 1),
                       (-102.5, -397.5, 4, 0), (50.0 + 2.5, -602.5, 4, 0)):
        assert (pairs[at(x, z)], contacts[a.gid[at(x, z)]]) == (p, c), (x, z)
    assert np.array_equal(case.medium.region_at([-50.0, 0.0, 50.0, 50.0, 100.0, -50.0],
                                                [-500.0, -500.0, -500.0, -550.0, -400.0, -450.0]),
                          [1, 1, 1, 0, 1, 1])
    labels = model.edge_watch.labels
    assert len(labels) == 4 + 3 + 4 and not any("top edge of grid zone 1" in t for t in labels)
    bottom = labels.index("bottom edge of grid zone 0 (z = -500 m, grid inside it)")
    assert len(model.edge_watch._gids[bottom]) == 20  # x in (0, 100) m only
    assert np.isin(np.concatenate(model.edge_watch._gids), a.gid).all()
    text = check_report(case, MPI.COMM_SELF)
    assert "bottom matching line, 100 m shared with zone 1" in text and "30656 automata" in text


def test_touching_zones_are_one_body_of_automata():
    """Zones sharing a stretch of an edge are one body: their automata pair across it (4
    lattice pairs, no contact), the grid's nodes strictly inside the union (those on the
    shared stretch among them) are the hole, and only the union's outline has contacts
    (160 of 5 m around the L, 48 around the third zone); the re-entrant corner's node and
    the node where the third zone meets the first at a corner point are material. A
    point on the shared stretch belongs to the automata, one on the outline to the grid.
    The damage watch leaves the shared stretch out (the second zone's top edge entirely),
    and ``parmca check`` names it."""
    from parmca.case.zones import bodies
    from parmca.mca.surface import lattice_pairs
    case = load_case("inclusion-plane-p", TOUCHING)
    assert bodies(case.medium) == [[0, 1], [2]]
    model = Model(case, MPI.COMM_SELF)
    a, g, zc = model.solvers["mca"], model.solvers["grid"], model.couplings[0]
    assert a.n_own == 40 * 20 + 20 * 20 + 12 * 12
    assert g.spec.void.sum() == 20 * 10 + 10 * 10 + 6 * 6
    assert g.hole_nodes.sum() == 19 * 9 + 9 * 9 + 9 + 5 * 5  # the shared stretch's 9 inner nodes
    xn, hole = np.asarray(g.node_position)[g.owned_node_slice], g.hole_nodes[g.owned_node_slice]
    node = lambda x, z: bool(hole[(np.abs(xn[..., 0] - x) < 1e-6) & (np.abs(xn[..., 1] - z) < 1e-6)][0])  # noqa: E731
    assert node(-50.0, -500.0) and not node(0.0, -500.0) and not node(100.0, -400.0) and not node(50.0, -500.0)
    assert zc.nc == 160 + 48 and np.allclose(zc.weights.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    pos = a.position[:a.n_own]
    pairs = lattice_pairs("square", a.ncols, a.nrows, a.gid, a._site_present)
    row = lambda z: np.abs(pos[:, 1] - z) < 1e-9  # noqa: E731
    assert np.all(pairs[(row(-502.5) | row(-497.5)) & (pos[:, 0] > -97.0) & (pos[:, 0] < -3.0)] == 4)  # across it
    assert np.all(pairs[row(-497.5) & (pos[:, 0] > 0.0) & (pos[:, 0] < 97.0)] == 3)  # the L's bottom edge
    at = lambda x, z: int(np.flatnonzero((np.abs(pos[:, 0] - x) < 1e-9) & row(z))[0])  # noqa: E731
    assert pairs[at(97.5, -402.5)] == 2 and pairs[at(102.5, -397.5)] == 2  # the corner point's automata
    assert pairs[at(-2.5, -497.5)] == 4 and pairs[at(2.5, -497.5)] == 3 and pairs[at(-2.5, -502.5)] == 3
    contacts = np.bincount(zc.gid, minlength=a.n_global)
    assert contacts[a.gid[at(-2.5, -497.5)]] == 0 and contacts[a.gid[at(2.5, -497.5)]] == 1
    assert contacts[a.gid[at(97.5, -402.5)]] == 2 and contacts[a.gid[at(102.5, -397.5)]] == 2
    assert np.array_equal(case.medium.region_at([-50.0, -50.0, 0.0, 100.0, 50.0, -100.0],
                                                [-500.0, -450.0, -500.0, -400.0, -500.0, -550.0]),
                          [1, 1, 0, 0, 0, 0])
    labels = model.edge_watch.labels
    assert len(labels) == 4 + 3 + 4 and not any("top edge of automata zone 1" in t for t in labels)
    bottom = labels.index("bottom edge of automata zone 0 (z = -500 m, grid beyond it)")
    assert len(model.edge_watch._gids[bottom]) == 20  # x in (0, 100) m only
    text = check_report(case, MPI.COMM_SELF)
    assert "bottom matching line, 100 m shared with zone 1" in text and "1344 automata in 3 zones" in text


@pytest.mark.parametrize("lower, words", [
    ("{x_min = -50.0, x_max = 50.0, z_min = -150.0, z_max = -10.0}", None),
    ("{x_min = -50.0, x_max = 0.0, z_min = -150.0, z_max = -10.0}",
     "medium.zones[0] is 10 m thick across that side, fewer than 3 automata of mca.d = 5 m, and no zone it "
     "touches makes up the rest at x = 2.5 m"),
])
def test_a_thin_zone_on_the_load_side_may_be_backed_by_one_it_touches(lower, words):
    """``inclusion-plane-p-sides`` (the plane wave enters through the top, ``surface_load =
    "extrapolated"``: its traction on the three outer layers of automata) with its top zone
    as a 10 m strip (two automata) and the rest below it, touching it along its whole
    edge: the three layers are held, the case is accepted and the load's automata and
    lengths are the one zone's exactly; with the lower zone under half the strip only, the
    third layer is missing beyond it, an error says where."""
    top = "{x_min = -50.0, x_max = 50.0, z_min = -10.0, z_max = 0.0}"
    bottom = "{x_min = -50.0, x_max = 50.0, z_min = -600.0, z_max = -450.0}"
    over = (f"medium.zones=[{top}, {lower}, {bottom}]", "time.duration=0.01")
    if words is not None:
        assert words in error_of(over, case="inclusion-plane-p-sides")
        return
    one = Model(load_case("inclusion-plane-p-sides", ("time.duration=0.01",)), MPI.COMM_SELF).solvers["mca"]
    split = Model(load_case("inclusion-plane-p-sides", over), MPI.COMM_SELF).solvers["mca"]
    assert len(one._plane) == len(split._plane) == 1
    for a, b in zip(one._plane[0], split._plane[0]):
        assert np.array_equal(np.asarray(a), np.asarray(b))
    assert len(one._plane[0][0]) == 3 * 20
def _spanning_forms(case):
    """A line case (``stacking = "x" | "z"``, two regions, one matching line) written as a
    zone that spans the medium, both ways round: each region as the background and the
    other as the zone, whose one matching edge is the line. Returns the overrides."""
    m = case.medium
    line = m.matching_lines[0]
    boxes = {"x": ({"x_min": m.x_min, "x_max": line, "z_min": -m.depth, "z_max": 0.0},
                   {"x_min": line, "x_max": m.x_max, "z_min": -m.depth, "z_max": 0.0}),
             "z": ({"x_min": m.x_min, "x_max": m.x_max, "z_min": line, "z_max": 0.0},
                   {"x_min": m.x_min, "x_max": m.x_max, "z_min": -m.depth, "z_max": line})}[m.stacking]
    forms = []
    for k, box in enumerate(boxes):  # region k as the zone, the other as the background
        zone = ", ".join(f"{key} = {value!r}" for key, value in box.items())
        forms.append(('medium.stacking="zones"', "medium.matching_lines=[]",
                      f'medium.regions=["{m.regions[1 - k]}", "{m.regions[k]}"]', f"medium.zones=[{{{zone}}}]"))
    return forms


def _line_cases():
    from parmca.case.load import builtin_names
    return [n for n in builtin_names() if load_case(n).medium.stacking != "zones"
            and len(load_case(n).medium.regions) == 2]


@pytest.mark.parametrize("name", _line_cases())
def test_every_line_case_is_a_zone_that_spans_the_medium(name):
    """Every built-in case with a straight matching line, written as a zone that spans the
    medium (either region as the zone), is the same case: the medium holds a spanning
    zone in its line form (``parmca.case.zones.spanning_layout``), so the settings are
    equal and the run, which reads nothing else, is the line case's bit for bit
    (``test_a_spanning_zone_runs_the_line_case_bit_for_bit``). Hexagonal packing and
    the lines' sub-steps (``mca.substeps = 0``: ``grid.dx / mca.d``) come with it."""
    line = load_case(name)
    for form in _spanning_forms(line):
        zoned = load_case(name, form)
        assert zoned == line, form
        assert case_toml(zoned) == case_toml(line)  # what parmca show prints, and a checkpoint compares
        assert zoned.medium.spanning_zone is not None and line.medium.spanning_zone is None
        assert zoned.substeps() == line.substeps()
    report = check_report(load_case(name, _spanning_forms(line)[1]), None, ranks=1)
    assert f"spans the medium with one matching edge: read as stacking '{line.medium.stacking}'" in report


def test_a_spanning_zone_runs_the_line_case_bit_for_bit():
    """A horizontal line with automata of half the pitch (two sub-steps through the
    line's sub-stepped grid edge), 20 x 40 grid zones, the plane P wave through the line
    and past the receiver 30 m above it, and the same medium written as a grid zone
    spanning the bottom of automata: the receivers' traces agree bit for bit
    (the same engine, the same operations)."""
    from parmca.run import simulate
    small = ("medium.x_min=-100", "medium.x_max=100", "medium.depth=400", "medium.matching_lines=[-200.0]",
             "grid.dx=10", "mca.d=5", "boundaries.absorbing_width=60", "time.duration=0.2",
             'receivers=[{name = "below", x = 0.0, z = -230.0}, {name = "above", x = 0.0, z = -170.0}]')
    zone = ('medium.stacking="zones"', "medium.matching_lines=[]", 'medium.regions=["mca", "grid"]',
            "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -400.0, z_max = -200.0}]")
    line = load_case("plane-p-grid-to-mca-horizontal", small)
    assert line.substeps() == 2
    runs = [simulate(load_case("plane-p-grid-to-mca-horizontal", small + extra), MPI.COMM_SELF)
            for extra in ((), zone)]
    assert np.abs(runs[0].trace[1]).max() > 0.5 * np.abs(runs[0].trace[0]).max() > 0.0  # the pulse crossed
    assert np.array_equal(runs[0].trace, runs[1].trace) and np.array_equal(runs[0].trace_time, runs[1].trace_time)
