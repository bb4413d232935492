"""A small Lamb-like case run on any number of ranks; rank 0 writes the receiver traces.

Usage: ``mpirun -n N python -m mpi4py tests/mpi/grid_parallel_case.py OUT.npz [MASS]``
(``MASS``: ``lumped``, the default, or ``corrected``; ``lumped-small`` and
``corrected-small`` with ``kinematics = "small"``, ``lumped-small-single`` and
``corrected-small-single`` also with ``precision = "single"``), or with a comma-separated
list of ``MASS`` values ``... OUT_DIR MASS,MASS,...``: each variant in turn in the same
job, into ``OUT_DIR/MASS.npz`` (a job's start, some 2 CPU seconds per rank, costs far
more than this grid's 300 steps).

Writes ``traces`` (nt, nrec, 2) summed over ranks from the owned samples of :meth:`GridSolver.sample_velocity`
and the final ``vx``, ``vz``, ``pressure`` fields gathered on rank 0.
"""
import sys

import numpy as np
from mpi4py import MPI

from parmca.grid import Force, GridSolver, GridSpec, PlaneWave, serial_strip
from parmca.layout import Layout, RegionExtent


def ricker(t, f0=60.0, t0=0.025):
    a = (np.pi * f0 * (t - t0)) ** 2
    return (1.0 - 2.0 * a) * np.exp(-a)


def build(comm, spec, strip):
    forces = [Force(x=13.0, z=spec.z1, width=3.0, direction=(0.0, -1.0), magnitude=1e6, stf=ricker),
              Force(x=30.5, z=-10.0, width=0.0, direction=(0.6, 0.8), magnitude=5e5, stf=ricker)]
    waves = [PlaneWave("left", "tangential", 2e4, stf=lambda t: ricker(t, 40.0, 0.04))]
    return GridSolver(spec, strip, forces=forces, plane_waves=waves)


def spec_for(mass="lumped"):
    """The case's GridSpec for ``MASS`` (see the module docstring)."""
    mass, *options = mass.split("-")
    kin = dict(kinematics="small") if "small" in options else {}
    if "single" in options:
        kin["precision"] = "single"
    # the corrected mass also gets a fixed bottom and a heterogeneous density, so that
    # wall masks and unequal zone masses cross the rank boundaries
    extra = {} if mass == "lumped" else dict(
        mass="corrected", rho=2200.0 + 300.0 * np.sin(np.arange(48)[:, None] * 0.7 + np.arange(30)[None, :]))
    bottom = "absorbing" if mass == "lumped" else "fixed"
    spec = GridSpec(nx=48, nz=30, dx=1.0, x0=0.0, z0=-30.0, **{"rho": 2200.0, **extra}, vp=2400.0, vs=1300.0,
                    absorbing_width=8, viscosity_quadratic=1.5, viscosity_linear=0.05,
                    boundaries=dict(left="absorbing", right="absorbing", bottom=bottom, top="free"), **kin)
    return spec


def warm_up(comm, spec):
    """Compile (and write the numba cache) on one rank before the others start."""
    if comm.rank == 0:
        warm = build(MPI.COMM_SELF, spec, serial_strip(spec))
        warm.step(warm.stable_dt(), 0.0)
        warm.sample_velocity([[1.0, -1.0]])
        warm.snapshot()
    comm.Barrier()


def main(out, mass="lumped"):
    comm = MPI.COMM_WORLD
    spec = spec_for(mass)
    warm_up(comm, spec)
    strip = Layout(comm, [RegionExtent("grid", spec.nx, spec.nz, spec.x0, spec.x1)]).strip("grid")
    s = build(comm, spec, strip)
    dt = s.stable_dt(0.5)
    rec = np.array([[x, spec.z1] for x in (0.0, 11.0, 12.0, 24.0, 36.0, 47.3, 48.0)] + [[20.0, -15.5]])
    nt = 300
    traces = np.zeros((nt, len(rec), 2))
    for n in range(nt):
        s.step(dt, n * dt)
        v, owned = s.sample_velocity(rec)
        traces[n] = np.where(owned[:, None], v, 0.0)
    assert comm.allreduce(int(0), op=MPI.SUM) == 0
    total = np.zeros_like(traces) if comm.rank == 0 else None
    comm.Reduce(traces, total, op=MPI.SUM, root=0)
    snaps = comm.gather(s.snapshot(), root=0)
    if comm.rank == 0:
        fields = {name: np.concatenate([sn[name] for sn in snaps]) for name in ("vx", "vz", "pressure")}
        np.savez(out, traces=total, **fields)


if __name__ == "__main__":
    out, masses = sys.argv[1], (sys.argv[2] if len(sys.argv) > 2 else "lumped")
    if "," in masses:
        for m in masses.split(","):
            main(f"{out}/{m}.npz", m)
    else:
        main(out, masses)
