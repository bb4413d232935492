"""``parmca bench`` from a wheel install (issue 15: it ran scripts of the source tree).

Builds a wheel of this checkout, installs it into a temporary venv that sees the test
environment's dependencies but not the source tree, and runs a benchmark from a
directory outside the checkout."""
import os
import subprocess
import sys
import venv
from pathlib import Path


ROOT = Path(__file__).resolve().parents[2]


def test_bench_runs_from_a_wheel_install(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(wheels), str(ROOT)], check=True)
    env_dir = tmp_path / "venv"
    # no pip of its own (ensurepip costs seconds): this environment's pip installs into it
    venv.EnvBuilder(with_pip=False).create(env_dir)
    py = env_dir / "bin" / "python"
    site_new = subprocess.run([py, "-c", "import site; print(site.getsitepackages()[0])"], check=True,
                              capture_output=True, text=True).stdout.strip()
    # the dependencies (numba, mpi4py, h5py ...) of this environment, without its parmca
    deps = [p for p in sys.path if p.endswith("site-packages")]
    Path(site_new, "deps.pth").write_text("\n".join(deps) + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index", "-q",
                    *map(str, wheels.glob("parmca-*.whl"))], check=True)
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    env.pop("PYTHONPATH", None)
    where = subprocess.run([py, "-c", "import parmca; print(parmca.__file__)"], cwd=tmp_path, env=env,
                           check=True, capture_output=True, text=True).stdout
    assert str(env_dir) in where, where
    out = subprocess.run([env_dir / "bin" / "parmca", "bench", "lamb", "--quick", "--pitches", "20",
                          "--options", "lumped/small"], cwd=tmp_path, env=env, check=True, capture_output=True,
                         text=True, timeout=500).stdout
    assert "| 20 | 6.7 | lumped | small |" in out, out
