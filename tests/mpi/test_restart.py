"""Checkpoint and restart: an interrupted run continued from its checkpoint gives bit for
bit the output of the uninterrupted run (same number of ranks), also for a fracture run
with broken pairs and migrating automata, and for a hybrid run with automaton sub-steps.

Reference: the uninterrupted run of the same case.
"""
import os
import shlex
import signal
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from parmca.output.checkpoint import EXIT_STOPPED
from tests.conftest import REPO, child_env, normal_priority, run_cli_jobs, run_mpi

#: lamb-hybrid with lumped masses (its file corrects both; the sub-step variant needs a lumped grid)
HYBRID = ["lamb-hybrid", "--set", "grid.mass=lumped", "--set", "mca.mass=lumped",
          "--set", "time.duration=0.3", "--set", "grid.dx=10", "--set", "mca.d=10",
          "--set", "boundaries.absorbing_width=100", "--set", "output.snapshot_interval=0.05"]
FRACTURE = ["fracture-notched-plate", "--set", "time.duration=0.15"]
#: automata half the pitch: the checkpoint falls between grid steps of two sub-steps each
SUBSTEPS = HYBRID + ["--set", "mca.d=5", "--set", "boundaries.absorbing_width=60"]
#: a horizontal matching line shared by every rank (automata above, grid below)
HORIZONTAL = ["plane-p-grid-to-mca-horizontal", "--set", "medium.x_min=-100", "--set", "medium.x_max=100",
              "--set", "medium.depth=400", "--set", "medium.matching_lines=[-200.0]", "--set", "grid.dx=10",
              "--set", "mca.d=10", "--set", "receivers=[]", "--set", "boundaries.absorbing_width=60",
              "--set", "time.duration=0.36",
              "--set", "output.snapshot_interval=0.05"]

#: an automata zone in the grid whose pairs break (from 0.03 s), checkpointed at step 120 of 180
ZONE = ["impact-hybrid", "--set", "grid.dx=4", "--set", "mca.d=4", "--set", "time.duration=0.12",
        "--set", "output.snapshot_interval=0.04"]
#: the same with hexagonal automata (pairs break from 0.037 s, step 57 of 184), whose
#: breaking surface-row pairs leave the stiffer membrane springs (parmca/mca/surface.py)
ZONE_HEX = ZONE + ["--set", "mca.packing=hex"]


def contents(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[...]
        f.visititems(visit)
        attrs = dict(f.attrs)
    return out, attrs


def assert_same_output(a, b, energy_rtol=0.0):
    """Every dataset equal bit for bit (NaN in the same places); the energy sums to
    ``energy_rtol`` (sums over ranks are added in another order when the rank count
    changes)."""
    da, aa = contents(a)
    db, ab = contents(b)
    assert aa["finished"] and ab["finished"]
    assert da.keys() == db.keys()
    for k in da:
        if k.startswith("diagnostics/energy/") and energy_rtol:
            np.testing.assert_allclose(db[k], da[k], rtol=energy_rtol, atol=0, err_msg=k)
        else:
            # NaN where the grid has a hole under an automata zone: the same places in both
            nan = np.issubdtype(da[k].dtype, np.floating)
            assert np.array_equal(da[k], db[k], equal_nan=nan), f"{k} differs after restart"


#: the cases whose 2-rank run is checkpointed and continued, by name
CASES = {"hybrid": HYBRID, "fracture": FRACTURE, "substeps": SUBSTEPS, "horizontal": HORIZONTAL, "zone": ZONE,
         "zone-hex": ZONE_HEX}
#: continued on 2 ranks from the last periodic checkpoint
PERIODIC = ["hybrid", "fracture", "substeps"]
#: continued on another number of ranks from the same checkpoint
OTHER_RANKS = [("hybrid", 1), ("hybrid", 3), ("fracture", 1), ("fracture", 4), ("horizontal", 3), ("zone", 1),
               ("zone-hex", 1)]


@pytest.fixture(scope="module")
def restarted(tmp_path_factory):
    """``restarted(case, n)``: the folder of the uninterrupted 2-rank run of ``case`` with a
    checkpoint every 120 steps (``n = None``), or of its copy continued on ``n`` ranks from
    the last checkpoint. Step 120 is a snapshot step of the hybrid, sub-step, horizontal
    and zone cases (every 30 or 60 steps): the restarted run writes that snapshot again
    from the restored state, before any step refreshes the regions' energies, so they must
    come from the checkpoint (on another rank count too: the automata's once, on the first
    strip). All in one job per rank count (:func:`tests.conftest.run_cli_jobs`)."""
    d = tmp_path_factory.mktemp("restart")
    runs = [(name, 2, [*case, "--set", "output.checkpoint_interval=120"], None) for name, case in CASES.items()]
    runs += [(f"{name}-2", 2, CASES[name], name) for name in PERIODIC]
    runs += [(f"{name}-{n}", n, CASES[name], name) for name, n in OTHER_RANKS]
    run_cli_jobs(d, runs, timeout=600)
    return lambda case, n=None: d / (case if n is None else f"{case}-{n}")


@pytest.mark.parametrize("case", PERIODIC)
def test_restart_from_a_periodic_checkpoint_is_bit_for_bit(case, restarted):
    full = restarted(case)
    with h5py.File(full / "checkpoint.h5", "r") as f:
        step = int(f.attrs["step"])
    assert step > 0
    # the copy continued from the last checkpoint rewrites the steps after it
    assert_same_output(full / "parmca.h5", restarted(case, 2) / "parmca.h5")


def test_signal_writes_a_checkpoint_and_the_restart_finishes_the_run(tmp_path):
    """SIGUSR1 (what batch schedulers send before the time limit) stops the run after a
    checkpoint with exit code 3 and a file that says how far it is valid; the restart
    finishes it with the output of the uninterrupted run."""
    # 20 m: the signal's path is under test, not the waves; 0.6 s leaves some 330 steps
    # after the first progress line for the signal to arrive on a loaded machine
    case = HYBRID + ["--set", "grid.dx=20", "--set", "mca.d=20", "--set", "time.duration=0.6",
                     "--set", "output.progress_interval=0.02"]
    ref = tmp_path / "ref"
    run_mpi(2, ["-m", "parmca.cli", "run", *case, "--out", ref], timeout=300)
    out = tmp_path / "cut"
    cmd = ["mpirun", "--oversubscribe", "-n", "2", sys.executable, "-m", "mpi4py", "-m", "parmca.cli", "run",
           *case, "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=child_env(), preexec_fn=normal_priority)
    for line in proc.stdout:
        if "INFO: step " in line:
            proc.send_signal(signal.SIGUSR1)
            break
    rest = proc.stdout.read()
    assert proc.wait(timeout=300) == 3, rest
    with h5py.File(out / "parmca.h5", "r") as f:
        assert not f.attrs["finished"]
        assert "incomplete" in f.attrs["status"]
        valid = int(f.attrs["last_valid_step"])
        n_steps = int(round(0.6 / f.attrs["dt"]))
    with h5py.File(out / "checkpoint.h5", "r") as f:
        assert 0 < int(f.attrs["step"]) == valid < n_steps
    run_mpi(2, ["-m", "parmca.cli", "run", *case, "--out", out, "--restart", out / "checkpoint.h5"], timeout=300)
    assert_same_output(ref / "parmca.h5", out / "parmca.h5")
    assert contents(out / "parmca.h5")[1]["restarts"] == 1


@pytest.mark.parametrize("case, nranks", OTHER_RANKS, ids=[f"{c}-{n}" for c, n in OTHER_RANKS])
def test_restart_on_another_number_of_ranks_is_bit_for_bit(case, nranks, restarted):
    """A checkpoint written on 2 ranks continues on 1, 3 or 4: the grid is reassembled by
    columns and the automata by their strip at the last neighbour search, and since every
    result is independent of the rank count the output is still bit for bit that of the
    uninterrupted 2-rank run; only the energy totals, sums over ranks, agree to 1e-12."""
    assert_same_output(restarted(case) / "parmca.h5", restarted(case, nranks) / "parmca.h5", energy_rtol=1e-12)


def test_stopped_console_script_on_two_ranks_exits_3_and_prints_the_restart_command(tmp_path):
    """``mpirun -n 2 parmca run`` (the console script, as users run it) stopped by SIGUSR1
    exits with EXIT_STOPPED (3) and ends with the command that continues it, not "plot it";
    that command, run as printed, finishes the run."""
    parmca = Path(sys.executable).parent / "parmca"
    assert parmca.is_file(), f"no console script {parmca}: pip install -e ."
    case = ["lamb-grid", "--set", "time.duration=0.3", "--set", "grid.dx=10", "--set", "output.progress_interval=0.02"]
    out = tmp_path / "cut"
    env = child_env({"PATH": f"{parmca.parent}:{os.environ['PATH']}"})
    proc = subprocess.Popen(["mpirun", "--oversubscribe", "-n", "2", "parmca", "run", *case, "--out", str(out)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                            preexec_fn=normal_priority)
    for line in proc.stdout:
        if "INFO: step " in line:
            proc.send_signal(signal.SIGUSR1)
            break
    rest = proc.stdout.read()
    assert proc.wait(timeout=300) == EXIT_STOPPED, rest
    assert "plot it" not in rest
    lines = rest.splitlines()
    at = [k for k, ln in enumerate(lines) if "continue the run with:" in ln]
    assert len(at) == 1, rest  # once, from rank 0
    command = lines[at[0] + 1].strip()
    expect = shlex.join(["mpirun", "-n", "2", "parmca", "run", *case, "--out", str(out), "--restart",
                         str(out / "checkpoint.h5")])
    assert command == expect
    with h5py.File(out / "parmca.h5", "r") as f:
        assert command in f.attrs["status"]
    again = subprocess.run(shlex.split(command), cwd=REPO, capture_output=True, text=True, env=env, timeout=300,
                           preexec_fn=normal_priority)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "plot it" in again.stdout + again.stderr
    with h5py.File(out / "parmca.h5", "r") as f:
        assert f.attrs["finished"] and f.attrs["restarts"] == 1


def test_signal_during_the_set_up_stops_after_the_first_step(tmp_path):
    """A pre-timeout signal that comes before the time loop (imports, model, output file:
    under a loaded node these can take minutes) is kept: the run checkpoints after its first
    step and exits 3, instead of the rank dying of the signal."""
    parmca = Path(sys.executable).parent / "parmca"
    out = tmp_path / "early"
    proc = subprocess.Popen([str(parmca), "run", "lamb-grid", "--set", "grid.dx=10", "--set", "time.duration=0.05",
                             "--out", str(out)], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in proc.stdout:
        if "INFO: case lamb-grid" in line:  # the model is built, the time loop not begun
            proc.send_signal(signal.SIGUSR1)
            break
    rest = proc.stdout.read()
    assert proc.wait(timeout=300) == EXIT_STOPPED, rest
    with h5py.File(out / "checkpoint.h5", "r") as f:
        assert int(f.attrs["step"]) == 1
