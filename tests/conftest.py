"""Shared test configuration: MPI launch helper and environment for child processes."""
from __future__ import annotations

import getpass
import os
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import pytest

from tests.numba_warm import kernel_cache_folders, merge_caches, newest, replace_cache_folder

REPO = Path(__file__).resolve().parent.parent

# mpirun as root needs both switches; child ranks must not start thread pools.
os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
os.environ.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
# The two pytest-xdist workers each start MPI jobs on the same 2 cores; Open MPI yields
# only when it sees more ranks than cores in its own job, so a rank of a 2-rank job
# waiting for its partner would spin through the time slice the other job's ranks need.
# Measured (AMD EPYC, two 2-rank lamb-hybrid runs side by side, 2026-12-18): 11-16 CPU s
# per job spinning, 6-7 yielding; on an otherwise idle machine 54 s wall against 12.
os.environ.setdefault("OMPI_MCA_mpi_yield_when_idle", "1")



# --- who gets the cores: the MPI jobs first ---------------------------------------------
# The two workers share the 2 cores. A rank of an MPI job that loses its core to the other
# worker's in-process test leaves its partners waiting (yielding or spinning) for it, and
# a job that needs 24 CPU s alone took 99-107 in the suite (tests/README.md, "The budget").
# So a worker runs its own work at ``SCHED_IDLE`` (sched(7): it gets a core only when no
# ordinary process wants it) and starts its MPI jobs at the ordinary policy
# (:func:`normal_priority` as ``preexec_fn``): a job's ranks take the cores they need and
# the in-process tests fill what is left, as a 1-rank job leaves one core free.  Going back
# from ``SCHED_IDLE`` needs root or an ``RLIMIT_NICE`` of 20 or more; without either
# everything stays at the ordinary policy, as before.


def _may_leave_idle_policy() -> bool:
    """Whether a process here can go to ``SCHED_IDLE`` and back: tried in a child, since
    root in a container may lack ``CAP_SYS_NICE``."""
    if not hasattr(os, "SCHED_IDLE"):
        return False
    probe = ("import os; os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0)); "
             "os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))")
    try:
        return subprocess.run([sys.executable, "-c", probe], capture_output=True, timeout=60).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


def normal_priority() -> None:
    """``preexec_fn`` of the processes that start MPI ranks: the ordinary policy again
    (where that fails the job keeps the worker's policy: only slower)."""
    if _IDLE_WORKER:
        try:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        except OSError:
            pass


_IDLE_WORKER = False


def pytest_configure(config):
    global _IDLE_WORKER
    if hasattr(config, "workerinput") and os.environ.get("PARMCA_TEST_IDLE", "1") != "0" \
            and _may_leave_idle_policy():
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
        _IDLE_WORKER = True


#: numba cache of the whole session: the in-process tests and the MPI case scripts use it
#: directly, ``parmca`` on several ranks a folder ``rankR`` below it (``parmca/cli.py``)
NUMBA_CACHE = Path(os.environ.get("NUMBA_CACHE_DIR")
                   or Path(tempfile.gettempdir()) / f"parmca-numba-{getpass.getuser()}")
os.environ["NUMBA_CACHE_DIR"] = str(NUMBA_CACHE)
#: the most ranks a ``parmca`` run of a test has (each rank its numba cache folder, warmed)
MAX_RANKS = 6


def child_env(extra=None) -> dict:
    """The environment of a test's child process: this one's, with the checkout first on
    ``PYTHONPATH``, so that ``python -m mpi4py SCRIPT`` (whose ``sys.path`` starts at the
    script's folder, not the working directory) imports the ``parmca`` under test
    whatever package the environment has installed."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    env.update(extra or {})
    return env


def run_mpi(nranks: int, args, timeout: float = 300, check: bool = True, env=None) -> subprocess.CompletedProcess:
    """Run ``python -m mpi4py ARGS`` on ``nranks`` ranks and return the finished process.

    ``-m mpi4py`` makes an uncaught exception on any rank abort the whole job instead
    of hanging it, so a failing MPI test fails quickly.
    """
    cmd = ["mpirun", "--oversubscribe", "-n", str(nranks), sys.executable, "-m", "mpi4py", *map(str, args)]
    full_env = child_env(env)
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=full_env, cwd=REPO,
                          preexec_fn=normal_priority)
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed with exit code {proc.returncode}\n"
                             f"--- stdout ---\n{proc.stdout[-4000:]}\n--- stderr ---\n{proc.stderr[-4000:]}")
    return proc


def run_cli_jobs(folder, runs, timeout: float = 900) -> None:
    """Make ``runs`` in ``folder``, one MPI job per rank count (tests/mpi/cli_runs.py).

    ``runs`` holds ``(name, ranks, arguments, first)``: the ``parmca run`` arguments of
    the run whose output goes to ``folder / name``; a run with ``first`` continues from the
    checkpoint of a copy of that earlier run's folder. The jobs go in the order in which
    their rank counts first appear in ``runs``, each making its runs in their order, so
    ``first`` must come before in its own job or belong to an earlier one. A job's start
    costs some 2 CPU seconds per rank and its first run the numba cache loads, more than
    most of the runs of a test.
    """
    import json

    folder = Path(folder)
    for n in dict.fromkeys(n for _, n, _, _ in runs):
        argvs = []
        for name, m, args, first in runs:
            if m != n:
                continue
            extra = []
            if first is not None:
                argvs.append(["copy", str(folder / first), str(folder / name)])
                extra = ["--restart", str(folder / name / "checkpoint.h5")]
            argvs.append(["run", *map(str, args), "--out", str(folder / name), *extra])
        (folder / f"runs-{n}.json").write_text(json.dumps(argvs))
        run_mpi(n, ["tests/mpi/cli_runs.py", folder / f"runs-{n}.json"], timeout=timeout)


def read_finished_run(path) -> dict:
    """Receiver traces, source forces and every snapshot field (``grid/vx``, ``mca/x``,
    ...) of a finished ``parmca.h5``, for comparing runs on different rank counts."""
    import h5py

    with h5py.File(path, "r") as f:
        assert f.attrs["finished"]
        data = {"receivers": f["receivers/velocity"][...], "force": f["sources/force"][...]}
        for region in ("grid", "mca"):
            if f"snapshots/{region}" in f:
                for name, d in f[f"snapshots/{region}"].items():
                    data[f"{region}/{name}"] = d[...]
    return data


def warm_numba_cache() -> None:
    """Compile the kernels once (``tests/numba_warm.py`` on 2 ranks, each compiling half
    of them alone first) and hand the union of both ranks' caches
    (:func:`tests.numba_warm.merge_caches`) to the session's folder and every rank folder,
    so that no test process compiles what another one already did.

    On a fresh clone this replaces the compilation of every kernel family in each rank
    folder and in each serial process (some 80 CPU seconds each) by one.  It is skipped
    when every folder is already newer than the sources it caches.
    """
    try:
        folders = kernel_cache_folders()
    except (ImportError, AttributeError) as exc:  # numba moved its cache naming: only slower
        warnings.warn(f"numba cache not warmed: {exc}", stacklevel=1)
        return
    caches = [NUMBA_CACHE] + [NUMBA_CACHE / f"rank{r}" for r in range(MAX_RANKS)]
    if all(newest(c / name) >= newest(src, "*.py") for src, name in folders.items() for c in caches):
        return
    with tempfile.TemporaryDirectory(prefix="parmca-warm-") as out:
        try:
            run_mpi(2, ["tests/numba_warm.py", out], timeout=1800)
        except (AssertionError, subprocess.TimeoutExpired, OSError) as exc:
            # only slower: each test process compiles what it needs, and a broken case
            # fails the tests that run it, with their own message
            warnings.warn(f"numba cache not warmed: {str(exc)[-2000:]}", stacklevel=1)
            return
    for src, name in folders.items():
        merged = NUMBA_CACHE / f"merged-{os.getpid()}" / name
        merge_caches([caches[1] / name, caches[2] / name], merged, src)
        for dst in caches:
            dst.mkdir(parents=True, exist_ok=True)
            replace_cache_folder(merged, dst / name)
    shutil.rmtree(NUMBA_CACHE / f"merged-{os.getpid()}", ignore_errors=True)


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session):
    # once, in the controlling process (pytest-xdist workers carry ``workerinput``),
    # before any worker starts
    if hasattr(session.config, "workerinput") or os.environ.get("PARMCA_NUMBA_WARM", "1") == "0":
        return
    if session.config.option.collectonly:
        return
    warm_numba_cache()


#: The test modules with the most CPU seconds, heaviest first (the per-module table of
#: ``--cpu-durations=0``, AMD EPYC, 2026-12-18; tests/README.md, "Durations"). pytest-xdist's
#: ``loadscope`` hands whole modules to the workers in collection order (``./dev.sh test``
#: passes ``--no-loadscope-reorder``, which would otherwise order them by their number of
#: tests), so the longest go first and the many short ones fill the end: neither worker is
#: left running one long module alone while the other idles.  A module not listed keeps
#: its place after these, the unit tests last.
HEAVY_FIRST = (
    "tests/physics/test_coupling_lamb.py", "tests/physics/test_coupling_plane.py", "tests/mpi/test_grid_blocks.py",
    "tests/mpi/test_restart.py", "tests/physics/test_coupling_horizontal.py",
    "tests/physics/test_mca_dispersion_mass.py", "tests/mpi/test_mca_blocks.py", "tests/mpi/test_hybrid_parallel.py",
    "tests/mpi/test_cli_run.py", "tests/mpi/test_zone_parallel.py", "tests/physics/test_mca_lamb.py",
    "tests/physics/test_coupling_zone.py", "tests/physics/test_coupling_conservation.py",
    "tests/mpi/test_mca_parallel.py", "tests/physics/test_grid_lamb.py", "tests/physics/test_grid_energy.py",
    "tests/physics/test_grid_smallstrain.py", "tests/mpi/test_grid_parallel.py",
)


def pytest_collection_modifyitems(session, config, items):
    place = {name: k for k, name in enumerate(HEAVY_FIRST)}
    rest = len(HEAVY_FIRST)

    def order(item):
        module = item.nodeid.split("::")[0]
        return place.get(module, rest + module.startswith("tests/unit/"))

    items.sort(key=order)  # stable: the collection order within a module and among the rest


@pytest.fixture
def mpi():
    """The :func:`run_mpi` launcher as a fixture."""
    return run_mpi


# --- CPU time per test ---------------------------------------------------------------
# Wall times on a shared 2-core VM measure the neighbours as much as the tests; the CPU
# seconds of the test process and of the children it waited for (mpirun and its ranks)
# do not, and on an idle machine the wall time of the suite follows from them.


def pytest_addoption(parser):
    parser.addoption("--cpu-durations", type=int, default=None, metavar="N",
                     help="list the N tests with the most CPU seconds (own process and waited-for "
                          "children, e.g. the MPI ranks) next to their wall seconds; 0 lists all")


def _cpu_seconds() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _timed(item, when):
    start = _cpu_seconds()
    yield
    item.__dict__.setdefault("_parmca_cpu", {})[when] = _cpu_seconds() - start


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    yield from _timed(item, "setup")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    yield from _timed(item, "call")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item):
    yield from _timed(item, "teardown")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    # an attribute of the report travels from pytest-xdist workers to the controller
    outcome.get_result().parmca_cpu_s = item.__dict__.get("_parmca_cpu", {}).get(call.when, 0.0)


def pytest_terminal_summary(terminalreporter, config):
    n = config.getoption("--cpu-durations")
    if n is None:
        return
    wall, cpu, workers, modules = {}, {}, {}, {}
    for reports in terminalreporter.stats.values():
        for rep in reports:
            if hasattr(rep, "parmca_cpu_s"):
                wall[rep.nodeid] = wall.get(rep.nodeid, 0.0) + rep.duration
                cpu[rep.nodeid] = cpu.get(rep.nodeid, 0.0) + rep.parmca_cpu_s
                mod = rep.nodeid.split("::")[0]
                modules[mod] = modules.get(mod, 0.0) + rep.parmca_cpu_s
                node = getattr(rep, "node", None)  # pytest-xdist: the worker that ran it
                if node is not None:
                    workers.setdefault(node.gateway.id, set()).add(rep.nodeid)
    rows = sorted(cpu, key=cpu.get, reverse=True)
    tr = terminalreporter
    tr.write_sep("=", f"CPU seconds per test (setup + call + teardown), total {sum(cpu.values()):.0f} s "
                      f"CPU, {sum(wall.values()):.0f} s wall")
    for nodeid in rows[:n] if n else rows:
        tr.write_line(f"{cpu[nodeid]:9.2f} cpu {wall[nodeid]:9.2f} wall  {nodeid}")
    if workers:
        # a worker that ends long before the other shows an unbalanced schedule
        # (HEAVY_FIRST): its idle tail is wall time of the suite spent on one core
        tr.write_line("per worker: " + ", ".join(
            f"{w} {len(workers[w])} tests {sum(wall[i] for i in workers[w]):.0f} s wall "
            f"{sum(cpu[i] for i in workers[w]):.0f} s CPU" for w in sorted(workers)))
    if modules and n == 0:
        tr.write_sep("-", "CPU seconds per module (the order of HEAVY_FIRST in tests/conftest.py)")
        for mod in sorted(modules, key=modules.get, reverse=True):
            tr.write_line(f"{modules[mod]:9.2f} cpu  {mod}")
