"""Bad input and failures on 2 ranks: one clear line from rank 0, non-zero exit, within seconds."""
import subprocess
import sys
import time

import pytest

from tests.conftest import REPO, child_env, normal_priority

PARMCA = [sys.executable, "-c", "import sys; from parmca.cli import main; sys.exit(main())"]


def mpirun(nranks, args, env=None, timeout=60):
    e = child_env(env)
    t0 = time.perf_counter()
    proc = subprocess.run(["mpirun", "--oversubscribe", "-n", str(nranks), *PARMCA, *args], capture_output=True,
                          text=True, timeout=timeout, env=e, cwd=REPO, preexec_fn=normal_priority)
    return proc, time.perf_counter() - t0


@pytest.mark.parametrize("override, expect", [
    ("grid.dxx=5", "did you mean 'dx'"),
    ('grid.dx="fine"', "grid.dx: expected a number"),
    ("materials.rock.rho=-1", "materials.rock.rho = -1 kg/m^3 is out of range"),
    ("materials.rock.vs=2900", "Poisson ratio"),
    ("receiver_lines.0.x_end=9000", "lies outside the medium"),
    ("time.dt=0.01", "is unstable"),
    ("grid.dx=400", "too few for 2 ranks"),
    ("model.file=no-such-model.h5", "no-such-model.h5': no such file"),
])
def test_bad_case_gives_one_line_on_two_ranks(override, expect, tmp_path):
    """Every rank validates the same case; rank 0 alone reports it."""
    proc, wall = mpirun(2, ["run", "lamb-grid", "--set", override, "--out", str(tmp_path / "o")])
    assert proc.returncode != 0
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("parmca: error")]
    assert len(lines) == 1, proc.stderr
    assert expect in lines[0], lines[0]
    assert wall < 30
    assert not (tmp_path / "o").exists(), "a rejected case must not create its output folder"


def test_existing_output_folder_needs_force(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "parmca.h5").write_text("earlier run")
    proc, _ = mpirun(2, ["run", "lamb-grid", "--out", str(out)])
    assert proc.returncode != 0
    assert "pass --force" in proc.stderr
    assert (out / "parmca.h5").read_text() == "earlier run", "nothing may be lost"


def test_exception_on_one_rank_aborts_the_job(tmp_path):
    """Rank 1 raises before a collective call: without the abort, rank 0 would wait forever."""
    proc, wall = mpirun(2, ["run", "lamb-grid", "--out", str(tmp_path / "o")], env={"PARMCA_FAULT_RANK": "1"},
                        timeout=60)
    assert proc.returncode != 0
    assert "error on rank 1/2: RuntimeError: fault injected" in proc.stderr
    assert wall < 30
