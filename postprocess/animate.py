#!/usr/bin/env python
"""Animation of the snapshots (grid and automata, one frame per snapshot).

GIF through matplotlib's PillowWriter by default; ``--mp4`` through FFMpegWriter
when ``ffmpeg`` is on the PATH (otherwise a GIF is written and a note printed).
The colour scale is fixed over the whole animation.

    python postprocess/animate.py RUN/parmca.h5                  # RUN/parmca_animation.gif
    python postprocess/animate.py RUN/parmca.h5 --field vz --fronts --fps 8 --mp4
"""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

from postprocess import _cli, _data  # noqa: E402
from postprocess.snapshots import colour_norm, draw_fronts, draw_snapshot, fit_automata  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import animation  # noqa: E402


def make_animation(run, field: str = "v", *, fronts: bool = False, clip: float = 100.0, fps: int = 5):
    """Build the animation; returns (figure, FuncAnimation, update) where ``update(k)`` draws frame k."""
    indices = list(range(run.snap_time.size))
    norm, cmap = colour_norm(run, field, indices, clip)
    x0, x1 = run.x_range
    aspect = (x1 - x0) / run.depth
    fig, ax = plt.subplots(figsize=(8.0, 8.0 / aspect + 1.2), constrained_layout=True)
    art = draw_snapshot(ax, run, 0, field, norm, cmap, fronts=fronts)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label=_data.FIELD_LABELS[field], shrink=0.8)
    fit_automata(fig, run, [art])
    state = {"fronts": art["fronts"], "texts": list(ax.texts)}

    def update(k):
        vals, _ = _data.grid_field(run, field, k)
        changed = []
        if art["mesh"] is not None:
            art["mesh"].set_array(vals.ravel())
            changed.append(art["mesh"])
        if art["scatter"] is not None:
            sc = art["scatter"]
            sc.set_offsets(list(zip(run.mca["x"][k], run.mca["z"][k])))
            sc.set_array(_data.mca_field(run, field, k))
            changed.append(sc)
        if fronts:
            for _, ln in state["fronts"]:
                ln.remove()
            for t in state["texts"]:
                t.remove()
            state["fronts"] = draw_fronts(ax, run, float(run.snap_time[k]))
            state["texts"] = list(ax.texts)
        ax.set_title(f"t = {run.snap_time[k]:.4g} s", fontsize=9, loc="left", pad=10)
        return changed

    anim = animation.FuncAnimation(fig, update, frames=len(indices), interval=1000.0 / fps, blit=False)
    return fig, anim, update


def build_parser():
    p = _cli.parser(__doc__.split("\n\n")[0], default_suffix="animation")
    p.add_argument("--field", choices=_data.FIELDS, default="v", help="field drawn (see snapshots.py)")
    p.add_argument("--fronts", action="store_true", help="draw theoretical fronts in every frame")
    p.add_argument("--clip", type=float, default=99.9, help="percentile of |value| at the colour scale end")
    p.add_argument("--fps", type=int, default=5, help="frames per second")
    p.add_argument("--mp4", action="store_true", help="MP4 through ffmpeg (if installed) instead of GIF")
    return p


def main(argv=None):
    """Write the animation; returns ``{"figure", "animation", "update", "paths"}``."""
    args = build_parser().parse_args(argv)
    run = _data.read_run(args.file)
    if not run.has_snapshots:
        print(f"{args.file}: no snapshots to animate")
        return {"figure": None, "paths": []}
    fig, anim, update = make_animation(run, args.field, fronts=args.fronts, clip=args.clip, fps=args.fps)
    use_mp4 = args.mp4 and shutil.which("ffmpeg") is not None and animation.FFMpegWriter.isAvailable()
    if args.mp4 and not use_mp4:
        print("ffmpeg not found: writing a GIF instead")
    ext = "mp4" if use_mp4 else "gif"
    path = _cli.output_path(args, "animation", ext)
    if args.out and path.suffix.lower() != f".{ext}":
        path = path.with_suffix(f".{ext}")
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = animation.FFMpegWriter(fps=args.fps) if use_mp4 else animation.PillowWriter(fps=args.fps)
    anim.save(path, writer=writer, dpi=args.dpi)
    print(path)
    return {"figure": fig, "animation": anim, "update": update, "paths": [path]}


if __name__ == "__main__":
    main()
