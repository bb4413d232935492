"""``parmca run``: case -> output folder -> model -> time loop -> file that says it finished."""
from __future__ import annotations

import datetime as _dt
import logging
import os
import shutil
import time
from pathlib import Path

from .case import CaseError, case_toml, load_case

log = logging.getLogger("parmca")

OUTPUT_NAME = "parmca.h5"


def prepare_output_dir(out, case_name: str, force: bool, comm) -> Path:
    """Decide and create the output folder on rank 0; every rank gets the same answer.

    An existing folder that holds a run is only replaced with ``force``.
    """
    error = None
    path = None
    if comm.Get_rank() == 0:
        if out is None:
            stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
            out = Path("runs") / f"{case_name}-{stamp}"
        path = Path(out)
        if path.exists() and not path.is_dir():
            error = f"--out {path}: exists and is not a folder"
        elif path.exists() and any(path.iterdir()):
            if not force:
                error = (f"--out {path}: the folder exists and holds an earlier run; "
                         f"pass --force to overwrite it or choose another --out")
            else:
                for child in path.iterdir():
                    if child.is_dir():
                        shutil.rmtree(child)
                    else:
                        child.unlink()
        if error is None:
            path.mkdir(parents=True, exist_ok=True)
    error, path = comm.bcast((error, path), root=0)
    if error:
        raise CaseError(error)
    return path


def _inject_fault(comm) -> None:
    """Test aid: ``PARMCA_FAULT_RANK=R`` raises on rank R only, before the first collective
    call, to prove that an exception on one rank takes the whole job down."""
    fault = os.environ.get("PARMCA_FAULT_RANK")
    if fault is not None and fault.strip().isdigit() and int(fault) == comm.Get_rank():
        raise RuntimeError(f"fault injected on rank {comm.Get_rank()} by PARMCA_FAULT_RANK")


def run_case(case_name, overrides, comm, *, out=None, force=False, restart=None, command_line=None) -> int:
    """Run a case and write its output; returns the exit code."""
    from .model import Model
    from .output.checkpoint import Checkpointer, restore
    from .output.hdf5 import require_parallel_h5py
    from .output.runfile import RunFile
    from .stepper import Stepper

    require_parallel_h5py()
    case = load_case(case_name, overrides)
    model = Model(case, comm, build=False)  # validates layout and time step before any output is touched
    _inject_fault(comm)
    if restart is not None:
        out_dir = Path(out) if out is not None else Path(restart).resolve().parent
    else:
        out_dir = prepare_output_dir(out, case.case.name, force, comm)
    model.build()
    rank0 = comm.Get_rank() == 0
    log.info("case %s: %s", case.case.name, case.case.description)
    log.info("layout: %s", model.layout.describe().replace("\n", "\n    "))
    log.info("dt = %.4g s, %d steps to t = %.4g s; output in %s", model.dt, model.n_steps,
             case.time.duration, out_dir)
    path = out_dir / OUTPUT_NAME
    toml_text = case_toml(case)
    runfile = RunFile(path, comm, case_toml=toml_text, case_name=case.case.name,
                      layout_text=model.layout.describe(), receiver_names=case.receiver_points()[0],
                      receiver_positions=case.receiver_points()[1], source_positions=model.source_positions,
                      n_samples=0, n_snapshots=0, dt=model.dt, command_line=command_line,
                      **model.output_shapes(), defer=True)
    stepper = Stepper(model, runfile, progress_interval=case.output.progress_interval)
    runfile.create_datasets(stepper.cadence.n_samples, stepper.cadence.n_snapshots)
    model.write_static(runfile)
    checkpointer = Checkpointer(out_dir, model, stepper, toml_text, case.output.checkpoint_interval)
    if restart is not None:
        restore(restart, model, stepper, toml_text)
        log.info("restarted from %s at step %d", restart, stepper.step)
    wall = time.perf_counter()
    finished = False
    try:
        stepper.checkpointer = checkpointer
        finished = stepper.run()
    finally:
        checkpointer.uninstall()
        status = None if finished else (
            f"incomplete: stopped at step {stepper.step} of {stepper.n_steps}; a checkpoint was written, "
            f"continue with parmca run --restart" if checkpointer.stopped else None)
        try:
            runfile.close(finished, status)
        except Exception:  # noqa: BLE001 - the original error matters more
            if finished:
                raise
    if finished and rank0:
        from .output.xdmf import write_xdmf
        write_xdmf(path)
    elapsed = time.perf_counter() - wall
    log.info("finished %d steps in %.1f s; timers (s): %s", stepper.step, elapsed,
             ", ".join(f"{k} {v:.2f}" for k, v in stepper.timers.items()))
    log.info("output: %s", path)
    log.info("plot it: python postprocess/figures.py %s", path)
    return 0
