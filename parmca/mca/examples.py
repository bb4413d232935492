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


def elastic_wave_case(comm=MPI.COMM_SELF, packing="hex", ncols=48, nrows_depth=24.0, d=1.0, mass="lumped",
                      surface_blend=0.0):
    """A block with a Ricker line load on the top surface (elastic, free boundaries);
    ``mass``, ``surface_blend``: :attr:`MCASpec.mass`, :attr:`MCASpec.surface_blend`."""
    spec = MCASpec(packing=packing, d=d, x0=0.0, x1=ncols * d, z0=-nrows_depth * d, z1=0.0, rho=RHO, vp=VP, vs=VS,
                   mass=mass, surface_blend=surface_blend)
    f0 = VS / (12 * d)
    src = Force(x=spec.x0 + (ncols // 3 + 0.25) * d, z=0.0, width=3 * d, direction=(0.3, -1.0), magnitude=1e6,
                stf=RickerSource(f0=f0, t0=1.2 / f0))
    return make_solver(spec, comm, forces=(src,))


def notched_plate_case(comm=MPI.COMM_SELF, packing="hex", ncols=40, height=20.0, d=1.0, drift=5.0, pull=0.06,
                       surface_correction=None, mass="lumped", surface_blend=0.0):
    """A plate pulled apart in x by grips on its left and right columns, drifting to +x.

    A notch of very weak automata at the bottom of the middle column starts a crack
    that runs up to the top. The whole plate moves at ``drift`` m/s (so automata
    migrate between strips); the grips move at ``drift -+ pull * ramp(t)``.
    ``surface_correction`` None takes :class:`MCASpec`'s default; ``mass``,
    ``surface_blend``: :attr:`MCASpec.mass`, :attr:`MCASpec.surface_blend`.
    """
    xc = 0.5 * ncols * d
    sigma_t = 1e-3 * 2 * RHO * VS ** 2 * 1.25

    def weak(x, z):
        notch = (np.abs(x - xc) < 0.6 * d) & (z < -height * d + 4.0 * d)
        return np.where(notch, 1e-3 * sigma_t, sigma_t)

    spec = MCASpec(packing=packing, d=d, x0=0.0, x1=ncols * d, z0=-height * d, z1=0.0, rho=RHO, vp=VP, vs=VS,
                   sigma_t=weak, sigma_c=lambda x, z: 10.0 * weak(x, z), friction=0.5, mass=mass,
                   surface_blend=surface_blend,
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


def lamb_half_space_misfit(packing, nu, ppw=23.0, mass="corrected", mass_blend=None, surface_load="extrapolated",
                           surface_blend=0.0, courant=0.8):
    """Pure-automata Lamb's problem at ``ppw`` automata per S wavelength (d = 1, vs = 1000,
    rho = 2000, Poisson's ratio ``nu``; the set-up of docs/mca-dispersion.md, section 6):
    a Ricker line load of peak frequency ``vs / ppw`` on the surface at x = 0, sponges on
    the sides and the bottom, receivers on the top row 3, 5, 7 and 10 S wavelengths out,
    against ``parmca.reference.lamb.lamb_velocity(x, -d/2)``. Returns the normalised L2
    misfit of (vx, vz) over the four receivers and the list of the per-receiver ones.
    The medium scales with ``ppw`` (600 x 260 automata at 23)."""
    from ..reference.lamb import lamb_velocity
    from ..reference.waves import normalised_l2_misfit, ricker
    vp = VS * math.sqrt((2 - 2 * nu) / (1 - 2 * nu))
    f0 = VS / ppw
    t0 = 1.2 / f0
    rec = np.array([3.0, 5.0, 7.0, 10.0]) * VS / f0
    s = ppw / 23.0
    half = round(300.0 * s)
    x0 = -half - (0.25 if packing == "hex" else 0.5)
    spec = MCASpec(packing=packing, d=1.0, x0=x0, x1=x0 + 2 * half, z0=-round(260.0 * s), z1=0.0, rho=RHO, vp=vp,
                   vs=VS, boundaries={"left": "absorbing", "right": "absorbing", "bottom": "absorbing"},
                   absorbing_width=30.0 * s, surface_correction=True, mass=mass, mass_blend=mass_blend,
                   surface_load=surface_load, surface_blend=surface_blend)
    stf = lambda t: ricker(t, f0, t0)  # noqa: E731
    solver = make_solver(spec, forces=(Force(x=0.0, z=0.0, direction=(0.0, -1.0), magnitude=1e6, stf=stf),))
    solver.track_energy = False
    dt = solver.stable_dt(courant)
    n = int((t0 + rec.max() / (0.9 * VS) + 1.5 / f0) / dt)
    pts = np.column_stack([rec, np.full(rec.size, solver.position[:, 1].max())])
    vel = np.empty((rec.size, 2, n))
    for i in range(n):
        solver.step(dt, i * dt)
        vel[:, :, i] = solver.sample_velocity(pts)[0]
    t = np.arange(n) * dt
    rx, rz = lamb_velocity(rec, -0.5, t, rho=RHO, vp=vp, vs=VS, force=1e6, stf=lambda tt: stf(tt + 0.5 * dt))
    ref = np.stack([rx, rz], 1)
    return normalised_l2_misfit(vel, ref), [normalised_l2_misfit(vel[j], ref[j]) for j in range(rec.size)]
