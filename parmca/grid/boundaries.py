"""Boundary tables of the grid: wall masks, Cerjan damping strips, Lysmer dashpots.

Everything is tabulated per node column and per node row so that the node pass needs
no per-node boundary arrays:

* the velocity of node (i, k) is multiplied after each update by
  ``colfac[i, c] * rowfac[k, c]`` (component ``c``), the product of the Cerjan
  damping factors of the strips it lies in and of 0/1 wall masks (``fixed``: both
  components 0; ``roller``: the normal component 0).  Outside strips and walls the
  factor is exactly 1, which leaves the update bit-for-bit untouched;
* the zone stress state is multiplied by the same Cerjan profile evaluated at the zone
  centres (``zcolfac[j] * zrowfac[k]``), so the strip damps both fields as Cerjan et
  al. do, which reflects far less than damping the velocities alone;
* Lysmer-Kuhlemeyer dashpots (Lysmer & Kuhlemeyer 1969) on the edge nodes of
  ``absorbing`` sides: force ``-c v`` per component with ``c = sum over the two edge
  segments touching the node of (dx/2) rho c_p`` for the normal and ``rho c_s`` for the
  tangential component (N s/m^2), using the edge zone's material (none for a void
  zone, :attr:`GridSpec.void`: its stretch of the side is an automata zone's).

:func:`cerjan_factors` gives the same strip to the automata of a zone that touches an
absorbing side (docs/zones.md). The other way round, a grid zone inside automata
(:attr:`GridSpec.strip_frame`) takes the automata's strip, the medium's as they have it,
at its nodes and zone centres instead of a strip along its own sides.
"""
from __future__ import annotations

import numpy as np

from .spec import GridSpec


def cerjan_profile(n: int, width: int, strength: float) -> np.ndarray:
    """Damping factor of node ``d`` zones from the edge, ``d = 0..n-1`` (Cerjan et al. 1985).

    ``exp(-(strength * (width - d))^2)`` for ``d < width``, exactly 1 elsewhere.
    """
    d = np.arange(n, dtype=float)
    f = np.ones(n)
    inside = d < width
    f[inside] = np.exp(-(strength * (width - d[inside])) ** 2)
    return f


def cerjan_factors(x, z, boundaries, x_min, x_max, z_min, z_max, dx, width, strength):
    """The grid's Cerjan factor per step at points ``(x, z)`` (m) of a medium
    ``[x_min, x_max] x [z_min, z_max]``: the strip continued into an automata zone
    (:attr:`parmca.mca.MCASpec.strip`).

    A point ``s`` metres from an absorbing side is ``j = s / dx`` zones from it; the grid
    multiplies a node's velocity there by ``exp(-(a (w - j))^2)`` every step
    (:func:`cerjan_profile`, ``w = width`` zones, ``a = strength``), and a zone's stress
    likewise at its centre (:func:`stress_factors`); where two strips meet, by the
    product of their factors. This is that profile at any point, exactly 1 outside the
    strips.
    """
    x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
    f = np.ones(x.shape)
    dist = {"left": x - x_min, "right": x_max - x, "bottom": z - z_min, "top": z_max - z}
    for side, kind in boundaries.items():
        if kind != "absorbing":
            continue
        j = np.clip(dist[side] / dx, 0.0, None)
        f = f * np.where(j < width, np.exp(-(strength * (width - j)) ** 2), 1.0)
    return f


def _frame_factors(spec: GridSpec, x, z):
    """The strip of ``spec.strip_frame`` (a larger medium's, :class:`GridSpec`) at the
    columns ``x`` and the rows ``z`` (m): the factors of its left and right sides per
    column and of its bottom and top per row, whose product is :func:`cerjan_factors`
    at the point (the strips of the sides are a product, each of one coordinate)."""
    f = spec.strip_frame
    box = (f["x_min"], f["x_max"], f["z_min"], f["z_max"], f["pitch"], int(f["width"]), spec.absorbing_strength)
    b = dict(f["boundaries"])
    across = {s: k for s, k in b.items() if s in ("left", "right")}
    down = {s: k for s, k in b.items() if s in ("bottom", "top")}
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    mid = 0.5 * (f["z_min"] + f["z_max"])
    centre = 0.5 * (f["x_min"] + f["x_max"])
    fc = cerjan_factors(x, np.full(x.shape, mid), across, *box)
    fr = cerjan_factors(np.full(z.shape, centre), z, down, *box)
    return np.ascontiguousarray(fc), np.ascontiguousarray(fr)


def velocity_factors(spec: GridSpec, gcols: np.ndarray):
    """Column factors (len(gcols), 2) for global node columns ``gcols`` and row factors (nz+1, 2)."""
    b = spec.boundaries
    nx, nz, w, a = spec.nx, spec.nz, spec.absorbing_width, spec.absorbing_strength
    col = np.ones((len(gcols), 2))
    row = np.ones((nz + 1, 2))
    gc = np.clip(gcols, 0, nx)
    if spec.strip_frame is not None:
        # a grid zone inside automata, or the grid of a line in a strip: the medium's strip at the nodes' positions
        fc, fr = _frame_factors(spec, spec.x0 + gc * spec.dx, spec.z0 + np.arange(nz + 1) * spec.dx)
        col *= fc[:, None]
        row *= fr[:, None]
    else:
        if b["left"] == "absorbing":
            col *= cerjan_profile(nx + 1, w, a)[gc][:, None]
        if b["right"] == "absorbing":
            col *= cerjan_profile(nx + 1, w, a)[nx - gc][:, None]
        if b["bottom"] == "absorbing":
            row *= cerjan_profile(nz + 1, w, a)[:, None]
        if b["top"] == "absorbing":
            row *= cerjan_profile(nz + 1, w, a)[::-1][:, None]
    # walls multiply by exactly 0 or 1, so the product is the strip factor or 0
    wall_col, wall_row = wall_masks(spec, gcols)
    return np.ascontiguousarray(col * wall_col), np.ascontiguousarray(row * wall_row)


def wall_masks(spec: GridSpec, gcols: np.ndarray):
    """0/1 wall masks alone: column (len(gcols), 2) and row (nz+1, 2) factors.

    ``fixed``: both components 0; ``roller``: the normal component 0. They are part of
    :func:`velocity_factors`; alone (without the Cerjan factors) they serve the
    corrected mass, which needs the acceleration of a constrained component (0), not
    its damping.
    """
    b = spec.boundaries
    nx, nz = spec.nx, spec.nz
    col = np.ones((len(gcols), 2))
    row = np.ones((nz + 1, 2))
    for side, normal in (("left", 0), ("right", 0), ("bottom", 1), ("top", 1)):
        kind = b[side]
        if kind not in ("fixed", "roller"):
            continue
        m = np.zeros(2)
        if kind == "roller":
            m[1 - normal] = 1.0
        if side == "left":
            col[gcols == 0] *= m
        elif side == "right":
            col[gcols == nx] *= m
        elif side == "bottom":
            row[0] *= m
        else:
            row[nz] *= m
    return np.ascontiguousarray(col), np.ascontiguousarray(row)


def dashpots(spec: GridSpec, gcols: np.ndarray):
    """Dashpot coefficient tables ``(dleft, dright, dbot, dtop)``.

    ``dleft``/``dright``: (nz+1, 2) for the nodes of the left/right edge column;
    ``dbot``/``dtop``: (len(gcols), 2) for the bottom/top node of each local column.
    Column 0 is x, column 1 is z.  Zero where the side is not ``absorbing``.
    """
    b = spec.boundaries
    nx, nz, h = spec.nx, spec.nz, spec.dx
    zp = spec.rho * spec.vp * (0.5 * h)  # per half edge segment
    zs = spec.rho * spec.vs * (0.5 * h)
    if spec.void is not None:
        # a void zone's edge segment is the automata's (a zone on an absorbing side, whose
        # outer layer has its own dashpots): the node at the zone's corner keeps the half
        # segment of its material zone only
        zp = np.where(spec.void, 0.0, zp)
        zs = np.where(spec.void, 0.0, zs)

    def along(vals_p, vals_s, n, normal):
        # vals_*: impedance per edge segment (n segments), node j touches j-1 and j
        out = np.zeros((n + 1, 2))
        seg = np.zeros((n + 2, 2))
        seg[1:-1, normal] = vals_p
        seg[1:-1, 1 - normal] = vals_s
        out[:] = seg[:-1] + seg[1:]
        return out

    dleft = along(zp[0], zs[0], nz, 0) if b["left"] == "absorbing" else np.zeros((nz + 1, 2))
    dright = along(zp[-1], zs[-1], nz, 0) if b["right"] == "absorbing" else np.zeros((nz + 1, 2))
    gc = np.clip(gcols, 0, nx)
    inside = (gcols >= 0) & (gcols <= nx)
    dbot = np.zeros((len(gcols), 2))
    dtop = np.zeros((len(gcols), 2))
    if b["bottom"] == "absorbing":
        dbot = np.where(inside[:, None], along(zp[:, 0], zs[:, 0], nx, 1)[gc], 0.0)
    if b["top"] == "absorbing":
        dtop = np.where(inside[:, None], along(zp[:, -1], zs[:, -1], nx, 1)[gc], 0.0)
    return (np.ascontiguousarray(dleft), np.ascontiguousarray(dright),
            np.ascontiguousarray(dbot), np.ascontiguousarray(dtop))


def stress_factors(spec: GridSpec, gzones: np.ndarray):
    """Cerjan factors for the zone stresses: per global zone column (len(gzones),) and row (nz,).

    A zone ``d`` zones from an absorbing edge (its centre at ``d + 1/2``) gets
    ``exp(-(a (w - d - 1/2))^2)`` inside the strip, exactly 1 elsewhere.
    """
    b = spec.boundaries
    nx, nz, w, a = spec.nx, spec.nz, spec.absorbing_width, spec.absorbing_strength

    def prof(d):
        d = np.asarray(d, dtype=float) + 0.5
        return np.where(d < w, np.exp(-(a * (w - d)) ** 2), 1.0)

    col = np.ones(len(gzones))
    row = np.ones(nz)
    gz = np.clip(gzones, 0, nx - 1)
    if spec.strip_frame is not None:
        return _frame_factors(spec, spec.x0 + (gz + 0.5) * spec.dx, spec.z0 + (np.arange(nz) + 0.5) * spec.dx)
    if b["left"] == "absorbing":
        col = col * prof(gz)
    if b["right"] == "absorbing":
        col = col * prof(nx - 1 - gz)
    if b["bottom"] == "absorbing":
        row = row * prof(np.arange(nz))
    if b["top"] == "absorbing":
        row = row * prof(nz - 1 - np.arange(nz))
    return np.ascontiguousarray(col), np.ascontiguousarray(row)
