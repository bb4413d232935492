"""Checkpoint format: typed HDF5 entries only, a format version, and refusal of anything else.

A checkpoint written and read back gives every state entry with its value and dtype; a
fracture run with prescribed-velocity grips (ramps are Python callables) continues bit for
bit through a checkpoint file; a checkpoint of another format version, or one of the old
kind with pickled entries, is refused with an error naming the entry, and the pickle in it
is never run. The full runs (2 ranks, other rank counts) are in tests/mpi/test_restart.py.
"""
from __future__ import annotations

import pickle
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest
from mpi4py import MPI

from parmca.mca.examples import notched_plate_case
from parmca.output import checkpoint as ck

CASE_TOML = '[case]\nname = "unit"\n'


class FakeModel:
    """What write_checkpoint and restore use of a Model: comm, get_state, set_state."""

    def __init__(self, state):
        self.comm = MPI.COMM_WORLD
        self.state = state
        self.restored = None

    def get_state(self):
        return self.state

    def set_state(self, state):
        self.restored = state

    def redistribute_state(self, states):
        raise AssertionError("same rank count: no redistribution")


def _stepper(step=7, trace=True):
    rng = np.random.default_rng(1)
    return SimpleNamespace(step=step, dt=1e-3, n_steps=100, _flushed=5, flush=lambda: None,
                           trace=rng.normal(size=(2, 9, 2)) if trace else None,
                           trace_time=np.arange(9) * 1e-3 if trace else None,
                           source_force=rng.normal(size=(1, 9, 2)) if trace else None)


def _assert_same(a, b, where=""):
    assert a.keys() == b.keys(), where
    for k in a:
        if isinstance(a[k], dict):
            _assert_same(a[k], b[k], f"{where}/{k}")
        elif isinstance(a[k], np.ndarray):
            assert isinstance(b[k], np.ndarray) and b[k].dtype == a[k].dtype, f"{where}/{k}"
            assert b[k].shape == a[k].shape and np.array_equal(a[k], b[k]), f"{where}/{k}"
        else:
            assert b[k] == a[k] and type(b[k]) is not np.ndarray, f"{where}/{k}"


def test_round_trip_keeps_values_and_dtypes(tmp_path):
    rng = np.random.default_rng(0)
    state = {"grid": {"node_velocity": rng.normal(size=(4, 3, 2)), "node_columns": np.array([0, 4])},
             "mca": {"aut": rng.normal(size=(5, 33)), "broken_log": np.zeros((0, 3), np.int64),
                     "ke": np.array([1.5, 2.5, 1e-300]), "flags": np.array([True, False]),
                     "steps": 41, "t": 0.0123, "n8": np.int8(-3), "label": "hex"},
             "coupling_0": {}, "coupling_1": {"sig": np.float32([1, 2]), "tau": np.uint16([3])}}
    model, stepper = FakeModel(state), _stepper()
    path = tmp_path / "checkpoint.h5"
    ck.write_checkpoint(path, model, stepper, CASE_TOML)
    assert not path.with_name("checkpoint.h5.partial").exists()
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == ck.FORMAT and f.attrs["format_version"] == ck.FORMAT_VERSION == 1
        assert f["rank_0/mca"].attrs["label"] == "hex" and f["rank_0/mca/aut"].dtype == np.float64
    back, again = FakeModel(None), _stepper(step=0)
    for name in ("trace", "trace_time", "source_force"):
        getattr(again, name)[...] = 0.0
    ck.restore(path, back, again, CASE_TOML)
    _assert_same(state, back.restored)
    assert again.step == 7 and again._flushed == 5
    for name in ("trace", "trace_time", "source_force"):
        assert np.array_equal(getattr(again, name), getattr(stepper, name))


@pytest.mark.parametrize("value, what", [([np.zeros(3)], "list"), ((1.0, 2.0), "tuple"), (lambda t: t, "function"),
                                         (np.array(["a"]), "dtype <U1"), (None, "NoneType")])
def test_untyped_state_entries_are_refused_by_name(value, what, tmp_path):
    model = FakeModel({"mca": {"aut": np.zeros((1, 33)), "odd": value}})
    with pytest.raises(ck.CheckpointError, match=f"mca/odd.*{what}"):
        ck.write_checkpoint(tmp_path / "checkpoint.h5", model, _stepper(trace=False), CASE_TOML)


def _typed_only(state, where=""):
    for k, v in state.items():
        if isinstance(v, dict):
            _typed_only(v, f"{where}/{k}")
        else:
            assert isinstance(v, (np.ndarray, int, float, str, np.integer, np.floating)), \
                f"{where}/{k} is a {type(v).__name__}"
            if isinstance(v, np.ndarray):
                assert v.dtype.kind in "biuf", f"{where}/{k}: {v.dtype}"


def _continue(solver, n0, n, dt):
    for k in range(n0, n0 + n):
        solver.step(dt, k * dt)


def test_fracture_with_ramped_grips_continues_bit_for_bit_through_a_file(tmp_path):
    """The grips' ramps are lambdas (not storable): they come from the case, not the file."""
    a = notched_plate_case(ncols=24, height=12.0, pull=0.4)
    dt = a.stable_dt(0.9)
    n0 = 0
    while a.pair_counts()["broken"] == 0:
        assert n0 < 3000, "the notched plate never broke a pair"
        _continue(a, n0, 50, dt)
        n0 += 50
    state = a.get_state()
    _typed_only(state)
    assert state["broken_log"].dtype == np.int64 and state["broken_log"].shape == (a.pair_counts()["broken"], 3)
    assert state["ke"].shape == (3,)
    ck.write_checkpoint(tmp_path / "checkpoint.h5", FakeModel(state), _stepper(n0, trace=False), CASE_TOML)
    back = FakeModel(None)
    ck.restore(tmp_path / "checkpoint.h5", back, _stepper(0, trace=False), CASE_TOML)
    b = notched_plate_case(ncols=24, height=12.0, pull=0.4)
    b.set_state(back.restored)
    _continue(a, n0, 300, dt)
    _continue(b, n0, 300, dt)
    assert np.array_equal(a._kin[:a.n_own], b._kin[:b.n_own])
    assert np.array_equal(a._psig[:a._npairs], b._psig[:b._npairs])
    assert np.array_equal(a.broken_pairs(), b.broken_pairs()) and a.pair_counts() == b.pair_counts()
    assert a.energies() == b.energies()


def test_state_from_a_solver_without_the_grips_is_refused():
    a = notched_plate_case(ncols=24, height=12.0)
    b = notched_plate_case(ncols=24, height=12.0)
    b._groups = b._groups[:2]  # built without the two grips
    with pytest.raises(ValueError, match="prescribed-velocity group 3"):
        b.set_state(a.get_state())


def _checkpoint(tmp_path):
    path = tmp_path / "checkpoint.h5"
    ck.write_checkpoint(path, FakeModel({"mca": {"aut": np.zeros((2, 33)), "steps": 3}}), _stepper(trace=False),
                        CASE_TOML)
    return path


def test_unknown_format_version_is_refused(tmp_path):
    path = _checkpoint(tmp_path)
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = 2
    with pytest.raises(ck.CheckpointError, match="version 2; this parmca reads 'parmca-checkpoint' version 1"):
        ck.restore(path, FakeModel(None), _stepper(trace=False), CASE_TOML)


class _Payload:
    """Unpickling this touches a file: proof that a loader ran code from the checkpoint."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (Path(self.marker),))


def test_old_checkpoint_with_pickles_is_refused_and_not_unpickled(tmp_path):
    path = tmp_path / "checkpoint.h5"
    marker = tmp_path / "unpickled"
    # the layout parmca wrote before format 1: no format_version, lists pickled as NAME@pickle
    with h5py.File(path, "w") as f:
        for k, v in dict(step=3, time=0.003, dt=1e-3, mpi_size=1, case_toml=CASE_TOML, flushed=0).items():
            f.attrs[k] = v
        f["rank_0/mca/aut"] = np.zeros((2, 33))
        f["rank_0/mca/groups@pickle"] = np.frombuffer(pickle.dumps(_Payload(marker), protocol=4), np.uint8)
    with pytest.raises(ck.CheckpointError, match=r"pickled Python objects \(rank_0/mca/groups@pickle\)"):
        ck.restore(path, FakeModel(None), _stepper(trace=False), CASE_TOML)
    assert not marker.exists()
    with h5py.File(path, "a") as f:
        del f["rank_0/mca/groups@pickle"]
    with pytest.raises(ck.CheckpointError, match="no format_version attribute"):
        ck.restore(path, FakeModel(None), _stepper(trace=False), CASE_TOML)


def test_a_checkpoint_of_another_case_or_no_hdf5_is_refused(tmp_path):
    path = _checkpoint(tmp_path)
    with pytest.raises(ck.CheckpointError, match="belongs to a different case"):
        ck.restore(path, FakeModel(None), _stepper(trace=False), '[case]\nname = "other"\n')
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5")
    with pytest.raises(ck.CheckpointError, match="cannot open it as an HDF5 checkpoint"):
        ck.restore(junk, FakeModel(None), _stepper(trace=False), CASE_TOML)


def test_a_case_written_before_a_setting_existed_is_the_same_case():
    """A checkpoint's case text from before ``[model]`` existed (the stored text lists
    every table, so an older one lacks it) belongs to the case that leaves the model at
    its default; a changed physical setting does not."""
    import re

    from parmca.case import case_toml, load_case

    today = case_toml(load_case("lamb-hybrid"))
    older = re.sub(r"\[model\]\n(?:[^\[].*\n)*", "", today)
    assert "[model]" in today and "[model]" not in older
    assert ck._physics(older) == ck._physics(today)
    assert ck._physics(older.replace("\ndx = 2.5", "\ndx = 5.0")) != ck._physics(today)


def test_a_model_file_changed_since_the_checkpoint_is_refused(tmp_path):
    """The checkpoint keeps a digest of the model file's axes and fields: the same values
    written anew (a new modification time) restart; one changed value is refused with
    an error naming ``model.file``; a checkpoint without a digest (older) is not checked."""
    x, z = np.linspace(0.0, 100.0, 11), np.linspace(-50.0, 0.0, 6)
    fields = {k: np.full((11, 6), v) for k, v in (("vp", 3000.0), ("vs", 1700.0), ("rho", 2500.0))}
    file = tmp_path / "model.npz"
    np.savez(file, x=x, z=z, **fields)
    case = f'[case]\nname = "unit"\n[model]\nfile = "{file}"\n'
    path = tmp_path / "checkpoint.h5"
    ck.write_checkpoint(path, FakeModel({"mca": {"aut": np.zeros((2, 33))}}), _stepper(trace=False), case)
    np.savez(file, x=x, z=z, **fields)
    ck.restore(path, FakeModel(None), _stepper(trace=False), case)
    fields["vs"][3, 2] = 1650.0
    np.savez(file, x=x, z=z, **fields)
    with pytest.raises(ck.CheckpointError, match=r"model.file = .*model.npz.* holds other values"):
        ck.restore(path, FakeModel(None), _stepper(trace=False), case)
    with h5py.File(path, "a") as f:
        del f.attrs["model_digest"]
    ck.restore(path, FakeModel(None), _stepper(trace=False), case)
