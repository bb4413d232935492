"""Compile every numba kernel the test suite uses once, before the tests start.

Usage: ``mpirun -n 2 python -m mpi4py tests/numba_warm.py OUT_DIR`` (``tests/conftest.py``
runs it once per test session; ``OUT_DIR`` takes the throw-away output files).

The kernels are ``cache=True``, so a process that finds them in its numba cache loads
them in well under a second instead of compiling them again (about 20 CPU seconds for
the kernels of a hybrid run).  ``parmca`` run on several ranks gives each rank its own
cache folder, ``rankR`` below ``NUMBA_CACHE_DIR`` (see ``parmca/cli.py``), so without
this step every rank index 0 to 3 compiles the whole set on its first MPI test.  Here
the two ranks compile into ``rank0`` and ``rank1`` through the same command line a
test uses, short runs of the built-in cases that together reach every kernel family
(grid with lumped and corrected mass, square and hexagonal automata, automaton
sub-steps, fracture, vertical and horizontal matching lines, split and shared
placement); ``tests/conftest.py`` then copies ``rank0`` to the folders of the other
ranks and to ``NUMBA_CACHE_DIR`` itself (used by the serial tests and the MPI case
scripts).  Nothing here checks a result: the physics is tested by the tests.
"""
import os
import sys
from pathlib import Path

from mpi4py import MPI

from parmca.cli import main

COARSE = ["--set", "grid.dx=10", "--set", "mca.d=10", "--set", "boundaries.absorbing_width=100"]
HORIZONTAL = ["plane-p-grid-to-mca-horizontal", "--set", "medium.x_min=-100", "--set", "medium.x_max=100",
              "--set", "medium.depth=400", "--set", "medium.matching_lines=[-200.0]", "--set", "grid.dx=10",
              "--set", "mca.d=10", "--set", "receivers=[]", "--set", "boundaries.absorbing_width=60"]

#: (case and overrides, duration in s): a few steps each, every one writes receivers and a snapshot
RUNS = [
    (["lamb-hybrid", *COARSE, "--set", "layout.placement=split"], 0.02),
    (["lamb-hybrid", *COARSE, "--set", "layout.placement=shared", "--set", "grid.mass=corrected"], 0.02),
    (["lamb-hybrid", *COARSE, "--set", "mca.d=5", "--set", "boundaries.absorbing_width=60"], 0.01),
    (["lamb-hybrid", *COARSE, "--set", "mca.packing=hex"], 0.02),
    ([*HORIZONTAL, "--set", "layout.placement=shared"], 0.02),
    ([*HORIZONTAL, "--set", "layout.placement=split", "--set", "mca.d=5"], 0.02),
    (["fracture-notched-plate"], 0.005),
    (["lamb-grid"], 0.005),
    (["lamb-grid", "--set", "grid.kinematics=small", "--set", "grid.precision=single"], 0.005),
]


def warm(out_dir: Path) -> None:
    base = os.environ["NUMBA_CACHE_DIR"]
    for n, (case, duration) in enumerate(RUNS):
        # main() appends rankR to NUMBA_CACHE_DIR, and numba's compiler re-reads it
        os.environ["NUMBA_CACHE_DIR"] = base
        main(["run", *case, "--set", f"time.duration={duration}", "--set", "output.snapshot_interval=0.005",
              "--out", str(out_dir / f"run{n}"), "--force"])
        MPI.COMM_WORLD.Barrier()


if __name__ == "__main__":
    warm(Path(sys.argv[1]))
