"""Benchmark of the Wilkins grid step (not a test).

Run:  ``parmca bench grid``  or  ``mpirun -n 2 parmca bench grid`` (or ``python -m parmca.bench.grid``)

Prints a markdown table: zone-updates per second per core for the elastic step on the
ranks of the run (and, under mpirun, on one rank alone for the parallel efficiency),
bytes per zone, cost per step against zone count (1e4 .. 1e7) and the effect of
flush-to-zero on a wave running into a field of zeros (subnormals).
Options: ``--n 2000`` grid side for the throughput/efficiency case, ``--steps 20``,
``--quick`` (small sizes, for a smoke run), ``--mass corrected`` (every case with the
dispersion-corrected mass), ``--kinematics small`` (every case on the small-strain
path), ``--compare-mass`` (only the elastic step with the lumped and the corrected
mass, alternately, and their ratio), ``--compare-kinematics`` (only the elastic step,
large and small strain for both masses, alternately, and the small / large speed-up),
``--precision single`` (every case with float32 storage; needs ``--kinematics small``),
``--compare-precision`` (only the small-strain elastic step in double and single
precision for both masses, alternately, with the process CPU time per step of the
slowest rank beside the wall time, and the double / single speed-up).
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from mpi4py import MPI

from parmca.grid import Force, GridSolver, GridSpec
from parmca.grid.fpu import enable_flush_to_zero, flush_to_zero_enabled
from parmca.layout import Layout, RegionExtent


def make(comm, nx, nz, with_source=False, mass="lumped", kinematics="large", precision="double"):
    spec = GridSpec(nx=nx, nz=nz, dx=1.0, z0=-float(nz), rho=2500.0, vp=4000.0, vs=2300.0,
                    absorbing_width=min(20, nx // 4, nz // 2), mass=mass, kinematics=kinematics,
                    precision=precision)
    strip = Layout(comm, [RegionExtent("grid", nx, nz, spec.x0, spec.x1)]).strip("grid")
    forces = ()
    if with_source:
        f0 = 4000.0 / 20 / 1.0  # 20 zones per P wavelength

        def stf(t):
            a = (np.pi * f0 * (t - 1.5 / f0)) ** 2
            return (1 - 2 * a) * np.exp(-a)

        forces = (Force(x=nx / 2, z=0.0, magnitude=1e6, stf=stf),)
    return GridSolver(spec, strip, forces=forces)


def array_bytes(s):
    """Bytes of the arrays the step touches (node state, masses, zone state and corner
    forces, material index and rows; with the corrected mass also the zone masses and the
    stored ``(alpha / 36) / m``), per rank; ``node_force`` is only used by the separate phases."""
    arrays = [s._P, s.node_mass, s._invm, s._Z, s._zidx, s._mtab, s._mcols]
    if s.single_precision:
        arrays.append(s._geo)
    if s.corrected_mass:
        arrays += [s._zmass, s._amass]
    return sum(a.nbytes for a in arrays)


def time_steps(comm, s, steps, warm=2):
    """Wall time per step (slowest rank) after ``warm`` steps."""
    return time_steps_cpu(comm, s, steps, warm)[0]


def time_steps_cpu(comm, s, steps, warm=2):
    """(wall, process CPU) time per step, each the slowest rank's, after ``warm`` steps."""
    dt = s.stable_dt()
    rng = np.random.default_rng(comm.rank)
    o = s.owned_node_slice
    s.node_velocity[o] = 1e-3 * rng.standard_normal(s.node_velocity[o].shape)
    for n in range(warm):
        s.step(dt, n * dt)
    comm.Barrier()
    t = time.perf_counter()
    c = time.process_time()
    for n in range(steps):
        s.step(dt, n * dt)
    c = time.process_time() - c
    comm.Barrier()
    t = time.perf_counter() - t
    return comm.allreduce(t, op=MPI.MAX) / steps, comm.allreduce(c, op=MPI.MAX) / steps


def main(argv=None):
    ap = argparse.ArgumentParser(prog="parmca bench grid")
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--mass", choices=("lumped", "corrected"), default="lumped")
    ap.add_argument("--kinematics", choices=("large", "small"), default="large")
    ap.add_argument("--compare-mass", action="store_true")
    ap.add_argument("--compare-kinematics", action="store_true")
    ap.add_argument("--precision", choices=("double", "single"), default="double")
    ap.add_argument("--compare-precision", action="store_true")
    args = ap.parse_args(argv)
    if args.precision == "single" and args.kinematics != "small":
        ap.error("--precision single needs --kinematics small (GridSpec.precision)")
    comm = MPI.COMM_WORLD
    size, rank = comm.size, comm.rank
    n = 400 if args.quick else args.n
    rows = []

    def out(*cols):
        if rank == 0:
            rows.append("| " + " | ".join(str(c) for c in cols) + " |")

    enable_flush_to_zero(True)
    if args.compare_mass:
        # alternate the two, so that drift of a shared machine hits both alike
        best = {"lumped": np.inf, "corrected": np.inf}
        for _ in range(3):
            for mass in best:
                s = make(comm, n, n, mass=mass)
                best[mass] = min(best[mass], time_steps(comm, s, args.steps))
                del s
        for mass, t in best.items():
            out(f"elastic step {n}x{n}, {size} rank(s), {mass} mass (best of 3)", f"{t * 1e3:.1f} ms/step",
                f"{n * n / t / size / 1e6:.1f} M zone-updates/s/core")
        out("corrected / lumped", f"{best['corrected'] / best['lumped']:.3f}", "")
        if rank == 0:
            print("| case | time | rate |")
            print("|---|---|---|")
            print("\n".join(rows))
        return
    if args.compare_kinematics:
        # alternate the four, so that drift of a shared machine hits all alike
        times = {(m, k): [] for m in ("lumped", "corrected") for k in ("large", "small")}
        for _ in range(3):
            for key in times:
                s = make(comm, n, n, mass=key[0], kinematics=key[1])
                times[key].append(time_steps(comm, s, args.steps))
                del s
        for (mass, kin), ts in times.items():
            t = float(np.median(ts))
            out(f"elastic step {n}x{n}, {size} rank(s), {mass} mass, {kin} strain (median of 3)",
                f"{t * 1e3:.1f} ms/step", f"{n * n / t / size / 1e6:.1f} M zone-updates/s/core")
        for mass in ("lumped", "corrected"):
            r = np.median(times[(mass, "large")]) / np.median(times[(mass, "small")])
            out(f"{mass}: small-strain speed-up (large / small)", f"{r:.2f}x", "")
        if rank == 0:
            print("| case | time | rate |")
            print("|---|---|---|")
            print("\n".join(rows))
        return
    if args.compare_precision:
        # alternate the four, so that drift of a shared machine hits all alike
        times = {(m, p): [] for m in ("lumped", "corrected") for p in ("double", "single")}
        for _ in range(3):
            for key in times:
                s = make(comm, n, n, mass=key[0], kinematics="small", precision=key[1])
                times[key].append(time_steps_cpu(comm, s, args.steps))
                del s
        for (mass, prec), ts in times.items():
            t, c = (float(np.median([x[i] for x in ts])) for i in (0, 1))
            out(f"small-strain step {n}x{n}, {size} rank(s), {mass} mass, {prec} (median of 3)",
                f"{t * 1e3:.1f} ms/step (cpu {c * 1e3:.1f})", f"{n * n / t / size / 1e6:.1f} M zone-updates/s/core")
        for mass in ("lumped", "corrected"):
            r = [np.median([x[i] for x in times[(mass, "double")]]) / np.median([x[i] for x in times[(mass, "single")]])
                 for i in (0, 1)]
            out(f"{mass}: single-precision speed-up (double / single)", f"{r[0]:.2f}x (cpu {r[1]:.2f}x)", "")
        if rank == 0:
            print("| case | time | rate |")
            print("|---|---|---|")
            print("\n".join(rows))
        return
    mk = lambda c, nx, nz, **kw: make(c, nx, nz, mass=args.mass, kinematics=args.kinematics,  # noqa: E731
                                      precision=args.precision, **kw)
    # throughput and efficiency
    s = mk(comm, n, n)
    t_par = time_steps(comm, s, args.steps)
    zones = n * n
    bpz = comm.allreduce(array_bytes(s)) / zones
    out(f"elastic step {n}x{n}, {size} rank(s)", f"{t_par * 1e3:.1f} ms/step",
        f"{zones / t_par / size / 1e6:.1f} M zone-updates/s/core")
    del s
    if size > 1:
        t_ser = None
        if rank == 0:
            s1 = mk(MPI.COMM_SELF, n, n)
            t_ser = time_steps(MPI.COMM_SELF, s1, args.steps)
            del s1
        t_ser = comm.bcast(t_ser)
        out(f"elastic step {n}x{n}, 1 rank (other core idle)", f"{t_ser * 1e3:.1f} ms/step",
            f"{zones / t_ser / 1e6:.1f} M zone-updates/s/core")
        out(f"parallel efficiency on {size} ranks", f"{t_ser / (size * t_par) * 100:.1f}%", "")
    out("bytes per zone (sum of array nbytes / zones)", f"{bpz:.0f} B", "")

    # cost per step against zone count
    sides = [100, 316, 1000] if args.quick else [100, 316, 1000, 3162]
    for side in sides:
        s = mk(comm, side, side)
        steps = max(3, int(2e8 / side ** 2)) if not args.quick else 5
        steps = min(steps, 200)
        t = time_steps(comm, s, steps)
        out(f"{side * side:.1e} zones", f"{t * 1e3:.3f} ms/step",
            f"{t / (side * side) * 1e9 * size:.1f} ns per zone-update per core")
        del s

    # flush-to-zero: a wave front running into zeros
    side = 300 if args.quick else 1000
    nsteps = 100 if args.quick else 600
    times = {}
    for ftz in (False, True):
        enable_flush_to_zero(ftz)
        s = mk(comm, side, side, with_source=True)
        dt = s.stable_dt()
        s.step(dt, 0.0)
        comm.Barrier()
        t0 = time.perf_counter()
        for k in range(1, nsteps):
            s.step(dt, k * dt)
        comm.Barrier()
        times[ftz] = comm.allreduce(time.perf_counter() - t0, op=MPI.MAX)
        tiny = np.finfo(s.node_velocity.dtype).tiny
        sub = np.count_nonzero((np.abs(s.node_velocity) < tiny) & (s.node_velocity != 0))
        sub = comm.allreduce(sub)
        out(f"source run {side}x{side}, {nsteps} steps, FTZ|DAZ {'on' if flush_to_zero_enabled() else 'off'}",
            f"{times[ftz]:.2f} s", f"{sub} subnormal velocities at the end")
        del s
    out("flush-to-zero speed-up", f"{times[False] / times[True]:.2f}x", "")
    enable_flush_to_zero(True)
    if rank == 0:
        print("| case | time | rate |")
        print("|---|---|---|")
        print("\n".join(rows))


if __name__ == "__main__":
    main()
