"""Shared set-up of the hybrid-medium tests: run a case and its single-region references."""
from __future__ import annotations

import numpy as np
from mpi4py import MPI

from parmca.case import load_case
from parmca.model import substeps, time_step
from parmca.run import simulate

_cache: dict = {}


def run(name: str, overrides=(), dt: float | None = None):
    """Run a built-in case in memory on one rank (cached per set of overrides).

    Returns (case, times, traces (nrec, nt, 2), stepper).
    """
    over = tuple(overrides) + ((f"time.dt={dt!r}",) if dt else ())
    key = (name, over)
    if key not in _cache:
        case = load_case(name, over)
        st = simulate(case, MPI.COMM_SELF)
        _cache[key] = (case, st.trace_time.copy(), st.trace.copy(), st)
    return _cache[key]


def hybrid_and_reference(name: str, overrides=(), region: str | None = None, reference_overrides=()):
    """The hybrid run and the same case with the whole medium made of one region
    (default: the region holding the source), both with the hybrid's time step so that
    the traces compare sample by sample. With sub-steps an automata reference takes the
    automata's step and is sampled at the hybrid's (grid) steps. ``reference_overrides``
    apply to the reference alone (e.g. a depth the single region can fill)."""
    case = load_case(name, overrides)
    dt, _ = time_step(case)
    region = region or case.medium.regions[0]
    hyb = run(name, overrides, dt)
    alone = (f'medium.regions=["{region}"]', "medium.matching_lines=[]", *reference_overrides)
    m = substeps(case) if region == "mca" else 1
    if m > 1:
        ref = run(name, tuple(overrides) + alone + (f"output.receiver_interval={dt!r}",), dt / m)
        assert np.allclose(ref[1], hyb[1], rtol=0, atol=1e-9 * dt)
        ref = (ref[0], hyb[1], ref[2], ref[3])
    else:
        ref = run(name, tuple(overrides) + alone, dt)
    return hyb, ref


def window(t, centre, half_width):
    return np.abs(t - centre) < half_width
