"""Do sub-steps at an automata zone pay?  (issue 12)

Run::

    python benchmarks/zone_substeps.py [--steps 300] [--repeat 3] [--profile]
    mpirun -n 2 python benchmarks/zone_substeps.py [...]

``inclusion-plane-p`` with automata of half the pitch (``mca.d = 2.5``) is run two ways,
alternating, ``--repeat`` times: with two sub-steps per grid step (``mca.substeps = 2``,
``time.dt = 8e-4``: the grid's nodes around the zone's edges sub-stepped with the
automata, :meth:`parmca.grid.GridSolver.subcycle_rectangles`) and with the whole grid at
the small step (``mca.substeps = 1``, ``time.dt = 4e-4``), the settings of
tests/physics/test_coupling_zone.py.  After 20 warm-up steps each run times ``--steps``
grid steps of the sub-stepped run and twice as many of the small-step run (the same
simulated time), and prints, per 8e-4 s of simulated time (one sub-stepped grid step):
the whole step and the stepper's timers (grid, mca, coupling), and the grid's coarse
phases (all of the small-step run's) and fine phases (the ring's sub-steps, both) apart;
the slowest rank's, the median over the repeats and the least (on a shared machine the
least disturbed run), and the sub-stepped run's time over the small-step run's.
``--cpu`` takes every figure as the thread's CPU time instead of the wall time: other
work on the cores takes them away from a run, not its work (Open MPI spins while a rank
waits, so on 2 ranks waiting counts as CPU time too).  ``--profile`` runs cProfile on
rank 0 over one round of each and prints its top entries by own time.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time

import numpy as np
from mpi4py import MPI

CASE = "inclusion-plane-p"
RUNS = {"substeps": ("mca.d=2.5", "mca.substeps=2", "time.dt=8e-4"),
        "small-dt": ("mca.d=2.5", "mca.substeps=1", "time.dt=4e-4")}
#: grid steps per 8e-4 s of simulated time
PER = {"substeps": 1, "small-dt": 2}


def _timed(acc, key, fn):
    def call(*args):
        t = time.perf_counter()
        fn(*args)
        acc[key] = acc.get(key, 0.0) + time.perf_counter() - t
    return call


def _run(comm, name, steps, profile=False, warm=20, cpu=False):
    import types

    import parmca.stepper
    from parmca.case import load_case
    from parmca.model import Model
    from parmca.stepper import Stepper

    model = Model(load_case(CASE, list(RUNS[name])), comm)
    st = Stepper(model, progress_interval=1e9)
    phases = {}
    grid = next(r for r in model.regions if r.name == "grid")
    for obj, tag in ((grid, "grid coarse"), (grid.fine, "grid fine")):
        for method in ("compute_forces", "advance_velocity", "advance_position", "update_internal"):
            setattr(obj, method, _timed(phases, tag, getattr(obj, method)))
    clock = time.thread_time if cpu else time.perf_counter
    # the stepper's timers read parmca.stepper.time.perf_counter
    parmca.stepper.time = types.SimpleNamespace(perf_counter=clock) if cpu else time
    n = steps * PER[name]
    for _ in range(warm):
        st.advance()
    for k in st.timers:
        st.timers[k] = 0.0
    phases.clear()
    prof = cProfile.Profile() if profile and comm.Get_rank() == 0 else None
    comm.Barrier()
    t0 = clock()
    if prof is not None:
        prof.enable()
    for _ in range(n):
        st.advance()
    if prof is not None:
        prof.disable()
    wall = clock() - t0
    out = {"step": wall, **{k: v for k, v in st.timers.items() if k != "output"}, **phases}
    out = {k: comm.allreduce(v, op=MPI.MAX) * 1e3 / steps for k, v in out.items()}
    text = None
    if prof is not None:
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(25)
        text = s.getvalue()
    return out, text


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--cpu", action="store_true", help="thread CPU time instead of wall time")
    a = ap.parse_args()
    comm = MPI.COMM_WORLD
    res = {name: [] for name in RUNS}
    for _ in range(a.repeat):
        for name in RUNS:
            r, text = _run(comm, name, a.steps, a.profile, cpu=a.cpu)
            res[name].append(r)
            if text is not None:
                print(f"--- cProfile, {name}, {a.steps * PER[name]} steps, rank 0 ---\n{text}")
        a.profile = False
    if comm.Get_rank() != 0:
        return
    print(f"{CASE} mca.d=2.5 on {comm.Get_size()} rank(s): ms ({'CPU' if a.cpu else 'wall'}) per 8e-4 s of simulated time "
          f"(median of {a.repeat} alternating runs of {a.steps} sub-stepped grid steps; each run)")
    keys = ("step", "grid", "mca", "coupling", "grid coarse", "grid fine")
    for name, rs in res.items():
        print(f"  {name:9s} median" + "".join(f"  {k} {np.median([r.get(k, 0.0) for r in rs]):7.3f}" for k in keys)
              + "   (steps: " + ", ".join(f"{r['step']:.3f}" for r in rs) + ")")
        print(f"  {name:9s} least " + "".join(f"  {k} {min(r.get(k, 0.0) for r in rs):7.3f}" for k in keys))
    for k in ("step", "grid"):
        ratio = [s[k] / d[k] for s, d in zip(res["substeps"], res["small-dt"])]
        least = min(r[k] for r in res["substeps"]) / min(r[k] for r in res["small-dt"])
        print(f"  sub-stepped / small-dt, {k}: median of the pairs {np.median(ratio):.3f}, of the least "
              f"{least:.3f} (pairs: " + ", ".join(f"{x:.3f}" for x in ratio) + ")")


if __name__ == "__main__":
    main()
