"""A blast hole inside an automata zone: the hybrid gives the pure-automata answer.

``blast-hybrid`` (a 10 MPa pressure pulse on the wall of a 16 m cavity 50 m deep in
breakable rock, automata of 2 m in a 200 m x 140 m zone around it up to the surface, a
small-strain grid of 4 m outside) against ``blast-mca`` (the same all in automata of
2 m), both to 0.12 s with the hybrid's time step (the automata's own), so that the
automata around the hole take the same steps in both runs; the seismograms on the
surface 100-140 m from the epicentre, on the grid 0-40 m outside the zone. The cavity's
own accuracy against the analytic solution: tests/physics/test_cavity.py.
Measured (AMD EPYC VM, this version) in the docstrings of the tests.
"""
import numpy as np

from tests.physics.zone_vs_automata import Runs, assert_far_field_matches, damage_map

run = Runs("blast-hybrid")
#: 10 m bins over the zone
BINS = (np.arange(-100.0, 100.1, 10.0), np.arange(-140.0, 0.1, 10.0))


def test_blast_cracks_as_in_the_pure_automata():
    """The same cracks: broken pairs within 10% of the pure automata's (measured 875
    against 877), the damage map (broken pairs per 10 m bin) within 15% in L1 of the
    total (measured 0.23%), and the damage inside the zone, off its edges (it reaches
    61 m out and 111 m down; with a zone of 160 m x 100 m the radial cracks ran into its
    bottom edge, rank 0 warned, and the map differed by 17%)."""
    hyb, mca = run("blast-hybrid"), run("blast-mca")
    assert mca["broken"] > 100, "the pressure must crack the rock"
    assert abs(hyb["broken"] / mca["broken"] - 1.0) < 0.10, (hyb["broken"], mca["broken"])
    a, b = damage_map(hyb, *BINS), damage_map(mca, *BINS)
    assert np.abs(a - b).sum() / b.sum() < 0.15
    hit = hyb["damage"] > 0
    assert np.abs(hyb["x"][hit]).max() < 100.0 - 10.0 and hyb["z"][hit].min() > -140.0 + 10.0
    # the pure automata crack nowhere beyond the zone either
    assert np.abs(mca["x"][mca["damage"] > 0]).max() < 100.0 - 10.0


def test_blast_far_field_matches_the_pure_automata():
    """Surface seismograms 100-140 m from the epicentre, on the grid outside the zone.

    Elastic (the same pressure, the rock unbreakable): within 3% of the pure automata's
    (normalised L2; measured 1.7%, 1.1%, 1.1%). With fracture the breaking pairs
    radiate at the lattice scale, where neither method is accurate (30-36% apart over
    the whole band, as in tests/physics/test_zone_impact.py); in the band of the main
    lobe (a raised-cosine low-pass from 50 to 100 Hz) within 5% (measured 3.2%, 1.9%,
    1.6%)."""
    assert_far_field_matches(run, "blast-hybrid", "blast-mca")


#: a grid zone inside the automata of blast-mca, 30-90 m from the hole, that its radial
#: cracks run into; the reference fills it with automata of the same material that
#: cannot break
GRID_ZONE = ("medium.regions=['mca', 'grid']", "medium.stacking=zones",
             "medium.zones=[{x_min = 30.0, x_max = 90.0, z_min = -90.0, z_max = -30.0}]", "grid.dx=2.0")
UNBREAKABLE = ("materials.hard={rho = 2500.0, vp = 3000.0, vs = 1732.0508}",
               "inclusions=[{shape = 'rectangle', x_min = 30.0, x_max = 90.0, z_min = -90.0, z_max = -30.0, "
               "material = 'hard'}]")


def test_blast_cracks_up_to_a_grid_zone():
    """Cracks that run into a grid zone inside the automata (to 0.06 s): rank 0 warned once
    for each edge the damage reached, with the edge, and for no other (the edges whose
    row of automata next to them holds a broken pair at the end: left and top, measured;
    with the former blend 0.36 of the corrected mass, before each automaton took the
    Rayleigh blend of its Poisson's ratio, the radial crack also reached the bottom
    edge), and the rock cracks as around automata of the same material that cannot
    break: broken pairs within 10% (measured 735 against 733) and the damage map away
    from the zone (10 m bins, a 10 m band around the zone left out) within 15% in L1
    (measured 9.4%). Next to the zone the two differ by design: a pair between the
    rock and an unbreakable automaton takes the rock's strength (the smaller of its
    two) and may break, a contact with the grid never does. Without fracture the two
    agree to 0.3% in the surface seismograms 100-140 m out (measured, not a test: the
    grid zones' own verification is tests/physics/test_coupling_zone.py)."""
    window = ("time.duration=0.06", 'receiver_lines=[{name = "surface", x_start = -140.0, x_end = -100.0, '
              'z_start = 0.0, z_end = 0.0, count = 3}]')
    runs = Runs("blast-mca", window, GRID_ZONE)
    hyb, ref = runs("blast-mca", GRID_ZONE), runs("blast-mca", UNBREAKABLE)
    warned = [label for label, step in zip(hyb["watch"].labels, hyb["watch"].first_step) if step is not None]
    x, z, hit = hyb["x"], hyb["z"], hyb["damage"] > 0
    d = 2.0  # blast-mca's mca.d; the zone is 30-90 m x -90..-30 m
    inside_x, inside_z = (x > 30) & (x < 90), (z > -90) & (z < -30)
    rows = {"left": (x > 30 - d) & (x < 30) & inside_z, "right": (x > 90) & (x < 90 + d) & inside_z,
            "top": (z > -30) & (z < -30 + d) & inside_x, "bottom": (z > -90 - d) & (z < -90) & inside_x}
    reached = sorted(edge for edge, row in rows.items() if hit[row].any())
    assert len(reached) >= 2, reached  # the cracks do run into the zone
    assert sorted(w.split(" edge")[0].split()[-1] for w in warned) == reached, (warned, reached)
    assert abs(hyb["broken"] / ref["broken"] - 1.0) < 0.10, (hyb["broken"], ref["broken"])
    away = lambda x, z: ~((x > 20) & (x < 100) & (z > -100) & (z < -20))  # noqa: E731
    bins = (np.arange(-120.0, 120.1, 10.0), np.arange(-160.0, 0.1, 10.0))
    a, b = damage_map(hyb, *bins, keep=away), damage_map(ref, *bins, keep=away)
    assert b.sum() > 100 and np.abs(a - b).sum() / b.sum() < 0.15
