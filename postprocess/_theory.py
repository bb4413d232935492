"""Theoretical wave fronts, arrival times and the analytic Lamb overlay.

Speeds come from the case stored in the run file (``[medium] material``); the
Rayleigh speed and the Lamb solution from :mod:`parmca.reference`.
"""
from __future__ import annotations

import math

import numpy as np

from parmca.reference import lamb_velocity, normalised_l2_misfit, rayleigh_speed

SURFACE_TOL = 1e-6  # m: a source or receiver this close to z = 0 is on the free surface


def on_surface(z, run=None) -> bool:
    tol = SURFACE_TOL if run is None else max(SURFACE_TOL, 1e-6 * run.depth)
    return bool(abs(z) <= tol)


def front_curves(run, t: float, n: int = 181):
    """Theoretical fronts at time ``t`` for every source of the run.

    Returns a list of ``(label, x, z)`` polylines (NaN where outside the medium):
    ``P`` and ``S`` circles around force sources (radius ``v (t - t_c)``, ``t_c``
    the centre of the load pulse), a ``P`` circle around a cavity (its radius plus
    ``vp (t - t_c)``), the ``H`` head (conical, von Schmidt) wave of
    a source on the free surface, and plane fronts of plane-wave sources; and
    ``R`` points on the surface for the Rayleigh wave of surface sources.
    """
    mat = run.material
    vp, vs = mat.vp, mat.vs
    c_r = rayleigh_speed(vp, vs)
    x0, x1 = run.x_range
    zb = -run.depth
    out = []

    def clip(x, z):
        x = np.asarray(x, float).copy()
        z = np.asarray(z, float).copy()
        bad = (x < x0) | (x > x1) | (z < zb) | (z > 1e-9 * run.depth)
        x[bad] = np.nan
        z[bad] = np.nan
        return x, z

    for src in run.sources:
        tau = t - src.centre_time
        if tau <= 0:
            continue
        if src.kind == "plane_wave":
            v = vp if src.component == "normal" else vs
            label = "P" if src.component == "normal" else "S"
            d = v * tau
            if src.side == "left":
                x, z = np.full(2, x0 + d), np.array([zb, 0.0])
            elif src.side == "right":
                x, z = np.full(2, x1 - d), np.array([zb, 0.0])
            elif src.side == "bottom":
                x, z = np.array([x0, x1]), np.full(2, zb + d)
            else:  # top
                x, z = np.array([x0, x1]), np.full(2, -d)
            out.append((label, *clip(x, z)))
            continue
        phi = np.linspace(0.0, 2.0 * math.pi, n)
        if src.kind == "cavity":
            # the wall's pressure sends a cylindrical P wave out of the hole (no S wave)
            r = src.radius + vp * tau
            out.append(("P", *clip(src.x + r * np.cos(phi), src.z + r * np.sin(phi))))
            continue
        for label, v in (("P", vp), ("S", vs)):
            r = v * tau
            out.append((label, *clip(src.x + r * np.cos(phi), src.z + r * np.sin(phi))))
        if on_surface(src.z, run):
            # head wave: t = |x - xs|/vp + |z| sqrt(1/vs^2 - 1/vp^2), beyond the critical ray
            q = math.sqrt(1.0 / vs**2 - 1.0 / vp**2)
            zmax = tau / (q + vs / math.sqrt(vp**2 - vs**2) / vp)  # depth of the tangency point on S
            z = -np.linspace(0.0, zmax, 50)
            ax = vp * (tau + z * q)  # z <= 0
            for sign in (1.0, -1.0):
                out.append(("H", *clip(src.x + sign * ax, z)))
            for sign in (1.0, -1.0):
                out.append(("R", *clip(np.array([src.x + sign * c_r * tau]), np.array([0.0]))))
    return out


def arrival_times(run, positions):
    """Arrival times (s) of the pulse centre at ``positions`` (n, 2) from the first source.

    Returns a dict label -> array (NaN where the wave does not exist): ``P``, ``S``
    (straight rays), ``R`` (surface receivers of a surface source) and ``H``
    (head wave of a surface source at receivers at depth beyond the critical ray).
    Plane-wave sources: ``P`` or ``S`` plane fronts from their side.
    """
    positions = np.asarray(positions, float).reshape(-1, 2)
    if not run.sources:
        return {}
    src = run.sources[0]
    mat = run.material
    vp, vs = mat.vp, mat.vs
    tc = src.centre_time
    x, z = positions[:, 0], positions[:, 1]
    if src.kind == "plane_wave":
        x0, x1 = run.x_range
        dist = {"left": x - x0, "right": x1 - x, "bottom": z + run.depth, "top": -z}[src.side]
        if src.component == "normal":
            return {"P": dist / vp + tc}
        return {"S": dist / vs + tc}
    r = np.hypot(x - src.x, z - src.z)
    if src.kind == "cavity":
        return {"P": (r - src.radius) / vp + tc}
    out = {"P": r / vp + tc, "S": r / vs + tc}
    if on_surface(src.z, run):
        surf = np.array([on_surface(zz, run) for zz in z], dtype=bool)
        out["R"] = np.where(surf, np.abs(x - src.x) / rayleigh_speed(vp, vs) + tc, np.nan)
        ax, az = np.abs(x - src.x), np.abs(z)
        head = ax / vp + az * math.sqrt(1.0 / vs**2 - 1.0 / vp**2) + tc
        exists = (~surf) & (ax >= az * vs / math.sqrt(vp**2 - vs**2))
        out["H"] = np.where(exists, head, np.nan)
    return out


# -- Lamb's problem -------------------------------------------------------------------
def lamb_case_reason(run):
    """None if the run is a Lamb problem, else a sentence saying why not.

    A Lamb problem: exactly one source, a vertical force on the free surface (z = 0),
    a homogeneous medium whose top is free, and receivers in the solid.
    """
    srcs = run.sources
    if len(srcs) != 1:
        return f"{len(srcs)} sources (Lamb's problem has one)"
    s = srcs[0]
    if s.kind != "force":
        return f"the source is a {s.kind}, not a force"
    dx, dz = s.direction
    if abs(dx) > 1e-9 * max(abs(dz), 1e-300) or dz == 0:
        return f"the force direction {s.direction} is not vertical"
    if not on_surface(s.z, run):
        return f"the source is at z = {s.z} m, not on the free surface"
    if run.boundaries.get("top") != "free":
        return f"the top boundary is {run.boundaries.get('top')!r}, not free"
    if not run.homogeneous:
        return "the medium is heterogeneous (inclusions of another material, or a model file)"
    if run.src_force.shape[0] != 1 or run.src_force.shape[1] != run.rec_time.size:
        return "/sources/force does not match the receiver time axis"
    return None


def _time_from_zero(t, dt_hint):
    """Number of samples to prepend so that a uniform axis ``t`` starts at 0 (or None)."""
    if t.size < 2:
        return None
    dt = (t[-1] - t[0]) / (t.size - 1)
    if dt <= 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
        return None
    k = t[0] / dt
    if abs(k - round(k)) > 1e-6 or k < -1e-6:
        return None
    return int(round(k))


def lamb_overlay(run):
    """Analytic Lamb velocities at every receiver for the load actually applied.

    The load history is ``/sources/force`` as sampled on the receiver time axis
    (the reference takes it as an array ``stf`` with ``force = 1``; its positive
    force points down, so ``stf = -fz``). The horizontal offset is ``x - x_source``.

    Returns
    -------
    dict with ``vx``, ``vz`` (nrec, nt) (NaN at a receiver on the load point) and
    ``valid`` (nrec,) bool; or None with ``reason`` if the overlay cannot be made.
    """
    reason = lamb_case_reason(run)
    if reason:
        return {"reason": reason}
    t = run.rec_time
    pad = _time_from_zero(t, run.dt)
    if pad is None:
        return {"reason": "the receiver time axis is not uniform from a whole multiple of its step"}
    src = run.sources[0]
    sx = run.src_position[0, 0] if run.src_position.size else src.x
    pos = run.rec_position
    fz = run.src_force[0, :, 1]
    dt = (t[-1] - t[0]) / (t.size - 1)
    t_full = np.arange(pad + t.size) * dt
    stf = np.concatenate([np.zeros(pad), -fz])
    offset = pos[:, 0] - sx
    depth = np.minimum(pos[:, 1], 0.0)
    valid = ~((np.abs(offset) < 1e-9 * run.depth) & (np.abs(depth) < 1e-9 * run.depth))
    nrec, nt = pos.shape[0], t.size
    vx = np.full((nrec, nt), np.nan)
    vz = np.full((nrec, nt), np.nan)
    if np.any(np.abs(stf) > 0) and valid.any():
        mat = run.material
        ax, az = lamb_velocity(offset[valid], depth[valid], t_full, rho=mat.rho, vp=mat.vp, vs=mat.vs,
                               force=1.0, stf=stf)
        vx[valid] = ax[:, pad:]
        vz[valid] = az[:, pad:]
    return {"vx": vx, "vz": vz, "valid": valid, "reason": None}


def misfits(run, overlay):
    """Normalised L2 misfits of the traces against the overlay.

    Returns (per_receiver list of dicts name/x/z/vx/vz/both, overall float); a
    component whose reference is identically zero gets NaN.
    """
    rows = []
    sims, refs = [], []
    for i, name in enumerate(run.rec_names):
        if not overlay["valid"][i]:
            rows.append(dict(name=name, x=run.rec_position[i, 0], z=run.rec_position[i, 1], vx=math.nan,
                             vz=math.nan, both=math.nan))
            continue
        sim = run.rec_velocity[i]  # (nt, 2)
        ref = np.stack([overlay["vx"][i], overlay["vz"][i]], axis=1)
        row = dict(name=name, x=run.rec_position[i, 0], z=run.rec_position[i, 1])
        for key, sl in (("vx", 0), ("vz", 1), ("both", slice(None))):
            try:
                row[key] = normalised_l2_misfit(sim[:, sl], ref[:, sl])
            except ValueError:
                row[key] = math.nan
        rows.append(row)
        sims.append(sim)
        refs.append(ref)
    overall = normalised_l2_misfit(np.array(sims), np.array(refs)) if refs else math.nan
    return rows, overall
