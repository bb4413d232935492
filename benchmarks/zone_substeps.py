"""Do sub-steps at an automata zone pay?  (issue 12)

Run::

    python benchmarks/zone_substeps.py [--blocks 30] [--chunk 10] [--cpu] [--profile]
    mpirun -n 2 python benchmarks/zone_substeps.py [...]

``inclusion-plane-p`` with automata of half the pitch (``mca.d = 2.5``) is built two
ways in one process: with two sub-steps per grid step (``mca.substeps = 2``, ``time.dt =
8e-4``: the grid's nodes around the zone's edges sub-stepped with the automata,
:meth:`parmca.grid.GridSolver.subcycle_rectangles`) and with the whole grid at the small
step (``mca.substeps = 1``, ``time.dt = 4e-4``), the settings of
tests/physics/test_coupling_zone.py.  After 20 warm-up steps of each, the two advance in
turn, ``--blocks`` times ``--chunk`` grid steps of the sub-stepped run and twice as many
of the small-step run (the same simulated time), so that a disturbance of a shared
machine lasting longer than a block falls on both alike.  Printed per 8e-4 s of
simulated time (one sub-stepped grid step), the slowest rank's: the whole step, the
stepper's timers (grid, mca, coupling) and the grid's coarse phases (all of the
small-step run's) and fine phases (the ring's sub-steps, both) apart, over all blocks
and over the quickest half of them (by the two runs' sum), and the sub-stepped run's
time over the small-step run's (also the median of the blocks' ratios).  ``--cpu``
takes every figure as the thread's CPU time instead of the wall time (Open MPI spins
while a rank waits, so on 2 ranks waiting counts as CPU time too).  ``--profile`` runs
cProfile on rank 0 over the timed blocks and prints the top entries by own time.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time
import types

import numpy as np
from mpi4py import MPI

CASE = "inclusion-plane-p"
RUNS = {"substeps": ("mca.d=2.5", "mca.substeps=2", "time.dt=8e-4"),
        "small-dt": ("mca.d=2.5", "mca.substeps=1", "time.dt=4e-4")}
#: grid steps per 8e-4 s of simulated time
PER = {"substeps": 1, "small-dt": 2}
KEYS = ("step", "grid", "mca", "coupling", "grid coarse", "grid fine")


def _timed(acc, key, fn, clock):
    def call(*args):
        t = clock()
        fn(*args)
        acc[key] = acc.get(key, 0.0) + clock() - t
    return call


class _Run:
    """One of :data:`RUNS`, built and warmed up; :meth:`block` times ``n`` of its steps."""

    def __init__(self, comm, name, clock, warm=20):
        import parmca.stepper
        from parmca.case import load_case
        from parmca.model import Model
        from parmca.stepper import Stepper

        self.comm, self.name, self.clock = comm, name, clock
        # the stepper's timers read parmca.stepper.time.perf_counter
        parmca.stepper.time = types.SimpleNamespace(perf_counter=clock)
        self.model = Model(load_case(CASE, list(RUNS[name])), comm)
        self.st = Stepper(self.model, progress_interval=1e9)
        self.phases = {}
        grid = next(r for r in self.model.regions if r.name == "grid")
        for obj, tag in ((grid, "grid coarse"), (grid.fine, "grid fine")):
            for method in ("compute_forces", "advance_velocity", "advance_position", "update_internal"):
                setattr(obj, method, _timed(self.phases, tag, getattr(obj, method), clock))
        for _ in range(warm):
            self.st.advance()

    def block(self, n):
        """Seconds of ``n`` grid steps per :data:`KEYS` (this rank's)."""
        st = self.st
        for k in st.timers:
            st.timers[k] = 0.0
        self.phases.clear()
        self.comm.Barrier()
        t0 = self.clock()
        for _ in range(n):
            if st.step >= st.n_steps:
                raise RuntimeError(f"{self.name}: the case's {st.n_steps} steps are used up; fewer --blocks")
            st.advance()
        out = {"step": self.clock() - t0, **st.timers, **self.phases}
        return np.array([out.get(k, 0.0) for k in KEYS])


def measure(comm, blocks=30, chunk=10, cpu=False, profile=False):
    """Per block and run, ms per 8e-4 s of :data:`KEYS` (the slowest rank's), and rank 0's
    profile text (or None)."""
    clock = time.thread_time if cpu else time.perf_counter
    runs = [_Run(comm, name, clock) for name in RUNS]
    prof = cProfile.Profile() if profile and comm.Get_rank() == 0 else None
    out = np.zeros((blocks, len(runs), len(KEYS)))
    for b in range(blocks):
        for r, run in enumerate(runs):
            if prof is not None:
                prof.enable()
            out[b, r] = run.block(chunk * PER[run.name])
            if prof is not None:
                prof.disable()
    slowest = np.empty_like(out)
    comm.Allreduce(out, slowest, op=MPI.MAX)
    out = slowest * 1e3 / chunk
    text = None
    if prof is not None:
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(30)
        text = s.getvalue()
    return out, text


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", type=int, default=30)
    ap.add_argument("--chunk", type=int, default=10, help="sub-stepped grid steps per block")
    ap.add_argument("--cpu", action="store_true", help="thread CPU time instead of wall time")
    ap.add_argument("--profile", action="store_true")
    a = ap.parse_args()
    comm = MPI.COMM_WORLD
    out, text = measure(comm, a.blocks, a.chunk, a.cpu, a.profile)
    if comm.Get_rank() != 0:
        return
    if text is not None:
        print(text)
    quick = np.argsort(out[:, :, 0].sum(axis=1))[:max(1, a.blocks // 2)]
    print(f"{CASE} mca.d=2.5 on {comm.Get_size()} rank(s): ms ({'CPU' if a.cpu else 'wall'}) per 8e-4 s of "
          f"simulated time, {a.blocks} blocks of {a.chunk} sub-stepped grid steps and {2 * a.chunk} small steps")
    for sel, label in ((slice(None), "all blocks"), (quick, "quickest half")):
        m = out[sel].mean(axis=0)
        for r, name in enumerate(RUNS):
            print(f"  {label:13s} {name:9s}" + "".join(f"  {k} {m[r, i]:6.3f}" for i, k in enumerate(KEYS)))
        for i, k in enumerate(KEYS[:2]):
            per = np.median(out[sel, 0, i] / out[sel, 1, i])
            print(f"  {label:13s} sub-stepped / small-dt, {k}: {m[0, i] / m[1, i]:.3f} (median of the blocks {per:.3f})")


if __name__ == "__main__":
    main()
