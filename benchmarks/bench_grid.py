"""Thin wrapper kept for old command lines: the benchmark lives in :mod:`parmca.bench.grid`
(run it as ``parmca bench grid [options]``)."""
from parmca.bench.grid import main

if __name__ == "__main__":
    main()
