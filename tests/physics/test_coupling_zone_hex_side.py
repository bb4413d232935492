"""Hexagonal zones on a free vertical side of the medium (parmca/mca/surface.py, "The
vertical free sides of the hexagonal packing"; docs/zones.md, "Zones on the sides of the
medium").

Rows of ``N`` hexagonal automata alternate a quarter cell either way, so ``2N - 1``
slanted pairs cross each gap between two rows and, at a free side, the rows carried
``sigma_zz`` over their width less ``d/2`` where the grid beside them carries it over the
whole width. The pair of each gap that joins the two rows' end automata, and a zone
edge's contact that is half such a pair, now have stiffer normal and shear springs, whose
extra force under the side's uniform state is vertical and a quarter automaton wide.

References: the patch test (the uniform strain that leaves the side unloaded: no
automaton accelerates, every averaged stress the continuum's, the grid's node where the
zone's edge meets the side loaded as the continuum would load it), and the same medium
all in grid (an invisible zone).
"""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.mca.records import ST_XX, ST_XZ, ST_ZZ
from parmca.model import Model
from parmca.run import simulate
from tests.physics.test_coupling_zone import BLOCK, _block_material, _uniform_strain_rate_steps
from tests.physics.test_coupling_zone_hex import HEX, _contact_scale


@pytest.mark.parametrize("grid_zone, side", [(False, "left"), (False, "right"), (True, "left")],
                         ids=["automata-zone-left", "automata-zone-right", "grid-zone-left"])
@pytest.mark.parametrize("vs", [1732.0508, 1500.0, 1000.0], ids=["nu-0.25", "nu-0.33", "nu-0.44"])
def test_hex_side_corner_under_a_traction_free_strain(grid_zone, side, vs):
    """A hexagonal zone on a free side of the closed block (140 m x 65 m, 15 rows of
    5 m), or a grid zone there inside hexagonal automata, under the uniform strain rate
    that leaves the side unloaded (``e (z z - kappa x x)``), after the first step of
    stress, at Poisson's ratios 0.25, 0.33 and 0.44 (vp 3000 m/s).

    * No automaton accelerates (bound 1e-6 of one contact's force; measured 2e-8), and
      every automaton's averaged stress is the continuum's ``sigma_zz`` (bound 1e-6;
      measured 6e-8 to 1.6e-7). Without the side's averaged-stress term (``M_t``) the
      end automata read 1.5 ``sigma_zz``.
    * The grid's node where the zone's top or bottom edge meets the side: off by 0.0088,
      0.0075 and 0.0039 of one contact's force (the grid zone 0.026, 0.022, 0.012); bound
      0.04. Before, with plain end pairs, 0.29, 0.25 and 0.13 (0.30, 0.26, 0.13): the
      rows' missing quarter automaton at each side, a net force no weights could move.
      With the end pairs stiffened but the side corners' weights unfitted, 0.146 at nu =
      1/4: the total was right, its share between the corner node and the next one not.
    """
    xz = "x_min = -100.0, x_max = 40.0" if side == "left" else "x_min = -40.0, x_max = 100.0"
    zone = f"medium.zones=[{{{xz}, z_min = -165.0, z_max = -100.0}}]"
    grid = ('medium.regions=["mca", "grid"]',) if grid_zone else ()
    case = load_case("inclusion-plane-p", BLOCK + grid + (HEX, zone, "mca.d=5.0", "grid.kinematics=small",
                                                          f"materials.rock.vs={vs}"))
    m, dx = case.medium, case.grid.dx
    assert (m.zones[0].x_min == m.x_min) if side == "left" else (m.zones[0].x_max == m.x_max)
    model = Model(case, MPI.COMM_SELF)
    g, a = model.solvers["grid"], model.solvers["mca"]
    _, _, kap = _block_material(vs=vs)
    e = 2.0e-4
    x, st, v0_grid, v0_mca, x_mca = _uniform_strain_rate_steps(model, np.diag([-kap * e, e]), steps=2)

    def away(p):  # four grid zones from every side but the zone's
        ok = (p[..., 1] < -4 * dx) & (p[..., 1] > -m.depth + 4 * dx)
        return ok & ((p[..., 0] < m.x_max - 4 * dx) if side == "left" else (p[..., 0] > m.x_min + 4 * dx))
    o = g.owned_node_slice
    sel = away(x[o]) & ~g.hole_nodes[o]
    scale = _contact_scale(st.dt, 5.0)
    dv_grid = np.abs(np.asarray(g.node_velocity)[o] - v0_grid[o]).max(axis=-1)[sel] / scale
    am = away(x_mca)
    dv_mca = np.abs(np.asarray(a.velocity) - v0_mca).max(axis=1)[am] / scale
    stress = np.asarray(a.stress_state)[:, [ST_XX, ST_ZZ, ST_XZ]][am]
    szz = np.median(stress[:, 1])
    edge = m.x_min if side == "left" else m.x_max
    assert abs(szz) > 0 and np.any(np.abs(x_mca[am][:, 0] - edge) < 0.3 * 5.0)  # the side column is checked
    err = np.abs(stress - np.array([0.0, szz, 0.0])).max() / abs(szz)
    print(f"grid node {dv_grid.max():.4f}, automata {dv_mca.max():.3g} (of one contact's force), stress {err:.3g}")
    assert dv_mca.max() < 1e-6, f"automata accelerate: {dv_mca.max():.3g}"
    assert err < 1e-6, f"an automaton's averaged stress is off by {err:.3g} of sigma_zz"
    assert dv_grid.max() < 0.04, f"grid nodes: {dv_grid.max():.3g}"


#: receiver lines over, beside and under the zone, 100 m past its corners
#: (benchmarks/zone_sides.py)
SIDE_RECEIVERS = ('receiver_lines=[{name = "behind", x_start = 400.0, x_end = 100.0, z_start = -300.0, '
                  'z_end = -300.0, count = 31}, {name = "beside", x_start = 150.0, x_end = 150.0, '
                  'z_start = -650.0, z_end = -350.0, count = 31}, {name = "before", x_start = 400.0, '
                  'x_end = 100.0, z_start = -700.0, z_end = -700.0, count = 31}]')


def test_hex_zone_on_a_free_side_is_invisible():
    """``inclusion-plane-p``'s plane P wave rising along a hexagonal automata zone of 200 m
    x 195 m on the medium's free right side (x [200, 400] m, z [-600, -405] m, 45 rows of
    5 m), against the same medium all in grid, at 5 m and 4e-4 s. The scattered field
    (normalised L2, both components) behind / beside / before the zone: 0.36% / 0.33% /
    0.33%; bound 0.6% on each line. With plain end pairs 3.4% / 1.0% / 0.67%, and for
    the zone 65 m high (``python benchmarks/zone_sides.py --sides free --packing hex``)
    1.85% / 0.60% / 0.77% at 5 m and 0.89% / 0.32% / 0.38% at 2.5 m (first order), now
    0.18% / 0.24% / 0.34% and 0.058% / 0.053% / 0.097% (second order; a square zone on
    the side 0.13% / 0.19% / 0.31% at 5 m, a hexagonal one 5 m short of the side
    0.072% / 0.22% / 0.32%)."""
    over = ("grid.dx=5.0", "mca.d=5.0", "time.dt=0.0004", SIDE_RECEIVERS, "boundaries.right=free")
    ref_case = load_case("inclusion-plane-p-grid", over)
    ref = simulate(ref_case, MPI.COMM_SELF).trace
    case = load_case("inclusion-plane-p", over + (HEX, "medium.zones=[{x_min = 200.0, x_max = 400.0, "
                                                       "z_min = -600.0, z_max = -405.0}]"))
    assert case.medium.zones[0].x_max == case.medium.x_max
    got = simulate(case, MPI.COMM_SELF).trace
    names = np.array(case.receiver_points()[0])
    for line in ("behind", "beside", "before"):
        sel = np.char.startswith(names, line)
        err = float(np.sqrt(np.sum((got[sel] - ref[sel]) ** 2) / np.sum(ref[sel] ** 2)))
        print(f"{line}: {100 * err:.3f}%")
        assert err < 0.006, f"{line}: {100 * err:.2f}%"
