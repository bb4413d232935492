"""Automata zones inside the grid: the case settings, their errors, and the geometry the
model builds from them (:mod:`parmca.case.zones`, :mod:`parmca.coupling.zone`)."""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import CaseError, load_case
from parmca.check import check_report
from parmca.model import Model

ZONE = "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -400.0}]"


def error_of(overrides, case="inclusion-plane-p"):
    with pytest.raises(CaseError) as exc:
        load_case(case, overrides)
    return str(exc.value)


@pytest.mark.parametrize("overrides, words", [
    (("medium.zones=[]",), "exactly one automata zone"),
    ((ZONE[:-1] + ", {x_min = 150.0, x_max = 200.0, z_min = -600.0, z_max = -400.0}]",), "exactly one"),
    (('medium.regions=["mca", "grid"]',), "grid zone inside automata is not built yet"),
    (("medium.matching_lines=[0.0]",), "leave matching_lines out"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -397.0}]",),
     "z_max = -397 m must lie on a grid line"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -600.0, z_max = -650.0}]",), "must be greater"),
    (("medium.zones=[{x_min = -500.0, x_max = 100.0, z_min = -600.0, z_max = -400.0}]",), "leaves the medium"),
    (("medium.zones=[{x_min = -400.0, x_max = 400.0, z_min = -600.0, z_max = -400.0}]",), "spans the medium"),
    (("mca.packing=hex",), "'square' only"),
    (("mca.substeps=2", "mca.d=2.5"), "sub-steps around a zone"),
    (("medium.zones=[{x_min = -400.0, x_max = 100.0, z_min = -600.0, z_max = -400.0}]",
      "boundaries.left=absorbing"), "touches the left side of the medium, which is absorbing"),
    (("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -1000.0, z_max = -400.0}]",),
     "plane wave on the bottom side"),
    (('medium.stacking="x"',), "zones needs medium.stacking = 'zones'"),
])
def test_zone_errors_name_the_setting(overrides, words):
    assert words in error_of(overrides)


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


def test_surface_zone_has_no_contacts_on_the_free_surface():
    model = Model(load_case("lamb-zone", ("medium.x_min=-400.0", "medium.x_max=400.0", "medium.depth=300.0",
                                          "boundaries.absorbing_width=50.0", "receiver_lines=[]")),
                  MPI.COMM_SELF)
    zc = model.couplings[0]
    assert zc.nc == 2 * 30 + 60  # the two vertical edges and the bottom, not the surface
    assert not np.any(zc.n[:, 1] > 0.5)


def test_check_describes_the_zone():
    text = check_report(load_case("lamb-zone"), MPI.COMM_SELF, ranks=2)
    line = next(t for t in text.splitlines() if t.startswith("zone 0"))
    assert "x [-150, 150] m, z [-150, 0] m (1800 grid zones void)" in line
    assert "left matching line" in line and "top on the free side" in line
