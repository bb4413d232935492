"""Where a step of a zone case goes, phase by phase, on this rank count (issue 12).

Run::

    python benchmarks/zone_phases.py [CASE] [KEY=VALUE ...]            # 1 rank
    mpirun -n 2 python benchmarks/zone_phases.py [CASE] [KEY=VALUE ...]

``CASE`` defaults to ``impact-hybrid``, at the time step ``parmca bench zone`` gives both
of its cases (the automata's). The case is built as ``parmca run`` builds it and
advanced without output: 17 steps to warm up, then ``--repeat`` (4) rounds of
``--steps`` (100) steps; for every rank the benchmark prints, in microseconds per step,
the wall time of each region's four phases, of the zone coupling's two exchanges, of
the receivers (this rank's samples, the reduction to rank 0 and the sources' forces;
on a tree without :meth:`parmca.receivers.Receiver.local` the older ``sample`` and
``applied_source_forces``), the time blocked in the halo and coupling ``Waitall``, the
point-to-point messages sent per step, and the whole step, from the round whose slowest
rank was fastest (on a machine shared with other work the fastest round is the one
least disturbed). Every phase's figure includes the exchanges it makes.

``cpu work`` is the rank's thread CPU time per step less the CPU time it spent in the
halo and coupling ``Waitall``, the collectives of its solvers and the receivers'
reduction (Open MPI spins while it waits, so that time is CPU time too): the rank's own
work, which other processes on the cores stretch much less than the wall time (they
take the core away, not the work); ``cpu waiting`` is what was left out. Each wait costs
two thread-clock reads (about 1 us).
"""
from __future__ import annotations

import argparse
import time

from mpi4py import MPI


def _clocked(acc, key, fn):
    def call(*args, **kwargs):
        t = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            acc[key] = acc.get(key, 0.0) + time.perf_counter() - t
    return call


class _TimedComm:
    """A communicator whose collectives count their thread CPU time into ``acc``."""

    COLLECTIVES = ("Allreduce", "allreduce", "Reduce", "reduce", "Barrier", "Allgather", "allgather")

    def __init__(self, comm, acc):
        self._comm, self._acc = comm, acc

    def __getattr__(self, name):
        attr = getattr(self._comm, name)
        if name not in self.COLLECTIVES:
            return attr
        acc = self._acc

        def call(*args, **kwargs):
            t = time.thread_time()
            try:
                return attr(*args, **kwargs)
            finally:
                acc["cpu waiting"] = acc.get("cpu waiting", 0.0) + time.thread_time() - t
        return call


def measure(comm, case_name="impact-hybrid", overrides=(), steps=100, repeat=4, warm=17):
    """Per rank (on rank 0) the seconds of every timed part over the best round."""
    from parmca.case import load_case
    from parmca.halo import comm_meter
    from parmca.model import Model
    from parmca.stepper import Stepper
    from parmca.timestep import time_step

    dt, _ = time_step(load_case("impact-hybrid"))
    case = load_case(case_name, [f"time.dt={dt!r}", *overrides])
    model = Model(case, comm)
    acc = {}
    for r in model.regions:
        for phase in ("compute_forces", "advance_velocity", "advance_position", "update_internal"):
            setattr(r, phase, _clocked(acc, f"{r.name} {phase}", getattr(r, phase)))
        r.solver.step = _clocked(acc, f"{r.name} step", r.solver.step)
    for line in model.couplings:
        line.exchange_forces = _clocked(acc, "coupling forces", line.exchange_forces)
        line.exchange_velocities = _clocked(acc, "coupling velocities", line.exchange_velocities)
    st = Stepper(model, progress_interval=1e9)
    for solver in model.solvers.values():
        solver.comm = _TimedComm(solver.comm, acc)
    st.receiver.comm = _TimedComm(st.receiver.comm, acc)
    waitall = comm_meter.waitall

    def timed_waitall(requests, kind="halo"):
        t = time.thread_time()
        try:
            return waitall(requests, kind)
        finally:
            acc["cpu waiting"] = acc.get("cpu waiting", 0.0) + time.thread_time() - t
    comm_meter.waitall = timed_waitall
    for owner, names in ((st.receiver, ("local", "reduce", "sample")),
                         (model, ("local_source_forces", "applied_source_forces"))):
        for name in names:
            if hasattr(owner, name):
                setattr(owner, name, _clocked(acc, f"receivers {name}", getattr(owner, name)))
    steps = min(steps, (model.n_steps - warm) // repeat)
    for _ in range(warm):
        st.advance()
    best, best_wall = None, None
    for _ in range(repeat):
        acc.clear()
        comm_meter.reset()
        comm.Barrier()
        comm_meter.on = True
        t0, c0 = time.perf_counter(), time.thread_time()
        for _ in range(steps):
            st.advance()
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        comm_meter.on = False
        acc["cpu work"] = cpu - acc.get("cpu waiting", 0.0)
        slowest = comm.allreduce(wall, op=MPI.MAX)
        if best_wall is None or slowest < best_wall:
            best = dict(acc, **{"wait halo": comm_meter.wait["halo"], "wait coupling": comm_meter.wait["coupling"],
                                "step": wall, "messages": comm_meter.messages})
            best_wall = slowest
    return comm.gather(best, root=0), steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", nargs="?", default="impact-hybrid")
    ap.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=4)
    a = ap.parse_args()
    comm = MPI.COMM_WORLD
    rows, steps = measure(comm, a.case, a.overrides, a.steps, a.repeat)
    if comm.Get_rank() == 0:
        print(f"{a.case} {' '.join(a.overrides)} on {comm.Get_size()} rank(s): us per step (messages: count "
              f"per step), the round of {steps} steps whose slowest rank was fastest of {a.repeat}")
        print(f"  {'':28s}" + "".join(f"{'rank ' + str(k):>10s}" for k in range(len(rows))))
        for key in sorted(set().union(*rows)):
            scale = 1.0 / steps if key == "messages" else 1e6 / steps
            print(f"  {key:28s}" + "".join(f"{r.get(key, 0.0) * scale:10.1f}" for r in rows))


if __name__ == "__main__":
    main()
