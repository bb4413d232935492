"""``parmca bench``: throughput and time-to-accuracy measurements (figures go to
BENCHMARKS.md, never to tests).

``parmca bench grid`` (:mod:`.grid`), ``parmca bench mca`` (:mod:`.mca`), ``parmca bench
hybrid`` (:mod:`.hybrid`), ``parmca bench lamb`` (:mod:`.lamb`, misfit against the
analytic Lamb solution and wall time per grid option), ``parmca bench zone``
(:mod:`.zone`, an automata zone against the pure automata on the impact or blast problem) and
``parmca bench scaling`` (:mod:`.scaling`, messages, bytes and the time split of a case's
step per rank).  They are part of the package,
so they run from any installation; run them under ``mpirun -n 2`` for the parallel
figures.  Options after the benchmark's name go to it (``parmca bench grid --n 1000``).
"""
from __future__ import annotations

import sys

from mpi4py import MPI

BENCHMARKS = ("all", "grid", "mca", "hybrid", "lamb", "zone", "scaling")


def run_bench(what: str, comm, quick: bool = False, options=()) -> int:
    """Run benchmark ``what`` (one of :data:`BENCHMARKS`) with its command-line ``options``."""
    if what not in BENCHMARKS:
        raise ValueError(f"parmca bench: unknown benchmark {what!r}; allowed: {', '.join(BENCHMARKS)}")
    argv = list(options) + (["--quick"] if quick else [])
    if what in ("grid", "all"):
        from .grid import main
        main(argv)
    if what in ("mca", "all"):
        from .mca import main
        main(argv)
    if what == "lamb":
        from .lamb import main
        main(argv, comm)
    if what == "zone":
        from .zone import main
        main(argv, comm)
    if what == "scaling":
        from .scaling import main
        main(argv, comm)
    if what in ("hybrid", "all"):
        from .hybrid import bench_hybrid, report_hybrid
        res = bench_hybrid(comm, quick=quick)
        if comm.Get_rank() == 0:
            print(report_hybrid(res, comm))
    return 0


if __name__ == "__main__":  # pragma: no cover
    run_bench(sys.argv[1] if len(sys.argv) > 1 else "hybrid", MPI.COMM_WORLD, quick="--quick" in sys.argv)
