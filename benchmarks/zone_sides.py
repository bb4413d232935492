"""Zones on the sides of the medium: the scattered field of an automata zone that reaches
a free, roller or fixed side (docs/zones.md, "Zones on the sides of the medium"; the
figures ``parmca check`` and ``parmca run`` warn of, parmca/case/zones.py
``zone_side_warnings``).

usage: python benchmarks/zone_sides.py [--sizes 5,2.5] [--sides free,roller,fixed]
       [--packing square,hex] [--top -535] [--short]

``inclusion-plane-p``'s plane P wave rises along a 200 m x 65 m automata zone on the
medium's right side (x [200, 400] m, z [-600, -535] m, a height that fits the hexagonal
rows at 5 m and 2.5 m); three receiver lines over, beside and under it reach 100 m past
its corners; ``--top -405`` makes it 195 m high (the hexagonal rows then fit at 5 m
only). Printed per run: the normalised L2 of the zone run minus the same medium all in
grid (both at the step 4e-4 s at 5 m, 2e-4 s at 2.5 m), per receiver line, and the CPU
time. ``--short`` adds the zone ended a grid zone (5 m) short of the side. A run takes
1-2 CPU s at 5 m, some 7 at 2.5 m (AMD EPYC VM).
"""
import argparse
import time

import numpy as np
from mpi4py import MPI

from parmca.case import load_case
from parmca.run import simulate

#: receiver lines over, beside and under the zone, 100 m past its corners
RECEIVERS = ('receiver_lines=[{name = "behind", x_start = 400.0, x_end = 100.0, z_start = -300.0, '
             'z_end = -300.0, count = 31}, {name = "beside", x_start = 150.0, x_end = 150.0, '
             'z_start = -650.0, z_end = -350.0, count = 31}, {name = "before", x_start = 400.0, '
             'x_end = 100.0, z_start = -700.0, z_end = -700.0, count = 31}]')
ZONE = "{{x_min = {x0}, x_max = {x1}, z_min = -600.0, z_max = {top}}}"


def traces(name, overrides):
    case = load_case(name, overrides)
    names, _ = case.receiver_points()
    return np.array(names), simulate(case, MPI.COMM_SELF).trace.copy()


def misfits(names, got, ref):
    """Normalised L2 of ``got - ref`` per receiver line (both components, whole traces)."""
    return {line: float(np.sqrt(np.sum((got[sel] - ref[sel]) ** 2) / np.sum(ref[sel] ** 2)))
            for line in ("behind", "beside", "before") for sel in [np.char.startswith(names, line)]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="5,2.5")
    ap.add_argument("--sides", default="free,roller,fixed")
    ap.add_argument("--packing", default="square,hex")
    ap.add_argument("--top", type=float, default=-535.0)
    ap.add_argument("--short", action="store_true")
    a = ap.parse_args()
    print("| size (m) | side | packing | zone | behind | beside | before | CPU s |")
    print("|---|---|---|---|---|---|---|---|")
    for size in map(float, a.sizes.split(",")):
        dt = 4e-4 * size / 5.0
        common = (f"grid.dx={size!r}", f"mca.d={size!r}", f"time.dt={dt!r}", RECEIVERS)
        for side in a.sides.split(","):
            over = common + (f"boundaries.right={side}",)
            ref = traces("inclusion-plane-p-grid", over)[1]
            for packing in a.packing.split(","):
                for x0, x1, where in ((200.0, 400.0, "on the side"), (195.0, 395.0, "5 m short"))[:1 + a.short]:
                    t = time.process_time()
                    zone = ZONE.format(x0=x0, x1=x1, top=a.top)
                    names, got = traces("inclusion-plane-p",
                                        over + (f"mca.packing={packing}", f"medium.zones=[{zone}]"))
                    m = misfits(names, got, ref)
                    print(f"| {size:g} | {side} | {packing} | {where} | {100 * m['behind']:.3f}% | "
                          f"{100 * m['beside']:.3f}% | {100 * m['before']:.3f}% | {time.process_time() - t:.0f} |",
                          flush=True)


if __name__ == "__main__":
    main()
