"""Fracture inside an automata zone: the hybrid gives the pure-automata answer.

``impact-hybrid`` (a strong short surface load on breakable rock, automata of 2 m in a
200 m x 80 m zone around it, a small-strain grid of 4 m outside) against ``impact-mca``
(the same all in automata of 2 m), both to 0.12 s and with the hybrid's time step (the
automata's own: the coarser grid is stable at twice it), so that the automata under the
load take the same steps in both runs. The Lagrangian grid gives the same figures to the
digits quoted below.
Measured (AMD EPYC VM, this version) in the docstrings of the tests.
"""
import numpy as np

from tests.physics.zone_vs_automata import Runs, assert_far_field_matches, damage_map

run = Runs("impact-hybrid")
#: 10 m bins over the zone
BINS = (np.arange(-100.0, 100.1, 10.0), np.arange(-80.0, 0.1, 10.0))


def test_fracture_matches_the_pure_automata():
    """The same crack: broken pairs within 10% of the pure-automata run's (measured 266
    against 264; 251 against 249 with the grid at 2 m), and the damage map, broken pairs
    per 10 m bin, within 15% in L1 of the total (measured 3.0%; 2.4% with the grid at
    2 m: the grid's pitch outside the zone does not set the crack; AMD EPYC VM,
    2026-12-25). The crack is sensitive: it runs where the stress
    first reaches the strength, so a small change of the wave field moves a few pairs'
    breaking to a neighbour; 10 m bins (five automata) average that out. Before the free
    surface's corner automata of the zone were corrected (parmca/mca/surface.py) their
    mean stress came out 20% high, and the hybrid cracked at the zone's corners, 40 m
    beyond the pure automata's damage."""
    hyb, mca = run("impact-hybrid"), run("impact-mca")
    assert mca["broken"] > 100, "the load must break the rock"
    assert abs(hyb["broken"] / mca["broken"] - 1.0) < 0.10, (hyb["broken"], mca["broken"])
    a, b = damage_map(hyb, *BINS), damage_map(mca, *BINS)
    assert np.abs(a - b).sum() / b.sum() < 0.15
    # the damage stays inside the zone, off its edges (the zone is large enough)
    assert np.abs(hyb["x"][hyb["damage"] > 0]).max() < 100.0 - 10.0


def test_far_field_matches_the_pure_automata():
    """Surface seismograms 100-140 m from the load, on the grid 0-40 m outside the zone.

    Elastic (the same load, the rock unbreakable): within 3% of the pure automata's
    (normalised L2; measured 2.7%, 1.4%, 1.8% with the grid at 4 m, 1.6%, 1.1%, 1.1% at
    2 m, 3.8%, 3.2%, 5.8% at 6 m: the pulse's main lobe reaches 50 Hz, 8.7 grid cells
    per S wavelength at 4 m and 5.8 at 6 m, where the grid's phase error, growing with
    the distance run, passes 3%). With fracture the breaking pairs radiate at the
    lattice scale, where neither method is accurate and the two differ by 19-39%; in
    the band of the main lobe (a raised-cosine low-pass from 50 to 100 Hz) they agree
    within 5% (measured 4.8% at 100 m, on the zone's edge, 3.4% and 1.7% beyond)."""
    assert_far_field_matches(run, "impact-hybrid", "impact-mca")


#: impact-hybrid with hexagonal automata in rock 4% stronger (below), the zone's bottom
#: at -92 m to fit the rows (parmca/case/zone_rows.py)
HEX = ("mca.packing=hex", "materials.rock.sigma_t=5.2e6", "materials.rock.sigma_c=5.2e7")
HEX_ZONE = HEX + ("medium.zones=[{x_min = -100.0, x_max = 100.0, z_min = -92.0, z_max = 0.0}]",)
run_hex = Runs("impact-hybrid", hybrid_extra=HEX_ZONE)
HEX_BINS = (np.arange(-100.0, 100.1, 10.0), np.arange(-90.0, 0.1, 10.0))


def test_hex_fracture_matches_the_pure_automata():
    """The same checks with hexagonal automata: broken pairs within 10% (measured 443
    against 446), the damage map within 15% (measured 1.3%), the damage off the zone's
    edges (to 81.5 m; the pure automata's to 82.5 m).

    The rock is 4% stronger than impact-hybrid's (sigma_t 5.2 MPa): at 5.0 MPa the
    hexagonal rock, whose Rayleigh wave keeps the surface near its strength far out,
    cracks beyond any 200 m zone (482 broken pairs, a crack from the surface at -150 m at
    0.103 s) and the zone's top corners, where its automata's peak sigma_xx is 3.7-4.3%
    above the pure automata's with the grid at 4 m (1.6-1.7% at 2 m, both packings),
    break pairs by its edges; at 5.1-5.3 MPa the two runs agree as here (2026-12-25).
    Before the strength criteria read the hexagonal surface rows' own stress and the
    contacts' share of the averaged stress (parmca/mca/surface.py, the coupling's
    ``on_stress``) this case failed at 5.2 MPa too: 552 broken pairs to 178 m in the
    pure automata, the hybrid's 509 at its edges, the map 7.1% apart."""
    hyb, mca = run_hex("impact-hybrid", HEX_ZONE), run_hex("impact-mca", HEX)
    assert mca["broken"] > 100, "the load must break the rock"
    assert abs(hyb["broken"] / mca["broken"] - 1.0) < 0.10, (hyb["broken"], mca["broken"])
    a, b = damage_map(hyb, *HEX_BINS), damage_map(mca, *HEX_BINS)
    assert np.abs(a - b).sum() / b.sum() < 0.15
    assert np.abs(hyb["x"][hyb["damage"] > 0]).max() < 100.0 - 10.0
    assert np.abs(mca["x"][mca["damage"] > 0]).max() < 100.0 - 10.0


def test_hex_far_field_matches_the_pure_automata():
    """The surface seismograms of :func:`test_far_field_matches_the_pure_automata` with
    hexagonal automata: elastic within 3% (measured 2.9%, 2.5%, 2.9%), with fracture
    within 5% below 50 Hz (measured 4.0%, 3.8%, 4.1%)."""
    assert_far_field_matches(run_hex, "impact-hybrid", "impact-mca", HEX_ZONE, HEX)

