"""Synthetic parmca run files for the postprocessing and XDMF tests.

Written in-process with the real writer, ``RunFile(..., MPI.COMM_SELF)``, so they
have exactly the layout of ``docs/output.md``. Two cases:

``lamb``
    A hybrid medium, grid left of the matching line x = 0 and hex-packed automata
    right of it, a vertical Ricker force on the surface at the matching line.
    Receiver traces are the analytic Lamb solution for the load written in
    ``/sources/force``; the snapshots are a Gaussian blob (vz symmetric in x, vx
    antisymmetric) moving down, evaluated at the grid nodes and automaton centres.
``plane``
    A plane P wave entering from the left side; receivers before the matching line
    see the incident pulse plus a reflection of known amplitude, receivers after it
    the transmitted pulse with a known amplitude.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import h5py
import numpy as np
from mpi4py import MPI

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from parmca.output.runfile import RunFile  # noqa: E402
from parmca.reference import lamb_surface_velocity, ricker  # noqa: E402

RHO, VP, VS = 2500.0, 3000.0, 1732.0508
F0, MAG = 15.0, 1.0e6
T0 = 1.2 / F0
DT = 1.0e-3
X_MIN, X_MAX, DEPTH = -600.0, 600.0, 400.0
DX, D_MCA = 20.0, 20.0
BLOB_W = 60.0

LAMB_TOML = f"""
[case]
name = "synthetic-lamb"
description = "synthetic file for the postprocess tests"

[medium]
x_min = {X_MIN}
x_max = {X_MAX}
depth = {DEPTH}
regions = ["grid", "mca"]
matching_lines = [0.0]
material = "rock"

[materials.rock]
rho = {RHO}
vp = {VP}
vs = {VS}

[grid]
dx = {DX}

[mca]
d = {D_MCA}
packing = "hex"

[boundaries]
left = "absorbing"
right = "absorbing"
bottom = "absorbing"
top = "free"

[[sources]]
kind = "force"
x = 0.0
z = 0.0
direction = [0.0, -1.0]
magnitude = {MAG}
time_function = "ricker"
frequency = {F0}
delay = -1.0

[[receiver_lines]]
name = "surface"
x_start = -450.0
x_end = 450.0
z_start = 0.0
z_end = 0.0
count = 10

[time]
duration = 0.4
"""

PLANE_TOML = LAMB_TOML.replace('name = "synthetic-lamb"', 'name = "synthetic-plane"').split("[[sources]]")[0] + f"""
[[sources]]
kind = "plane_wave"
side = "left"
component = "normal"
magnitude = {MAG}
time_function = "ricker"
frequency = {F0}
delay = -1.0

[[receivers]]
name = "before1"
x = -400.0
z = -200.0

[[receivers]]
name = "before2"
x = -300.0
z = -200.0

[[receivers]]
name = "after1"
x = 200.0
z = -200.0

[[receivers]]
name = "after2"
x = 400.0
z = -200.0

[time]
duration = 0.5
"""

#: known interface coefficients written into the ``plane`` file
PLANE_R, PLANE_T = 0.05, 0.97


def grid_nodes():
    xs = np.arange(X_MIN, 0.0 + 0.5 * DX, DX)
    zs = np.arange(-DEPTH, 0.0 + 0.5 * DX, DX)
    return np.meshgrid(xs, zs, indexing="ij")  # (nx+1, nz+1), x leading


def hex_automata():
    """Centres of hex-packed automata of size D_MCA filling 0 < x < X_MAX, -DEPTH < z < 0."""
    pts = []
    dz = D_MCA * math.sqrt(3.0) / 2.0
    row = 0
    z = -D_MCA / 2.0
    while z > -DEPTH:
        x = D_MCA / 2.0 + (D_MCA / 2.0 if row % 2 else 0.0)
        while x < X_MAX:
            pts.append((x, z))
            x += D_MCA
        z -= dz
        row += 1
    return np.array(pts)


def blob(x, z, t):
    """Gaussian blob moving down from the source: (vx, vz, pressure)."""
    zc = -50.0 - 500.0 * t
    amp = 1.0e-3 * (1.0 + t)
    g = np.exp(-((x) ** 2 + (z - zc) ** 2) / BLOB_W**2)
    return amp * (x / BLOB_W) * g, amp * g, 1.0e6 * amp * g


def _write(path, toml, names, positions, src_pos, times, velocity, forces, snap_times, mca=True, finished=True,
           n_written=None):
    X, Z = grid_nodes()
    pts = hex_automata() if mca else None
    ns = len(snap_times)
    rf = RunFile(path, MPI.COMM_SELF, case_toml=toml, case_name=toml.split('name = "')[1].split('"')[0],
                 layout_text="rank 0: grid and mca (synthetic)", receiver_names=names,
                 receiver_positions=positions, source_positions=src_pos, n_samples=times.size, n_snapshots=ns,
                 grid_nodes=X.shape, grid_zones=(X.shape[0] - 1, X.shape[1] - 1),
                 mca_count=None if pts is None else len(pts), dt=DT, command_line="synthetic")
    n_written = ns if n_written is None else n_written
    # a complete run has every sample; an incomplete one those up to its last snapshot
    last_sample = times.size - 1 if n_written == ns else int(round(snap_times[n_written - 1] / DT))
    rf.write_receivers(0, times[:last_sample + 1], velocity[:, :last_sample + 1], forces[:, :last_sample + 1])
    rf.write_grid_static(0, X, Z)
    xc, zc = 0.25 * (X[1:, 1:] + X[:-1, 1:] + X[1:, :-1] + X[:-1, :-1]), 0.25 * (Z[1:, 1:] + Z[:-1, 1:]
                                                                                 + Z[1:, :-1] + Z[:-1, :-1])
    for s, t in enumerate(snap_times[:n_written]):
        step = int(round(t / DT))
        rf.write_snapshot_meta(s, t, step)
        vx, vz, _ = blob(X, Z, t)
        _, _, p = blob(xc, zc, t)
        rf.write_grid_field("vx", s, 0, vx)
        rf.write_grid_field("vz", s, 0, vz)
        rf.write_grid_field("pressure", s, 0, p)
        rf.write_grid_field("von_mises", s, 0, 0.5 * p)
        if pts is not None:
            gid = np.arange(len(pts))
            ax = pts[:, 0] + 0.01 * t * pts[:, 0]  # automata move a little
            az = pts[:, 1]
            mvx, mvz, mp = blob(ax, az, t)
            for name, vals in (("x", ax), ("z", az), ("vx", mvx), ("vz", mvz), ("omega", 0 * ax),
                               ("mean_stress", -mp), ("broken", 0 * ax)):
                rf.write_mca_field(name, s, gid, vals)
        rf.mark_valid(step, t)
    rf.close(finished and n_written == ns)
    with h5py.File(path, "a") as f:
        # synthetic files carry energy only when a test asks for it (add_energy)
        del f["diagnostics"]
    return path


def make_lamb_run(path, *, nt=400, finished=True, n_written=None, energy=False):
    """The ``lamb`` file; returns its path. ``n_written < 5`` leaves an incomplete file."""
    times = np.arange(nt) * DT
    xr = np.linspace(-450.0, 450.0, 10)
    positions = np.stack([xr, np.zeros_like(xr)], axis=1)
    names = [f"surface{k:03d}" for k in range(xr.size)]
    stf = ricker(times, F0, T0)
    fz = -MAG * stf  # the load points down: direction (0, -1)
    forces = np.zeros((1, nt, 2))
    forces[0, :, 1] = fz
    vx, vz = lamb_surface_velocity(xr, times, rho=RHO, vp=VP, vs=VS, force=1.0, stf=-fz)
    velocity = np.stack([vx, vz], axis=2)
    snap_times = np.arange(5) * 0.08 + 0.0
    _write(path, LAMB_TOML, names, positions, np.array([[0.0, 0.0]]), times, velocity, forces, snap_times,
           finished=finished, n_written=n_written)
    if energy:
        add_energy(path)
    return Path(path)


def add_energy(path):
    with h5py.File(path, "a") as f:
        g = f.require_group("diagnostics/energy")
        t = np.linspace(0.0, 0.3, 31)
        work = 1.0e3 * np.clip(t / 0.2, 0, 1)
        kin = 0.5 * work * (1 + 0.1 * np.sin(30 * t))
        g["time"] = t
        g["kinetic"] = kin
        g["strain"] = work - kin
        g["source_work"] = work
        for k in g:
            g[k].attrs["units"] = "s" if k == "time" else "J/m"


def plane_pulse(t, x, x0=X_MIN):
    return ricker(t - (x - x0) / VP, F0, T0)


def make_plane_run(path, *, nt=500):
    times = np.arange(nt) * DT
    positions = np.array([[-400.0, -200.0], [-300.0, -200.0], [200.0, -200.0], [400.0, -200.0]])
    names = ["before1", "before2", "after1", "after2"]
    xm = 0.0
    amp = 1.0e-3
    velocity = np.zeros((4, nt, 2))
    for i, (x, _) in enumerate(positions):
        if x < xm:
            v = plane_pulse(times, x) + PLANE_R * plane_pulse(times, 2 * xm - x)
        else:
            v = PLANE_T * plane_pulse(times, x)
        velocity[i, :, 0] = amp * v
    forces = np.zeros((1, nt, 2))
    forces[0, :, 0] = MAG * DEPTH * ricker(times, F0, T0)
    _write(path, PLANE_TOML, names, positions, np.array([[X_MIN, -DEPTH / 2]]), times, velocity, forces,
           np.arange(5) * 0.1, mca=True)
    return Path(path)
