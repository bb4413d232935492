"""The Slurm job script under a real Slurm: a one-node slurmctld + slurmd started by the test.

Off by default. ``PARMCA_TEST_SLURM=1 python -m pytest tests/mpi/test_jobs_slurm.py`` runs it;
it needs root (slurmd launches the tasks), Debian's ``slurm-wlm`` (``apt-get install -y
slurm-wlm``: slurmctld, slurmd, sbatch, srun with PMIx) and about 10 minutes. The test writes
its own ``slurm.conf`` (no munge: ``auth/none``, free ports, state in the test's temporary
folder), starts both daemons in the foreground as its own children and stops them at the end,
whatever happens.

The job is submitted as the issue 15 report did: ``sbatch --time=3:00 --signal=B:USR1@60``, a
limit under the script's own 300 s offset. It must checkpoint before each limit, resubmit itself
with the offset it was given (not the script's 300 s, which would signal each resubmission at
once until PARMCA_RESUBMIT_MAX), finish, and give the receiver traces and snapshots of one
uninterrupted ``mpirun -n 2`` run bit for bit.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from tests.conftest import REPO

pytestmark = pytest.mark.skipif(os.environ.get("PARMCA_TEST_SLURM") != "1",
                                reason="a real Slurm run: set PARMCA_TEST_SLURM=1 (root, apt-get install slurm-wlm)")

#: about 3 minutes on 2 ranks of the shared 2-core test machine (10 steps/s): two or three 3-minute jobs
CASE = ["lamb-grid", "time.duration=1.5", "grid.dx=5"]
LIMIT, LEAD = "3:00", 60
#: the whole test, daemons included, ends within this
DEADLINE_S = 1200


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _slurm_conf(root: Path, host: str) -> Path:
    for d in ("state", "spool", "log"):
        (root / d).mkdir(parents=True, exist_ok=True)
    conf = root / "slurm.conf"
    conf.write_text(f"""\
ClusterName=parmcatest
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={_free_port()}
SlurmdPort={_free_port()}
SlurmUser=root
SlurmdUser=root
AuthType=auth/none
CredType=cred/none
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldLogFile={root}/log/slurmctld.log
SlurmdLogFile={root}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=pmix
ReturnToService=2
NodeName={host} NodeAddr=127.0.0.1 CPUs={os.cpu_count()} State=UNKNOWN
PartitionName=test Nodes={host} Default=YES MaxTime=INFINITE State=UP
""")
    return conf


@pytest.fixture
def slurm(tmp_path):
    """A running one-node Slurm; yields the environment its clients need."""
    missing = [b for b in ("slurmctld", "slurmd", "sbatch", "squeue", "srun", "scancel") if not shutil.which(b)]
    assert not missing, f"PARMCA_TEST_SLURM=1 but {missing} not found: apt-get install -y slurm-wlm"
    assert os.geteuid() == 0, "PARMCA_TEST_SLURM=1 needs root (slurmd runs the tasks as their user)"
    host = socket.gethostname().split(".")[0]
    conf = _slurm_conf(tmp_path / "slurm", host)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SLURM_", "SBATCH_", "PARMCA_", "OMPI_MCA_io"))}
    env["SLURM_CONF"] = str(conf)
    daemons = [subprocess.Popen(["slurmctld", "-D", "-i", "-f", str(conf)], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.STDOUT)]
    time.sleep(1)
    daemons.append(subprocess.Popen(["slurmd", "-D", "-f", str(conf), "-N", host], env=env,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT))
    try:
        t0 = time.time()
        while True:
            state = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True).stdout
            if state.strip() == "idle":
                break
            assert all(d.poll() is None for d in daemons), (tmp_path / "slurm" / "log" / "slurmctld.log").read_text()
            assert time.time() - t0 < 60, f"the Slurm node never became idle: {state!r}"
            time.sleep(1)
        yield env
    finally:
        subprocess.run(["scancel", "--full", "--user=root"], env=env, capture_output=True, timeout=30)
        for d in reversed(daemons):
            d.send_signal(signal.SIGTERM)
            try:
                d.wait(timeout=30)
            except subprocess.TimeoutExpired:
                d.kill()
                d.wait()


def _datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        assert f.attrs["finished"], f.attrs["status"]
        f.visititems(lambda name, obj: out.__setitem__(name, obj[...]) if isinstance(obj, h5py.Dataset) else None)
        restarts = int(f.attrs.get("restarts", 0))
    return out, restarts


def test_slurm_job_with_a_short_limit_resubmits_itself_and_matches_one_plain_run(slurm, tmp_path):
    parmca = Path(sys.executable).parent / "parmca"
    out, work, numba = tmp_path / "out", tmp_path / "jobs", tmp_path / "numba"
    work.mkdir()
    # The reference first: it also fills the numba cache the jobs use (the same folders,
    # NUMBA_CACHE_DIR/rankR), so that no job spends its minutes compiling.
    ref = tmp_path / "ref"
    overrides = [w for item in CASE[1:] for w in ("--set", item)]
    plain = subprocess.run(["mpirun", "--oversubscribe", "-n", "2", str(parmca), "run", CASE[0], *overrides,
                            "--out", str(ref)], cwd=tmp_path, capture_output=True, text=True, timeout=900,
                           env=dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                                    NUMBA_CACHE_DIR=str(numba)))
    assert plain.returncode == 0, plain.stdout + plain.stderr
    exports = ",".join(["ALL", f"PARMCA_ROOT={REPO}", f"PARMCA_BIN={parmca}", f"PARMCA_CASE={CASE[0]}",
                        f"PARMCA_OUT={out}", "PARMCA_SET=" + " ".join(CASE[1:]), "PARMCA_RESUBMIT_MAX=6",
                        # the jobs run one after the other, so they can share one numba cache
                        f"PARMCA_NUMBA_CACHE={numba}"])
    t0 = time.time()
    sub = subprocess.run(["sbatch", "--ntasks=2", "--cpus-per-task=1", f"--time={LIMIT}", f"--signal=B:USR1@{LEAD}",
                          f"--export={exports}", str(REPO / "jobs" / "slurm" / "parmca.sbatch")],
                         cwd=work, env=slurm, capture_output=True, text=True, timeout=60)
    assert sub.returncode == 0, sub.stderr

    def logs():
        """The job logs in submission order."""
        files = sorted(work.glob("parmca-*.out"), key=lambda p: int(re.sub(r"\D", "", p.name)))
        return {p.name: p.read_text(errors="replace") for p in files}

    while True:
        queued = subprocess.run(["squeue", "-h", "-t", "PENDING,RUNNING,COMPLETING,CONFIGURING", "-o", "%i"],
                                env=slurm, capture_output=True, text=True).stdout.split()
        if not queued:
            break
        assert time.time() - t0 < DEADLINE_S, "the jobs did not finish in time:\n" + "\n".join(logs().values())
        time.sleep(5)
    jobs = logs()
    text = "\n".join(f"--- {k}\n{v}" for k, v in jobs.items())
    assert len(jobs) >= 2, "the run finished without a checkpoint and resubmission: make CASE longer\n" + text
    assert f"[parmca-job] finished: {out}/parmca.h5" in text, text
    assert "already resubmitted" not in text, text
    # only the first job cannot know its --signal; the resubmissions are told it
    assert not any("warning: the time limit" in t for t in list(jobs.values())[1:]), text
    # every resubmission carries the offset the first job was given (to Slurm's resolution)
    leads = [int(m) for m in re.findall(r"resubmitting: sbatch .*--signal=B:USR1@(\d+)", text)]
    assert len(leads) == len(jobs) - 1 and len(set(leads)) == 1, text
    assert LEAD <= leads[0] <= LEAD + 60, text
    got, restarts = _datasets(out / "parmca.h5")
    assert restarts == len(jobs) - 1

    want, _ = _datasets(ref / "parmca.h5")
    assert got.keys() == want.keys()
    for k in want:
        assert np.array_equal(got[k], want[k]), f"{k} differs between the resubmitted Slurm jobs and one mpirun run"
