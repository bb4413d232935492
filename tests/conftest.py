"""Shared test configuration: MPI launch helper and environment for child processes."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent

# mpirun as root needs both switches; child ranks must not start thread pools.
os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
os.environ.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")


def run_mpi(nranks: int, args, timeout: float = 300, check: bool = True, env=None) -> subprocess.CompletedProcess:
    """Run ``python -m mpi4py ARGS`` on ``nranks`` ranks and return the finished process.

    ``-m mpi4py`` makes an uncaught exception on any rank abort the whole job instead
    of hanging it, so a failing MPI test fails quickly.
    """
    cmd = ["mpirun", "--oversubscribe", "-n", str(nranks), sys.executable, "-m", "mpi4py", *map(str, args)]
    full_env = dict(os.environ)
    if env:
        full_env.update(env)
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=full_env, cwd=REPO)
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed with exit code {proc.returncode}\n"
                             f"--- stdout ---\n{proc.stdout[-4000:]}\n--- stderr ---\n{proc.stderr[-4000:]}")
    return proc


@pytest.fixture
def mpi():
    """The :func:`run_mpi` launcher as a fixture."""
    return run_mpi
