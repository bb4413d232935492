#!/usr/bin/env python
"""Wave-field snapshots of the whole medium: grid and automata in one picture.

The continuum grid is drawn as a pcolormesh of the node field (velocity magnitude
by default, or ``--field vx|vz``; ``pressure`` is a zone field), the automata as
discs at their current positions with the same colour scale. Matching lines are
dashed and the automata regions outlined, sources are stars. ``--fronts`` draws and
labels the theoretical P, S, head (H, conical) and Rayleigh (R) fronts from the
material speeds of the case.

    python postprocess/snapshots.py RUN/parmca.h5                      # 4 times
    python postprocess/snapshots.py RUN/parmca.h5 --times 0.2,0.4 --field vz --fronts
"""
from __future__ import annotations

import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

import numpy as np  # noqa: E402

from postprocess import _cli, _data, _theory  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402  (after _cli selected Agg)
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

FRONT_COLOURS = {"P": "tab:red", "S": "tab:blue", "H": "tab:green", "R": "black"}


def select_indices(run, times=None, count: int = 4):
    """Snapshot indices nearest to ``times``, or ``count`` evenly spread ones (skipping t = 0)."""
    ns = run.snap_time.size
    if ns == 0:
        return []
    if times:
        return [run.snapshot_index(t) for t in times]
    first = 1 if ns > count else 0
    idx = np.unique(np.round(np.linspace(first, ns - 1, min(count, ns - first))).astype(int))
    return [int(i) for i in idx]


def colour_norm(run, field: str, indices, clip: float = 100.0):
    """One colour scale for grid and automata over the snapshots shown.

    ``clip`` is the percentile of |value| taken as the scale end (100: the maximum).
    Components and pressure get a symmetric scale, the magnitude ``0 .. max``.
    """
    vals = []
    for i in indices:
        g, _ = _data.grid_field(run, field, i)
        m = _data.mca_field(run, field, i)
        for a in (g, m):
            if a is not None and a.size:
                a = np.ravel(a)
                vals.append(np.abs(a[np.isfinite(a)]))  # the grid's hole under a zone is NaN
    top = float(np.percentile(np.concatenate(vals), clip)) if vals else 1.0
    if not np.isfinite(top) or top <= 0:
        top = 1.0
    if field == "v":
        return Normalize(0.0, top), "viridis"
    return Normalize(-top, top), "RdBu_r"


def _marker_size(ax, size_m: float) -> float:
    """Scatter size (points^2) of a disc of diameter ``size_m`` in data units."""
    ax.apply_aspect()
    p0, p1 = ax.transData.transform([(0.0, 0.0), (size_m, 0.0)])
    pts = abs(p1[0] - p0[0]) * 72.0 / ax.figure.dpi
    return max(pts, 0.5) ** 2


#: automaton markers are drawn this much wider than the cell: rasterised markers snap
#: to pixels, and a pixel row of background would show between cells of the exact size
CELL_OVERLAP = 1.1


def _marker(run) -> str:
    """The automaton's cell: a square or a hexagon (circles would leave the background,
    NaN under a zone, showing between them)."""
    return "s" if run.case.get("mca", {}).get("packing", "square") == "square" else "h"


def draw_snapshot(ax, run, index: int, field: str, norm, cmap, *, fronts: bool = False, marker_size=None):
    """Draw snapshot ``index`` into ``ax``; returns ``{"mesh": QuadMesh|None, "scatter": PathCollection|None}``."""
    x0, x1 = run.x_range
    ax.set_xlim(x0, x1)
    ax.set_ylim(-run.depth, 0.0)
    ax.set_aspect("equal")
    out = {"mesh": None, "scatter": None, "fronts": []}
    vals, on_nodes = _data.grid_field(run, field, index)
    if vals is not None:
        X, Z = run.grid["x"], run.grid["z"]
        out["mesh"] = ax.pcolormesh(X, Z, vals, shading="nearest" if on_nodes else "flat", norm=norm, cmap=cmap,
                                    rasterized=True)
    mvals = _data.mca_field(run, field, index)
    if mvals is not None:
        if marker_size is None:
            marker_size = _marker_size(ax, CELL_OVERLAP * _data.automaton_size(run))
        out["scatter"] = ax.scatter(run.mca["x"][index], run.mca["z"][index], c=mvals, s=marker_size, norm=norm,
                                    cmap=cmap, linewidths=0, marker=_marker(run), rasterized=True)
    out["outlines"] = draw_outlines(ax, run)
    if run.src_position.size:
        ax.plot(run.src_position[:, 0], run.src_position[:, 1], ls="none", marker="*", ms=10, mfc="gold",
                mec="k", mew=0.6, clip_on=False, label="source")
    t = float(run.snap_time[index])
    if fronts:
        out["fronts"] = draw_fronts(ax, run, t)
    ax.set_title(f"t = {t:.4g} s", fontsize=9, loc="left", pad=10)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    return out


def draw_outlines(ax, run):
    """The matching lines (dashed) and the outline of every automata region (solid);
    returns the outline patches. Drawn in every snapshot figure, so that a damage zone
    or a wave can be seen against the edge of the automata."""

    for line in run.matching_lines:
        (ax.axhline if run.stacking == "z" else ax.axvline)(line, color="0.3", ls="--", lw=0.8)
    patches = []
    for name, x0, x1, z0, z1 in run.region_rectangles():
        if name != "mca":
            continue
        r = Rectangle((x0, z0), x1 - x0, z1 - z0, fill=False, ec="0.15", lw=1.0, zorder=5, clip_on=False)
        r.set_gid("outline:mca")
        ax.add_patch(r)
        patches.append(r)
    return patches


def draw_fronts(ax, run, t: float):
    """Theoretical fronts at ``t`` with their labels; returns the Line2D objects with their labels."""
    lines = []
    labelled = set()
    for label, x, z in _theory.front_curves(run, t):
        colour = FRONT_COLOURS.get(label, "k")
        if label == "R":
            (ln,) = ax.plot(x, z, ls="none", marker="v", ms=7, color=colour, clip_on=False)
        else:
            (ln,) = ax.plot(x, z, color=colour, lw=0.9, ls=":" if label == "H" else "-")
        ln.set_gid(f"front:{label}")
        lines.append((label, ln))
        ok = np.isfinite(x) & np.isfinite(z)
        if ok.any():
            # label at the deepest point of the curve (circles), or at the surface point (R)
            k = np.nonzero(ok)[0][np.argmin(z[ok])] if label != "R" else np.nonzero(ok)[0][0]
            key = (label, round(float(x[k]), 3))
            if label in ("P", "S") and label in labelled:
                continue
            labelled.add(label)
            labelled.add(key)
            ax.annotate(label, (x[k], z[k]), xytext=(3, 3 if label == "R" else -10), textcoords="offset points",
                        color=colour, fontsize=9, fontweight="bold")
    return lines


def plot_snapshots(run, indices, field: str = "v", *, fronts: bool = False, clip: float = 100.0, ncols=None):
    """Figure with one panel per snapshot index and a shared colour bar.

    Returns (figure, list of per-panel artist dicts from :func:`draw_snapshot`).
    """
    n = len(indices)
    x0, x1 = run.x_range
    aspect = (x1 - x0) / run.depth
    if ncols is None:
        ncols = 1 if aspect > 1.8 or n == 1 else 2
    nrows = int(np.ceil(n / ncols))
    w = 6.5 if ncols == 1 else 10.0
    h_panel = w / ncols / aspect + 0.7
    fig, axes = plt.subplots(nrows, ncols, figsize=(w + 1.0, nrows * h_panel + 0.6), squeeze=False,
                             constrained_layout=True)
    norm, cmap = colour_norm(run, field, indices, clip)
    panels = []
    for k, idx in enumerate(indices):
        ax = axes.flat[k]
        panels.append(draw_snapshot(ax, run, idx, field, norm, cmap, fronts=fronts))
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    mappable = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(mappable, ax=axes.ravel().tolist(), label=_data.FIELD_LABELS[field],
                 shrink=0.8 if nrows <= 2 else 0.5)
    fig.suptitle(f"{run.attrs.get('case_name', '')}: {_data.FIELD_LABELS[field]}"
                 + ("" if run.finished else " (incomplete run)"), fontsize=10)
    fit_automata(fig, run, panels)
    return fig, panels


def fit_automata(fig, run, panels):
    """Size the automaton discs to their real diameter once the layout is final."""
    if run.mca is None:
        return
    fig.draw_without_rendering()
    d = CELL_OVERLAP * _data.automaton_size(run)
    for ax_panel in panels:
        sc = ax_panel["scatter"]
        if sc is not None:
            sc.set_sizes([_marker_size(sc.axes, d)])


def build_parser():
    p = _cli.parser(__doc__.split("\n\n")[0], default_suffix="snapshots")
    _cli.snapshot_options(p, count_help="number of evenly spread snapshots when --times is absent")
    p.add_argument("--fronts", action="store_true", help="draw and label theoretical P, S, head and Rayleigh fronts")
    return p


def main(argv=None):
    """Draw the snapshot panel; returns ``{"figure", "panels", "indices", "paths"}``."""
    args = build_parser().parse_args(argv)
    run = _data.read_run(args.file)
    if not run.has_snapshots:
        print(f"{args.file}: no snapshots to draw")
        return {"figure": None, "panels": [], "indices": [], "paths": []}
    indices = select_indices(run, _cli.parse_times(args.times), args.count)
    fig, panels = plot_snapshots(run, indices, args.field, fronts=args.fronts, clip=args.clip)
    path = _cli.save(fig, _cli.output_path(args, "snapshots"), args.dpi)
    print(path)
    return {"figure": fig, "panels": panels, "indices": indices, "paths": [path]}


if __name__ == "__main__":
    main()
