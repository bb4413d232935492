"""``parmca run``: case -> output folder -> model -> time loop -> file that says it finished."""
from __future__ import annotations

import datetime as _dt
import logging
import os
import shutil
import time
from pathlib import Path

from .case import CaseError, case_toml, load_case
from .case.zones import zone_side_warnings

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
    from .output.checkpoint import EXIT_STOPPED, Checkpointer, restore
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
    for warning in zone_side_warnings(case) if rank0 else ():
        log.warning("%s", warning)
    path = out_dir / OUTPUT_NAME
    toml_text = case_toml(case)
    stepper = Stepper(model, progress_interval=case.output.progress_interval)
    if restart is None:
        names, positions = case.receiver_points()
        runfile = RunFile(path, comm, case_toml=toml_text, case_name=case.case.name,
                          layout_text=model.layout.describe(), receiver_names=names, receiver_positions=positions,
                          source_positions=model.source_positions, n_samples=stepper.cadence.n_samples,
                          n_snapshots=stepper.cadence.n_snapshots, dt=model.dt, command_line=command_line,
                          energy_terms=model.ENERGY_TERMS, **model.output_shapes())
        model.write_static(runfile)
    else:
        if not path.is_file():
            raise CaseError(f"--restart: no output file {path} to continue; give --out with the folder of the "
                            f"interrupted run")
        restore(restart, model, stepper, toml_text)
        runfile = RunFile.reopen(path, comm)
        log.info("restarted from %s at step %d", restart, stepper.step)
    stepper.runfile = runfile
    checkpointer = Checkpointer(out_dir, model, stepper, toml_text, case.output.checkpoint_interval)
    wall = time.perf_counter()
    stepper.checkpointer = checkpointer
    try:
        finished = stepper.run()
    finally:
        checkpointer.uninstall()
    # Closing is collective: on an exception above we must not reach it (the other ranks
    # are elsewhere); the file then keeps finished = false and its last_valid_step.
    again = restart_command(case_name, overrides, out_dir, checkpointer.path, comm.Get_size())
    if not finished:
        status = (f"incomplete: stopped after a checkpoint at step {stepper.step} of {stepper.n_steps}; "
                  f"continue with {again}")
    else:
        status = None
    runfile.close(finished, status)
    if finished and rank0:
        from .output.xdmf import write_xdmf
        write_xdmf(path)
    elapsed = time.perf_counter() - wall
    log.info("%s %d steps in %.1f s; timers (s): %s", "finished" if finished else "stopped after", stepper.step, elapsed,
             ", ".join(f"{k} {v:.2f}" for k, v in stepper.timers.items()))
    log.info("output: %s", path)
    if not finished:
        # the stopped run's output is incomplete: what to do is continue it, not plot it
        # (other ranks print warnings too: this one once, from rank 0)
        if rank0:
            log.warning("stopped early at step %d of %d after writing %s; continue the run with:\n    %s",
                        stepper.step, stepper.n_steps, checkpointer.path, again)
        return EXIT_STOPPED
    log.info("plot it: python postprocess/figures.py %s", path)
    return 0


def restart_command(case_name, overrides, out_dir, checkpoint, nranks: int) -> str:
    """The command line that continues a stopped run from ``checkpoint`` (the same case and
    overrides; the rank count may change, see docs/output.md)."""
    import shlex

    words = (["mpirun", "-n", str(nranks)] if nranks > 1 else []) + ["parmca", "run"]
    if case_name is not None:
        words.append(str(case_name))
    for item in overrides:
        words += ["--set", item]
    words += ["--out", str(out_dir), "--restart", str(checkpoint)]
    return " ".join(shlex.quote(w) for w in words)


def simulate(case, comm, progress_interval: float = 1e9):
    """Run a validated case in memory, without output files (tests, notebooks).

    Returns
    -------
    stepper : parmca.stepper.Stepper
        ``stepper.trace`` (nrec, nt, 2), ``stepper.trace_time`` (nt,) and
        ``stepper.source_force`` (nsrc, nt, 2) and ``stepper.broken_pairs`` (nt,), the
        medium's broken pairs at the sample times, are filled on rank 0;
        ``stepper.model`` holds the solvers.
    """
    from .model import Model
    from .stepper import Stepper

    model = Model(case, comm)
    stepper = Stepper(model, runfile=None, progress_interval=progress_interval)
    stepper.run()
    return stepper
