"""Command-line plumbing shared by the postprocessing scripts (Agg backend, outputs)."""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display needed (clusters, CI)


def parser(description: str, *, default_suffix: str, multi: bool = False) -> argparse.ArgumentParser:
    """Common options; ``multi``: the script writes several files and ``--out`` is a folder."""
    p = argparse.ArgumentParser(description=description,
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("file", help="run file written by parmca (RUN/parmca.h5)")
    if multi:
        p.add_argument("-o", "--out-dir", dest="out_dir", default=None,
                       help=f"output folder (default: the folder of FILE; files STEM_{default_suffix}*.png)")
    else:
        p.add_argument("-o", "--out", default=None,
                       help=f"output file (default: next to FILE, named STEM_{default_suffix}.png or .pdf)")
    p.add_argument("--pdf", action="store_true", help="write PDF instead of PNG")
    p.add_argument("--dpi", type=int, default=150, help="resolution of PNG output")
    return p


def snapshot_options(p: argparse.ArgumentParser, *, count_help: str) -> argparse.ArgumentParser:
    """The options of the scripts that draw chosen snapshots (``--field``, ``--times``,
    ``--count``, ``--clip``), with one meaning in all of them."""
    from . import _data
    p.add_argument("--field", choices=_data.FIELDS, default="v",
                   help="v (velocity magnitude), vx, vz, or pressure (grid zones; automata: -mean_stress)")
    p.add_argument("--times", default=None, help="comma-separated times (s); nearest snapshots are drawn")
    p.add_argument("--count", type=int, default=4, help=count_help)
    p.add_argument("--clip", type=float, default=99.9,
                   help="percentile of |value| used as the end of the colour scale")
    return p


def output_path(args, suffix: str, ext: str | None = None) -> Path:
    """``--out`` if given, else ``DIR/STEM_SUFFIX.png`` (``.pdf`` with ``--pdf``) next to the input."""
    if getattr(args, "out", None):
        return Path(args.out)
    src = Path(args.file)
    ext = ext or ("pdf" if getattr(args, "pdf", False) else "png")
    folder = Path(args.out_dir) if getattr(args, "out_dir", None) else src.parent
    return folder / f"{src.stem}_{suffix}.{ext}"


def save(fig, path: Path, dpi: int = 150) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path


def parse_times(text: str | None):
    if not text:
        return None
    return [float(v) for v in text.replace(",", " ").split()]
