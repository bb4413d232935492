"""Compile every numba kernel the test suite uses once, before the tests start.

Usage: ``mpirun -n 2 python -m mpi4py tests/numba_warm.py OUT_DIR [--times]``
(``tests/conftest.py`` runs it once per test session; ``OUT_DIR`` takes the throw-away
output files; ``--times`` prints each run's CPU seconds and new cache entries, the
figures :data:`SERIAL` is balanced by).

The kernels are ``cache=True``, so a process that finds them in its numba cache loads
them in well under a second instead of compiling them again (about 20 CPU seconds for
the kernels of a hybrid run).  ``parmca`` run on several ranks gives each rank its own
cache folder, ``rankR`` below ``NUMBA_CACHE_DIR`` (see ``parmca/cli.py``), so without
this step every rank index 0 to 3 compiles the whole set on its first MPI test.

Compiling is serial work, so the two ranks do it in two steps:

1. each rank runs one half of :data:`SERIAL` alone (``MPI.COMM_SELF``, the code path of
   a 1-rank run) into its own folder, ``rank0`` or ``rank1``, both cores busy with
   different kernels; rank 0 then writes the union of both folders
   (:func:`merge_caches`) into both;
2. both ranks run :data:`SPLIT` together through ``parmca``'s command line, as the MPI
   tests run it; what step 1 compiled is loaded, not compiled again.  Measured with
   ``--times`` it adds only the two flush-to-zero kernels of ``parmca/grid/fpu.py``
   (the command line sets flush-to-zero, ``run_case`` does not), and none of the other
   runs adds anything on 2 ranks after the union: what rank 1 of a split grid reaches
   (``node_forces_rows``, ``side_forces``) the 1-rank runs have compiled already.

``tests/conftest.py`` then writes the union of ``rank0`` and ``rank1`` into the folders
of every rank and into ``NUMBA_CACHE_DIR`` itself (used by the serial tests and the MPI
case scripts of ``tests/mpi/``).  The runs are short runs of the built-in cases that
together reach every kernel family (grid with lumped and corrected mass, small-strain
and single precision, square and hexagonal automata, automaton sub-steps, fracture,
vertical and horizontal matching lines, split and shared placement) and the grid of
``tests/mpi/grid_parallel_case.py``, whose point forces and plane wave no case file
has.  Nothing here checks a result: the physics is tested by the tests.

The cache helpers below import neither ``mpi4py`` nor ``parmca``'s kernels at module
level, so ``tests/conftest.py`` uses them in the pytest process.
"""
from __future__ import annotations

import hashlib
import os
import pickle
import shutil
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

# --- numba cache folders ---------------------------------------------------------------


def kernel_cache_folders() -> dict[Path, str]:
    """The source folders of this checkout that hold numba kernels, each with the name
    of its folder below a numba cache.

    numba names it after the source folder: its last component and the SHA-1 of its
    absolute path (``numba.core.caching._CacheLocator.get_suitable_cache_subpath``), so
    other checkouts sharing the cache folder keep folders of their own.
    """
    import parmca
    from numba.core.caching import _CacheLocator

    out = {}
    for py in Path(parmca.__file__).parent.rglob("*.py"):
        if "njit" in py.read_text():
            out[py.parent] = _CacheLocator.get_suitable_cache_subpath(os.path.abspath(py))
    return out


def newest(folder: Path, pattern: str = "*") -> float:
    """Modification time of the newest file in ``folder`` matching ``pattern`` (0 if
    none, -1 if there is no folder)."""
    return max((f.stat().st_mtime for f in folder.glob(pattern)), default=0.0) if folder.is_dir() else -1.0


def _swap_in(part: Path, dst: Path) -> None:
    """Put the finished folder ``part`` in the place of ``dst`` by renames, so that no
    process ever finds ``dst`` half written."""
    old = dst.with_name(f"{dst.name}.old{os.getpid()}")
    if dst.exists():
        os.replace(dst, old)
    os.replace(part, dst)
    shutil.rmtree(old, ignore_errors=True)


def replace_cache_folder(src: Path, dst: Path) -> None:
    """Make ``dst`` a copy of ``src``, replaced whole (the copy is made beside it and
    renamed)."""
    part = dst.with_name(f"{dst.name}.part{os.getpid()}")
    shutil.rmtree(part, ignore_errors=True)
    shutil.copytree(src, part)
    _swap_in(part, dst)


def _read_index(path: Path):
    """``(stamp, overloads)`` of a numba index file, or None if it is not one this numba
    reads.

    The format is numba's ``IndexDataCacheFile``: the pickled numba version, then the
    pickled pair of the source stamp (the SHA-256 of the source file) and the dict from
    overload key (signature, target, bytecode hash) to data file name.
    """
    import numba

    try:
        with open(path, "rb") as f:
            if pickle.load(f) != numba.__version__:
                return None
            stamp, overloads = pickle.loads(f.read())
    except Exception:  # noqa: BLE001 - an unreadable index is one numba would ignore too
        return None
    return stamp, overloads


def _write_index(path: Path, stamp, overloads: dict) -> None:
    """Write a numba index file as ``IndexDataCacheFile._save_index`` does."""
    import numba
    from numba.core.serialize import dumps

    with open(path, "wb") as f:
        pickle.dump(numba.__version__, f, protocol=-1)
        f.write(dumps((stamp, overloads)))


def _source_stamp(source: Path):
    """numba's stamp of a kernel module (``_SourceFileBackedLocatorMixin.get_source_stamp``),
    None when the file is gone."""
    try:
        return hashlib.sha256(source.read_bytes()).digest()
    except OSError:
        return None


def merge_caches(folders: list[Path], dst: Path, source_dir: Path) -> None:
    """Write into ``dst`` the union of the numba cache folders ``folders`` of the kernel
    modules in ``source_dir``: every compiled specialization any of them holds.

    A process caches the specializations its own runs reach (one half of the warm-up's
    cases, or rank 1 of a split grid, which alone calls a few kernels or calls them with
    other array layouts), so no one folder holds them all.  Per function, the index file
    (``module.function-line.py311.nbi``) maps each overload key to a data file
    (``module.function-line.py311.N.nbc``) by number; the union keeps each key once, from
    the first folder that has it, and numbers the data files anew.  An index that is
    stale (its source stamp is not that of the module as it is now), from another numba
    version or unreadable is left out, as numba itself would ignore it.  ``dst`` is
    replaced whole.
    """
    stamps: dict[str, object] = {}
    merged: dict[str, tuple[object, dict, list[Path]]] = {}
    for folder in folders:
        for index in sorted(folder.glob("*.nbi")) if folder.is_dir() else ():
            stem = index.name[: -len(".nbi")]
            module = stem.split(".", 1)[0]
            if module not in stamps:
                stamps[module] = _source_stamp(source_dir / f"{module}.py")
            got = _read_index(index)
            if got is None or stamps[module] is None or got[0] != stamps[module]:
                continue
            _, overloads, files = merged.setdefault(stem, (got[0], {}, []))
            for key, data_name in got[1].items():
                if key not in overloads and (folder / data_name).is_file():
                    files.append(folder / data_name)
                    overloads[key] = f"{stem}.{len(files)}.nbc"
    part = dst.with_name(f"{dst.name}.part{os.getpid()}")
    shutil.rmtree(part, ignore_errors=True)
    part.mkdir(parents=True)
    for stem, (stamp, overloads, files) in merged.items():
        for n, f in enumerate(files, 1):
            shutil.copy2(f, part / f"{stem}.{n}.nbc")
        _write_index(part / f"{stem}.nbi", stamp, overloads)
    _swap_in(part, dst)


# --- the runs ----------------------------------------------------------------------------

COARSE = ["grid.dx=10", "mca.d=10", "boundaries.absorbing_width=100"]
#: the lumped masses of the hybrid MPI tests (lamb-hybrid's file corrects both)
LUMPED = ["grid.mass=lumped", "mca.mass=lumped"]
HORIZONTAL = ["medium.x_min=-100", "medium.x_max=100", "medium.depth=400", "medium.matching_lines=[-200.0]",
              "grid.dx=10", "mca.d=10", "receivers=[]", "boundaries.absorbing_width=60"]

#: name: (case, overrides, duration in s), a few steps each; every one writes receivers
#: and a snapshot.  ``grid-case-MASS``: the grid of ``tests/mpi/grid_parallel_case.py``.
RUNS = {
    "hybrid-split": ("lamb-hybrid", [*COARSE, *LUMPED, "layout.placement=split"], 0.02),
    "hybrid-corrected": ("lamb-hybrid", [*COARSE, "layout.placement=shared"], 0.02),
    "hybrid-substeps": ("lamb-hybrid", [*COARSE, *LUMPED, "mca.d=5", "boundaries.absorbing_width=60"], 0.01),
    "hybrid-hex": ("lamb-hybrid", [*COARSE, *LUMPED, "mca.packing=hex"], 0.02),
    "horizontal-shared": ("plane-p-grid-to-mca-horizontal", [*HORIZONTAL, "layout.placement=shared"], 0.02),
    "horizontal-split": ("plane-p-grid-to-mca-horizontal", [*HORIZONTAL, "layout.placement=split", "mca.d=5"], 0.02),
    "fracture": ("fracture-notched-plate", [], 0.005),
    "grid": ("lamb-grid", [], 0.005),
    "grid-small-single": ("lamb-grid", ["grid.kinematics=small", "grid.precision=single"], 0.005),
}
GRID_CASE = ["lumped", "corrected", "lumped-small", "corrected-small", "lumped-small-single",
             "corrected-small-single"]
RUNS.update({f"grid-case-{mass}": ("grid_parallel_case", [mass], None) for mass in GRID_CASE})

#: the 1-rank runs of rank 0 and of rank 1, balanced by the CPU seconds each run compiles
#: after those before it (``--times``, fresh cache, tests/README.md)
SERIAL = (["hybrid-split", "grid", "hybrid-substeps", "horizontal-shared", "horizontal-split", "hybrid-hex",
           "fracture", "hybrid-corrected", "grid-case-lumped", "grid-case-corrected", "grid-case-corrected-small"],
          ["grid-small-single", "grid-case-lumped-small", "grid-case-lumped-small-single",
           "grid-case-corrected-small-single"])
#: the 2-rank runs, after the union of both halves: the one in which a rank still compiles
#: something (``--times``: the flush-to-zero kernels; the others compile nothing on 2 ranks)
SPLIT = ["hybrid-split"]


def _run(name: str, comm, out_dir: Path) -> None:
    """One warm-up run on ``comm``: a built-in case through ``parmca`` (the command line
    on several ranks, which picks the rank's cache folder as a test's run does) or the
    grid of ``tests/mpi/grid_parallel_case.py``."""
    case, overrides, duration = RUNS[name]
    if case == "grid_parallel_case":
        sys.path.insert(0, str(REPO))
        from tests.mpi import grid_parallel_case

        if comm.size == 1:
            grid_parallel_case.warm_up(comm, grid_parallel_case.spec_for(*overrides))
        else:
            grid_parallel_case.main(out_dir / f"{name}.npz", *overrides)
        return
    overrides = [*overrides, f"time.duration={duration}", "output.snapshot_interval=0.005"]
    if comm.size == 1:
        from parmca.run import run_case

        # one rank holds every region whatever the placement ('split' refuses one rank)
        overrides = [o for o in overrides if not o.startswith("layout.placement=")]
        run_case(case, overrides, comm, out=out_dir / f"{name}-serial", force=True)
    else:
        from parmca.cli import main

        main(["run", case, *[a for o in overrides for a in ("--set", o)], "--out", str(out_dir / name), "--force"])


def warm(out_dir: Path, times: bool = False) -> None:
    """Steps 1 and 2 of the module docstring on this job's 2 ranks."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    rank = comm.rank
    base = os.environ["NUMBA_CACHE_DIR"]
    own = Path(base) / f"rank{rank}"
    # before the first kernel module is imported: numba fixes a kernel's cache folder then
    os.environ["NUMBA_CACHE_DIR"] = str(own)

    def timed(name, comm):
        entries = len(list(own.glob("*/*.nbc")))
        cpu = time.process_time()
        _run(name, comm, out_dir)
        if times:
            print(f"[numba_warm] rank {rank} {'serial' if comm.size == 1 else 'split '} {name:34s} "
                  f"{time.process_time() - cpu:6.1f} CPU s {len(list(own.glob('*/*.nbc'))) - entries:4d} new",
                  flush=True)

    for name in SERIAL[rank]:
        timed(name, MPI.COMM_SELF)
    comm.Barrier()
    if rank == 0:
        for src, name in kernel_cache_folders().items():
            merged = Path(base) / f"merged-{os.getpid()}" / name
            merge_caches([Path(base) / f"rank{r}" / name for r in range(comm.size)], merged, src)
            for r in range(comm.size):
                replace_cache_folder(merged, Path(base) / f"rank{r}" / name)
        shutil.rmtree(Path(base) / f"merged-{os.getpid()}", ignore_errors=True)
    comm.Barrier()
    for name in SPLIT:
        # parmca's main() appends rankR to NUMBA_CACHE_DIR
        os.environ["NUMBA_CACHE_DIR"] = base
        timed(name, comm)
        comm.Barrier()


if __name__ == "__main__":
    warm(Path(sys.argv[1]), times="--times" in sys.argv[2:])
