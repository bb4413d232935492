"""The ``parmca`` command: run, cases, show, check, bench.

Environment: ``PARMCA_DEBUG=1`` prints tracebacks; ``PARMCA_FTZ=0`` keeps subnormal
floating-point numbers (flush-to-zero is on by default, on every rank). Under MPI each
rank compiles into its own numba cache, a folder ``rankR`` below ``NUMBA_CACHE_DIR``
(default: the system's temporary folder).

``main()`` is the console-script entry point. It is not run through
``python -m mpi4py``, so it catches every exception itself: a bad case (the same on
every rank) exits cleanly with one line from rank 0; anything else prints the rank and
the message and aborts the whole MPI job, because an uncaught exception on one rank
would leave the others waiting forever.
"""
from __future__ import annotations

import argparse
import os
import shlex
import sys
import traceback

EXIT_BAD_INPUT = 2
EXIT_FAILURE = 1

_EPILOG = """\
examples:
  mpirun -n 2 parmca                              the default case (lamb-hybrid)
  parmca cases                                    list the built-in cases
  parmca show lamb-grid > my.toml                 a complete case file to edit
  mpirun -n 2 parmca run my.toml --set time.duration=0.3 --out runs/mine
  parmca check lamb-mca-hex                       derived numbers, no run
"""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="parmca", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_EPILOG,
        description="Hybrid continuum (Wilkins finite differences) and movable cellular automata "
                    "simulation of elastic-plastic waves and fracture, in parallel with MPI.")
    p.add_argument("--version", action="store_true", help="print the version and exit")
    sub = p.add_subparsers(dest="command")

    def case_args(sp, optional=False):
        sp.add_argument("case", nargs="?" if optional else None, default=None,
                        help="built-in case name or path to a TOML case file (default: lamb-hybrid)")
        sp.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="override a setting (repeatable), e.g. --set grid.dx=5 --set mca.packing=hex")

    r = sub.add_parser("run", help="run a case (the default command)")
    case_args(r, optional=True)
    r.add_argument("--out", default=None, help="output folder (default: runs/CASE-DATE-TIME)")
    r.add_argument("--force", action="store_true", help="overwrite an existing output folder")
    r.add_argument("--restart", default=None, metavar="CHECKPOINT",
                   help="continue from a checkpoint file written by an earlier run")
    sub.add_parser("cases", help="list the built-in cases")
    s = sub.add_parser("show", help="print a case as complete TOML (all defaults filled in)")
    case_args(s, optional=True)
    c = sub.add_parser("check", help="validate a case and print the derived numbers without running")
    case_args(c, optional=True)
    c.add_argument("--ranks", type=int, default=None, help="rank count to lay out for (default: this job's)")
    b = sub.add_parser("bench", help="measure throughput of the solvers (see BENCHMARKS.md)")
    b.add_argument("what", nargs="?", default="all",
                   choices=("all", "grid", "mca", "hybrid", "lamb", "zone", "scaling"))
    b.add_argument("--quick", action="store_true", help="small sizes only (a smoke run)")
    b.add_argument("options", nargs=argparse.REMAINDER,
                   help="options of the benchmark (e.g. 'parmca bench grid --n 1000'; see BENCHMARKS.md)")
    return p


def _dispatch(args, comm) -> int:
    from . import case as case_mod

    if args.version:
        from . import __version__
        if comm.Get_rank() == 0:
            print(f"parmca {__version__}")
        return 0
    cmd = args.command or "run"
    if cmd == "cases":
        if comm.Get_rank() == 0:
            for name in case_mod.builtin_names():
                c = case_mod.load_case(name)
                print(f"{name:28s} {c.case.description}")
        return 0
    if cmd == "show":
        c = case_mod.load_case(args.case, args.overrides)
        if comm.Get_rank() == 0:
            sys.stdout.write(case_mod.case_toml(c))
        return 0
    if cmd == "check":
        from .check import check_report
        c = case_mod.load_case(args.case, args.overrides)
        report = check_report(c, comm, ranks=args.ranks)
        if comm.Get_rank() == 0:
            print(report)
        return 0
    if cmd == "bench":
        from .bench import run_bench
        return run_bench(args.what, comm, quick=args.quick, options=args.options)
    # run
    from .run import run_case
    overrides = getattr(args, "overrides", [])
    return run_case(getattr(args, "case", None), overrides, comm, out=getattr(args, "out", None),
                    force=getattr(args, "force", False), restart=getattr(args, "restart", None),
                    command_line="parmca " + " ".join(shlex.quote(a) for a in sys.argv[1:]))


def main(argv=None) -> int:
    """Entry point of the ``parmca`` console script."""
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    args = _parser().parse_args(argv)
    if (args.command or "run") == "run" and not args.version:
        # a pre-timeout signal during the set-up (imports, model, numba compilation) must
        # not end the rank: it stops the run with a checkpoint after the first step
        from .output.checkpoint import catch_stop_signals
        catch_stop_signals()
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    rank, size = comm.Get_rank(), comm.Get_size()
    if size > 1:
        # Ranks compiling into one numba cache at once can corrupt it (numba issues 10434,
        # 7952): each rank keeps its own folder, below NUMBA_CACHE_DIR when that is set.
        import getpass
        import tempfile
        base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(tempfile.gettempdir(),
                                                                 f"parmca-numba-{getpass.getuser()}")
        if os.path.basename(base) != f"rank{rank}":  # not yet: main() again in one process keeps it
            os.environ["NUMBA_CACHE_DIR"] = os.path.join(base, f"rank{rank}")
    from .case import CaseError
    from .layout import LayoutError
    from .log import setup_logging

    setup_logging(comm)
    if os.environ.get("PARMCA_FTZ", "1") != "0":
        # Subnormal numbers in the quiet field ahead of a wavefront cost ~25% of a step;
        # flushing them to zero changes nothing above 1e-300 (see parmca/grid/fpu.py).
        from .grid.fpu import enable_flush_to_zero
        enable_flush_to_zero(True)
    try:
        code = _dispatch(args, comm)
    except (CaseError, LayoutError) as exc:
        # Validation is deterministic, so every rank raises the same error: one clean line.
        if rank == 0:
            print(f"parmca: error: {exc}", file=sys.stderr, flush=True)
        return _exit(EXIT_BAD_INPUT)
    except SystemExit:
        raise
    except BrokenPipeError:  # `parmca show CASE | head`: the reader left, nothing is wrong
        return 0
    except BaseException as exc:  # noqa: BLE001 - anything else must take the job down
        msg = f"parmca: error on rank {rank}/{size}: {type(exc).__name__}: {exc}"
        if os.environ.get("PARMCA_DEBUG"):
            traceback.print_exc()
        print(msg + ("\n  (set PARMCA_DEBUG=1 for the traceback)" if not os.environ.get("PARMCA_DEBUG") else ""),
              file=sys.stderr, flush=True)
        if size > 1:
            comm.Abort(EXIT_FAILURE)
        return _exit(EXIT_FAILURE)
    return _exit(code)


def _exit(code: int) -> int:
    sys.stdout.flush()
    sys.stderr.flush()
    if code:
        sys.exit(code)
    return 0


if __name__ == "__main__":
    main()
