"""One variant of the grid's elastic step, timed, in a fresh process: for interleaving
this tree against issue 14's baseline dec2271 (or any other checkout) in one sitting.

Run it with ``PYTHONPATH`` pointing at the tree to time; ``--tree`` names the same tree
so that the baseline's ``make`` (in its ``benchmarks/bench_grid.py``, before
``parmca/bench/grid.py`` existed) is found::

    PYTHONPATH=../wt-dec2271 python benchmarks/bench_grid_baseline.py --tree ../wt-dec2271 --mass lumped
    PYTHONPATH=. python benchmarks/bench_grid_baseline.py --tree . --mass lumped --kinematics small
    mpirun -n 2 --oversubscribe ...   # the same, on 2 ranks

It makes the case of ``parmca bench grid`` (``make``: a uniform 1 m grid with an
absorbing frame), sets random velocities, takes ``--warm`` steps, then ``--reps`` x
``--steps`` timed steps, and prints one line: the variant, then wall and process CPU
milliseconds per step (the slowest rank's; the median of the repetitions). Flush-to-zero
is on, as in ``parmca``. Options the tree does not know (``kinematics``, ``precision``
in dec2271) must stay at their defaults.
"""

import argparse
import importlib.util
import os
import sys
import time

import numpy as np
from mpi4py import MPI


def load_make(tree):
    """``make`` of the tree: ``parmca.bench.grid`` where it exists, else its
    ``benchmarks/bench_grid.py``."""
    path = os.path.join(tree, "parmca", "bench", "grid.py")
    if not os.path.exists(path):
        path = os.path.join(tree, "benchmarks", "bench_grid.py")
    spec = importlib.util.spec_from_file_location("_bench_grid_tree", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.make


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--tree", required=True)
    ap.add_argument("--label", default="")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--mass", choices=("lumped", "corrected"), default="lumped")
    ap.add_argument("--kinematics", choices=("large", "small"), default=None)
    ap.add_argument("--precision", choices=("double", "single"), default=None)
    ap.add_argument("--warm", type=int, default=3)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args(argv)
    import parmca
    from parmca.grid.fpu import enable_flush_to_zero
    tree = os.path.realpath(args.tree)
    if not os.path.realpath(parmca.__file__).startswith(tree + os.sep):
        sys.exit(f"parmca is imported from {parmca.__file__}, not from --tree {tree}: set PYTHONPATH")
    enable_flush_to_zero(True)
    make = load_make(tree)
    kw = {"mass": args.mass}
    if args.kinematics is not None:
        kw["kinematics"] = args.kinematics
    if args.precision is not None:
        kw["precision"] = args.precision
    comm = MPI.COMM_WORLD
    s = make(comm, args.n, args.n, **kw)
    dt = s.stable_dt()
    rng = np.random.default_rng(comm.rank)
    o = s.owned_node_slice
    s.node_velocity[o] = 1e-3 * rng.standard_normal(s.node_velocity[o].shape)
    n = 0
    for _ in range(args.warm):
        s.step(dt, n * dt)
        n += 1
    walls, cpus = [], []
    for _ in range(args.reps):
        comm.Barrier()
        t = time.perf_counter()
        c = time.process_time()
        for _ in range(args.steps):
            s.step(dt, n * dt)
            n += 1
        c = time.process_time() - c
        comm.Barrier()
        t = time.perf_counter() - t
        walls.append(comm.allreduce(t, op=MPI.MAX) / args.steps)
        cpus.append(comm.allreduce(c, op=MPI.MAX) / args.steps)
    if comm.rank == 0:
        label = args.label or f"{args.mass}-{args.kinematics or 'large'}-{args.precision or 'double'}"
        print(f"RESULT {label} n={args.n} ranks={comm.size} wall_ms={1e3 * np.median(walls):.3f} "
              f"cpu_ms={1e3 * np.median(cpus):.3f} load={os.getloadavg()[0]:.2f}", flush=True)


if __name__ == "__main__":
    main()
