"""Run an MCA case on the ranks of COMM_WORLD and save the gathered result (rank 0).

usage: python -m mpi4py tests/mpi/mca_parallel_case.py CASE OUT.npz
CASE: wave-hex | wave-square | fracture-hex | fracture-square | restart-hex, each with an
optional suffix "-corrected" (MCASpec.mass = "corrected") or "-surface" (the corrected mass
with the packing's surface blend, MCASpec.surface_blend)

or ``... CASE,CASE,... OUT_DIR``: the cases one after the other in the same job, each into
``OUT_DIR/CASE.npz`` (a job's start costs some 2 CPU seconds per rank, as much as a
small case).
"""
import sys

import numpy as np
from mpi4py import MPI

from parmca.mca.examples import elastic_wave_case, gather_sorted, notched_plate_case, run
from parmca.stability import SURFACE_MASS_BLEND


def main(case, out):
    comm = MPI.COMM_WORLD
    kind, packing, *rest = case.split("-")
    mass = "corrected" if rest in (["corrected"], ["surface"]) else "lumped"
    kw = {"mass": mass, "surface_blend": SURFACE_MASS_BLEND[packing] if rest == ["surface"] else 0.0}
    if kind == "wave":
        s = elastic_wave_case(comm, packing=packing, **kw)
        run(s, 300)
    elif kind == "restart":
        s = elastic_wave_case(comm, packing=packing, **kw)
        run(s, 150)
        st = s.get_state()
        s2 = elastic_wave_case(comm, packing=packing, **kw)
        s2.set_state(st)
        dt = s.stable_dt(0.9)
        t = 150 * dt
        for k in range(150):
            s2.step(dt, t + k * dt)
        s = s2
    else:
        s = notched_plate_case(comm, packing=packing, **kw)
        run(s, 1200)
    initial_cols = (s.strip.start, s.strip.stop)
    col0 = np.floor(s.initial_position[:, 0] / s.d).astype(int)
    moved_in = int(((col0 < initial_cols[0]) | (col0 >= initial_cols[1])).sum())
    migrated = comm.allreduce(moved_in, op=MPI.SUM)
    g = gather_sorted(s)
    broken = s.broken_pairs()
    counts = s.pair_counts()
    e = s.energies()
    if comm.Get_rank() == 0:
        np.savez(out, broken=broken, migrated=migrated, searches=s.n_searches,
                 linked=counts["linked"], nbroken=counts["broken"], **g)
        print(f"{case} on {comm.Get_size()} ranks: {len(g['gid'])} automata, broken {counts['broken']}, "
              f"migrated {migrated}, searches {s.n_searches}, energy {e['total']:.6e}")


if __name__ == "__main__":
    cases, out = sys.argv[1], sys.argv[2]
    if "," in cases:
        for c in cases.split(","):
            main(c, f"{out}/{c}.npz")
    else:
        main(cases, out)
