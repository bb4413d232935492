"""Job scripts: directive syntax, shell syntax, one parmca command line for every launcher,
pre-timeout checkpoint forwarding and resubmission (with fake schedulers), scaling table."""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
JOBS = REPO / "jobs"
SCRIPTS = {"local": JOBS / "local" / "run.sh", "slurm": JOBS / "slurm" / "parmca.sbatch",
           "pbs": JOBS / "pbs" / "parmca.pbs", "scaling": JOBS / "slurm" / "scaling.sbatch"}
ALL_SHELL = sorted([JOBS / "common.sh", *SCRIPTS.values()])

# sbatch(1): "#SBATCH --long-option[=value]" or "#SBATCH -x [value]"
SBATCH_RE = re.compile(r"^#SBATCH (--[a-z][a-z-]*(=\S+)?|-[A-Za-z]( \S+)?)$")
SBATCH_OPTIONS = {"job-name", "ntasks", "cpus-per-task", "time", "signal", "output", "error", "open-mode", "array",
                  "exclusive", "nodes", "ntasks-per-node", "partition", "account", "mem", "mem-per-cpu", "qos",
                  "constraint", "mail-type", "mail-user"}
SLURM_VALUES = {"time": r"(\d+-)?\d+:\d{2}:\d{2}", "signal": r"(B:|R:|RB:)?[A-Z0-9]+(@\d+)?",
                "ntasks": r"\d+", "cpus-per-task": r"\d+", "array": r"\d+(-\d+)?(:\d+)?(%\d+)?(,\d+(-\d+)?)*",
                "open-mode": r"append|truncate"}
# qsub(1B), PBS Professional: "#PBS -X [value]"
PBS_RE = re.compile(r"^#PBS -[A-Za-z]( \S+)?$")
PBS_OPTIONS = {"N", "l", "j", "o", "e", "q", "A", "m", "M", "r", "V", "W", "J", "k", "S"}
PBS_RESOURCE = re.compile(r"^(select=\d+(:[a-z_]+=[\w.]+)*|walltime=\d+:\d{2}:\d{2}|place=[\w:]+)$")


def directives(path, prefix):
    lines = path.read_text().splitlines()
    out, seen_command = [], False
    for n, line in enumerate(lines[1:], start=2):
        if line.startswith(prefix):
            assert not seen_command, f"{path.name}:{n}: {prefix} after the first command is ignored by the scheduler"
            out.append(line)
        elif line.strip() and not line.startswith("#"):
            seen_command = True
    return out


@pytest.mark.parametrize("name", ["slurm", "scaling"])
def test_sbatch_directives_are_well_formed(name):
    found = directives(SCRIPTS[name], "#SBATCH")
    assert found
    for line in found:
        assert SBATCH_RE.match(line), line
        opt = line.split()[1]
        if opt.startswith("--"):
            key, _, value = opt[2:].partition("=")
            assert key in SBATCH_OPTIONS, f"unknown sbatch option {key}"
            if key in SLURM_VALUES:
                assert re.fullmatch(SLURM_VALUES[key], value), line
    text = SCRIPTS[name].read_text()
    if name == "slurm":
        assert "#SBATCH --signal=B:USR1@300" in text
    else:
        assert re.search(r"^#SBATCH --array=", text, re.M)


def test_pbs_directives_are_well_formed():
    found = directives(SCRIPTS["pbs"], "#PBS")
    assert found
    for line in found:
        assert PBS_RE.match(line), line
        opt = line.split()[1][1:]
        assert opt in PBS_OPTIONS, f"unknown qsub option -{opt}"
        if opt == "l":
            assert PBS_RESOURCE.match(line.split()[2]), line


@pytest.mark.parametrize("path", ALL_SHELL, ids=lambda p: p.name)
def test_bash_syntax(path):
    proc = subprocess.run(["bash", "-n", str(path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def _env(tmp_path, **extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SLURM_", "PBS_", "PARMCA_", "OMPI_MCA_io"))}
    env.update(PARMCA_CASE="lamb-grid", PARMCA_OUT=str(tmp_path / "out"),
               PARMCA_SET="time.duration=0.01 grid.dx=10", PARMCA_ROOT=str(REPO), TMPDIR=str(tmp_path))
    env.update(extra)
    return env


def _dry(script, tmp_path, args=(), **extra):
    env = _env(tmp_path, PARMCA_DRY_RUN="1", **extra)
    proc = subprocess.run(["bash", str(script), *args], capture_output=True, text=True, env=env, cwd=tmp_path,
                          timeout=30)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = dict(line.split(": ", 1) for line in proc.stdout.splitlines() if line.startswith("parmca-"))
    return lines


def test_every_scheduler_runs_the_local_command_line(tmp_path):
    nodefile = tmp_path / "nodes"
    nodefile.write_text("n1\n" * 4)
    local = _dry(SCRIPTS["local"], tmp_path, ["-n", "4", "-t", "2"])
    slurm = _dry(SCRIPTS["slurm"], tmp_path, SLURM_NTASKS="4", SLURM_CPUS_PER_TASK="2", SLURM_JOB_ID="11",
                 SLURM_SUBMIT_DIR=str(tmp_path))
    pbs = _dry(SCRIPTS["pbs"], tmp_path, PBS_NODEFILE=str(nodefile), OMP_NUM_THREADS="2", PBS_JOBID="12.srv",
               PBS_O_WORKDIR=str(tmp_path))
    cmd = local["parmca-command"]
    assert slurm["parmca-command"] == pbs["parmca-command"] == cmd
    assert cmd.endswith(f"run lamb-grid --out {tmp_path / 'out'} --set time.duration=0.01 --set grid.dx=10")
    # launchers: ranks, threads and binding
    assert local["parmca-launcher"].startswith("mpirun -n 4")
    assert "--bind-to" in local["parmca-launcher"] and "-x NUMBA_NUM_THREADS" in local["parmca-launcher"]
    assert slurm["parmca-launcher"].startswith("srun --ntasks=4 --cpus-per-task=2 --cpu-bind=cores")
    assert pbs["parmca-launcher"].startswith("mpirun -n 4 --map-by slot:pe=2 --bind-to core")
    for d in (local, slurm, pbs):
        assert "NUMBA_NUM_THREADS=2 " in d["parmca-env"]
        assert "OMPI_MCA_io= " not in d["parmca-env"] or d["parmca-env"].endswith("OMPI_MCA_io=")
    # one numba cache per job
    caches = {d["parmca-env"].split("NUMBA_CACHE_DIR=")[1].split()[0] for d in (local, slurm, pbs)}
    assert len(caches) == 3


def test_scaling_array_runs_the_same_command_with_its_rank_count(tmp_path):
    d = _dry(SCRIPTS["scaling"], tmp_path, SLURM_NTASKS="16", SLURM_ARRAY_TASK_ID="2", SLURM_ARRAY_JOB_ID="77",
             SLURM_JOB_ID="78", SLURM_SUBMIT_DIR=str(tmp_path), PARMCA_OUT="")
    assert d["parmca-launcher"].startswith("srun --ntasks=4 ")
    assert d["parmca-command"].endswith("run lamb-grid --out runs/scaling-77/n004 --set time.duration=0.01 "
                                        "--set grid.dx=10 --force")


def test_scaling_array_cuts_the_grid_into_blocks(tmp_path):
    """PARMCA_SCALING_BLOCKS: one PXxPZ per rank count, or auto ([0, 0]); a shape that
    does not multiply to the element's ranks, or a list of the wrong length, stops the
    element with an error naming the variable. PARMCA_SCALING_BENCH=1 adds parmca bench
    scaling on the same ranks and overrides."""
    common = dict(SLURM_NTASKS="16", SLURM_ARRAY_TASK_ID="2", SLURM_ARRAY_JOB_ID="77", SLURM_JOB_ID="78",
                  SLURM_SUBMIT_DIR=str(tmp_path), PARMCA_OUT="")
    d = _dry(SCRIPTS["scaling"], tmp_path, PARMCA_SCALING_BLOCKS="1x1 2x1 2x2 4x2 4x4", PARMCA_SCALING_BENCH="1",
             **common)
    # (printed with printf %q: the brackets and the comma escaped)
    assert d["parmca-command"].endswith(r"--set grid.dx=10 --set layout.grid_blocks=\[2\,2\] --force")
    assert d["parmca-bench"].startswith("srun --ntasks=4 ")
    assert d["parmca-bench"].endswith("bench scaling --case lamb-grid --set time.duration=0.01 --set grid.dx=10 "
                                      r"--set layout.grid_blocks=\[2\,2\]")
    d = _dry(SCRIPTS["scaling"], tmp_path, PARMCA_SCALING_BLOCKS="auto", **common)
    assert d["parmca-command"].endswith(r"--set layout.grid_blocks=\[0\,0\] --force") and "parmca-bench" not in d
    assert "layout.grid_blocks" not in _dry(SCRIPTS["scaling"], tmp_path, **common)["parmca-command"]
    for shapes, message in (("1x1 2x1 3x1 4x2 4x4", "'3x1' for 4 ranks"), ("1x1 2x1", "has 2 shapes for the 5"),
                            ("1x1 2x1 2,2 4x2 4x4", "'2,2' for 4 ranks")):
        env = _env(tmp_path, PARMCA_DRY_RUN="1", PARMCA_SCALING_BLOCKS=shapes, **common)
        proc = subprocess.run(["bash", str(SCRIPTS["scaling"])], capture_output=True, text=True, env=env,
                              cwd=tmp_path, timeout=30)
        assert proc.returncode == 2 and "PARMCA_SCALING_BLOCKS" in proc.stdout and message in proc.stdout, \
            proc.stdout


def test_romio_switch_and_restart(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "checkpoint.h5").write_bytes(b"")
    d = _dry(SCRIPTS["local"], tmp_path, ["-n", "1"], PARMCA_MPIIO="romio321", PARMCA_RESTART="auto")
    assert "OMPI_MCA_io=romio321" in d["parmca-env"] and "-x OMPI_MCA_io" in d["parmca-launcher"]
    assert d["parmca-command"].endswith(f"--restart {tmp_path / 'out' / 'checkpoint.h5'}")
    env = _env(tmp_path, PARMCA_DRY_RUN="1", PARMCA_MPIIO="bogus")
    proc = subprocess.run(["bash", str(SCRIPTS["local"])], capture_output=True, text=True, env=env, timeout=30)
    assert proc.returncode == 2 and "PARMCA_MPIIO must be" in proc.stdout


FAKE_PARMCA = """#!/bin/bash
# fake parmca: records its arguments, waits for USR1, then 'checkpoints' and exits 3
out=""; prev=""
for a in "$@"; do [ "$prev" = --out ] && out="$a"; prev="$a"; done
echo "$*" >> "$FAKE_LOG/parmca-args"
trap 'mkdir -p "$out"; touch "$out/checkpoint.h5"; echo usr1 >> "$FAKE_LOG/parmca-signal"; exit 3' USR1
touch "$FAKE_LOG/started"
for i in $(seq 200); do sleep 0.05; done
exit 0
"""
FAKE_LAUNCHER = """#!/bin/bash
# fake srun/mpirun: drop launcher options, run the rest (from the parmca binary on)
echo "$(basename "$0") $*" >> "$FAKE_LOG/launcher"
while [ $# -gt 0 ] && [ "$1" != "$PARMCA_BIN" ]; do shift; done
"$@" &
child=$!
trap 'kill -USR1 $child' USR1
wait $child; rc=$?
[ $rc -gt 128 ] && { wait $child; rc=$?; }
exit $rc
"""
FAKE_SQUEUE = """#!/bin/bash
# fake squeue -h -j ID -o %l (time limit) | %e (end time): FAKE_LIMIT, now + FAKE_LEFT seconds
case "$*" in
    *%e*) date -d "@$(( $(date +%s) + ${FAKE_LEFT:-7200} ))" +%Y-%m-%dT%H:%M:%S ;;
    *) echo "${FAKE_LIMIT:-02:00:00}" ;;
esac
"""
FAKE_SUBMIT = """#!/bin/bash
printf '%s\\n' "$@" > "$FAKE_LOG/$(basename "$0")-args"
"""


def _fakes(tmp_path):
    bin_dir = tmp_path / "bin"
    log = tmp_path / "log"
    bin_dir.mkdir(parents=True)
    log.mkdir()
    for name, text in (("parmca", FAKE_PARMCA), ("srun", FAKE_LAUNCHER), ("mpirun", FAKE_LAUNCHER),
                       ("sbatch", FAKE_SUBMIT), ("qsub", FAKE_SUBMIT), ("squeue", FAKE_SQUEUE),
                       ("qstat", "#!/bin/bash\necho '    Resource_List.walltime = 00:00:03'\n"
                                 "echo '    Resource_List.select = 1:ncpus=2:mpiprocs=2'\n")):
        p = bin_dir / name
        p.write_text(text)
        p.chmod(0o755)
    return bin_dir, log


def _wait_for(path, timeout=10.0):
    t0 = time.time()
    while not path.exists():
        assert time.time() - t0 < timeout, f"{path} never appeared"
        time.sleep(0.05)


def test_slurm_pre_timeout_signal_checkpoints_and_resubmits(tmp_path):
    bin_dir, log = _fakes(tmp_path)
    env = _env(tmp_path, PATH=f"{bin_dir}:{os.environ['PATH']}", PARMCA_BIN=str(bin_dir / "parmca"),
               FAKE_LOG=str(log), SLURM_NTASKS="2", SLURM_CPUS_PER_TASK="1", SLURM_JOB_ID="5",
               SLURM_SUBMIT_DIR=str(tmp_path))
    proc = subprocess.Popen(["bash", str(SCRIPTS["slurm"])], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env, cwd=tmp_path)
    _wait_for(log / "started")
    os.kill(proc.pid, signal.SIGUSR1)  # what --signal=B:USR1@300 does
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out
    assert (log / "parmca-signal").read_text().strip() == "usr1"
    args = (log / "sbatch-args").read_text().splitlines()
    assert args[-1] == str(SCRIPTS["slurm"])
    exports = [a for a in args if a.startswith("--export=")][0]
    assert f"PARMCA_RESTART={tmp_path / 'out' / 'checkpoint.h5'}" in exports
    assert "PARMCA_RESUBMIT_COUNT=1" in exports and "--ntasks=2" in args and "--time=02:00:00" in args


def _slurm_signalled(tmp_path, **extra):
    """The Slurm script under fakes, sent USR1 once parmca runs: (output, sbatch arguments)."""
    bin_dir, log = _fakes(tmp_path)
    env = _env(tmp_path, PATH=f"{bin_dir}:{os.environ['PATH']}", PARMCA_BIN=str(bin_dir / "parmca"),
               FAKE_LOG=str(log), SLURM_NTASKS="2", SLURM_CPUS_PER_TASK="1", SLURM_JOB_ID="5",
               SLURM_SUBMIT_DIR=str(tmp_path), **extra)
    proc = subprocess.Popen(["bash", str(SCRIPTS["slurm"])], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env, cwd=tmp_path)
    _wait_for(log / "started")
    os.kill(proc.pid, signal.SIGUSR1)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out
    return out, (log / "sbatch-args").read_text().splitlines()


def _lead(args):
    """The --signal offset of the resubmission and the PARMCA_SIGNAL_LEAD it exports."""
    sig = [a for a in args if a.startswith("--signal=")]
    exports = [a for a in args if a.startswith("--export=")][0].split(",")
    lead = [e.split("=", 1)[1] for e in exports if e.startswith("PARMCA_SIGNAL_LEAD=")]
    assert len(sig) == 1 and sig[0].startswith("--signal=B:USR1@") and lead, args
    return int(sig[0].rsplit("@", 1)[1]), int(lead[0])


@pytest.mark.parametrize("given, expect", [({"PARMCA_SIGNAL_LEAD": "60"}, 60), ({"SBATCH_SIGNAL": "B:USR1@45"}, 45),
                                           ({"SBATCH_SIGNAL": "USR1"}, 60)],
                         ids=["PARMCA_SIGNAL_LEAD", "SBATCH_SIGNAL", "SBATCH_SIGNAL-default"])
def test_slurm_resubmission_keeps_the_given_signal_offset(given, expect, tmp_path):
    """Without --signal the resubmitted job would get the script's 300 s (issue 15)."""
    out, args = _slurm_signalled(tmp_path, FAKE_LIMIT="4:00", FAKE_LEFT="230", **given)
    assert _lead(args) == (expect, expect)
    assert "--time=4:00" in args and "warning" not in out


def test_slurm_resubmission_keeps_a_command_line_signal_offset(tmp_path):
    """sbatch --signal=B:USR1@100 is not visible to the job: the offset is the time left when
    the signal came (Slurm's resolution is a minute, so at most a minute more than asked)."""
    out, args = _slurm_signalled(tmp_path, FAKE_LIMIT="4:00", FAKE_LEFT="100")
    sig, lead = _lead(args)
    assert sig == lead and 97 <= lead <= 100, args
    assert f"the signal came {lead} s before the time limit" in out


def test_slurm_warns_when_the_limit_is_not_longer_than_the_offset(tmp_path):
    out, args = _slurm_signalled(tmp_path, FAKE_LIMIT="1:00", FAKE_LEFT="50", PARMCA_SIGNAL_LEAD="120")
    assert "warning: the time limit (60 s) is not longer than the pre-timeout signal offset (120 s" in out
    out, _ = _slurm_signalled(tmp_path / "default", FAKE_LIMIT="4:00", FAKE_LEFT="230")
    assert "warning: the time limit (240 s) is not longer than the pre-timeout signal offset (300 s" in out


def test_pbs_own_alarm_checkpoints_and_resubmits(tmp_path):
    bin_dir, log = _fakes(tmp_path)
    env = _env(tmp_path, PATH=f"{bin_dir}:{os.environ['PATH']}", PARMCA_BIN=str(bin_dir / "parmca"),
               FAKE_LOG=str(log), PBS_JOBID="8.srv", PBS_O_WORKDIR=str(tmp_path), PARMCA_SIGNAL_LEAD="2")
    proc = subprocess.run(["bash", str(SCRIPTS["pbs"])], capture_output=True, text=True, env=env, cwd=tmp_path,
                          timeout=30)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (log / "parmca-signal").read_text().strip() == "usr1"  # walltime 3 s - lead 2 s
    args = (log / "qsub-args").read_text().splitlines()
    assert args[-1] == str(SCRIPTS["pbs"]) and "select=1:ncpus=2:mpiprocs=2" in args
    v = args[args.index("-v") + 1]
    assert f"PARMCA_RESTART={tmp_path / 'out' / 'checkpoint.h5'}" in v


def test_no_resubmission_after_the_limit(tmp_path):
    bin_dir, log = _fakes(tmp_path)
    env = _env(tmp_path, PATH=f"{bin_dir}:{os.environ['PATH']}", PARMCA_BIN=str(bin_dir / "parmca"),
               FAKE_LOG=str(log), PBS_JOBID="8.srv", PBS_O_WORKDIR=str(tmp_path), PARMCA_SIGNAL_LEAD="2",
               PARMCA_RESUBMIT_COUNT="3", PARMCA_RESUBMIT_MAX="3")
    proc = subprocess.run(["bash", str(SCRIPTS["pbs"])], capture_output=True, text=True, env=env, timeout=30)
    assert proc.returncode == 3 and not (log / "qsub-args").exists()
    assert "already resubmitted 3 times" in proc.stdout


def test_scaling_table(tmp_path):
    sys.path.insert(0, str(JOBS))
    import scaling_table

    for r, s in ((1, 100.0), (2, 52.0), (4, 30.0)):
        (tmp_path / f"n{r:03d}.log").write_text(
            f"[parmca-job] ranks={r} threads=1 case=lamb-grid out=x job=1\n"
            f"12:00:00 parmca INFO: finished 1000 steps in {s:.1f} s; timers (s): grid 1.0\n")
    (tmp_path / "broken.log").write_text("no timing here\n")
    text = scaling_table.main([str(tmp_path), "-o", str(tmp_path / "t.md")])
    rows = [r for r in text.splitlines() if r.startswith("| ") and not r.startswith("| ranks")]
    assert len(rows) == 3
    cells = [[c.strip() for c in r.strip("|").split("|")] for r in rows]
    assert [c[0] for c in cells] == ["1", "2", "4"]
    assert cells[1][6] == f"{100 / 52:.2f}" and cells[2][7] == f"{100 * 100 / 30 / 4:.0f} %"
    assert (tmp_path / "t.md").read_text() == text
    assert [c[8] for c in cells] == ["-", "-", "-"] and [c[9] for c in cells] == ["-", "-", "-"]


def test_scaling_table_reads_the_blocks_and_the_bench_figures(tmp_path):
    sys.path.insert(0, str(JOBS))
    import scaling_table

    (tmp_path / "n002.log").write_text(
        "[parmca-job] blocks=strips\n[parmca-job] ranks=2 threads=1 case=lamb-hybrid out=x job=1\n"
        "12:00:00 parmca [0/2] INFO: layout: 2 rank(s), placement shared\n"
        "      grid: 130 columns x 110 items; rank 0: columns 0-64, rank 1: columns 65-129\n"
        "12:00:09 parmca [0/2] INFO: finished 100 steps in 10.0 s; timers (s): grid 1.0\n")
    (tmp_path / "n004.log").write_text(
        "[parmca-job] blocks=[0,0]\n[parmca-job] ranks=4 threads=1 case=lamb-hybrid out=x job=1\n"
        "12:00:00 parmca [0/4] INFO: layout: 4 rank(s), placement shared\n"
        "      grid: 130 columns x 110 rows in 2 x 2 blocks (columns x rows)\n"
        "12:00:06 parmca [0/4] INFO: finished 100 steps in 6.0 s; timers (s): grid 1.0\n"
        "| rank | messages | bytes | compute | halo | coupling | waiting | receivers | other | step |\n"
        "| 3 | 5 | 2368 | 4.49 | 0.28 | 0.12 | 24.90 | 1.00 | 0.53 | 31.32 |\n"
        "| mean | 6.0 | 3520 | 4.04 | 0.28 | 0.10 | 19.78 | 1.00 | 6.93 | 32.13 |\n"
        "| max | 7.0 | 4224 | 5.57 | 0.30 | 0.16 | 25.00 | 1.00 | 17.02 | 32.56 |\n")
    rows = [r for r in scaling_table.main([str(tmp_path)]).splitlines() if r.startswith("| ") and "ranks" not in r]
    cells = [[c.strip() for c in r.strip("|").split("|")] for r in rows]
    assert [c[8] for c in cells] == ["strips", "2 x 2"]
    assert cells[1][9:11] == ["7", "4224"] and cells[0][9:11] == ["-", "-"]


def test_local_script_runs_parmca_for_real(tmp_path):
    """The local script with the installed parmca, end to end; a parmca that does not run
    is a failure here, not a reason to skip."""
    exe = shutil.which("parmca", path=str(Path(sys.executable).parent)) or shutil.which("parmca")
    assert exe is not None, f"no parmca executable next to {sys.executable} or on PATH: pip install -e ."
    # the session's numba cache (warmed by tests/numba_warm.py) instead of the script's
    # per-job default, which would compile every kernel again (~40 CPU s)
    env = _env(tmp_path, PARMCA_SET="time.duration=0.01", PARMCA_BIN=exe,
               PARMCA_NUMBA_CACHE=os.environ["NUMBA_CACHE_DIR"])
    proc = subprocess.run(["bash", str(SCRIPTS["local"]), "-n", "1", "lamb-grid"], capture_output=True, text=True,
                          env=env, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    import h5py

    with h5py.File(tmp_path / "out" / "parmca.h5", "r") as f:
        assert f.attrs["finished"]
