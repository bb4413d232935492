"""Checkpoints: every N steps and on SIGTERM/SIGUSR1, written so a crash never destroys the last one.

A checkpoint restarts on any number of ranks; on the number that wrote it each rank
reads only its own part.
A checkpoint is an HDF5 file written collectively to ``checkpoint.h5.partial`` and
renamed to ``checkpoint.h5`` by rank 0 only after every rank has closed it, so the
previous checkpoint survives any failure while writing. It holds every rank's
solver state (``/rank_R/REGION/NAME``), the step counter, the receiver traces
recorded so far and the case TOML, which must match on restart, as typed datasets and
attributes only (format :data:`FORMAT_VERSION`, laid out in docs/output.md); a reader
refuses any other version.

Batch schedulers send SIGTERM or SIGUSR1 some minutes before the wall-time limit.
The handler only sets a flag; after the current step all ranks agree (one allreduce)
to write a checkpoint and stop, and ``parmca run`` exits with :data:`EXIT_STOPPED`.
"""
from __future__ import annotations

import logging
import os
import signal
import tomllib
from pathlib import Path

import numpy as np
from mpi4py import MPI

from ..case import CaseError
from . import hdf5

log = logging.getLogger("parmca")

CHECKPOINT_NAME = "checkpoint.h5"
#: Exit code of a run that stopped early after writing a checkpoint (job scripts resubmit on it).
EXIT_STOPPED = 3
SIGNALS = (signal.SIGTERM, signal.SIGUSR1)


#: Set by the stop handler. Module-level so that a signal that comes while the run is still
#: being set up (imports, model, output file) is kept for the first step: ``parmca run``
#: installs the handler first thing (:func:`catch_stop_signals`); before, Python's default
#: action for SIGUSR1 and SIGTERM ended the rank without a checkpoint.
_PENDING = np.zeros(1, np.int32)


def _on_signal(signum, frame):
    _PENDING[0] = 1


def catch_stop_signals() -> dict:
    """Make SIGTERM and SIGUSR1 ask for a checkpoint-stop; returns the handlers replaced."""
    previous = {}
    for sig in SIGNALS:
        try:
            previous[sig] = signal.signal(sig, _on_signal)
        except ValueError:  # not in the main thread (tests)
            pass
    return previous


class Checkpointer:
    """Decide after each step whether to write a checkpoint, and whether to stop."""

    def __init__(self, out_dir, model, stepper, case_toml: str, interval: int):
        self.path = Path(out_dir) / CHECKPOINT_NAME
        self.model = model
        self.stepper = stepper
        self.case_toml = case_toml
        self.interval = interval
        self.comm = model.comm
        self._flag = _PENDING
        self._any = np.zeros(1, np.int32)
        self.stopped = False
        self._previous = catch_stop_signals()

    def uninstall(self) -> None:
        for sig, old in self._previous.items():
            signal.signal(sig, old)
        self._previous = {}

    def __call__(self, stepper) -> bool:
        """Called after every step; True means: checkpoint written, stop now."""
        self.comm.Allreduce(self._flag, self._any, op=MPI.MAX)
        stop = bool(self._any[0]) and stepper.step < stepper.n_steps
        periodic = self.interval > 0 and stepper.step % self.interval == 0 and stepper.step < stepper.n_steps
        if stop or periodic:
            stepper.flush()
            write_checkpoint(self.path, self.model, stepper, self.case_toml)
            log.info("checkpoint at step %d written to %s", stepper.step, self.path)
        if stop:
            # parmca run ends with the command that continues the run
            log.info("stopping after a checkpoint on a signal")
            self.stopped = True
        return stop


#: What a checkpoint says it is (attribute ``format`` of ``/``).
FORMAT = "parmca-checkpoint"
#: Layout version (attribute ``format_version`` of ``/``); see docs/output.md, "Checkpoints".
#: A reader refuses any other version rather than guess at a layout it does not know.
FORMAT_VERSION = 1
#: Array dtypes a checkpoint stores: bool, signed and unsigned integers, floats.
_ARRAY_KINDS = "biuf"


class CheckpointError(CaseError):
    """A checkpoint that cannot be written or loaded: the message says which entry and why."""


def _entries(state: dict, prefix: str = ""):
    """Split a state dict into HDF5 groups, datasets and attributes.

    Returns ``(groups, arrays, attrs)``: the group paths (every dict, empty ones
    included), ``{path: array}`` for the arrays and ``[(group, name, value)]`` for the
    numbers and strings. Anything else is refused with the entry's path: a checkpoint
    holds no Python objects, so that loading one runs no code and a renamed class
    cannot break it.
    """
    groups, arrays, attrs = [prefix.rstrip("/")], {}, []
    for k, v in state.items():
        if not isinstance(k, str) or not k or "/" in k:
            raise CheckpointError(f"state entry {prefix}{k!r}: keys must be non-empty strings without '/'")
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            g, a, t = _entries(v, key + "/")
            groups += g
            arrays.update(a)
            attrs += t
        elif isinstance(v, np.ndarray) and v.ndim > 0:
            if v.dtype.kind not in _ARRAY_KINDS:
                raise CheckpointError(f"state entry {key}: arrays of dtype {v.dtype} cannot be checkpointed "
                                      f"(bool, integer or float only)")
            arrays[key] = v
        elif isinstance(v, (bool, int, float, str, np.bool_, np.integer, np.floating)) or (
                isinstance(v, np.ndarray) and v.dtype.kind in _ARRAY_KINDS):
            value = v[()] if isinstance(v, np.ndarray) else v
            attrs.append((prefix.rstrip("/"), k, value))
        else:
            raise CheckpointError(f"state entry {key} is a {type(v).__name__}: a checkpoint holds only numpy "
                                  f"arrays (bool, integer, float), numbers, strings and dicts of them")
    return groups, arrays, attrs


def write_checkpoint(path, model, stepper, case_toml: str) -> None:
    """Write the state of every rank into ``path`` (collective), atomically.

    Layout (format :data:`FORMAT_VERSION`, docs/output.md): ``/rank_R`` holds rank R's
    state, a dict as a group, an array as a dataset, a number or string as an attribute
    of its group; ``/rank_R/stepper`` the receiver traces recorded so far.
    """
    comm = model.comm
    rank = comm.Get_rank()
    path = Path(path)
    partial = path.with_name(path.name + ".partial")
    state = dict(model.get_state())
    if stepper.trace is not None:
        state["stepper"] = {"trace": stepper.trace, "trace_time": stepper.trace_time,
                            "source_force": stepper.source_force}
        if getattr(stepper, "broken_pairs", None) is not None:
            state["stepper"]["broken_pairs"] = stepper.broken_pairs
    groups, arrays, attrs = _entries(state)
    # Creating groups, datasets and attributes is collective in parallel HDF5: every rank
    # makes every rank's, from one table.
    tables = comm.allgather((groups, {k: (v.shape, v.dtype.str) for k, v in arrays.items()}, attrs))
    f = hdf5.open_parallel(partial, "w", comm)
    try:
        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["step"] = stepper.step
        f.attrs["time"] = stepper.step * stepper.dt
        f.attrs["dt"] = stepper.dt
        f.attrs["mpi_size"] = comm.Get_size()
        f.attrs["case_toml"] = case_toml
        f.attrs["model_digest"] = _model_digest(case_toml)
        f.attrs["flushed"] = stepper._flushed
        dsets = {}
        for r, (rgroups, shapes, rattrs) in enumerate(tables):
            root = f"rank_{r}"
            for g in rgroups:
                f.require_group(f"{root}/{g}" if g else root)
            for k, (shape, dt) in shapes.items():
                dsets[(r, k)] = f.create_dataset(f"{root}/{k}", shape=shape, dtype=dt)
            for g, name, value in rattrs:
                f[f"{root}/{g}" if g else root].attrs[name] = value
        for r, (_, shapes, _) in enumerate(tables):
            for k, (shape, _) in shapes.items():
                hdf5.write_slab(dsets[(r, k)], (0,) * len(shape), arrays[k] if r == rank else None)
    finally:
        f.close()
    comm.Barrier()
    if rank == 0:
        os.replace(partial, path)
    comm.Barrier()


def _physics(case_toml: str):
    """The case without its run-time knobs, which a restart may change, with every
    setting it leaves out at its default: a checkpoint written before a setting existed
    (``[model]``, ``medium.zones``) still belongs to the case that leaves it at its
    default. A text the schema does not accept is compared as it stands."""
    from ..case.schema import Case
    from ..case.settings import build

    data = tomllib.loads(case_toml)
    data.pop("output", None)
    data.pop("layout", None)
    try:
        return build(Case, data)
    except (CaseError, TypeError, ValueError):
        return data


def _model_digest(case_toml: str) -> str:
    """:attr:`~parmca.case.velocity_model.VelocityModel.digest` of the case's model file
    (``[model] file``, an absolute path in the stored case text), "" without one."""
    from ..case.velocity_model import read_model

    file = tomllib.loads(case_toml).get("model", {}).get("file") or ""
    return read_model(file).digest if file else ""


def _read_group(group) -> dict:
    """A ``/rank_R`` group back as the nested dict :func:`_entries` split (typed entries only)."""
    import h5py

    out = {}
    for name, value in group.attrs.items():
        if not isinstance(value, (str, np.bool_, np.integer, np.floating)):
            raise CheckpointError(f"checkpoint entry {group.name}@{name} is not a number or string "
                                  f"({type(value).__name__}): not a format-{FORMAT_VERSION} checkpoint")
        out[name] = value
    for name, obj in group.items():
        if isinstance(obj, h5py.Group):
            out[name] = _read_group(obj)
        elif obj.dtype.kind not in _ARRAY_KINDS or obj.shape == ():
            raise CheckpointError(f"checkpoint entry {obj.name} has dtype {obj.dtype} and shape {obj.shape}: "
                                  f"not a format-{FORMAT_VERSION} checkpoint")
        else:
            out[name] = obj[...]
    return out


def check_format(f, path) -> None:
    """Refuse a checkpoint of another format version, or one with pickled entries.

    Checkpoints before format 1 stored lists and callables pickled (entries named
    ``NAME@pickle``); unpickling runs whatever code the file names, so they are not loaded.
    """
    import h5py

    pickled = []

    def visit(name, obj):
        if name.endswith("@pickle") and isinstance(obj, h5py.Dataset):
            pickled.append(name)
    f.visititems(visit)
    version = f.attrs.get("format_version")
    if pickled or version is None:
        if pickled:
            more = f" and {len(pickled) - 1} more" if len(pickled) > 1 else ""
            what = f"pickled Python objects ({pickled[0]}{more})"
        else:
            what = "no format_version attribute"
        raise CheckpointError(f"--restart {path}: this checkpoint has {what}; it was written by a parmca before "
                              f"checkpoint format {FORMAT_VERSION}, which stored pickled Python objects that "
                              f"parmca does not load (loading them could run any code). Rerun the case, or "
                              f"continue it with the parmca version that wrote the checkpoint")
    if f.attrs.get("format") != FORMAT or int(version) != FORMAT_VERSION:
        raise CheckpointError(f"--restart {path}: checkpoint format {f.attrs.get('format')!r} version {version}; "
                              f"this parmca reads {FORMAT!r} version {FORMAT_VERSION} only")


def restore(path, model, stepper, case_toml: str) -> None:
    """Load a checkpoint (collective).

    On the number of ranks that wrote it, every rank reads its own state. On another
    number, or on the same number with the grid cut otherwise (strips and blocks, docs/
    decomposition.md), every rank reads all of them and takes its share
    (:meth:`parmca.model.Model.redistribute_state`): the grid by columns and rows, the automata
    by the strip their position at the last neighbour search falls in, which is where an
    uninterrupted run on this number of ranks would have them.
    """
    import h5py

    comm = model.comm
    rank = comm.Get_rank()
    try:
        f = h5py.File(path, "r", driver="mpio", comm=comm)
    except OSError as exc:
        raise CheckpointError(f"--restart {path}: cannot open it as an HDF5 checkpoint ({exc})") from None
    with f:
        check_format(f, path)
        if _physics(f.attrs["case_toml"]) != _physics(case_toml):
            raise CheckpointError(f"--restart {path}: the checkpoint belongs to a different case; restart with the "
                                  f"case (and --set overrides) of the original run (only [output] and [layout] "
                                  f"may change)")
        stored = f.attrs.get("model_digest")  # checkpoints before it existed are not checked
        if stored is not None and str(stored) != _model_digest(case_toml):
            file = tomllib.loads(case_toml).get("model", {}).get("file")
            raise CheckpointError(f"--restart {path}: model.file = {file!r} holds other values than when the "
                                  f"checkpoint was written (the checkpoint keeps a digest of its axes and fields); "
                                  f"restart with the model file of the original run")
        written_on = int(f.attrs["mpi_size"])
        same = written_on == comm.Get_size()
        if same:
            state = _read_group(f[f"rank_{rank}"])
            traces = state.pop("stepper", None)
            # the same rank count may cut the grid otherwise (strips 4 x 1 -> blocks 2 x 2)
            # (a model without ``holds`` has one way to cut its state)
            holds = getattr(model, "holds", None)
            same = bool(comm.allreduce(holds(state) if holds else True, op=MPI.LAND))
        if not same:
            parts = [_read_group(f[f"rank_{r}"]) for r in range(written_on)]
            # only rank 0 records traces, on every rank count
            traces = parts[0].get("stepper")
            for p in parts:
                p.pop("stepper", None)
            state = model.redistribute_state(parts)
        stepper.step = int(f.attrs["step"])
        stepper._flushed = int(f.attrs["flushed"])
        # write_checkpoint flushed first: the broken-pair counts are summed up to there
        stepper._reduced = stepper._flushed
    # a sample carried over from a step of this stepper is not the restored state's
    # (Stepper.drop_carried_sample, as an attribute: any stepper-like object takes it)
    stepper._carry = None
    model.set_state(state)
    if stepper.trace is not None:
        stepper.trace[...] = traces["trace"]
        stepper.trace_time[...] = traces["trace_time"]
        stepper.source_force[...] = traces["source_force"]
        if "broken_pairs" in traces and getattr(stepper, "broken_pairs", None) is not None:
            # (checkpoints written before /diagnostics/broken_pairs lack it)
            stepper.broken_pairs[...] = traces["broken_pairs"]
