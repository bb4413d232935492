"""``parmca bench scaling``: where a step of a case goes on this rank count.

Run:  ``mpirun -n P parmca bench scaling [--case lamb-hybrid] [--set KEY=VALUE ...]
[--steps 20] [--warm 3]``

The case is built as ``parmca run`` builds it (any ``--set``, ``layout.grid_blocks``
included) and advanced without output: ``--warm`` steps (compilation, caches), then
``--steps`` timed steps. For every rank the benchmark prints the point-to-point
messages and bytes it sends per step and the step's wall time split into

compute
    the regions' phases less their halo exchanges (the automata's collective
    neighbour-search test, an allreduce per step, is counted here);
halo
    the halo exchanges of both regions (posting, packing, placing), less their waiting;
coupling
    the matching lines' exchanges, less their waiting;
waiting
    time blocked in ``Waitall`` of the halo and line exchanges, plus the time to the
    slowest rank at the end of each step (a barrier the benchmark adds; a run has none,
    it waits at the next exchange instead);
receivers
    sampling the receivers, the sources' totals and the one reduction of both to
    rank 0 per sampled step (its wait included: a reduction waits for the slowest rank);
other
    the rest of the step (the stepper's own work).

The counters (:data:`parmca.halo.comm_meter`) and the end-of-step barrier are on only
here; ``parmca run`` pays one attribute test per message for them. Every figure is the
mean over the timed steps (the stepper's phase timers use ``perf_counter``, the waits
and the step ``MPI.Wtime``). With more ranks than cores (``--oversubscribe``) the times
mean nothing; the message and byte counts do not depend on the machine.
"""
from __future__ import annotations

import argparse

import numpy as np
from mpi4py import MPI

#: columns of the per-rank table, seconds per step unless noted
FIELDS = ("messages", "bytes", "compute", "halo", "coupling", "waiting", "receivers", "other", "step")


def measure(comm, case_name: str = "lamb-hybrid", overrides=(), steps: int = 20, warm: int = 3) -> dict:
    """Advance the case ``warm`` + ``steps`` steps on ``comm``; per rank (on rank 0) the
    figures of :data:`FIELDS`, per step, with the layout's text."""
    from ..case import load_case
    from ..halo import comm_meter, halo_clock
    from ..model import Model
    from ..stepper import Stepper

    case = load_case(case_name, list(overrides))
    model = Model(case, comm)
    st = Stepper(model, progress_interval=1e9)
    steps = min(steps, max(1, model.n_steps - warm))
    for _ in range(min(warm, model.n_steps - 1)):
        st.advance()
    # the receivers' time, by wrapping the calls of Stepper.advance that do it
    clock = {"receivers": 0.0}

    def timed(fn):
        def call(*args):
            t = MPI.Wtime()
            try:
                return fn(*args)
            finally:
                clock["receivers"] += MPI.Wtime() - t
        return call
    st.receiver.local = timed(st.receiver.local)
    st.receiver.reduce = timed(st.receiver.reduce)
    model.local_source_forces = timed(model.local_source_forces)
    for k in st.timers:
        st.timers[k] = 0.0
    clock["receivers"] = 0.0
    halo_clock.reset()
    comm_meter.reset()
    imbalance = 0.0
    comm.Barrier()
    comm_meter.on = True
    t0 = MPI.Wtime()
    try:
        for _ in range(steps):
            st.advance()
            t = MPI.Wtime()
            comm.Barrier()
            imbalance += MPI.Wtime() - t
    finally:
        comm_meter.on = False
    wall = MPI.Wtime() - t0
    regions = sum(v for k, v in st.timers.items() if k not in ("coupling", "output"))
    halo_wait, line_wait = comm_meter.wait["halo"], comm_meter.wait["coupling"]
    row = {"messages": comm_meter.messages / steps, "bytes": comm_meter.bytes / steps,
           "compute": (regions - halo_clock.seconds) / steps,
           "halo": (halo_clock.seconds - halo_wait) / steps,
           "coupling": (st.timers["coupling"] - line_wait) / steps,
           "waiting": (halo_wait + line_wait + imbalance) / steps,
           "receivers": clock["receivers"] / steps, "step": wall / steps}
    row["other"] = row["step"] - sum(row[k] for k in ("compute", "halo", "coupling", "waiting", "receivers"))
    rows = comm.gather(row, root=0)
    return {"rows": rows, "steps": steps, "case": case_name, "overrides": list(overrides),
            "layout": model.layout.describe(), "dt": model.dt}


def report(res: dict) -> str:
    """The markdown table of :func:`measure` (rank 0)."""
    rows = res["rows"]
    p = len(rows)
    lines = [f"parmca bench scaling: {res['case']} {' '.join('--set ' + o for o in res['overrides'])}".rstrip(),
             f"{p} rank(s), {res['steps']} timed steps; per rank and step: messages and bytes sent "
             f"(point to point), wall time in ms",
             "layout: " + res["layout"].replace("\n", "\n        "), "",
             "| rank | messages | bytes | compute | halo | coupling | waiting | receivers | other | step |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for k, r in enumerate(rows):
        lines.append(f"| {k} | {r['messages']:.0f} | {r['bytes']:.0f} | " + " | ".join(
            f"{1e3 * r[f]:.2f}" for f in FIELDS[2:]) + " |")
    for name, fn in (("mean", np.mean), ("max", np.max)):
        lines.append(f"| {name} | {fn([r['messages'] for r in rows]):.1f} | {fn([r['bytes'] for r in rows]):.0f} | "
                     + " | ".join(f"{1e3 * fn([r[f] for r in rows]):.2f}" for f in FIELDS[2:]) + " |")
    return "\n".join(lines)


def main(argv, comm=MPI.COMM_WORLD) -> None:
    ap = argparse.ArgumentParser(prog="parmca bench scaling", description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="lamb-hybrid", help="built-in case name or case file (default lamb-hybrid)")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="case override, as for parmca run (repeatable)")
    ap.add_argument("--steps", type=int, default=20, help="timed steps (default 20)")
    ap.add_argument("--warm", type=int, default=3, help="untimed steps first (default 3)")
    ap.add_argument("--quick", action="store_true", help="lamb-hybrid at dx = d = 10 m, 5 steps (a smoke run)")
    a = ap.parse_args(argv)
    overrides = a.overrides
    if a.quick:
        overrides = ["grid.dx=10", "mca.d=10", "medium.x_min=-400", "medium.x_max=400", "medium.depth=200",
                     "boundaries.absorbing_width=50", "receiver_lines=[]",
                     "receivers=[{name = \"r\", x = -100.0, z = 0.0}]"] + overrides
        a.steps = min(a.steps, 5)
    res = measure(comm, a.case, overrides, a.steps, a.warm)
    if comm.Get_rank() == 0:
        print(report(res))
