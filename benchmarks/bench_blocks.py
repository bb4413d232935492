"""Strips against blocks for the Wilkins grid (benchmark, not a test).

Run:  ``mpirun -n P python benchmarks/bench_blocks.py [--n 1000] [--steps 30] [--mass lumped]``

For every factorisation ``px x pz`` of the rank count (strips ``P x 1`` first), alternately
``--repeat`` times, prints a markdown row: ms per step (median over the repeats of the
slowest rank's mean), the part of it spent in the halo exchange (posting, packing and
waiting, :data:`parmca.halo.halo_clock`, slowest rank), the rest (compute), the ghost nodes
and bytes a rank receives per step (worst rank; every exchanged node carries x, z, vx, vz:
32 B, plus F/m, 16 B, with the corrected mass) and the messages it receives per step.

The communication model of BENCHMARKS.md ("Decomposition") is printed with ``--model``
(no MPI run needed): halo bytes per rank per step for strips and blocks of a 4000 x 2000
grid at 16 .. 1024 ranks and the step time they imply for a stated per-zone cost,
network latency and bandwidth.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from mpi4py import MPI

from parmca.blocks import choose_blocks, factor_pairs, halo_items
from parmca.layout import MIN_COLUMNS_PER_RANK


def build(comm, n, px, pz, mass):
    from parmca.grid import GridSolver, GridSpec
    from parmca.layout import Layout, RegionExtent
    spec = GridSpec(nx=n, nz=n, dx=1.0, z0=-float(n), rho=2500.0, vp=4000.0, vs=2300.0,
                    absorbing_width=min(20, n // 4), mass=mass)
    lay = Layout(comm, [RegionExtent("grid", n, n, spec.x0, spec.x1, z_min=spec.z0, z_max=spec.z1)],
                 block_settings={"grid": (px, pz)})
    return GridSolver(spec, lay.strip("grid"))


def time_shape(comm, s, steps):
    from parmca.halo import halo_clock
    dt = s.stable_dt()
    rng = np.random.default_rng(comm.rank)
    o = s.owned_node_slice
    s.node_velocity[o] = 1e-3 * rng.standard_normal(s.node_velocity[o].shape)
    for k in range(2):
        s.step(dt, k * dt)
    comm.Barrier()
    halo_clock.reset()
    t = time.perf_counter()
    for k in range(steps):
        s.step(dt, k * dt)
    t = (time.perf_counter() - t) / steps
    h = halo_clock.seconds / steps
    return comm.allreduce(t, op=MPI.MAX), comm.allreduce(h, op=MPI.MAX)


def ghost_nodes(n, px, pz):
    """Worst rank's ghost nodes received per exchange, and its messages (both per exchange)."""
    # node rows n+1 and columns n+1; the halo ring of the nodes' blocks
    nodes = int(halo_items(n + 1, n + 1, px, pz).max())
    messages = min(px - 1, 2) + min(pz - 1, 2)
    return nodes, messages


def run(args):
    comm = MPI.COMM_WORLD
    p = comm.Get_size()
    shapes = [(a, b) for a, b in factor_pairs(p) if args.n >= a * MIN_COLUMNS_PER_RANK and args.n >= b * 4]
    solvers = {sh: build(comm, args.n, *sh, args.mass) for sh in shapes}
    times = {sh: [] for sh in shapes}
    for _ in range(args.repeat):
        for sh in shapes:
            times[sh].append(time_shape(comm, solvers[sh], args.steps))
    if comm.rank == 0:
        per_node = 32 + (16 if args.mass == "corrected" else 0)
        print(f"{args.n} x {args.n} zones, {p} rank(s), {args.mass} mass, {args.steps} steps x {args.repeat}")
        print("| blocks | ms per step | of which halo | compute | ghost nodes per rank | bytes per rank per step "
              "| messages per rank per step |")
        print("|---|---|---|---|---|---|---|")
        for sh in shapes:
            t = statistics.median(x[0] for x in times[sh]) * 1e3
            h = statistics.median(x[1] for x in times[sh]) * 1e3
            nodes, msgs = ghost_nodes(args.n, *sh)
            exchanges = 2 if args.mass == "corrected" else 1
            print(f"| {sh[0]} x {sh[1]} | {t:.2f} | {h:.2f} | {t - h:.2f} | {nodes} | {nodes * per_node} "
                  f"| {msgs * exchanges} |")


def model(args):
    nx, nz = 4000, 2000
    print(f"{nx} x {nz} zones; {args.zone_ns:g} ns per zone-update (strips), x{args.block_factor:g} on blocks; "
          f"latency {args.latency_us:g} us per message round, {args.bandwidth_gbs:g} GB/s per rank; "
          f"32 B per ghost node (lumped mass)")
    print("| ranks | decomposition | zones per rank | ghost nodes per rank | halo bytes per rank per step | "
          "rounds | compute (us) | halo (us) | step (us) | halo share |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for p in (16, 64, 256, 1024):
        rows = []
        if nx >= p * MIN_COLUMNS_PER_RANK:
            rows.append(("strips", (p, 1), 1.0))
        else:
            rows.append(("strips", None, 1.0))
        rows.append(("blocks", choose_blocks(nx, nz, p, MIN_COLUMNS_PER_RANK), args.block_factor))
        for name, sh, factor in rows:
            if sh is None:
                print(f"| {p} | strips | - | - | - | - | - | - | - | impossible: {nx} columns < "
                      f"{MIN_COLUMNS_PER_RANK} x {p} |")
                continue
            px, pz = sh
            zones = nx * nz / p
            nodes = int(halo_items(nx + 1, nz + 1, px, pz).max())
            nbytes = 32 * nodes
            rounds = 1 if pz == 1 else 2
            comp = zones * args.zone_ns * factor * 1e-3
            halo = rounds * args.latency_us + nbytes / (args.bandwidth_gbs * 1e3)
            step = comp + halo
            print(f"| {p} | {name} {px} x {pz} | {zones:.0f} | {nodes} | {nbytes / 1024:.1f} KiB | {rounds} | "
                  f"{comp:.0f} | {halo:.1f} | {step:.0f} | {halo / step:.1%} |")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--mass", default="lumped", choices=("lumped", "corrected"))
    ap.add_argument("--model", action="store_true", help="print the communication model only")
    ap.add_argument("--zone-ns", type=float, default=21.0)
    ap.add_argument("--block-factor", type=float, default=1.0)
    ap.add_argument("--latency-us", type=float, default=2.0)
    ap.add_argument("--bandwidth-gbs", type=float, default=1.0)
    a = ap.parse_args()
    model(a) if a.model else run(a)
