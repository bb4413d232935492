"""Accuracy of the automata's waves against spacing: pure-automata Lamb's problem
(:func:`parmca.mca.examples.lamb_half_space_misfit`, docs/mca-dispersion.md, sections 6
and 6b) at several numbers of automata per S wavelength, for the lumped mass and for the
corrected one with the extrapolated load and the surface blend.

usage: python benchmarks/mca_lamb_accuracy.py [--ppw 11.5,23,46] [--nu 0.25]
       [--packing square,hex] [--options lumped,corrected]

Prints one line per run: packing, nu, automata per S wavelength, option, the misfit over
the receivers 3-10 S wavelengths out and the largest single receiver's, and the CPU time.
"""
import argparse
import time

from parmca.mca.examples import lamb_half_space_misfit
from parmca.stability import SURFACE_MASS_BLEND

OPTIONS = {
    "lumped": lambda packing: dict(mass="lumped", surface_load="centre"),
    "corrected": lambda packing: dict(mass="corrected", surface_load="extrapolated",
                                      surface_blend=SURFACE_MASS_BLEND[packing]),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ppw", default="11.5,23,46")
    ap.add_argument("--nu", default="0.25")
    ap.add_argument("--packing", default="square,hex")
    ap.add_argument("--options", default="lumped,corrected")
    a = ap.parse_args()
    print("| packing | nu | automata per S wavelength | option | misfit | largest receiver | CPU s |")
    print("|---|---|---|---|---|---|---|")
    for packing in a.packing.split(","):
        for nu in map(float, a.nu.split(",")):
            for ppw in map(float, a.ppw.split(",")):
                for opt in a.options.split(","):
                    t = time.process_time()
                    total, each = lamb_half_space_misfit(packing, nu, ppw=ppw, **OPTIONS[opt](packing))
                    print(f"| {packing} | {nu:g} | {ppw:g} | {opt} | {total:.4f} | {max(each):.4f} | "
                          f"{time.process_time() - t:.0f} |", flush=True)


if __name__ == "__main__":
    main()
