"""MCA solver throughput: automaton-updates/s/core of the elastic step, both packings.

usage:  parmca bench mca [--sizes 1e4,1e5,1e6] [--steps 20] [--mass lumped,corrected] [--quick]
        mpirun -n 2 parmca bench mca --sizes 1e6
With more than one rank each case is first run by rank 0 alone (COMM_SELF, the others
waiting), then by all ranks, and the parallel efficiency
``rate(P ranks) / rate(1 rank)`` (per core) is reported. Steps are timed through
``MCASolver.step`` (the path a run takes). Also: ns per automaton-update, the log-log
slope of the step time against the number of automata (1 = linear cost, with two or
more sizes), the cost of one neighbour
search with migration (``_rebuild``), bytes per automaton (all per-automaton and
per-pair arrays incl. ghosts and the CSR, divided by owned automata). Prints a
markdown table. With ``--mass lumped,corrected`` every case is run with each translational
inertia (:attr:`parmca.mca.MCASpec.mass`, the packing's default blend), alternating
(lumped, corrected, lumped, ... ``--repeat`` times), and the ratio of the median
step times corrected / lumped is printed per case (issue 16's cost target: at most 1.25).
"""
import argparse
import math
import time

import numpy as np
from mpi4py import MPI

from parmca.mca import MCASpec
from parmca.mca.spec import MASS_KINDS
from parmca.mca.testing import make_solver


def build(comm, packing, n, mass="lumped"):
    g = 1.0 if packing == "square" else math.sqrt(3) / 2
    ncols = int(round(math.sqrt(n * g)))
    depth = n / ncols * g
    spec = MCASpec(packing=packing, d=1.0, x0=0.0, x1=float(ncols), z0=-depth, z1=0.0,
                   rho=2000.0, vp=1732.0508, vs=1000.0, mass=mass)
    s = make_solver(spec, comm)
    s.track_energy = False
    rng = np.random.default_rng(comm.Get_rank())
    s.velocity[:] = rng.normal(0, 1e-3, (s.n_own, 2))
    return s


def nbytes(s):
    """Bytes of the solver's arrays and, with the corrected mass, of its buffers."""
    arrays = [v for v in vars(s).values() if isinstance(v, np.ndarray)]
    if s._cmass is not None:
        c = s._cmass
        arrays += [v for v in (c._buf or ()) + (c._lnk or ()) if isinstance(v, np.ndarray)]
    return sum(v.nbytes for v in arrays)


def time_steps(s, steps):
    """Mean wall time of ``s.step`` (the path a run takes: fused automaton pass)."""
    dt = s.stable_dt(0.9)
    s.step(dt, 0.0)  # warm-up: compilation of the first step (pair forces) ...
    s.step(dt, dt)  # ... and of the next ones (fused automaton pass)
    s.comm.Barrier()
    t0 = time.perf_counter()
    for k in range(steps):
        s.step(dt, (k + 2) * dt)
    s.comm.Barrier()
    return (time.perf_counter() - t0) / steps


def bench(comm, packing, n, steps, mass="lumped"):
    s = build(comm, packing, n, mass)
    t_step = time_steps(s, steps)
    comm.Barrier()
    t0 = time.perf_counter()
    s._rebuild()
    t_rb = comm.allreduce(time.perf_counter() - t0, op=MPI.MAX)
    n_all = comm.allreduce(s.n_own)
    npairs = comm.allreduce(int((s._pa < s.n_own).sum()))
    b = comm.allreduce(nbytes(s)) / n_all
    rate = n_all / t_step / comm.Get_size()
    return dict(packing=packing, mass=mass, n=n_all, ranks=comm.Get_size(), t_step=t_step, rate=rate, rebuild=t_rb,
                bytes=b, pairs=npairs / n_all)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="parmca bench mca")
    ap.add_argument("--sizes", default="1e4,1e5,1e6")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--packings", default="hex,square")
    ap.add_argument("--mass", default="lumped", help="comma-separated MCASpec.mass kinds (lumped, corrected)")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each case and mass, alternating (medians)")
    ap.add_argument("--quick", action="store_true", help="10^4 automata, 5 steps (a smoke run)")
    a = ap.parse_args(argv)
    if a.quick:
        a.sizes, a.steps = "1e4", 5
    world = MPI.COMM_WORLD
    rank, size = world.Get_rank(), world.Get_size()
    sizes = [int(float(x)) for x in a.sizes.split(",")]
    masses = a.mass.split(",")
    for m in masses:
        if m not in MASS_KINDS:
            raise SystemExit(f"parmca bench mca: --mass {m!r}; allowed: {', '.join(MASS_KINDS)}")
    if a.repeat < 1:
        raise SystemExit(f"parmca bench mca: --repeat {a.repeat}; allowed: an integer >= 1")
    rows = []
    for packing in a.packings.split(","):
        for n in sizes:
            runs = {}
            for _ in range(a.repeat):
                for mass in masses:
                    r1 = None
                    if size > 1:
                        if rank == 0:
                            r1 = bench(MPI.COMM_SELF, packing, n, a.steps, mass)
                        world.Barrier()
                        r1 = world.bcast(r1)
                    rp = bench(world, packing, n, a.steps, mass)
                    if r1 is not None:
                        rp["eff"] = rp["rate"] / r1["rate"]
                    runs.setdefault(mass, []).append((r1, rp))
            for mass in masses:
                for r1, rp in runs[mass]:
                    if r1 is not None:
                        rows.append(r1)
                    rows.append(rp)
    if rank == 0:
        print("| packing | mass | automata | ranks | pairs/aut | step (ms) | ns per aut-update | "
              "M aut-updates/s/core | search+migration (ms) | bytes/aut | par. eff. |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            eff = f"{100 * r['eff']:.0f}%" if "eff" in r else "-"
            print(f"| {r['packing']} | {r['mass']} | {r['n']} | {r['ranks']} | {r['pairs']:.2f} | {1e3 * r['t_step']:.2f} | "
                  f"{1e9 * r['t_step'] * r['ranks'] / r['n']:.1f} | "
                  f"{r['rate'] / 1e6:.2f} | {1e3 * r['rebuild']:.0f} | {r['bytes']:.0f} | {eff} |")
        # scaling: log-log slope of the cost per step against the number of automata
        # (1 = linear), least squares over the sizes of each packing at this rank count
        for packing in a.packings.split(","):
            rs = [r for r in rows if r["packing"] == packing and r["ranks"] == size and r["mass"] == masses[0]]
            if len({r["n"] for r in rs}) > 1:
                lx = np.log([r["n"] for r in rs])
                ly = np.log([r["t_step"] for r in rs])
                print(f"{packing}: log-log slope of step time vs automata = {np.polyfit(lx, ly, 1)[0]:.3f}")
        # the cost of the corrected mass: ratio of the median step times, per case
        if "lumped" in masses and "corrected" in masses:
            for packing in a.packings.split(","):
                for n in sizes:
                    for ranks in sorted({r["ranks"] for r in rows}):
                        med = {m: float(np.median([r["t_step"] for r in rows if r["packing"] == packing
                                                   and r["mass"] == m and r["ranks"] == ranks
                                                   and abs(r["n"] - n) <= 0.05 * n])) for m in ("lumped", "corrected")}
                        print(f"{packing}, {n:.0e} automata, {ranks} rank(s): corrected / lumped step time = "
                              f"{med['corrected'] / med['lumped']:.3f} (medians of {a.repeat} run(s) each)")


if __name__ == "__main__":
    main()
