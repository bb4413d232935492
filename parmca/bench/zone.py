"""``parmca bench zone``: what an automata zone saves, on the impact or the blast problem.

Runs ``impact-hybrid`` (automata of 2 m in a 200 m x 80 m zone around the load, a
grid of 4 m outside) and ``impact-mca`` (the same all in automata of 2 m), or with
``--problem blast`` ``blast-hybrid`` and ``blast-mca`` (a pressurised cavity in a 200 m x
140 m zone, docs/cavities.md), with the
hybrid's time step (the automata's own), on the ranks it is started on, and prints for
each the wall time of its time loop, the steps, the automata and grid zones it holds,
the broken pairs at the end, and the hybrid's time as a fraction of the pure automata's.
``--quick`` runs 0.03 s of the 0.15 s. ``--repeat N`` runs the two N times, alternating
(hybrid, automata, hybrid, ...), and reports the medians: on a shared machine only
such interleaved ratios mean something. Run it under ``mpirun -n 2`` for the workstation
figure; BENCHMARKS.md records it.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from mpi4py import MPI


def _one(name, comm, extra):
    from ..case import load_case
    from ..model import Model
    from ..stepper import Stepper

    case = load_case(name, extra)
    model = Model(case, comm)
    st = Stepper(model, progress_interval=1e9)
    st.advance()  # compile and warm up before the clock starts
    comm.Barrier()
    t0 = time.perf_counter()
    while st.step < st.n_steps:
        st.advance()
    comm.Barrier()
    wall = time.perf_counter() - t0
    mca = model.solvers.get("mca")
    broken = mca.pair_counts()["broken"] if mca is not None else comm.allreduce(0)
    n_aut = comm.allreduce(mca.n_own if mca is not None else 0)
    grid = model.solvers.get("grid")
    n_zones = int(grid.spec.nx * grid.spec.nz - (grid.spec.void.sum() if grid.spec.void is not None else 0)) \
        if grid is not None else 0
    n_zones = comm.allreduce(n_zones, op=MPI.MAX)
    return {"wall": wall, "steps": st.n_steps - 1, "automata": n_aut, "zones": n_zones, "broken": broken}


PROBLEMS = ("impact", "blast")


def bench_zone(comm, quick: bool = False, repeat: int = 1, problem: str = "impact") -> dict:
    """Both runs of ``problem`` (:data:`PROBLEMS`), ``repeat`` times alternating; returns
    their figures (on every rank), the wall time the median over the repeats, ``walls``
    every repeat's."""
    from ..case import load_case
    from ..timestep import time_step

    if problem not in PROBLEMS:
        raise ValueError(f"problem = {problem!r}; allowed: {', '.join(PROBLEMS)}")
    dt, _ = time_step(load_case(f"{problem}-hybrid"))
    extra = [f"time.dt={dt!r}"] + (["time.duration=0.03"] if quick else [])
    names = (f"{problem}-hybrid", f"{problem}-mca")
    runs = {name: [] for name in names}
    for _ in range(max(1, repeat)):
        for name in names:
            runs[name].append(_one(name, comm, extra))
    out = {}
    for name, rs in runs.items():
        walls = [r["wall"] for r in rs]
        out[name] = dict(rs[-1], wall=float(np.median(walls)), walls=walls)
    return out


def report_zone(res, comm) -> str:
    (hname, h), (_, m) = list(res.items())
    n = len(h["walls"])
    lines = [f"parmca bench zone: {hname.split('-')[0]} problem on {comm.Get_size()} rank(s), time loop only"
             + (f", median of {n} alternating runs" if n > 1 else "")]
    for name, r in res.items():
        lines.append(f"  {name:14s} {r['wall']:8.2f} s  {r['steps']:5d} steps  {r['automata']:7d} automata  "
                     f"{r['zones']:7d} grid zones  {r['broken']:6d} broken pairs")
    ratios = ", ".join(f"{a / b:.3f}" for a, b in zip(h["walls"], m["walls"]))
    lines.append(f"  hybrid / pure automata: time {h['wall'] / m['wall']:.3f}"
                 + (f" (each pair: {ratios})" if n > 1 else "")
                 + f", broken pairs {h['broken'] / max(1, m['broken']):.3f}")
    return "\n".join(lines)


def main(argv, comm) -> None:
    p = argparse.ArgumentParser(prog="parmca bench zone", description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="0.03 s of simulated time instead of 0.15 s")
    p.add_argument("--repeat", type=int, default=1, help="run both this many times, alternating; report medians")
    p.add_argument("--problem", choices=PROBLEMS, default="impact",
                   help="impact-hybrid against impact-mca, or blast-hybrid against blast-mca")
    args = p.parse_args(argv)
    if args.repeat < 1:
        p.error(f"--repeat {args.repeat}: give a whole number of runs, 1 or more")
    res = bench_zone(comm, quick=args.quick, repeat=args.repeat, problem=args.problem)
    if comm.Get_rank() == 0:
        print(report_zone(res, comm))
