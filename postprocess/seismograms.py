#!/usr/bin/env python
"""Receiver traces against distance (a record section) with theoretical arrivals.

Each trace is drawn at its receiver's position (x, or z for a vertical line),
``position + gain * v(t)`` against time, with the theoretical P, S and Rayleigh
(and head, at depth) arrival times of the pulse centre from the material speeds of
the case. When the case is Lamb's problem (one vertical force on the free surface
of a homogeneous medium with a free top) the analytic solution for the load actually
applied (``/sources/force``) is overlaid (red, dashed) and the normalised L2 misfit
``||v - v_ref|| / ||v_ref||`` is printed per receiver and overall.

    python postprocess/seismograms.py RUN/parmca.h5
    python postprocess/seismograms.py RUN/parmca.h5 --component vx --each --no-lamb
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

import numpy as np  # noqa: E402

from postprocess import _cli, _data, _theory  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402

ARRIVAL_STYLE = {"P": ("tab:red", "-"), "S": ("tab:blue", "-"), "R": ("tab:green", "-"), "H": ("tab:purple", ":")}
COMPONENTS = {"vx": 0, "vz": 1}


def section_axis(run):
    """'x' or 'z': the receiver coordinate that spreads the traces (the one spanning more)."""
    pos = run.rec_position
    if pos.shape[0] < 2:
        return "x"
    return "x" if np.ptp(pos[:, 0]) >= np.ptp(pos[:, 1]) else "z"


def trace_gain(run, component: str, axis: str, *, each: bool = False, scale: float = 1.0):
    """Gain(s) turning velocities into offsets in metres: the largest trace swings 0.8 spacings.

    The common gain ignores receivers within half a spacing of a source (the load point).
    """
    pos = run.rec_position[:, 0 if axis == "x" else 1]
    spacing = float(np.median(np.diff(np.unique(pos)))) if np.unique(pos).size > 1 else 1.0
    v = run.rec_velocity[:, :, COMPONENTS[component]]
    peak = np.max(np.abs(v), axis=1) if v.size else np.zeros(len(pos))
    if each:
        peak = np.where(peak > 0, peak, 1.0)
        return 0.8 * spacing * scale / peak
    # a receiver on the load point would dwarf all others: the common gain ignores it
    far = np.ones(len(pos), bool)
    for sp in run.src_position:
        far &= np.hypot(*(run.rec_position - sp).T) > 0.5 * spacing
    ref = peak[far] if far.any() else peak
    top = float(ref.max()) if ref.size and ref.max() > 0 else 1.0
    return np.full(len(pos), 0.8 * spacing * scale / top)


def plot_section(run, component: str = "vz", *, lamb: bool = True, each: bool = False, scale: float = 1.0):
    """Draw the section; returns a dict of the figure, artists, gains and the Lamb comparison."""
    axis = section_axis(run)
    coord = run.rec_position[:, 0 if axis == "x" else 1]
    gain = trace_gain(run, component, axis, each=each, scale=scale)
    ci = COMPONENTS[component]
    overlay = _theory.lamb_overlay(run) if lamb else {"reason": "disabled with --no-lamb"}
    have_overlay = overlay.get("reason") is None
    ncols = 2 if have_overlay else 1
    fig, axes = plt.subplots(1, ncols, figsize=(10.5 if have_overlay else 8.0, 6.5), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 1] if have_overlay else [1]}, constrained_layout=True)
    ax = axes[0, 0]
    t = run.rec_time
    traces, refs = [], []
    for i in range(coord.size):
        (ln,) = ax.plot(t, coord[i] + gain[i] * run.rec_velocity[i, :, ci], color="k", lw=0.8,
                        label="parmca" if i == 0 else None)
        ln.set_gid(f"trace:{run.rec_names[i] if i < len(run.rec_names) else i}")
        traces.append(ln)
        if have_overlay and overlay["valid"][i]:
            (lr,) = ax.plot(t, coord[i] + gain[i] * overlay[component][i], color="tab:red", lw=0.9, ls="--",
                            label="Lamb (analytic)" if not refs else None)
            lr.set_gid(f"lamb:{run.rec_names[i]}")
            refs.append(lr)
    arrivals = {}
    order = np.argsort(coord)
    collinear = coord.size > 1 and np.ptp(run.rec_position[:, 1 if axis == "x" else 0]) < 1e-6 * run.depth
    for label, times in _theory.arrival_times(run, run.rec_position).items():
        if np.all(np.isnan(times)):
            continue
        colour, ls = ARRIVAL_STYLE.get(label, ("k", "-"))
        if collinear:
            (la,) = ax.plot(times[order], coord[order], color=colour, ls=ls, lw=1.0, alpha=0.7, label=label)
        else:
            (la,) = ax.plot(times, coord, color=colour, ls="none", marker="|", ms=14, label=label)
        la.set_gid(f"arrival:{label}")
        arrivals[label] = la
    ax.set_xlim(t[0] if t.size else 0, t[-1] if t.size else 1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"receiver {axis} (m)")
    gain_txt = "each trace normalised" if each else f"gain {gain[0]:.3g} m per m/s" if gain.size else ""
    ax.set_title(f"{run.attrs.get('case_name', '')}: {component} ({gain_txt})"
                 + ("" if run.finished else " - incomplete run"), fontsize=9)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", fontsize=7, ncol=8)
    result = {"figure": fig, "axes": ax, "traces": traces, "lamb_lines": refs, "arrivals": arrivals, "gain": gain,
              "axis": axis, "overlay": overlay, "misfits": None, "overall_misfit": math.nan}
    if have_overlay:
        rows, overall = _theory.misfits(run, overlay)
        result["misfits"], result["overall_misfit"] = rows, overall
        am = axes[0, 1]
        pos = np.array([r[axis] for r in rows])
        for key, marker in (("vz", "o"), ("vx", "s")):
            am.plot([r[key] for r in rows], pos, ls="none", marker=marker, label=key)
        am.axvline(overall, color="k", ls="--", lw=0.8, label=f"overall {overall:.3g}")
        vals = np.array([r[k] for r in rows for k in ("vx", "vz")], dtype=float)
        if np.any(vals > 0):
            am.set_xscale("log")
        am.set_xlabel("normalised L2 misfit")
        am.set_ylim(ax.get_ylim())
        am.legend(fontsize=7)
        am.set_title("misfit vs Lamb", fontsize=9)
    return result


def misfit_table(rows, overall) -> str:
    lines = [f"{'receiver':<14s} {'x (m)':>9s} {'z (m)':>9s} {'vx':>10s} {'vz':>10s} {'both':>10s}"]
    for r in rows:
        lines.append(f"{r['name']:<14s} {r['x']:9.2f} {r['z']:9.2f} {r['vx']:10.3e} {r['vz']:10.3e} {r['both']:10.3e}")
    lines.append(f"overall normalised L2 misfit (all receivers, vx and vz): {overall:.3e}")
    return "\n".join(lines)


def build_parser():
    p = _cli.parser(__doc__.split("\n\n")[0], default_suffix="seismograms")
    p.add_argument("--component", choices=tuple(COMPONENTS), default="vz", help="velocity component drawn")
    p.add_argument("--each", action="store_true", help="normalise every trace to its own peak")
    p.add_argument("--scale", type=float, default=1.0, help="extra factor on the trace gain")
    p.add_argument("--no-lamb", dest="lamb", action="store_false", help="no analytic Lamb overlay")
    return p


def main(argv=None):
    """Draw the section; returns the dict of :func:`plot_section` plus ``paths``."""
    args = build_parser().parse_args(argv)
    run = _data.read_run(args.file, snapshots=False)
    if run.rec_position.shape[0] == 0 or run.rec_time.size == 0:
        print(f"{args.file}: no receiver data to draw")
        return {"figure": None, "paths": [], "misfits": None, "overall_misfit": math.nan}
    res = plot_section(run, args.component, lamb=args.lamb, each=args.each, scale=args.scale)
    if res["misfits"] is not None:
        print(misfit_table(res["misfits"], res["overall_misfit"]))
    elif args.lamb:
        print(f"no Lamb overlay: {res['overlay']['reason']}")
    path = _cli.save(res["figure"], _cli.output_path(args, "seismograms"), args.dpi)
    print(path)
    res["paths"] = [path]
    return res


if __name__ == "__main__":
    main()
