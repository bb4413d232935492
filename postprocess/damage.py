#!/usr/bin/env python
"""Damage over the wave field: where the automata broke, and when.

One panel per snapshot: the wave field of grid and automata as in ``snapshots.py``
(velocity magnitude by default), the automata regions outlined and the matching lines
dashed; on top, every damaged automaton (``/snapshots/mca/damage > 0``: the share of its
lattice pairs that are broken, docs/output.md) as a square coloured from light to dark
red by its damage. Below, the number of broken pairs of the medium against time
(``/diagnostics/broken_pairs``), with the snapshot times marked.

    python postprocess/damage.py RUN/parmca.h5                 # 4 snapshots after the first break
    python postprocess/damage.py RUN/parmca.h5 --times 0.017,0.02 --field vz
"""
from __future__ import annotations

import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

import numpy as np  # noqa: E402

from postprocess import _cli, _data  # noqa: E402
from postprocess.snapshots import colour_norm, draw_snapshot, fit_automata, select_indices  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402  (after _cli selected Agg)
from matplotlib.colors import Normalize  # noqa: E402

#: colour scale of the damage marks (0 .. 1)
DAMAGE_NORM = Normalize(0.0, 1.0)
DAMAGE_CMAP = "Reds"


def has_damage(run) -> bool:
    """Whether the file records any damage (a broken pair, or a damaged automaton)."""
    if run.broken_pairs is not None and run.broken_pairs.size and run.broken_pairs.max() > 0:
        return True
    return bool(run.mca is not None and run.mca.get("damage") is not None and run.mca["damage"].size
                and np.nanmax(run.mca["damage"]) > 0)


def damage_indices(run, times=None, count: int = 4):
    """``times`` as in ``snapshots.py``; by default ``count`` snapshots from the first one
    with damage to the last (all of them when damage never appears)."""
    if times or run.mca is None or run.mca.get("damage") is None:
        return select_indices(run, times, count)
    hit = np.nonzero((run.mca["damage"] > 0).any(axis=1))[0]
    if hit.size == 0:
        return select_indices(run, None, count)
    first, last = int(hit[0]), run.snap_time.size - 1
    return [int(i) for i in np.unique(np.round(np.linspace(first, last, min(count, last - first + 1))).astype(int))]


def draw_damage(ax, run, index: int, marker_size=None):
    """Mark the damaged automata of snapshot ``index`` in ``ax``; returns the scatter or None."""
    if run.mca is None or run.mca.get("damage") is None:
        return None
    dmg = run.mca["damage"][index]
    hit = dmg > 0
    if not hit.any():
        return None
    sc = ax.scatter(run.mca["x"][index][hit], run.mca["z"][index][hit], c=dmg[hit], norm=DAMAGE_NORM,
                    cmap=DAMAGE_CMAP, marker="s", s=marker_size or 4.0, linewidths=0.3, edgecolors="k", zorder=6)
    sc.set_gid("damage")
    return sc


def plot_damage(run, indices, field: str = "v", clip: float = 100.0):
    """Figure: one wave-field panel per snapshot with the damage marked, and the
    broken-pair count against time. Returns (figure, panels, count_axis)."""
    n = len(indices)
    x0, x1 = run.x_range
    aspect = (x1 - x0) / run.depth
    w = 10.0
    panel_w = w / max(n, 1)
    panel_h = min(max(panel_w / aspect, 2.0), 7.0)
    fig = plt.figure(figsize=(w + 1.5, panel_h + 2.8), constrained_layout=True)
    grid = fig.add_gridspec(2, max(n, 1), height_ratios=[panel_h, 2.0])
    norm, cmap = colour_norm(run, field, indices, clip)
    panels = []
    for k, idx in enumerate(indices):
        ax = fig.add_subplot(grid[0, k])
        art = draw_snapshot(ax, run, idx, field, norm, cmap)
        art["ax"] = ax
        art["damage"] = draw_damage(ax, run, idx)
        panels.append(art)
    fit_automata(fig, run, panels)
    d = _data.automaton_size(run)
    from postprocess.snapshots import _marker_size

    for art in panels:
        if art["damage"] is not None:
            # squares a little smaller than the automata, so the wave field shows around them
            art["damage"].set_sizes([0.5 * _marker_size(art["ax"], d)])
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=[p["ax"] for p in panels],
                 label=_data.FIELD_LABELS[field], shrink=0.8)
    fig.colorbar(plt.cm.ScalarMappable(norm=DAMAGE_NORM, cmap=DAMAGE_CMAP), ax=[p["ax"] for p in panels],
                 label="damage (share of broken pairs)", shrink=0.8)
    axc = fig.add_subplot(grid[1, :])
    if run.broken_pairs is not None:
        axc.plot(run.rec_time[:run.broken_pairs.size], run.broken_pairs, color="darkred", lw=1.2,
                 gid="broken_pairs")
    else:
        axc.text(0.5, 0.5, "no /diagnostics/broken_pairs in this file", transform=axc.transAxes, ha="center")
    for idx in indices:
        axc.axvline(run.snap_time[idx], color="0.5", lw=0.6, ls=":")
    axc.set_xlabel("t (s)")
    axc.set_ylabel("broken pairs")
    fig.suptitle(f"{run.attrs.get('case_name', '')}: damage over {_data.FIELD_LABELS[field]}"
                 + ("" if run.finished else " (incomplete run)"), fontsize=10)
    return fig, panels, axc


def build_parser():
    p = _cli.parser(__doc__.split("\n\n")[0], default_suffix="damage")
    _cli.snapshot_options(p, count_help="number of snapshots when --times is absent")
    return p


def main(argv=None):
    """Draw the damage figure; returns ``{"figure", "panels", "count_axis", "indices", "paths"}``."""
    args = build_parser().parse_args(argv)
    run = _data.read_run(args.file)
    if not run.has_snapshots or run.mca is None:
        print(f"{args.file}: no automata snapshots, no damage to draw")
        return {"figure": None, "panels": [], "count_axis": None, "indices": [], "paths": []}
    indices = damage_indices(run, _cli.parse_times(args.times), args.count)
    fig, panels, axc = plot_damage(run, indices, args.field, args.clip)
    path = _cli.save(fig, _cli.output_path(args, "damage"), args.dpi)
    print(path)
    return {"figure": fig, "panels": panels, "count_axis": axc, "indices": indices, "paths": [path]}


if __name__ == "__main__":
    main()
