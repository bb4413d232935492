"""The hybrid against the same problem all in automata: the runs and measures that the
zone fracture tests share (tests/physics/test_zone_impact.py, test_zone_blast.py).

Both runs take the hybrid's time step (the automata's own: the coarser grid is stable at
twice it), so that the automata of the zone take the same steps in both.
"""
import numpy as np
from mpi4py import MPI

from parmca.case import load_case
from parmca.reference import normalised_l2_misfit
from parmca.run import simulate
from parmca.timestep import time_step

#: the case files to 0.12 s, when the Rayleigh wave has passed 140 m, with receivers there
WINDOW = ("time.duration=0.12", 'receiver_lines=[{name = "surface", x_start = 100.0, x_end = 140.0, '
          'z_start = 0.0, z_end = 0.0, count = 3}]')
#: the same rock, unbreakable
ELASTIC = ("materials.rock.sigma_t=inf", "materials.rock.sigma_c=inf")


class Runs:
    """``runs(name, extra)``: the traces, broken pairs and damage of case ``name`` with
    ``window + extra``, at the time step of ``hybrid`` with ``window + hybrid_extra``, each
    run once."""

    def __init__(self, hybrid: str, window=WINDOW, hybrid_extra=()):
        self.hybrid, self.window, self._done = hybrid, tuple(window), {}
        self._step_case = (hybrid, self.window + tuple(hybrid_extra))

    def __call__(self, name, extra=()):
        key = (name, tuple(extra))
        if key not in self._done:
            dt, _ = time_step(load_case(*self._step_case))
            st = simulate(load_case(name, self.window + tuple(extra) + (f"time.dt={dt!r}",)), MPI.COMM_SELF)
            m = st.model.solvers["mca"]
            snap = m.snapshot()
            self._done[key] = {"trace": st.trace.copy(), "broken": m.pair_counts()["broken"], "x": snap["x"],
                               "z": snap["z"], "damage": snap["broken_pairs"], "dt": dt,
                               "watch": st.model.edge_watch}
        return self._done[key]


def damage_map(r, x_edges, z_edges, keep=None):
    """Broken pairs per bin (each pair counted at both ends), over the held automata
    (NaN sites left out) and, with ``keep`` (a function of x, z), those it keeps."""
    ok = np.isfinite(r["x"])
    if keep is not None:
        ok &= keep(r["x"], r["z"])
    h, _, _ = np.histogram2d(r["x"][ok], r["z"][ok], bins=[x_edges, z_edges], weights=r["damage"][ok])
    return h


def lowpass(trace, dt, f_cut):
    """Zero-phase low-pass with a raised-cosine roll-off from f_cut to 2 f_cut."""
    n = trace.shape[0]
    spec = np.fft.rfft(trace, n=2 * n, axis=0)
    f = np.fft.rfftfreq(2 * n, dt)
    w = np.where(f < f_cut, 1.0, np.where(f < 2 * f_cut, 0.5 * (1 + np.cos(np.pi * (f - f_cut) / f_cut)), 0.0))
    return np.fft.irfft(spec * w[:, None], n=2 * n, axis=0)[:n]


def assert_far_field_matches(runs, hybrid, automata, hybrid_extra=(), automata_extra=()):
    """The surface seismograms of the window's receivers: without fracture (:data:`ELASTIC`)
    within 3% of the pure automata's (normalised L2), with fracture within 5% in the band
    of the pulse's main lobe (a raised-cosine low-pass from 50 to 100 Hz; the breaking
    pairs radiate at the lattice scale, where neither method is accurate). ``*_extra``:
    settings of each run before those."""
    for extra in (ELASTIC, ()):
        hyb, mca = runs(hybrid, tuple(hybrid_extra) + extra), runs(automata, tuple(automata_extra) + extra)
        for k in range(hyb["trace"].shape[0]):
            if extra:
                m = normalised_l2_misfit(hyb["trace"][k], mca["trace"][k])
                assert m < 0.03, f"elastic, receiver {k}: {m:.4f}"
            else:
                m = normalised_l2_misfit(lowpass(hyb["trace"][k], hyb["dt"], 50.0),
                                         lowpass(mca["trace"][k], mca["dt"], 50.0))
                assert m < 0.05, f"fracture, receiver {k}: {m:.4f}"
