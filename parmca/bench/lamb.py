"""Time to accuracy on Lamb's problem: misfit against the analytic solution and wall time.

``parmca bench lamb`` (``mpirun -n 2 parmca bench lamb`` on two ranks) runs the Lamb
problem that SOFI2D users run: a half-space of vp 3464 m/s, vs 2000 m/s, rho 2200
kg/m^3, a vertical line load with a Ricker pulse of 15 Hz on the free surface, 71
surface receivers 40-2840 m from it, 1.2 s.  The load is on the mirror plane x = 0
(a roller wall with half the load, exact for a vertical load: vx is odd, vz even), so
the grid spans 0-3400 m by 2000 m (the 6.8 km x 2 km half-space it mirrors); the right
and bottom sides are absorbing (dashpots and a 200 m Cerjan strip).

For every grid pitch (``--pitches``, m) and grid option (lumped / corrected mass,
large / small strain, and ``mass/small/single`` for float32 storage; ``--options``) it prints the pitch, cells per S wavelength at
the peak frequency, the normalised L2 misfit of vz and vx over all receivers against
:func:`parmca.reference.lamb_surface_velocity` (sampled at the same half steps) and
the wall time of the time loop (steps and receiver sampling, slowest rank) on the
ranks of the run.  The courant number is the case default 0.5, the hourglass
viscosity 0 (the elastic hourglass stiffness alone, as in the built-in ``lamb-grid``).

``--quick`` scales the distances down by 4 (receivers 10-710 m, 0.375 s, grid 850 x
500 m) at the same pitches and cells per wavelength: the waves travel a quarter of the
distance, so the misfits are smaller than the full problem's (dispersion grows with
the distance travelled) and the runs 64 times cheaper.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from mpi4py import MPI

from ..grid import Force, GridSolver, GridSpec
from ..layout import Layout, RegionExtent
from ..reference import lamb_surface_velocity, normalised_l2_misfit, ricker

RHO, VP, VS, F0 = 2200.0, 3464.0, 2000.0, 15.0
T0 = 1.5 / F0
OPTIONS = ("lumped/large", "lumped/small", "corrected/large", "corrected/small")
#: options that can be asked for with ``--options``: the default ones, and the
#: small-strain ones with float32 storage (``GridSpec.precision = "single"``)
ALLOWED = OPTIONS + ("lumped/small/single", "corrected/small/single")


def problem(quick: bool) -> dict:
    """Receiver offsets, duration and grid extent of the full (or the ``quick``) problem."""
    s = 0.25 if quick else 1.0
    return dict(offsets=np.linspace(40.0, 2840.0, 71) * s, duration=T0 + (1.2 - T0) * s,
                width=3400.0 * s, depth=2000.0 * s, strip=200.0 * s)


def run_one(comm, prob: dict, dx: float, mass: str, kinematics: str, warm: bool = True, precision: str = "double"):
    """One run; returns (misfit vz, misfit vx, wall time s, steps) on rank 0 (None elsewhere).

    With ``warm`` a run of the same option on a coarse grid goes first, so that the
    kernels' compilation (or loading from the cache) is not timed."""
    if warm:
        run_one(comm, dict(prob, duration=0.01), 0.1 * prob["width"] / 2, mass, kinematics, warm=False,
                precision=precision)
    nx, nz = int(round(prob["width"] / dx)), int(round(prob["depth"] / dx))
    spec = GridSpec(nx=nx, nz=nz, dx=dx, x0=0.0, z0=-nz * dx, rho=RHO, vp=VP, vs=VS,
                    absorbing_width=int(round(prob["strip"] / dx)), hourglass=0.0, mass=mass,
                    kinematics=kinematics, precision=precision,
                    boundaries=dict(left="roller", right="absorbing", bottom="absorbing", top="free"))
    strip = Layout(comm, [RegionExtent("grid", nx, nz, spec.x0, spec.x1)]).strip("grid")
    stf = lambda t: ricker(t, F0, T0)  # noqa: E731
    s = GridSolver(spec, strip, forces=[Force(x=0.0, z=0.0, direction=(0.0, -1.0), magnitude=0.5, stf=stf)])
    dt = s.stable_dt(0.5)
    nt = int(np.ceil(prob["duration"] / dt))
    rec = np.column_stack([prob["offsets"], np.zeros_like(prob["offsets"])])
    trace = np.zeros((nt, len(rec), 2))
    comm.Barrier()
    t0 = time.perf_counter()
    for n in range(nt):
        s.step(dt, n * dt)
        v, owned = s.sample_velocity(rec)
        trace[n] = np.where(owned[:, None], v, 0.0)
    wall = comm.allreduce(time.perf_counter() - t0, op=MPI.MAX)
    total = np.zeros_like(trace) if comm.rank == 0 else None
    comm.Reduce(trace, total, op=MPI.SUM, root=0)
    if comm.rank != 0:
        return None
    # velocities are those of the half steps (n + 1/2) dt
    t_half = np.arange(2 * nt + 1) * (0.5 * dt)
    vx, vz = lamb_surface_velocity(rec[:, 0], t_half, rho=RHO, vp=VP, vs=VS, force=1.0, stf=stf)
    ref_x, ref_z = vx[:, 1::2][:, :nt].T, vz[:, 1::2][:, :nt].T
    return (normalised_l2_misfit(total[:, :, 1], ref_z), normalised_l2_misfit(total[:, :, 0], ref_x), wall, nt)


def main(argv=None, comm=None) -> list:
    """Run the table; returns its rows (on rank 0) as dicts."""
    ap = argparse.ArgumentParser(prog="parmca bench lamb")
    ap.add_argument("--quick", action="store_true", help="the problem's distances scaled down by 4")
    ap.add_argument("--pitches", default=None, help="grid pitches in m, comma-separated (default 8,4,2)")
    ap.add_argument("--options", default=",".join(OPTIONS),
                    help=f"grid options mass/kinematics[/precision], comma-separated (default {','.join(OPTIONS)}; "
                         f"also {', '.join(ALLOWED[len(OPTIONS):])})")
    args = ap.parse_args(argv)
    comm = comm or MPI.COMM_WORLD
    pitches = [float(p) for p in (args.pitches or "8,4,2").split(",")]
    options = [o.strip() for o in args.options.split(",")]
    for o in options:
        if o not in ALLOWED:
            raise ValueError(f"parmca bench lamb --options: {o!r} is not one of {', '.join(ALLOWED)}")
    prob = problem(args.quick)
    rows = []
    if comm.rank == 0:
        print(f"Lamb's problem{' (quick: scaled by 1/4)' if args.quick else ''}: receivers "
              f"{prob['offsets'][0]:g}-{prob['offsets'][-1]:g} m, {prob['duration']:g} s, grid {prob['width']:g} x "
              f"{prob['depth']:g} m (mirror plane x = 0), {comm.size} rank(s), courant 0.5", flush=True)
        print("| pitch (m) | cells per S wavelength | mass | kinematics | precision | steps | misfit vz | misfit vx | "
              "wall time (s) |")
        print("|---|---|---|---|---|---|---|---|---|", flush=True)
    for dx in pitches:
        for opt in options:
            mass, kin, *prec = opt.split("/")
            prec = prec[0] if prec else "double"
            r = run_one(comm, prob, dx, mass, kin, precision=prec)
            if comm.rank == 0:
                mz, mx, wall, nt = r
                rows.append(dict(dx=dx, cells=VS / F0 / dx, mass=mass, kinematics=kin, precision=prec, steps=nt,
                                 misfit_vz=mz, misfit_vx=mx, wall=wall))
                print(f"| {dx:g} | {VS / F0 / dx:.1f} | {mass} | {kin} | {prec} | {nt} | {100 * mz:.2f}% | "
                      f"{100 * mx:.2f}% | {wall:.2f} |", flush=True)
    return rows


if __name__ == "__main__":  # pragma: no cover
    main()
