#!/usr/bin/env python
"""The first pictures of a run: snapshot panel, seismogram section, interface diagnostics.

Draws, next to the run file (or in ``--out-dir``):

* ``STEM_snapshots.png``   the wave field at four times with theoretical fronts;
* ``STEM_seismograms.png`` the receiver section with arrivals (and the Lamb
  overlay and misfits when the case is Lamb's problem);
* ``STEM_interface_*.png``, ``STEM_energy.png`` when they apply (plane wave through a
  matching line, source on a matching line, energy diagnostics in the file);
* ``STEM_damage.png`` when pairs broke: damage over the wave field and the broken-pair
  count against time;

and prints the paths written. ``./dev.sh run`` calls it on the default run.

    python postprocess/figures.py RUN/parmca.h5
    python postprocess/figures.py RUN/parmca.h5 --pdf --out-dir figs/
"""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

from postprocess import _cli, _data, damage, interface, seismograms, snapshots  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402


def build_parser():
    p = _cli.parser(__doc__.split("\n\n")[0], default_suffix="*", multi=True)
    p.add_argument("--field", choices=_data.FIELDS, default="v", help="snapshot field")
    p.add_argument("--count", type=int, default=4, help="number of snapshots in the panel")
    return p


def main(argv=None):
    """Draw every figure that applies; returns the list of paths written."""
    args = build_parser().parse_args(argv)
    common = ["--dpi", str(args.dpi)] + (["--pdf"] if args.pdf else [])

    def out(suffix):
        return ["--out", str(_cli.output_path(args, suffix))]

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = _data.read_run(args.file, snapshots=False)
    print(run.describe())
    for note in run.notes:
        print(f"note: {note}")
    paths = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the incomplete-run note is printed once above
        res = snapshots.main([args.file, "--fronts", "--field", args.field, "--count", str(args.count),
                              *common, *out("snapshots")])
        paths += res["paths"]
        res = seismograms.main([args.file, *common, *out("seismograms")])
        paths += res["paths"]
        extra = ["--out-dir", args.out_dir] if args.out_dir else []
        res = interface.main([args.file, *common, *extra])
        paths += res["paths"]
        if damage.has_damage(run):
            res = damage.main([args.file, "--field", args.field, "--count", str(args.count), *common,
                               *out("damage")])
            paths += res["paths"]
    plt.close("all")
    print("figures written:")
    for p in paths:
        print(f"  {p}")
    return paths


if __name__ == "__main__":
    main()
