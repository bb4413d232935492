"""``./dev.sh run ARGS`` passes ARGS to ``parmca run`` (it used to drop them and run the default case)."""
from __future__ import annotations

import os
import subprocess
import sys
import tomllib

import h5py

from tests.conftest import REPO


def test_dev_sh_run_passes_its_arguments_to_parmca_run(tmp_path):
    out = tmp_path / "mine"
    env = dict(os.environ, PARMCA_VENV=sys.prefix, PARMCA_NP="1", MPLBACKEND="Agg")
    proc = subprocess.run([str(REPO / "dev.sh"), "run", "lamb-grid", "--set", "time.duration=0.01", "--set",
                           "grid.dx=10", "--out", str(out)], capture_output=True, text=True, env=env, cwd=tmp_path,
                          timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with h5py.File(out / "parmca.h5", "r") as f:
        assert f.attrs["finished"]
        case = tomllib.loads(f.attrs["case_toml"])
    assert case["case"]["name"] == "lamb-grid"
    assert case["time"]["duration"] == 0.01 and case["grid"]["dx"] == 10
    assert "--force" not in proc.stdout, "a folder given with --out is not overwritten unasked"
    assert any(p.suffix in (".png", ".pdf") for p in out.iterdir()), "the figures of the run are drawn"
