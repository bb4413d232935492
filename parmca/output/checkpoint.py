"""Checkpoints: every N steps and on SIGTERM/SIGUSR1, written so a crash never destroys the last one.

A checkpoint restarts on any number of ranks; on the number that wrote it each rank
reads only its own part.
A checkpoint is an HDF5 file written collectively to ``checkpoint.h5.partial`` and
renamed to ``checkpoint.h5`` by rank 0 only after every rank has closed it, so the
previous checkpoint survives any failure while writing. It holds every rank's
solver state (``/rank_R/REGION/NAME``), the step counter, the receiver traces
recorded so far and the case TOML, which must match on restart.

Batch schedulers send SIGTERM or SIGUSR1 some minutes before the wall-time limit.
The handler only sets a flag; after the current step all ranks agree (one allreduce)
to write a checkpoint and stop, and ``parmca run`` exits with :data:`EXIT_STOPPED`.
"""
from __future__ import annotations

import logging
import os
import pickle
import signal
import tomllib
from pathlib import Path

import numpy as np
from mpi4py import MPI

from . import hdf5

log = logging.getLogger("parmca")

CHECKPOINT_NAME = "checkpoint.h5"
#: Exit code of a run that stopped early after writing a checkpoint (job scripts resubmit on it).
EXIT_STOPPED = 3
SIGNALS = (signal.SIGTERM, signal.SIGUSR1)


class Checkpointer:
    """Decide after each step whether to write a checkpoint, and whether to stop."""

    def __init__(self, out_dir, model, stepper, case_toml: str, interval: int):
        self.path = Path(out_dir) / CHECKPOINT_NAME
        self.model = model
        self.stepper = stepper
        self.case_toml = case_toml
        self.interval = interval
        self.comm = model.comm
        self._flag = np.zeros(1, np.int32)
        self._any = np.zeros(1, np.int32)
        self.stopped = False
        self._previous = {}
        for sig in SIGNALS:
            try:
                self._previous[sig] = signal.signal(sig, self._on_signal)
            except ValueError:  # not in the main thread (tests)
                pass

    def _on_signal(self, signum, frame):
        self._flag[0] = 1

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
            log.warning("stopping after a checkpoint on a signal; continue with: parmca run CASE --out %s "
                        "--restart %s", self.path.parent, self.path)
            self.stopped = True
        return stop


#: Suffix of state entries that are not arrays (lists, tuples) and travel pickled.
PICKLED = "@pickle"


def _flatten_state(state: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in state.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten_state(v, key + "/"))
        elif isinstance(v, np.ndarray) or np.isscalar(v):
            out[key] = np.asarray(v)
        else:
            out[key + PICKLED] = np.frombuffer(pickle.dumps(v, protocol=4), dtype=np.uint8)
    return out


def write_checkpoint(path, model, stepper, case_toml: str) -> None:
    """Write the state of every rank into ``path`` (collective), atomically."""
    comm = model.comm
    rank = comm.Get_rank()
    path = Path(path)
    partial = path.with_name(path.name + ".partial")
    local = _flatten_state(model.get_state())
    if stepper.trace is not None:
        local["stepper/trace"] = stepper.trace
        local["stepper/trace_time"] = stepper.trace_time
        local["stepper/source_force"] = stepper.source_force
    shapes = comm.allgather({k: (v.shape, v.dtype.str) for k, v in local.items()})
    f = hdf5.open_parallel(partial, "w", comm)
    try:
        f.attrs["step"] = stepper.step
        f.attrs["time"] = stepper.step * stepper.dt
        f.attrs["dt"] = stepper.dt
        f.attrs["mpi_size"] = comm.Get_size()
        f.attrs["case_toml"] = case_toml
        f.attrs["flushed"] = stepper._flushed
        dsets = {}
        for r, table in enumerate(shapes):
            for k, (shape, dt) in table.items():
                dsets[(r, k)] = f.create_dataset(f"rank_{r}/{k}", shape=shape if shape else (), dtype=dt)
        for r, table in enumerate(shapes):
            for k, (shape, _) in table.items():
                d = dsets[(r, k)]
                if len(shape) == 0:
                    continue
                mine = local[k] if r == rank else None
                hdf5.write_slab(d, (0,) * len(shape), mine)
        # scalars are small: written as attributes, identical on all ranks
        for r, table in enumerate(shapes):
            for k, (shape, _) in table.items():
                if len(shape) == 0:
                    value = comm.bcast(local[k].item() if r == rank else None, root=r)
                    dsets[(r, k)].attrs["value"] = value
    finally:
        f.close()
    comm.Barrier()
    if rank == 0:
        os.replace(partial, path)
    comm.Barrier()


def _physics(case_toml: str) -> dict:
    """The case without its run-time knobs, which a restart may change."""
    data = tomllib.loads(case_toml)
    data.pop("output", None)
    data.pop("layout", None)
    return data


def _read_group(group) -> dict:
    import h5py

    flat = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            flat[name] = obj.attrs["value"] if obj.shape == () else obj[...]
    group.visititems(visit)
    return flat


def _unflatten(flat: dict) -> dict:
    state = {}
    for k, v in flat.items():
        if k.startswith("stepper/"):
            continue
        node = state
        parts = k.split("/")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        if parts[-1].endswith(PICKLED):
            node[parts[-1][:-len(PICKLED)]] = pickle.loads(np.asarray(v, dtype=np.uint8).tobytes())
        else:
            node[parts[-1]] = v
    return state


def restore(path, model, stepper, case_toml: str) -> None:
    """Load a checkpoint (collective).

    On the number of ranks that wrote it, every rank reads its own state. On another
    number, every rank reads all of them and takes its share
    (:meth:`parmca.model.Model.redistribute_state`): the grid by columns, the automata
    by the strip their position at the last neighbour search falls in, which is where an
    uninterrupted run on this number of ranks would have them.
    """
    import h5py

    comm = model.comm
    rank = comm.Get_rank()
    with h5py.File(path, "r", driver="mpio", comm=comm) as f:
        if _physics(f.attrs["case_toml"]) != _physics(case_toml):
            raise RuntimeError(f"checkpoint {path} belongs to a different case; restart with the case (and --set "
                               f"overrides) of the original run (only [output] and [layout] may change)")
        written_on = int(f.attrs["mpi_size"])
        if written_on == comm.Get_size():
            flat = _read_group(f[f"rank_{rank}"])
            state = _unflatten(flat)
        else:
            parts = [_read_group(f[f"rank_{r}"]) for r in range(written_on)]
            flat = parts[0]
            state = model.redistribute_state([_unflatten(p) for p in parts])
        stepper.step = int(f.attrs["step"])
        stepper._flushed = int(f.attrs["flushed"])
    model.set_state(state)
    if stepper.trace is not None:
        stepper.trace[...] = flat["stepper/trace"]
        stepper.trace_time[...] = flat["stepper/trace_time"]
        stepper.source_force[...] = flat["stepper/source_force"]
