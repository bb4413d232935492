"""The fitted corner weights of hexagonal zones (parmca/coupling/corner_fit.py), checked on
the contacts of a zone inside a closed block (tests/physics/test_coupling_zone_hex.py):
what they must keep (each contact's weights sum to one and reproduce a linear field at
its point) and what they are for (the patch test's loads, equation (1) of the module);
and the target itself, against the divergence theorem."""
import numpy as np
import pytest

from parmca.coupling import corner_fit, zone
from parmca.mca.packing import geometry
from tests.physics.test_coupling_zone_hex import _hex_block


def _contacts(zone_name, d, fit=True, monkeypatch=None):
    model = _hex_block(zone_name, d, kinematics="small")
    case = model.case
    grid_ext = next(r for r in model.layout.regions if r.name == "grid")
    mca_ext = next(r for r in model.layout.regions if r.name == "mca")
    if not fit:
        monkeypatch.setattr(corner_fit, "inner_corners", lambda case, grid_ext: np.zeros((0, 2)))
    zc = zone.zone_contacts(case, grid_ext, mca_ext)
    return case, grid_ext, zc


def _node_xz(grid_ext, zc, dx):
    keys = zc.node_keys[zc.nodes]
    nk = zc.nz + 1
    return grid_ext.x_min + keys // nk * dx, grid_ext.z_min + keys % nk * dx


@pytest.mark.parametrize("zone_name, d", [("inside", 5.0), ("grid-inside", 5.0), ("L", 5.0), ("inside", 2.5)])
def test_fitted_weights_keep_momentum_and_linear_exactness(zone_name, d):
    """Every contact's weights sum to one (each force once on the grid) and carry a
    linear field of the grid to its contact point ``x + q n`` exactly (bound 1e-12 of the
    pitch)."""
    case, grid_ext, zc = _contacts(zone_name, d)
    xj, zj = _node_xz(grid_ext, zc, case.grid.dx)
    q = geometry("hex", d).q
    assert zc.weights.shape[1] > 8  # some contacts were fitted, on more nodes than their windows'
    assert np.abs(zc.weights.sum(axis=1) - 1.0).max() < 1e-12
    for got, want in (((zc.weights * xj).sum(axis=1), zc.x + q * zc.n[:, 0]),
                      ((zc.weights * zj).sum(axis=1), zc.z + q * zc.n[:, 1])):
        assert np.abs(got - want).max() < 1e-12 * case.grid.dx


@pytest.mark.parametrize("zone_name", ["inside", "grid-inside", "L"])
def test_fit_restores_the_edge_loads_at_the_corners(zone_name, monkeypatch):
    """Equation (1) of the module: without the fit the corner nodes miss ``m_j`` by 0.19-0.38
    of ``S`` (d = dx) while the straight edges meet it to round-off (the target moves the
    top and bottom edges to where the automata end, so their misfit is no error); with it
    every node is within 0.03 of ``S`` (measured 0.011-0.024, at the fits' outer nodes)."""
    case, grid_ext, plain = _contacts(zone_name, 5.0, fit=False, monkeypatch=monkeypatch)
    before = corner_fit.load_misfit(case, grid_ext, plain)
    assert before.max() > 0.15 and np.median(before) < 1e-12
    monkeypatch.undo()
    case, grid_ext, fitted = _contacts(zone_name, 5.0)
    after = corner_fit.load_misfit(case, grid_ext, fitted)
    assert after.max() < 0.03, f"largest misfit of the loads {after.max():.3g} of S"


@pytest.mark.parametrize("zone_name", ["inside", "grid-inside", "L"])
def test_edge_moments_close_and_match_the_contacts_first_moment(zone_name):
    """The target ``m_j`` over a closed outline sums to zero, and its first moment
    ``sum_j x_j m_j^T`` is the contacts' ``sum_c S p_c n_c^T``, which no weights that
    reproduce a linear field can change: by the divergence theorem both are the
    automata body's area times the identity (for a grid zone, minus its area), the body
    ending half a row beyond its outer rows (to 1e-9 of it)."""
    case, grid_ext, zc = _contacts(zone_name, 5.0)
    dx = case.grid.dx
    i, k = np.meshgrid(np.arange(grid_ext.columns + 1), np.arange(int(grid_ext.items_per_column) + 1), indexing="ij")
    i, k = i.ravel(), k.ravel()
    m = corner_fit.edge_moments(case, grid_ext, i, k, np.unique(zc.z), 0.5 * np.sqrt(3) * 5.0)
    xj = np.stack([grid_ext.x_min + i * dx, grid_ext.z_min + k * dx], axis=1)
    geo = geometry("hex", 5.0)
    p = np.stack([zc.x + geo.q * zc.n[:, 0], zc.z + geo.q * zc.n[:, 1]], axis=1)
    t_contacts = geo.contact * p.T @ zc.n
    t_target = xj.T @ m
    area = abs(t_target[0, 0])
    assert np.abs(m.sum(axis=0)).max() < 1e-9 * dx
    assert area > 1000.0 and np.abs(t_target - t_target[0, 0] * np.eye(2)).max() < 1e-9 * area
    assert np.abs(t_contacts - t_target).max() < 1e-9 * area


def test_square_packing_is_not_fitted():
    """The square packing's corners pass the patch test with their bilinear weights
    (tests/physics/test_coupling_zone.py): its contacts keep four nodes."""
    from mpi4py import MPI

    from parmca.case import load_case
    from parmca.model import Model
    from tests.physics.test_coupling_zone import BLOCK, ZONES

    model = Model(load_case("inclusion-plane-p", BLOCK + ZONES["inside"]), MPI.COMM_SELF)
    grid_ext = next(r for r in model.layout.regions if r.name == "grid")
    mca_ext = next(r for r in model.layout.regions if r.name == "mca")
    assert zone.zone_contacts(model.case, grid_ext, mca_ext).weights.shape[1] == 4
