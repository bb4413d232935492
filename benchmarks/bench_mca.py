"""Thin wrapper kept for old command lines: the benchmark lives in :mod:`parmca.bench.mca`
(run it as ``parmca bench mca [options]``)."""
from parmca.bench.mca import main

if __name__ == "__main__":
    main()
