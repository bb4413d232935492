"""The small grid case of grid_parallel_case.py on several ``px x pz`` block shapes in one job.

Usage: ``mpirun -n N python -m mpi4py tests/mpi/grid_blocks_case.py OUTDIR MASSES SHAPES``

``MASSES``: a comma-separated list of the ``MASS`` of grid_parallel_case.py; ``SHAPES``: a
comma-separated list of ``PXxPZ`` (``px * pz <= N``), each run on the first ``px * pz``
ranks of the job (the others wait), or ``PXxPZ<AxB``: half-way on ``A x B``, then the
state is handed over through :func:`parmca.model._grid_share` (what a checkpoint restart
on another decomposition does) and the run ends on ``PX x PZ``. One job runs them all so
that the start of the job (imports, the numba cache) is paid once.

Rank 0 writes ``OUTDIR/SHAPE_MASS.npz`` (``<`` written ``-from-``): ``traces`` (nt, nrec, 2)
summed over ranks from the owned samples, the final ``vx``, ``vz``, ``pressure`` and
``von_mises`` fields and ``energy`` (kinetic, strain) assembled from the owned blocks,
and ``covered``, how often each node was written (1 everywhere when the blocks tile the
grid).
"""
import sys
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

from parmca.layout import Layout, RegionExtent
from parmca.model import _grid_share

sys.path.insert(0, str(Path(__file__).resolve().parent))  # run as a script by mpirun
from grid_parallel_case import build, spec_for, warm_up  # noqa: E402

RECEIVERS = np.array([[x, 0.0] for x in (0.0, 11.0, 12.0, 24.0, 36.0, 47.3, 48.0)]
                     + [[20.0, -15.5], [24.0, -15.0], [30.5, -10.0], [47.0, -30.0], [13.0, -14.0],
                        [16.0, -20.0], [32.0, -7.5]])


def solver_on(comm, spec, px, pz):
    lay = Layout(comm, [RegionExtent("grid", spec.nx, spec.nz, spec.x0, spec.x1, z_min=spec.z0, z_max=spec.z1)],
                 block_settings={"grid": (px, pz)})
    return build(comm, spec, lay.strip("grid"))


def run(comm, out, spec, shape, before=None):
    s = solver_on(comm, spec, *(before or shape))
    dt = s.stable_dt(0.5)
    nt = 200  # the P wave crosses the 48 x 30 grid some twice (0.5 zone per step)
    traces = np.zeros((nt, len(RECEIVERS), 2))
    for n in range(nt):
        if before and n == nt // 2:
            parts = comm.allgather(s.get_state())
            s = solver_on(comm, spec, *shape)
            s.set_state(_grid_share(s, parts))
        s.step(dt, n * dt)
        v, owned = s.sample_velocity(RECEIVERS)
        traces[n] = np.where(owned[:, None], v, 0.0)
    total = np.zeros_like(traces) if comm.rank == 0 else None
    comm.Reduce(traces, total, op=MPI.SUM, root=0)
    e = s.energies()
    snaps = comm.gather(s.snapshot(), root=0)
    if comm.rank == 0:
        fields = {"vx": np.zeros((spec.nx + 1, spec.nz + 1)), "vz": np.zeros((spec.nx + 1, spec.nz + 1)),
                  "pressure": np.zeros((spec.nx, spec.nz)), "von_mises": np.zeros((spec.nx, spec.nz))}
        covered = np.zeros((spec.nx + 1, spec.nz + 1), int)
        for sn in snaps:
            for name, f in fields.items():
                kind = "node" if name in ("vx", "vz") else "zone"
                a, c = sn[f"{kind}_column_offset"], sn[f"{kind}_row_offset"]
                w, h = sn[name].shape
                f[a:a + w, c:c + h] = sn[name]
            a, c = sn["node_column_offset"], sn["node_row_offset"]
            covered[a:a + sn["vx"].shape[0], c:c + sn["vx"].shape[1]] += 1
        np.savez(out, traces=total, covered=covered, energy=np.array([e["kinetic"], e["strain"]]), **fields)


def polite_barrier(comm):
    """A barrier whose waiting ranks sleep instead of spinning: the ranks not in a shape
    (and all but rank 0 during the warm-up) would otherwise take the CPU from those that
    run it (6 ranks on the 2 cores of CI)."""
    req = comm.Ibarrier()
    while not req.Test():
        time.sleep(0.002)


def main(outdir, masses, shapes):
    world = MPI.COMM_WORLD
    for mass in masses.split(","):
        spec = spec_for(mass)
        if world.rank == 0:
            warm_up(MPI.COMM_SELF, spec)
        polite_barrier(world)
        for item in shapes.split(","):
            shape, _, before = item.partition("<")
            shape = tuple(int(x) for x in shape.split("x"))
            before = tuple(int(x) for x in before.split("x")) if before else None
            n = shape[0] * shape[1]
            sub = world.Split(0 if world.rank < n else MPI.UNDEFINED, world.rank)
            if sub != MPI.COMM_NULL:
                run(sub, Path(outdir) / f"{item.replace('<', '-from-')}_{mass}.npz", spec, shape, before)
                sub.Free()
            polite_barrier(world)


if __name__ == "__main__":
    main(*sys.argv[1:])
