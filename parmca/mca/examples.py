"""Ready-made MCA cases used by the tests (1 vs N ranks) and the benchmark."""
from __future__ import annotations

import math

import numpy as np
from mpi4py import MPI

from ..sources import RickerSource
from ..loads import Force
from .spec import MCASpec
from .testing import make_solver

RHO, VS = 2000.0, 1000.0
VP = VS * math.sqrt(3.0)


def elastic_wave_case(comm=MPI.COMM_SELF, packing="hex", ncols=48, nrows_depth=24.0, d=1.0, mass="lumped"):
    """A block with a Ricker line load on the top surface (elastic, free boundaries);
    ``mass``: :attr:`MCASpec.mass`."""
    spec = MCASpec(packing=packing, d=d, x0=0.0, x1=ncols * d, z0=-nrows_depth * d, z1=0.0, rho=RHO, vp=VP, vs=VS,
                   mass=mass)
    f0 = VS / (12 * d)
    src = Force(x=spec.x0 + (ncols // 3 + 0.25) * d, z=0.0, width=3 * d, direction=(0.3, -1.0), magnitude=1e6,
                stf=RickerSource(f0=f0, t0=1.2 / f0))
    return make_solver(spec, comm, forces=(src,))


def notched_plate_case(comm=MPI.COMM_SELF, packing="hex", ncols=40, height=20.0, d=1.0, drift=5.0, pull=0.06,
                       surface_correction=None, mass="lumped"):
    """A plate pulled apart in x by grips on its left and right columns, drifting to +x.

    A notch of very weak automata at the bottom of the middle column starts a crack
    that runs up to the top. The whole plate moves at ``drift`` m/s (so automata
    migrate between strips); the grips move at ``drift -+ pull * ramp(t)``.
    ``surface_correction`` None takes :class:`MCASpec`'s default; ``mass``:
    :attr:`MCASpec.mass`.
    """
    xc = 0.5 * ncols * d
    sigma_t = 1e-3 * 2 * RHO * VS ** 2 * 1.25

    def weak(x, z):
        notch = (np.abs(x - xc) < 0.6 * d) & (z < -height * d + 4.0 * d)
        return np.where(notch, 1e-3 * sigma_t, sigma_t)

    spec = MCASpec(packing=packing, d=d, x0=0.0, x1=ncols * d, z0=-height * d, z1=0.0, rho=RHO, vp=VP, vs=VS,
                   sigma_t=weak, sigma_c=lambda x, z: 10.0 * weak(x, z), friction=0.5, mass=mass,
                   **({} if surface_correction is None else {"surface_correction": surface_correction}))
    s = make_solver(spec, comm)
    s.track_energy = False
    s.velocity[:, 0] = drift
    ramp_time = 0.05
    ramp = lambda t: math.sin(0.5 * math.pi * min(t / ramp_time, 1.0)) ** 2
    # grips: the two outermost columns; velocity = drift + sign * pull * ramp
    s.set_prescribed_velocity(lambda x, z: x < spec.x0 + 2 * d, (1.0, 0.0),
                              ramp=lambda t: drift - pull * ramp(t))
    s.set_prescribed_velocity(lambda x, z: x > spec.x1 - 2 * d, (1.0, 0.0),
                              ramp=lambda t: drift + pull * ramp(t))
    return s


def run(solver, nsteps, courant=0.9):
    dt = solver.stable_dt(courant)
    t = 0.0
    for _ in range(nsteps):
        solver.step(dt, t)
        t += dt
    return t


def gather_sorted(solver):
    """Snapshot of all automata gathered on every rank, sorted by gid (collective)."""
    snap = solver.snapshot()
    comm = solver.comm
    if comm.Get_size() > 1:
        parts = comm.allgather(snap)
        snap = {k: np.concatenate([p[k] for p in parts]) for k in snap}
    o = np.argsort(snap["gid"])
    return {k: v[o] for k, v in snap.items()}
