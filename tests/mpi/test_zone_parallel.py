"""An automata zone inside the grid gives the same answer on any number of ranks.

Reference: the 1-rank run of the same case (``inclusion-plane-p`` at 10 m). The zone's
contacts are evaluated by the owner of their automaton, copied (never summed) between
ranks, and every grid node sums the reactions in the global contact order, so the
receiver traces and all snapshot fields (NaN inside the grid's hole) agree bit for bit,
with the strips of both regions cutting through the zone (2 and 3 ranks shared, the
grid in 2 x 2 blocks) or one rank group per region (split), and with the zone's
automata on 2 x 2 blocks (each stretch of an edge traded between its two owners only,
parmca/coupling/zone.py); also when pairs break inside the zone (``impact-hybrid``), on
automata blocks across their corner, and after a restart on another decomposition; and
with automata of half the pitch taking two sub-steps per grid step (two zones: strips
shared and split; 1 x 2 blocks with ``PARMCA_TEST_FULL=1``), the sub-stepped runs in the
jobs of the common step's. Grid zones inside automata likewise, with the same contacts
(two of different materials, the first cut by the strips of both regions), their runs in
the same jobs as the two automata zones'.
"""
import shutil

import h5py
import numpy as np
import pytest

from tests.conftest import read_finished_run, run_cli_jobs, run_mpi
from tests.mpi.test_restart import assert_same_output
from tests.sizes import FULL, full_only

CASE = ["inclusion-plane-p", "--set", "grid.dx=10", "--set", "mca.d=10", "--set", "time.duration=0.3",
        "--set", "output.snapshot_interval=0.1"]


#: automata of half the pitch with two sub-steps per grid step: the grid's nodes at the
#: zones' edges take the sub-steps (parmca.coupling.zone, "Sub-steps")
SUBSTEPS = ("--set", "mca.d=5", "--set", "mca.substeps=2")


def run(nranks, out, placement, extra=()):
    run_mpi(nranks, ["-m", "parmca.cli", "run", *CASE, *extra, "--set", f"layout.placement={placement}",
                     "--out", out], timeout=300)
    return read_finished_run(out / "parmca.h5")


#: the grid and the automata both on 1 x 2 blocks (cut in z)
BLOCKS_1X2 = ("--set", "layout.grid_blocks=[1,2]", "--set", "layout.mca_blocks=[1,2]")


def run_many(nranks, out, placement, variants, extra=()):
    """``{name: output}`` of the case with each of ``variants`` (``{name: extra
    arguments}``), one after the other in one MPI job (:func:`tests.conftest.run_cli_jobs`)."""
    run_cli_jobs(out, [(key, nranks, [*CASE, *extra, *more, "--set", f"layout.placement={placement}"], None)
                       for key, more in variants.items()], timeout=300)
    return {key: read_finished_run(out / key / "parmca.h5") for key in variants}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run(1, tmp_path_factory.mktemp("serial"), "auto")


def test_hole_is_written_as_nan(serial):
    """The grid's nodes inside the zone and its void zones are NaN in the snapshots; the
    nodes on the zone's edge are not."""
    vx = serial["grid/vx"]
    # nodes: x = -400 + 10 i, z = -1000 + 10 k; the zone is x in [-100, 100], z in [-600, -400]
    inside = vx[:, 31:50, 41:60]
    assert np.isnan(inside).all()
    assert np.isfinite(vx[:, 30, 40:61]).all() and np.isfinite(vx[:, 50, 40:61]).all()
    assert np.isfinite(vx[:, 30:51, 40]).all() and np.isfinite(vx[:, 30:51, 60]).all()
    assert np.isnan(serial["grid/pressure"][:, 30:50, 40:60]).all()
    assert np.isfinite(np.delete(serial["grid/pressure"][-1], np.s_[30:50], axis=0)).all()


@pytest.mark.parametrize("nranks, placement, extra", [
    pytest.param(2, "shared", (), id="2-shared"), pytest.param(2, "split", (), id="2-split"),
    pytest.param(3, "shared", (), id="3-shared"),
    pytest.param(4, "shared", ("--set", "layout.grid_blocks=[2,2]"), id="4-blocks-2x2")])
def test_zone_rank_count_invariance(serial, nranks, placement, extra, tmp_path):
    """2 shared ranks (the strips of both regions cutting the zone at x = 0), 2 split, 3
    shared ranks, and the grid in 2 x 2 blocks (4 ranks, oversubscribed on 2 cores: 2-3 s
    each)."""
    got = run(nranks, tmp_path, placement, extra)
    assert np.abs(serial["receivers"]).max() > 0
    for key, ref in serial.items():
        assert np.array_equal(got[key], ref, equal_nan=True), f"{key} differs on {nranks} ranks ({placement})"


def test_zone_on_automata_blocks_is_bit_for_bit_one_rank(serial, tmp_path):
    """The zone's 20 x 20 automata on 2 x 2 blocks and the grid on 2 x 2 blocks (4 ranks,
    shared): every rank holds a corner of the zone, two stretches of its edges and their
    nodes, and trades them with the two ranks across its block edges only. Traces and
    every snapshot field are those of one rank."""
    got = run(4, tmp_path, "shared", ("--set", "layout.mca_blocks=[2,2]", "--set", "layout.grid_blocks=[2,2]"))
    for key, ref in serial.items():
        assert np.array_equal(got[key], ref, equal_nan=True), f"{key} differs on 2 x 2 automata blocks"


FRACTURE = ["impact-hybrid", "--set", "grid.dx=4", "--set", "mca.d=4", "--set", "time.duration=0.07",
            "--set", "output.snapshot_interval=0.035"]
#: impact-hybrid with hexagonal automata (at 4 m its zone's bottom, z = -80 m, lies half
#: a row below a row laid from the surface to 0.016 m: parmca/case/zone_rows.py), run to
#: 0.09 s: its first pairs break at 0.037 s (119 broken by 0.09 s)
FRACTURE_HEX = ["impact-hybrid", "--set", "grid.dx=4", "--set", "mca.d=4", "--set", "time.duration=0.09",
                "--set", "output.snapshot_interval=0.045", "--set", "mca.packing=hex"]
#: a cavity whose wall carries the pressure (docs/cavities.md), cracking the zone
#: around it at 4 m; the hole and its wall cut by the strips at x = 0
BLAST = ["blast-hybrid", "--set", "grid.dx=4", "--set", "mca.d=4", "--set", "time.duration=0.07",
         "--set", "output.snapshot_interval=0.035"]
#: the blast in automata with a grid zone that its cracks run into (tests/physics/test_zone_blast.py)
BLAST_GRID_ZONE = ["blast-mca", "--set", "medium.regions=['mca', 'grid']", "--set", "medium.stacking=zones",
                   "--set", "medium.zones=[{x_min = 28.0, x_max = 92.0, z_min = -92.0, z_max = -28.0}]",
                   "--set", "grid.dx=4", "--set", "mca.d=4", "--set", "time.duration=0.07",
                   "--set", "output.snapshot_interval=0.035"]


def run_fracture(nranks, out, placement):
    """impact-hybrid, blast-hybrid and the blast next to a grid zone at 4 m, one after
    the other in one MPI job."""
    cases = {"impact": FRACTURE, "blast": BLAST, "blast-grid-zone": BLAST_GRID_ZONE, "impact-hex": FRACTURE_HEX}
    run_cli_jobs(out, [(key, nranks, [*args, "--set", f"layout.placement={placement}"], None)
                       for key, args in cases.items()], timeout=300)
    got = {}
    for key in cases:
        with h5py.File(out / key / "parmca.h5", "r") as f:
            assert f.attrs["finished"]
            got[key] = {"receivers": f["receivers/velocity"][...], "broken": f["snapshots/mca/broken"][...],
                        "mca/x": f["snapshots/mca/x"][...], "grid/vz": f["snapshots/grid/vz"][...]}
    return got


@pytest.fixture(scope="module")
def serial_fracture(tmp_path_factory):
    return run_fracture(1, tmp_path_factory.mktemp("serial_fracture"), "auto")


@pytest.mark.parametrize("nranks, placement", [(2, "shared"), (3, "split")])
def test_zone_fracture_rank_count_invariance(serial_fracture, nranks, placement, tmp_path):
    """Pairs break inside the zone (impact-hybrid at 4 m, square and hexagonal;
    blast-hybrid at 4 m, a cavity whose wall the strips cut) and up to a grid zone
    inside the automata (the blast next to one): the broken pairs per automaton, the automata's positions, the grid
    and the traces are the same bit for bit."""
    got = run_fracture(nranks, tmp_path, placement)
    for case, serial in serial_fracture.items():
        assert np.nansum(serial["broken"][-1]) > 0, f"{case}: the load must break pairs"
        for key, ref in serial.items():
            assert np.array_equal(got[case][key], ref, equal_nan=True), \
                f"{case}: {key} differs on {nranks} ranks ({placement})"


#: two zones (the second lower, of a softer material), the first cut by the strips of
#: both regions on 2 shared ranks (at x = 0); and two in the bottom corners, on the side
#: the plane wave enters through and on the left and right sides, made absorbing: their
#: automata take the wave's load and continue the grid's strip from the first step
TWO_ZONES = ["--set", "medium.zones=[{x_min = -400.0, x_max = -340.0, z_min = -1000.0, z_max = -900.0}, "
             "{x_min = -100.0, x_max = 20.0, z_min = -600.0, z_max = -400.0}, "
             "{x_min = 40.0, x_max = 100.0, z_min = -550.0, z_max = -450.0}, "
             "{x_min = 340.0, x_max = 400.0, z_min = -1000.0, z_max = -900.0}]",
             "--set", "boundaries.left=absorbing", "--set", "boundaries.right=absorbing",
             "--set", "materials.soft={rho = 2000.0, vp = 2000.0, vs = 1000.0}",
             "--set", "inclusions=[{shape = 'rectangle', x_min = 40.0, x_max = 100.0, z_min = -550.0, "
             "z_max = -450.0, material = 'soft'}]"]


#: grid zones inside automata (the automata over the medium, the grid over the zones'
#: bounding box x [-100, 100] m): two, of different materials, the first cut at x = 0 by
#: the strips of both regions on 2 shared ranks; the grid's stable step (1.67e-3 s) is
#: below the automata's. Its settings follow TWO_ZONES' (the later wins).
GRID_ZONES = ("--set", "medium.regions=['mca', 'grid']", "--set", "time.dt=1.6e-3",
              "--set", "medium.zones=[{x_min = -100.0, x_max = 20.0, z_min = -600.0, z_max = -400.0}, "
              "{x_min = 40.0, x_max = 100.0, z_min = -550.0, z_max = -450.0}]")


#: a zone across the medium (two matching edges, no line form: docs/zones.md), from the
#: absorbing left side to the absorbing right one, cut at x = 0 by the shared strips of
#: both regions and by both sides' strips. Its setting follows TWO_ZONES' (the later wins).
LAYER = ("--set", "medium.zones=[{x_min = -400.0, x_max = 400.0, z_min = -600.0, z_max = -400.0}]")

#: touching automata zones: an L-shaped body (x [-100, 100] m, z [-500, -400] m over
#: x [-100, 40] m, z [-600, -500] m; re-entrant corner at (40, -500) m) and a third zone
#: meeting its corner point (100, -400) m; the shared strips cut the grid at x = 0 (the
#: shared stretch's nodes) and the automata's box x [-100, 160] m at x = 30 m (pairs across
#: the shared stretch on both sides of the cut). Its settings follow TWO_ZONES'.
TOUCHING = ("--set", "medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -500.0, z_max = -400.0}, "
            "{x_min = -100.0, x_max = 40.0, z_min = -600.0, z_max = -500.0}, "
            "{x_min = 100.0, x_max = 160.0, z_min = -400.0, z_max = -340.0}]")

#: grid zones on the sides of the medium: one at the free surface (the top made free),
#: one on the left side (made roller), one on the absorbing right side, inside its 150 m
#: strip (the grid takes the automata's strip there and its dashpots on the side), and
#: one on the bottom the plane wave enters through (the grid's side nodes load its
#: stretch), the grid over their bounding box x [-400, 400] m, z [-1000, 0] m, void
#: between them; on 2 shared ranks the strips of both regions cut the surface and the
#: bottom zones at x = 0. Its settings follow TWO_ZONES' (the later wins).
GRID_SIDES = ("--set", "medium.regions=['mca', 'grid']", "--set", "time.dt=1.6e-3", "--set", "boundaries.top=free",
              "--set", "boundaries.left=roller",
              "--set", "medium.zones=[{x_min = -300.0, x_max = 20.0, z_min = -100.0, z_max = 0.0}, "
              "{x_min = -400.0, x_max = -340.0, z_min = -550.0, z_max = -450.0}, "
              "{x_min = 300.0, x_max = 400.0, z_min = -550.0, z_max = -450.0}, "
              "{x_min = -50.0, x_max = 50.0, z_min = -1000.0, z_max = -900.0}]")

#: touching grid zones inside automata, one grid body: the rectangles of TOUCHING given to
#: a grid (over their bounding box x [-100, 160] m, z [-600, -340] m, void in the notch
#: x [40, 100] m, z [-600, -500] m and beyond the corner point); the shared strips cut the
#: automata at x = 0 and the grid at x = 30 m, both across the shared stretch z = -500 m.
#: Its settings follow TWO_ZONES' (the later wins)
GRID_TOUCHING = ("--set", "medium.regions=['mca', 'grid']", "--set", "time.dt=1.6e-3") + TOUCHING[:2]

#: a near-surface layer of automata across the medium (one matching edge, z = -100 m, from
#: the absorbing left side to the absorbing right one, in both their strips; the top made
#: free) with a zone hanging from it (x [200, 300] m, z [-200, -100] m: one body across
#: the medium), beside the two middle zones of TWO_ZONES: the zone engine, not the line
#: form; the shared strips cut the layer and the first zone below it at x = 0. Its
#: settings follow TWO_ZONES' (the later wins)
SURFACE_LAYER = ("--set", "boundaries.top=free",
                 "--set", "medium.zones=[{x_min = -400.0, x_max = 400.0, z_min = -100.0, z_max = 0.0}, "
                 "{x_min = 200.0, x_max = 300.0, z_min = -200.0, z_max = -100.0}, "
                 "{x_min = -100.0, x_max = 20.0, z_min = -600.0, z_max = -400.0}, "
                 "{x_min = 40.0, x_max = 100.0, z_min = -550.0, z_max = -450.0}]")

#: hexagonal automata (parmca/case/zone_rows.py): two zones inside the medium, 130 m
#: high (15 rows of 10 m but for 0.1 m) and 130 m apart, their rows centred by one
#: phase, the first cut by the shared strips at x = 0, and the two bottom-corner zones
#: of TWO_ZONES made 90 m high (their tops where that phase puts a row half a row
#: below them), on the plane wave's side; and two grid zones inside hexagonal automata,
#: their edges where the rows from the surface fit them. Their settings follow
#: TWO_ZONES' (the later wins)
HEX = ("--set", "mca.packing=hex",
       "--set", "medium.zones=[{x_min = -400.0, x_max = -340.0, z_min = -1000.0, z_max = -910.0}, "
       "{x_min = -100.0, x_max = 20.0, z_min = -650.0, z_max = -520.0}, "
       "{x_min = 40.0, x_max = 100.0, z_min = -520.0, z_max = -390.0}, "
       "{x_min = 340.0, x_max = 400.0, z_min = -1000.0, z_max = -910.0}]")
#: the same hexagonal zones with the left and right sides free: the corner zones' end
#: pairs and contacts on them stiffened, their corners with the sides fitted
#: (parmca/mca/surface.py, "The vertical free sides of the hexagonal packing")
HEX_FREE = HEX + ("--set", "boundaries.left=free", "--set", "boundaries.right=free")
GRID_HEX = ("--set", "mca.packing=hex", "--set", "medium.regions=['mca', 'grid']", "--set", "time.dt=1.6e-3",
            "--set", "medium.zones=[{x_min = -100.0, x_max = 20.0, z_min = -780.0, z_max = -650.0}, "
            "{x_min = 40.0, x_max = 100.0, z_min = -330.0, z_max = -200.0}]")

#: the variants of the two-zone jobs, each run on 1 and on 2 ranks (the touching zones
#: with sub-steps, and the grid zones with sub-steps (their edge rings), with
#: ``PARMCA_TEST_FULL=1``: 5.6 CPU s more in CI)
VARIANTS = {"common": (), "substeps": SUBSTEPS, "grid": GRID_ZONES, "layer": LAYER, "touching": TOUCHING,
            "gridsides": GRID_SIDES, "gridtouching": GRID_TOUCHING, "surfacelayer": SURFACE_LAYER,
            "hex": HEX, "hexfree": HEX_FREE, "gridhex": GRID_HEX,
            **({"touchingsub": TOUCHING + SUBSTEPS, "gridsub": GRID_ZONES + SUBSTEPS} if FULL else {})}


@pytest.fixture(scope="module")
def serial_two(tmp_path_factory):
    return run_many(1, tmp_path_factory.mktemp("serial_two"), "auto", VARIANTS, TWO_ZONES)


def test_grid_zones_leave_their_sites_empty_and_the_grid_between_them_void(serial_two):
    """The 1-rank run of the two grid zones: the automata's sites inside the zones are NaN
    and those around them are not; the grid's nodes between the zones are NaN, those on
    their edges are not."""
    ref = serial_two["grid"]
    # sites of 10 m over x [-400, 400], z [-1000, 0]: 80 columns of 100 rows (gid = 100 i + k)
    held = np.isfinite(ref["mca/x"][0])
    assert (~held).sum() == 12 * 20 + 6 * 10
    assert not held[30 * 100 + 40:30 * 100 + 60].any() and held[30 * 100 + 39] and held[30 * 100 + 60]
    # grid nodes over x [-100, 100], z [-600, -400] (10 m): void between the zones, x (20, 40)
    assert np.isnan(ref["grid/vx"][:, 13, :]).all() and np.isfinite(ref["grid/vx"][:, 12, :]).all()


@pytest.mark.parametrize("placement", ["shared", "split"])
def test_two_zones_rank_count_invariance(serial_two, placement, tmp_path):
    """Two zones of different materials, 1 rank against 2 (the strips cut the first zone;
    or one rank per region), with two more in the bottom corners (on the plane wave's
    side and in the absorbing strips of the left and right sides): traces and every
    snapshot field bit for bit. The packing's sites between the zones hold no automaton
    and are NaN in the automata's fields.

    Also with automata of half the pitch and two sub-steps (:data:`SUBSTEPS`): the
    sub-stepped nodes of the middle two zones (2 grid zones apart) form one rectangle,
    which the shared strips cut at x = 0, those of the corner zones reach the sides; and
    with ``PARMCA_TEST_FULL=1`` on 2 shared ranks also with the grid and the automata on
    1 x 2 blocks, whose edge at z = -500 m cuts the middle zones (every grid rank trades
    its halo, rows and columns, at every sub-step). The sub-stepped run differs from the
    common step's.

    Also two grid zones inside automata (:data:`GRID_ZONES`, one common step), the
    first cut by the shared strips of both regions; with ``PARMCA_TEST_FULL=1`` also on
    1 x 2 blocks of both regions (the cut at z = -500 m through both zones).

    And on shared strips a layer across the medium (:data:`LAYER`, between the absorbing
    sides; split by hand: bit for bit too), and grid zones on the sides of the medium
    (:data:`GRID_SIDES`: at the free surface and on the plane wave's side, each cut by the
    strips, on a roller side and on the absorbing side, in its strip).

    Also touching automata zones (:data:`TOUCHING`: an L-shaped body, whose shared
    stretch the strips of both regions cut, and a zone meeting it at a corner point),
    with one common step; with ``PARMCA_TEST_FULL=1`` also with two sub-steps, and on 1 x 2
    blocks of both regions (the grid cut at z = -500 m, along the shared stretch, the
    automata at z = -470 m).

    With ``PARMCA_TEST_FULL=1`` also the two grid zones with automata of half the pitch
    and two sub-steps (``gridsub``: the node rings along the zones' edges sub-stepped, the
    first zone's cut by the shared strips; by hand on 1, 2 shared and 2 split ranks: bit
    for bit).

    And touching grid zones inside automata (:data:`GRID_TOUCHING`: the same L-shaped
    body and corner-point zone as one grid body), on shared strips: the automata's strips
    cut the shared stretch at x = 0, the grid's at x = 30 m.

    And a near-surface layer across the medium with one matching edge, a zone hanging
    from it, beside two zones (:data:`SURFACE_LAYER`: the zone engine), on shared strips
    cutting the layer and the zone under it at x = 0 (split by hand: bit for bit too).

    And hexagonal automata (:data:`HEX`: four zones, their rows centred by one phase, two
    on the plane wave's side; :data:`HEX_FREE`: the same with the corner zones on free
    sides, their end pairs stiffened; :data:`GRID_HEX`: two grid zones inside hexagonal
    automata), shared and split."""
    variants = dict(VARIANTS)
    if placement != "shared":
        del variants["layer"], variants["gridsides"], variants["gridtouching"], variants["surfacelayer"]
    if placement == "shared" and FULL:
        variants["substeps-blocks"] = SUBSTEPS + BLOCKS_1X2
        variants["grid-blocks"] = GRID_ZONES + BLOCKS_1X2
        variants["touching-blocks"] = TOUCHING + BLOCKS_1X2
    got = run_many(2, tmp_path, placement, variants, TWO_ZONES)
    x = serial_two["common"]["mca/x"]
    # sites of 10 m over x [-400, 400], z [-1000, -400]: 80 columns of 60 rows (gid = 60 i + k)
    held = np.isfinite(x[0])
    assert held.sum() == 12 * 20 + 6 * 10 + 2 * 6 * 10
    assert not held[6 * 60:30 * 60].any() and not held[42 * 60:44 * 60].any()  # x in [-340, -100], [20, 40]
    assert np.isfinite(serial_two["substeps"]["mca/x"][0]).sum() == 4 * (12 * 20 + 6 * 10 + 2 * 6 * 10)
    assert not np.array_equal(serial_two["substeps"]["receivers"], serial_two["common"]["receivers"])
    # the touching zones: 20 x 10 + 14 x 10 + 6 x 6 automata, NaN at the box's empty sites
    assert np.isfinite(serial_two["touching"]["mca/x"][0]).sum() == 20 * 10 + 14 * 10 + 6 * 6
    if FULL:
        assert np.isfinite(serial_two["touchingsub"]["mca/x"][0]).sum() == 4 * (20 * 10 + 14 * 10 + 6 * 6)
        assert not np.array_equal(serial_two["gridsub"]["receivers"], serial_two["grid"]["receivers"])
    # the surface layer, the zone hanging from it and the two zones below: 80 x 10 +
    # 10 x 10 + 12 x 20 + 6 x 10 automata
    assert np.isfinite(serial_two["surfacelayer"]["mca/x"][0]).sum() == 80 * 10 + 10 * 10 + 12 * 20 + 6 * 10
    # the grid's nodes on the shared stretch (z = -500 m, x = -90 ... 30 m) are the hole
    vx = serial_two["touching"]["grid/vx"]  # nodes x = -400 + 10 i, z = -1000 + 10 k
    assert np.isnan(vx[:, 31:44, 50]).all() and np.isfinite(vx[:, 44, 50]).all()  # (40, -500): material
    # touching grid zones: the shared stretch's nodes (z = -500 m, x = -100 ... 40 m) are
    # material, the notch's (x in (40, 100) m, z in [-600, -500) m) void
    vx = serial_two["gridtouching"]["grid/vx"]  # nodes x = -100 + 10 i, z = -600 + 10 k
    assert np.isfinite(vx[:, 0:15, 10]).all() and np.isfinite(vx[:, 14, 0:11]).all()
    assert np.isnan(vx[:, 15:20, 0:10]).all() and np.isfinite(vx[:, 15:20, 10]).all()
    for kind in variants:
        ref = serial_two[kind.split("-")[0]]
        assert np.abs(ref["receivers"]).max() > 0
        for key, value in ref.items():
            assert np.array_equal(got[kind][key], value, equal_nan=True), \
                f"{key} differs on 2 ranks ({placement}, {kind})"


def test_grid_zones_restart_on_two_ranks(tmp_path):
    """The 1-rank run of the two grid zones, checkpointed at step 100 of 188 and
    restarted on 2 shared ranks, writes the 1-rank file (the energies to 1e-12)."""
    args = [*CASE, *TWO_ZONES, *GRID_ZONES, "--set", "output.checkpoint_interval=100"]
    run_cli_jobs(tmp_path, [("a", 1, args, None), ("b", 2, args + ["--set", "layout.placement=shared"], "a")])
    assert_same_output(tmp_path / "a" / "parmca.h5", tmp_path / "b" / "parmca.h5", energy_rtol=1e-12)


def test_hex_zones_restart_on_two_ranks(tmp_path):
    """The 1-rank run of the four hexagonal zones (:data:`HEX`), checkpointed at step 100
    and restarted on 2 shared ranks, writes the 1-rank file (the energies to 1e-12): the
    contacts' two-row windows and the rows' phase come from the case alone."""
    args = [*CASE, *TWO_ZONES, *HEX, "--set", "output.checkpoint_interval=100"]
    run_cli_jobs(tmp_path, [("a", 1, args, None), ("b", 2, args + ["--set", "layout.placement=shared"], "a")])
    assert_same_output(tmp_path / "a" / "parmca.h5", tmp_path / "b" / "parmca.h5", energy_rtol=1e-12)


#: impact-hybrid at 4 m for 0.12 s: pairs break from 0.03 s on, down to 38 m under the
#: load (the 50 x 20 automata of 4 m over x [-100, 100] m, z [-80, 0] m)
FRACTURE_LONG = ["impact-hybrid", "--set", "grid.dx=4", "--set", "mca.d=4", "--set", "time.duration=0.12",
                 "--set", "output.snapshot_interval=0.04"]
#: the automata on 2 x 3 blocks (25 columns; automaton rows 0-6, 7-13, 14-19 from the
#: bottom: block edges at x = 0 under the load and z = -52, -24 m), the grid on 3 x 2
BLOCKS_2X3 = ["--set", "layout.placement=shared", "--set", "layout.mca_blocks=[2,3]", "--set",
              "layout.grid_blocks=[3,2]"]
BLOCKS_2X2 = ["--set", "layout.placement=shared", "--set", "layout.mca_blocks=[2,2]", "--set",
              "layout.grid_blocks=[2,2]"]


def run_long(nranks, out, *extra):
    run_mpi(nranks, ["-m", "parmca.cli", "run", *FRACTURE_LONG, *extra, "--set", "output.checkpoint_interval=120",
                     "--out", out], timeout=600)
    return out / "parmca.h5"


@full_only
def test_zone_fracture_on_automata_blocks_and_restart_across_decompositions(tmp_path):
    """With ``PARMCA_TEST_FULL=1`` (33 CPU s; 4 ranks on blocks and 3 on strips are in CI
    above): pairs break inside the zone on 2 x 3 automata blocks (and 3 x 2 grid blocks, 6
    ranks): the crack under the load crosses the block corner at (0, -24 m), broken pairs
    in all four blocks around it; the output file is that of one rank (the energies, sums
    over ranks, to 1e-12). Its checkpoint (step 120 of 180) restarts on 2 shared strips
    and on one rank, and the 1-rank checkpoint on 2 x 2 automata and grid blocks (4
    ranks), each writing the 1-rank file."""
    ref = run_long(1, tmp_path / "serial")
    with h5py.File(ref, "r") as f:
        broken, x, z = f["snapshots/mca/broken"][-1], f["snapshots/mca/x"][0], f["snapshots/mca/z"][0]
    hit = [int((broken[((x < 0) == left) & ((z > -24) == up) & (z > -52)] > 0).sum())
           for left in (True, False) for up in (True, False)]
    assert min(hit) > 0, f"the damage does not reach the four blocks around the corner: {hit}"
    blocks = run_long(6, tmp_path / "blocks", *BLOCKS_2X3)
    assert_same_output(ref, blocks, energy_rtol=1e-12)
    for nranks, extra, source in ((2, ["--set", "layout.placement=shared"], "blocks"), (1, [], "blocks"),
                                  (4, BLOCKS_2X2, "serial")):
        again = tmp_path / f"again-{nranks}-from-{source}"
        shutil.copytree(tmp_path / source, again)
        run_mpi(nranks, ["-m", "parmca.cli", "run", *FRACTURE_LONG, *extra, "--out", again, "--restart",
                         again / "checkpoint.h5"], timeout=600)
        assert_same_output(ref, again / "parmca.h5", energy_rtol=1e-12)
