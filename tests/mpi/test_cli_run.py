"""The parmca command as a user runs it: the default case on 2 ranks, cases, check, bench."""
import subprocess
import sys

import h5py

from tests.conftest import REPO, run_mpi


def test_default_case_on_two_ranks_writes_a_finished_file_and_says_how_to_plot_it(tmp_path):
    proc = run_mpi(2, ["-m", "parmca.cli", "run", "--set", "time.duration=0.05", "--out", tmp_path / "run"],
                   timeout=300)
    assert "lamb-hybrid" in proc.stdout
    assert f"python postprocess/figures.py {tmp_path / 'run' / 'parmca.h5'}" in proc.stdout
    assert "step " in proc.stdout and "steps/s" in proc.stdout
    with h5py.File(tmp_path / "run" / "parmca.h5", "r") as f:
        assert f.attrs["finished"] and f.attrs["mpi_size"] == 2
        assert f.attrs["case_name"] == "lamb-hybrid"
    assert (tmp_path / "run" / "parmca.xdmf").exists()


def test_only_rank_zero_prints_progress(tmp_path):
    proc = run_mpi(2, ["-m", "parmca.cli", "run", "lamb-grid", "--set", "time.duration=0.02", "--out",
                       tmp_path / "o"], timeout=300)
    assert "[0/2] INFO" in proc.stdout
    assert "[1/2]" not in proc.stdout + proc.stderr


def test_cases_and_check():
    out = subprocess.run([sys.executable, "-m", "parmca.cli", "cases"], capture_output=True, text=True,
                         cwd=REPO, check=True).stdout
    for name in ("lamb-hybrid", "lamb-shifted-mca", "plane-p-grid-to-mca", "fracture-notched-plate"):
        assert name in out
    proc = run_mpi(2, ["-m", "parmca.cli", "check", "lamb-hybrid"], timeout=120)
    assert "matching line x = 0 m" in proc.stdout and "expected load per rank" in proc.stdout


def test_hybrid_benchmark_runs(tmp_path):
    """A smoke run of the benchmark (its figures go to BENCHMARKS.md, not here)."""
    proc = run_mpi(2, ["-m", "parmca.cli", "bench", "hybrid", "--quick"], timeout=300)
    assert "coupling + idle" in proc.stdout and "of which halo ms" in proc.stdout
    assert "one snapshot with its receiver flush takes" in proc.stdout
