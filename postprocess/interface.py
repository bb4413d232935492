#!/usr/bin/env python
"""Interface diagnostics: reflection/transmission, mirror symmetry, energy budget.

Which diagnostics are drawn depends on the case stored in the file:

* plane-wave case (a source of kind ``plane_wave`` entering from the left or right):
  reflected and transmitted amplitudes at the receivers before / after the first
  matching line the wave crosses. Amplitudes are signed peak values in windows of
  one pulse half-length around the theoretical incident, reflected and transmitted
  arrivals; ``R = a_reflected / a_incident`` at each receiver before the line,
  ``T = a_transmitted / mean(a_incident)`` after it (a plane wave does not spread).
  With the same material on both sides the ideal is R = 0, T = 1.
* symmetric case (a force source on a matching line x_m, or ``--axis X``): the
  mirror-symmetry error of the snapshots, ``vz(x) - vz(2 x_m - x)`` and
  ``vx(x) + vx(2 x_m - x)`` sampled on a raster (grid nodes and automaton centres
  interpolated linearly together) over the medium outside the absorbing strips, at
  the points inside the samples' hull on both sides, with its normalised value
  ``eps = sqrt(sum(Ez^2 + Ex^2) / sum(vz^2 + vz'^2 + vx^2 + vx'^2))``
  (0: symmetric, about 1: unrelated halves); and the same for mirrored receiver pairs.
* energy budget, when the file has ``/diagnostics/energy/*`` (``time`` and any terms).

    python postprocess/interface.py RUN/parmca.h5
    python postprocess/interface.py RUN/parmca.h5 --axis 0 --times 0.2,0.3
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

import numpy as np  # noqa: E402

from postprocess import _cli, _data  # noqa: E402
from postprocess.snapshots import select_indices  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402


# -- plane waves -----------------------------------------------------------------------
def plane_wave_source(run):
    for s in run.sources:
        if s.kind == "plane_wave":
            return s
    return None


def plane_wave_coefficients(run):
    """Reflection and transmission at the first matching line a plane wave crosses.

    Returns a dict (``rows`` per receiver, ``R``/``T`` means, line position, ...) or
    ``{"reason": ...}`` when it does not apply.
    """
    src = plane_wave_source(run)
    if src is None:
        return {"reason": "no plane_wave source"}
    if run.stacking == "z":
        return {"reason": "the matching lines are horizontal (medium.stacking = 'z'); this analysis is for "
                          "vertical ones (tests/physics/test_coupling_horizontal.py measures horizontal lines)"}
    if src.side not in ("left", "right"):
        return {"reason": f"the plane wave enters from the {src.side}: it runs along the matching lines"}
    if not run.matching_lines:
        return {"reason": "no matching line"}
    x0, x1 = run.x_range
    x_side = x0 if src.side == "left" else x1
    lines = sorted(run.matching_lines, key=lambda x: abs(x - x_side))
    xm = lines[0]
    mat = run.material
    speed = mat.vp if src.component == "normal" else mat.vs
    ci = 0 if src.component == "normal" else 1
    tc, hw = src.centre_time, src.half_width
    t = run.rec_time
    pos = run.rec_position

    def peak(i, t_centre):
        sel = (t >= t_centre - hw) & (t <= t_centre + hw)
        if not sel.any() or t_centre + hw > t[-1]:
            return math.nan
        seg = run.rec_velocity[i, sel, ci]
        return float(seg[np.argmax(np.abs(seg))])

    rows = []
    for i, (x, z) in enumerate(pos):
        dist = abs(x - x_side)
        before = dist < abs(xm - x_side)
        t_inc = dist / speed + tc
        row = dict(name=run.rec_names[i], x=x, z=z, before=before, t_incident=t_inc, a_incident=peak(i, t_inc))
        if before:
            t_ref = (2.0 * abs(xm - x_side) - dist) / speed + tc
            row["t_reflected"] = t_ref
            resolved = t_ref - t_inc > 2.0 * hw
            row["a_reflected"] = peak(i, t_ref) if resolved else math.nan
            row["R"] = row["a_reflected"] / row["a_incident"] if row["a_incident"] else math.nan
        rows.append(row)
    inc = [r["a_incident"] for r in rows if r["before"] and np.isfinite(r["a_incident"])]
    a_ref = float(np.mean(inc)) if inc else math.nan
    for r in rows:
        if not r["before"]:
            r["T"] = r["a_incident"] / a_ref if a_ref else math.nan
    R = [r["R"] for r in rows if r["before"] and np.isfinite(r.get("R", math.nan))]
    T = [r["T"] for r in rows if not r["before"] and np.isfinite(r.get("T", math.nan))]
    if not R and not T:
        return {"reason": "no receiver resolves the incident and reflected or transmitted pulses"}
    return dict(reason=None, rows=rows, line=xm, component="vx" if ci == 0 else "vz", speed=speed,
                half_width=hw, incident=a_ref, R=float(np.mean(R)) if R else math.nan,
                T=float(np.mean(T)) if T else math.nan, ci=ci)


def plot_plane_wave(run, res):
    fig, (ax, ab) = plt.subplots(1, 2, figsize=(11, 4.8), gridspec_kw={"width_ratios": [2.2, 1]},
                                 constrained_layout=True)
    t = run.rec_time
    scale = abs(res["incident"]) if np.isfinite(res["incident"]) and res["incident"] else 1.0
    lines = []
    for k, r in enumerate(res["rows"]):
        i = run.rec_names.index(r["name"])
        (ln,) = ax.plot(t, run.rec_velocity[i, :, res["ci"]] / scale + 2.5 * k, lw=0.9,
                        color="tab:blue" if r["before"] else "tab:orange")
        lines.append(ln)
        for key, colour in (("t_incident", "0.85"), ("t_reflected", "#f4c7c3")):
            if key in r:
                ax.axvspan(r[key] - res["half_width"], r[key] + res["half_width"], ymin=0, ymax=1, color=colour,
                           alpha=0.25, lw=0)
        ax.text(t[-1], 2.5 * k, f" {r['name']} x={r['x']:g}", va="center", fontsize=7)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{res['component']} / incident amplitude (offset per receiver)")
    ax.set_title(f"plane wave through the matching line x = {res['line']:g} m", fontsize=9)
    names = [r["name"] for r in res["rows"]]
    vals = [abs(r["R"]) if r["before"] else r.get("T", math.nan) for r in res["rows"]]
    colours = ["tab:blue" if r["before"] else "tab:orange" for r in res["rows"]]
    bars = ab.bar(range(len(names)), np.nan_to_num(vals), color=colours)
    ab.set_xticks(range(len(names)), names, rotation=45, ha="right", fontsize=7)
    ab.axhline(1.0, color="k", lw=0.6, ls=":")
    ab.set_yscale("symlog", linthresh=1e-3)
    ab.set_title(f"|R| (blue) = {abs(res['R']):.3g}, T (orange) = {res['T']:.3g}", fontsize=9)
    return fig, {"traces": lines, "bars": bars}


def plane_wave_table(res) -> str:
    out = [f"plane wave ({res['component']}) at matching line x = {res['line']:g} m; incident amplitude "
           f"{res['incident']:.4g} m/s"]
    for r in res["rows"]:
        if r["before"]:
            out.append(f"  {r['name']:<12s} x = {r['x']:9.2f}  before: a_inc = {r['a_incident']:.4g}  "
                       f"a_refl = {r['a_reflected']:.4g}  R = {r['R']:.4g}")
        else:
            out.append(f"  {r['name']:<12s} x = {r['x']:9.2f}  after:  a_tr = {r['a_incident']:.4g}  T = {r['T']:.4g}")
    out.append(f"mean reflection coefficient R = {res['R']:.4g}, transmission T = {res['T']:.4g} (ideal 0 and 1)")
    return "\n".join(out)


# -- mirror symmetry -------------------------------------------------------------------
def symmetry_axis(run, axis=None):
    """The mirror line: ``axis`` if given, else a matching line holding a force source (or None)."""
    if axis is not None:
        return float(axis)
    tol = 0.5 * np.nanmin([_data.grid_spacing(run) if run.grid is not None else np.inf,
                           _data.automaton_size(run) if run.mca is not None else np.inf, 1e300])
    for s in run.sources:
        if s.kind != "force" or run.stacking == "z":
            continue
        for xm in run.matching_lines:
            if abs(s.x - xm) <= tol:
                return xm
    return None


def sample_fields(run, index: int, X, Z, nearest: bool = True):
    """vx, vz of snapshot ``index`` at points ``X, Z``.

    Grid nodes and automaton centres are taken together as one scattered sample of the
    medium and interpolated linearly (Delaunay), so points between the last grid node and
    the first automaton are covered too; outside their hull the nearest sample within one
    sample spacing is used (``nearest``), else NaN.
    """
    from scipy.interpolate import LinearNDInterpolator
    from scipy.spatial import Delaunay, cKDTree

    pts, vals_x, vals_z, spacing = [], [], [], []
    if run.grid is not None:
        pts.append(np.stack([run.grid["x"].ravel(), run.grid["z"].ravel()], axis=1))
        vals_x.append(run.grid["vx"][index].ravel())
        vals_z.append(run.grid["vz"][index].ravel())
        spacing.append(_data.grid_spacing(run))
    if run.mca is not None:
        pts.append(np.stack([run.mca["x"][index], run.mca["z"][index]], axis=1))
        vals_x.append(run.mca["vx"][index])
        vals_z.append(run.mca["vz"][index])
        spacing.append(_data.automaton_size(run))
    pts = np.concatenate(pts)
    q = np.stack([np.ravel(X), np.ravel(Z)], axis=1)
    tri = Delaunay(pts)
    dist, k = cKDTree(pts).query(q)
    near = dist <= max(spacing)
    out = []
    for vals in (np.concatenate(vals_x), np.concatenate(vals_z)):
        lin = LinearNDInterpolator(tri, vals)(q)
        outside = np.where(near, vals[k], np.nan) if nearest else np.nan
        out.append(np.where(np.isfinite(lin), lin, outside).reshape(np.shape(X)))
    return out[0], out[1]


def mirror_error(run, xm: float, index: int, h=None):
    """Mirror-symmetry error of snapshot ``index`` about ``x = xm``.

    Returns dict with the raster ``X, Z`` (the half x > xm), ``ez``, ``ex`` and ``eps``.
    """
    if h is None:
        cand = [v for v in ((_data.grid_spacing(run) if run.grid is not None else None),
                            (_data.automaton_size(run) if run.mca is not None else None)) if v]
        h = 0.5 * min(cand)
    x0, x1 = run.x_range
    z0 = -run.depth
    # the absorbing strips are left out: their damped field is not the medium's, and the
    # two methods' strips differ
    b = run.boundaries
    w = float(b.get("absorbing_width", 0.0))
    x0 += w if b.get("left") == "absorbing" else 0.0
    x1 -= w if b.get("right") == "absorbing" else 0.0
    z0 += w if b.get("bottom") == "absorbing" else 0.0
    n = int(math.floor(min(xm - x0, x1 - xm) / h))
    if n < 1 or z0 >= 0.0:
        return None
    xs = xm + h * np.arange(1, n + 1)
    zs = z0 + h * (np.arange(int(math.floor(-z0 / h)) + 1))
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    # only points inside the samples' hull on both sides: the automata's top centres lie
    # d/2 below the surface, and a nearest-sample value there is off by the gradient
    # (most near the load), which is no asymmetry of the medium
    vx_b, vz_b = sample_fields(run, index, np.stack([X, 2.0 * xm - X]), np.stack([Z, Z]), nearest=False)
    vx_r, vx_l = vx_b
    vz_r, vz_l = vz_b
    ez = vz_r - vz_l
    ex = vx_r + vx_l
    ok = np.isfinite(ez) & np.isfinite(ex)
    den = np.sum((vz_r**2 + vz_l**2 + vx_r**2 + vx_l**2)[ok])
    eps = float(np.sqrt(np.sum((ez**2 + ex**2)[ok]) / den)) if den > 0 else math.nan
    return dict(X=X, Z=Z, ez=ez, ex=ex, eps=eps, h=h, coverage=float(ok.mean()),
                scale=float(np.sqrt(np.nanmax(vz_r**2 + vx_r**2))) if ok.any() else math.nan)


def receiver_symmetry(run, xm: float):
    """Mirrored receiver pairs: normalised error of ``vz`` (symmetric) and ``vx`` (antisymmetric)."""
    pos = run.rec_position
    tol = 1e-6 * run.depth + 1e-9
    pairs = []
    for i in range(pos.shape[0]):
        if pos[i, 0] <= xm + tol:
            continue
        d = np.hypot(pos[:, 0] - (2 * xm - pos[i, 0]), pos[:, 1] - pos[i, 1])
        j = int(np.argmin(d))
        if d[j] <= tol:
            pairs.append((i, j))
    if not pairs:
        return None
    v = run.rec_velocity
    num = sum(np.sum((v[i, :, 1] - v[j, :, 1]) ** 2 + (v[i, :, 0] + v[j, :, 0]) ** 2) for i, j in pairs)
    den = sum(np.sum(v[i] ** 2 + v[j] ** 2) for i, j in pairs)
    return {"pairs": [(run.rec_names[i], run.rec_names[j]) for i, j in pairs],
            "eps": float(np.sqrt(num / den)) if den > 0 else math.nan}


def plot_symmetry(run, xm, indices):
    maps = [(i, mirror_error(run, xm, i)) for i in indices]
    maps = [(i, m) for i, m in maps if m is not None]
    if not maps:
        return None, []
    n = len(maps)
    x0, x1 = run.x_range
    half = min(xm - x0, x1 - xm)
    ncols = min(n, 2)
    nrows = int(math.ceil(n / ncols))
    w_panel = 5.0
    fig, axes = plt.subplots(nrows, ncols, figsize=(ncols * w_panel + 1, nrows * (w_panel * run.depth / half + 0.8)),
                             squeeze=False, constrained_layout=True)
    top = max(m["scale"] for _, m in maps if np.isfinite(m["scale"])) if maps else 1.0
    meshes = []
    for ax, (i, m) in zip(axes.flat, maps):
        err = np.hypot(m["ez"], m["ex"]) / (top if top > 0 else 1.0)
        qm = ax.pcolormesh(m["X"], m["Z"], err, shading="nearest", cmap="magma", vmin=0.0,
                           vmax=max(float(np.nanmax(err)) if np.isfinite(err).any() else 1.0, 1e-12))
        meshes.append(qm)
        ax.set_aspect("equal")
        ax.set_title(f"t = {run.snap_time[i]:.4g} s: eps = {m['eps']:.3g}", fontsize=9)
        ax.set_xlabel(f"x (m), mirror line x = {xm:g}")
        ax.set_ylabel("z (m)")
        fig.colorbar(qm, ax=ax, label="|E| / max|v|", shrink=0.8)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    fig.suptitle("mirror-symmetry error: vz(x) - vz(x'), vx(x) + vx(x'), x' = 2 x_m - x", fontsize=10)
    return fig, [(i, m, qm) for (i, m), qm in zip(maps, meshes)]


# -- energy ----------------------------------------------------------------------------
def plot_energy(run):
    e = run.energy
    t = e["time"]
    terms = {k: v for k, v in e.items() if k != "time" and np.shape(v) == np.shape(t)}
    fig, ax = plt.subplots(figsize=(7.5, 4.5), constrained_layout=True)
    lines = {}
    for k, v in terms.items():
        (lines[k],) = ax.plot(t, v, label=k)
    stored = [k for k in terms if not any(w in k for w in ("work", "input", "total"))]
    work = [k for k in terms if "work" in k or "input" in k]
    if "total" not in terms and len(stored) > 1:
        total = np.sum([terms[k] for k in stored], axis=0)
        (lines["total"],) = ax.plot(t, total, color="k", lw=1.5, label="total (" + " + ".join(stored) + ")")
        if work:
            (lines["balance"],) = ax.plot(t, terms[work[0]] - total, color="k", ls="--",
                                          label=f"{work[0]} - total")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("energy (J/m)")
    ax.legend(fontsize=8)
    ax.set_title("energy budget (/diagnostics/energy)", fontsize=9)
    return fig, lines


def build_parser():
    p = _cli.parser(__doc__.split("\n\n")[0], default_suffix="interface", multi=True)
    p.add_argument("--axis", type=float, default=None, help="mirror line x (default: a matching line holding a "
                                                              "force source)")
    p.add_argument("--times", default=None, help="snapshot times for the symmetry maps (default: --count spread)")
    p.add_argument("--count", type=int, default=4, help="number of symmetry maps when --times is absent")
    return p


def main(argv=None):
    """Draw the diagnostics that apply; returns ``{"figures": {name: fig}, "paths", "plane", "symmetry", ...}``."""
    args = build_parser().parse_args(argv)
    run = _data.read_run(args.file)
    figs, result = {}, {"plane": None, "symmetry": None, "receiver_symmetry": None, "energy": None}
    plane = plane_wave_coefficients(run)
    if plane.get("reason") is None:
        print(plane_wave_table(plane))
        figs["interface_plane"], result["plane_artists"] = plot_plane_wave(run, plane)
        result["plane"] = plane
    xm = symmetry_axis(run, args.axis)
    if xm is not None:
        indices = select_indices(run, _cli.parse_times(args.times), args.count)
        fig, maps = plot_symmetry(run, xm, indices) if indices and run.has_snapshots else (None, [])
        if fig is not None:
            figs["interface_symmetry"] = fig
            result["symmetry"] = maps
            for i, m, _ in maps:
                print(f"mirror symmetry about x = {xm:g} at t = {run.snap_time[i]:.4g} s: eps = {m['eps']:.4g} "
                      f"(raster {m['h']:g} m, {100 * m['coverage']:.0f} % covered)")
        rs = receiver_symmetry(run, xm)
        if rs is not None:
            result["receiver_symmetry"] = rs
            print(f"mirror symmetry of {len(rs['pairs'])} receiver pairs about x = {xm:g}: eps = {rs['eps']:.4g}")
    if run.energy is not None:
        figs["energy"], result["energy"] = plot_energy(run)
    if not figs:
        print(f"no interface diagnostics apply to {args.file}: {plane['reason']}; no force source on a matching "
              "line (use --axis X); no /diagnostics/energy")
    paths = [_cli.save(fig, _cli.output_path(args, name), args.dpi) for name, fig in figs.items()]
    for p in paths:
        print(p)
    result.update(figures=figs, paths=paths)
    return result


if __name__ == "__main__":
    main()
