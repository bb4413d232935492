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
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.reference import normalised_l2_misfit
from parmca.run import simulate
from parmca.timestep import time_step

#: the case files to 0.12 s, when the Rayleigh wave has passed 140 m, with receivers there
WINDOW = ("time.duration=0.12", 'receiver_lines=[{name = "surface", x_start = 100.0, x_end = 140.0, '
          'z_start = 0.0, z_end = 0.0, count = 3}]')
ELASTIC = ("materials.rock.sigma_t=inf", "materials.rock.sigma_c=inf")
_runs: dict = {}


def run(name, extra=()):
    key = (name, tuple(extra))
    if key not in _runs:
        dt, _ = time_step(load_case("impact-hybrid", WINDOW))
        case = load_case(name, WINDOW + tuple(extra) + (f"time.dt={dt!r}",))
        st = simulate(case, MPI.COMM_SELF)
        m = st.model.solvers["mca"]
        snap = m.snapshot()
        _runs[key] = {"trace": st.trace.copy(), "broken": m.pair_counts()["broken"], "x": snap["x"],
                      "z": snap["z"], "damage": snap["broken_pairs"], "dt": dt}
    return _runs[key]


def damage_map(r, bin_m=10.0):
    """Broken pairs per 10 m x 10 m bin of the zone (each pair counted at both ends)."""
    h, _, _ = np.histogram2d(r["x"], r["z"], bins=[np.arange(-100.0, 100.1, bin_m), np.arange(-80.0, 0.1, bin_m)],
                             weights=r["damage"])
    return h


def lowpass(trace, dt, f_cut):
    """Zero-phase low-pass with a raised-cosine roll-off from f_cut to 2 f_cut."""
    n = trace.shape[0]
    spec = np.fft.rfft(trace, n=2 * n, axis=0)
    f = np.fft.rfftfreq(2 * n, dt)
    w = np.where(f < f_cut, 1.0, np.where(f < 2 * f_cut, 0.5 * (1 + np.cos(np.pi * (f - f_cut) / f_cut)), 0.0))
    return np.fft.irfft(spec * w[:, None], n=2 * n, axis=0)[:n]


def test_fracture_matches_the_pure_automata():
    """The same crack: broken pairs within 10% of the pure-automata run's (measured 266
    against 256; 259 against 261 with the grid at 2 m), and the damage map, broken pairs
    per 10 m bin, within 15% in L1 of the total (measured 3.9%; 6.1% with the grid at
    2 m: the grid's pitch outside the zone does not set the crack). The crack is sensitive: it runs where the stress
    first reaches the strength, so a small change of the wave field moves a few pairs'
    breaking to a neighbour; 10 m bins (five automata) average that out. Before the free
    surface's corner automata of the zone were corrected (parmca/mca/surface.py) their
    mean stress came out 20% high, and the hybrid cracked at the zone's corners, 40 m
    beyond the pure automata's damage."""
    hyb, mca = run("impact-hybrid"), run("impact-mca")
    assert mca["broken"] > 100, "the load must break the rock"
    assert abs(hyb["broken"] / mca["broken"] - 1.0) < 0.10, (hyb["broken"], mca["broken"])
    a, b = damage_map(hyb), damage_map(mca)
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
    within 5% (measured 4.0% at 100 m, on the zone's edge, 2.5% and 1.7% beyond)."""
    for extra in (ELASTIC, ()):
        hyb, mca = run("impact-hybrid", extra), run("impact-mca", extra)
        for k in range(hyb["trace"].shape[0]):
            if extra:
                m = normalised_l2_misfit(hyb["trace"][k], mca["trace"][k])
                assert m < 0.03, f"elastic, receiver {k}: {m:.4f}"
            else:
                m = normalised_l2_misfit(lowpass(hyb["trace"][k], hyb["dt"], 50.0),
                                         lowpass(mca["trace"][k], mca["dt"], 50.0))
                assert m < 0.05, f"fracture, receiver {k}: {m:.4f}"
