"""A hybrid case with a model file runs on 2 ranks, gives the run of the same layers as
``[[inclusions]]`` on 1 rank bit for bit, and restarts from its checkpoint bit for bit.

The medium: Lamb's problem on the hybrid medium (grid left, automata right), shrunk to
800 m x 300 m at 10 m, with a faster layer below z = -100 m that crosses the matching
line. The model file (HDF5, a path relative to the case file) holds the two layers on
the cell centres and is sampled with ``model.interpolation = "nearest"``, so that every
zone centre, automaton centre and contact takes exactly the layer's values; the
reference gives the layer as an inclusion rectangle. References: the 1-rank inclusion
run (receivers and every snapshot field bit for bit: both runs sample the same values,
take the same time step, and the hybrid is rank-count invariant,
``test_hybrid_parallel.py``); the uninterrupted 2-rank run for the restart.
"""
import shutil

import h5py
import numpy as np
import pytest

from parmca.case import load_case
from parmca.case.load import builtin_text
from tests.conftest import run_mpi

SIZE = ["--set", "medium.x_min=-400", "--set", "medium.x_max=400", "--set", "medium.depth=300",
        "--set", "grid.dx=10", "--set", "mca.d=10", "--set", "boundaries.absorbing_width=60",
        "--set", "receiver_lines.0.x_start=-300", "--set", "receiver_lines.0.x_end=300",
        "--set", "time.duration=0.2", "--set", "output.snapshot_interval=0.05"]
DEEP = {"rho": 2700.0, "vp": 4000.0, "vs": 2309.4011}
LAYER = ("inclusions=[{shape = 'rectangle', material = 'deep', x_min = -400.0, x_max = 400.0, "
         "z_min = -300.0, z_max = -100.0}]")


def outputs(path):
    with h5py.File(path / "parmca.h5", "r") as f:
        assert f.attrs["finished"]
        data = {"receivers": f["receivers/velocity"][...]}
        for region in ("grid", "mca"):
            for name, d in f[f"snapshots/{region}"].items():
                data[f"{region}/{name}"] = d[...]
    return data


@pytest.fixture(scope="module")
def case_file(tmp_path_factory):
    """lamb-hybrid with ``[model] file = "layers.h5"`` next to it."""
    folder = tmp_path_factory.mktemp("case")
    base = load_case("lamb-hybrid", [s for s in SIZE if s != "--set"])
    rock, h, m = base.materials["rock"], base.grid.dx, base.medium
    x = np.arange(m.x_min + h / 2, m.x_max, h)
    z = np.arange(-m.depth + h / 2, 0.0, h)
    deep = np.repeat((z < -100.0)[None, :], len(x), axis=0)
    with h5py.File(folder / "layers.h5", "w") as f:
        f["x"], f["z"] = x, z
        for k in ("vp", "vs", "rho"):
            f[k] = np.where(deep, DEEP[k], getattr(rock, k))
    path = folder / "layered.toml"
    path.write_text(builtin_text("lamb-hybrid") + '\n[model]\nfile = "layers.h5"\ninterpolation = "nearest"\n')
    return path


def test_model_file_on_two_ranks_is_the_inclusion_run_and_restarts(case_file, tmp_path):
    ref = tmp_path / "inclusions"
    extra = [f"materials.deep.{k}={v}" for k, v in DEEP.items()] + [LAYER]
    run_mpi(1, ["-m", "parmca.cli", "run", "lamb-hybrid", *SIZE, *sum((["--set", e] for e in extra), []),
                "--out", ref], timeout=300)
    model = tmp_path / "model"
    run_mpi(2, ["-m", "parmca.cli", "run", case_file, *SIZE, "--set", "output.checkpoint_interval=60",
                "--out", model], timeout=300)
    want, got = outputs(ref), outputs(model)
    assert np.abs(want["receivers"]).max() > 0
    assert want.keys() == got.keys()
    for key in want:
        assert np.array_equal(got[key], want[key]), f"{key} differs between the model and the inclusion run"

    # continue a copy from its checkpoint: the model is read again from the case
    with h5py.File(model / "checkpoint.h5", "r") as f:
        assert int(f.attrs["step"]) > 0
    again = tmp_path / "again"
    shutil.copytree(model, again)
    run_mpi(2, ["-m", "parmca.cli", "run", case_file, *SIZE, "--set", "output.checkpoint_interval=60",
                "--out", again, "--restart", again / "checkpoint.h5"], timeout=300)
    for key, value in outputs(again).items():
        assert np.array_equal(value, got[key]), f"{key} differs after the restart"
