"""Several ``parmca`` command lines in one MPI job, one after the other.

usage: ``mpirun -n N python -m mpi4py tests/mpi/cli_runs.py RUNS.json``, where RUNS.json is
a list of argument lists, each what follows ``parmca`` on its command line (``run CASE
--set K=V ... --out DIR``), or ``["copy", SRC, DST]``: rank 0 copies the folder of an
earlier run (whose checkpoint a later ``run ... --restart DST/checkpoint.h5`` continues)
while the others wait. Each command line goes through :func:`parmca.cli.main` as the
console script does; a failing one ends the job with its exit code. A job's start costs
some 2 CPU seconds per rank, more than a small case's run, so the rank-count tests of
tests/mpi/test_hybrid_parallel.py and tests/mpi/test_grid_blocks.py run all their cases
of one rank count in one job.
"""
import json
import shutil
import sys

from mpi4py import MPI

from parmca.cli import main

if __name__ == "__main__":
    with open(sys.argv[1]) as f:
        for argv in json.load(f):
            if argv[0] == "copy":
                if MPI.COMM_WORLD.Get_rank() == 0:
                    shutil.copytree(argv[1], argv[2])
                MPI.COMM_WORLD.Barrier()
                continue
            code = main([str(a) for a in argv])
            if code:
                sys.exit(code)
