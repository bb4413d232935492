"""The time loop: the paper's step order, the common time step, receivers, snapshots, progress.

One step of a run, with velocities at half steps (leapfrog) in both regions:

1. every region computes its forces from the state at ``t_n`` (grid: zone stresses,
   hourglass, sources; MCA: pair forces and torques);
2. the matching lines add the contacts' forces to the interfacial automata and their
   reactions to the interface nodes (paper steps 2 and 5, :mod:`parmca.coupling`);
3. every region advances velocities to ``t_{n+1/2}``; the matching lines hand the
   interface nodes' new velocities to the automata (paper step 3); every region
   advances positions to ``t_{n+1}``;
4. every region updates its internal state (grid: strain rates, stresses; MCA: pair
   responses, fracture, contacts, migration) for the next step.

Grid and MCA work of a rank that holds both is done in the same pass, which gives the
same result as doing the grid first: the regions interact only through step 2.

With automata smaller than the grid pitch the automata take ``substeps`` steps of
``h = dt / substeps`` per grid step (:func:`parmca.timestep.substeps`), and so do the two
grid node columns (rows, at a horizontal line) at the matching line and the zones touching them
(:meth:`parmca.grid.GridSolver.subcycle_edge`; around automata zones the grid nodes of
their edges, :meth:`parmca.grid.GridSolver.subcycle_rectangles`): the rest of the grid does steps 1, 3
with ``dt``, then steps 1-4 run ``substeps`` times for the automata, the contacts and
the grid's edge, then the grid's other zones take step 4. Every force on an automaton or
a fine node is then evaluated at its own sub-step; the coarse grid meets the fine edge
through its first coarse node column (row), which takes each edge zone's impulse at
that zone's sub-steps, so that total momentum stays exact.
"""
from __future__ import annotations

import logging
import math
import time

import numpy as np
from mpi4py import MPI

from .receivers import Receiver

log = logging.getLogger("parmca")


class Cadence:
    """Which steps record receivers and snapshots."""

    def __init__(self, dt: float, n_steps: int, receiver_interval: float, snapshot_interval: float,
                 duration: float):
        self.sample_every = max(1, int(round(receiver_interval / dt))) if receiver_interval > 0 else 1
        # samples are taken at the start of steps 0 .. n_steps-1 (the velocity at t_n needs
        # the half steps on both sides of it)
        self.n_samples = (n_steps - 1) // self.sample_every + 1
        if snapshot_interval <= 0:
            snapshot_interval = duration / 10
        self.snapshot_every = max(1, int(round(snapshot_interval / dt)))
        self.n_snapshots = n_steps // self.snapshot_every + 1


def format_seconds(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60:d}:{s % 60:02d}"


class Stepper:
    """Advance a :class:`parmca.model.Model` in time and write its output.

    Parameters
    ----------
    model : parmca.model.Model
    runfile : parmca.output.runfile.RunFile or None
    progress_interval : float
        Wall seconds between progress lines on rank 0.
    checkpointer : callable or None
        ``checkpointer(step, force)`` is called after every step; it decides itself
        whether to write (interval, or a pending SIGTERM/SIGUSR1) and returns True when
        the run must stop after the checkpoint.
    """

    def __init__(self, model, runfile=None, progress_interval: float = 5.0, checkpointer=None):
        self.model = model
        self.runfile = runfile
        self.progress_interval = progress_interval
        self.checkpointer = checkpointer
        case = model.case
        self.dt = model.dt
        self.n_steps = model.n_steps
        self.cadence = Cadence(self.dt, self.n_steps, case.output.receiver_interval,
                               case.output.snapshot_interval, case.time.duration)
        names, positions = case.receiver_points()
        self.receiver = Receiver(names, positions, model.comm)
        self.step = 0
        root = model.comm.Get_rank() == 0
        ns = self.cadence.n_samples
        self.trace = np.zeros((len(names), ns, 2)) if root else None
        self.trace_time = np.zeros(ns) if root else None
        self.source_force = np.zeros((len(model.source_positions), ns, 2)) if root else None
        #: broken pairs of the whole medium at the sample times (rank 0; filled at each flush)
        self.broken_pairs = np.zeros(ns, np.int64) if root else None
        # this rank's share of that count at each sample time (every pair is counted by
        # one rank, :meth:`parmca.model.Model.broken_pair_count`), summed over the ranks
        # on rank 0 at each flush: one reduction per flush, not per sample
        self._broken_local = np.zeros(ns, np.int64)
        self._reduced = 0
        self._flushed = 0
        #: ``(step, sample)``: the reduced receiver sample taken at the end of the step
        #: before ``step`` (rank 0; None elsewhere), that step's ``before`` (:meth:`advance`)
        self._carry = None
        self.timers = {name: 0.0 for name in ("grid", "mca", "coupling", "output")}
        # with sub-steps: what takes the grid step, and what takes the sub-steps
        self._coarse_regions = [r for r in model.regions if r.name == "grid"]
        self._fine_regions = [r.fine if r.name == "grid" else r for r in model.regions]

    # -- one step ------------------------------------------------------------------
    def advance(self) -> None:
        """One step from ``t_n`` to ``t_{n+1}``.

        Receivers are sampled before and after the step: the half-step velocities on
        both sides of ``t_n``. A region alone takes its fused ``step`` (bit-for-bit the
        same as its four phases); regions joined by matching lines take the phases in
        the order of the module docstring.

        Each rank takes its part of both samples and of the sources' forces without a
        message, and one reduction at the end of the step sums them on rank 0
        (:meth:`_record`). When the step before was sampled and its sample ``after`` was
        taken at its end (every step sampled, no sub-steps), that sample is this step's
        ``before``: nothing changes the velocities between two steps, so it is the
        same bits, and it is neither taken nor reduced again. Code that changes the
        state between two calls (a restart does) calls :meth:`drop_carried_sample`.
        """
        m, dt = self.model, self.dt
        t = self.step * dt
        tm = self.timers
        sampling = self.step % self.cadence.sample_every == 0
        # the automata's stored energy costs a pass and an exchange: only for snapshots
        m.track_energy((self.step + 1) % self.cadence.snapshot_every == 0)
        before = None
        if sampling:
            carried, self._carry = self._carry, None
            if carried is not None and carried[0] == self.step:
                before = carried[1]  # rank 0's reduced sample (None elsewhere)
                before_local = None
            else:
                before_local = self.receiver.local(m.regions)
            # the pairs broken by t_n (breaks happen at the end of a step)
            self._broken_local[self.step // self.cadence.sample_every] = m.broken_pair_count()
        if not m.couplings:
            for r in m.regions:
                c0 = time.perf_counter()
                r.solver.step(dt, t)
                tm[r.name] += time.perf_counter() - c0
        elif m.substeps > 1:
            after_local = self._subcycled_step(t, sampling)
        else:
            self._coupled_step(t)
        if sampling and not m.substeps > 1:
            after_local = self.receiver.local(m.regions)
        if sampling:
            after = self._record(self.step // self.cadence.sample_every, t, before, before_local, after_local)
            if self.cadence.sample_every == 1 and not m.substeps > 1:
                self._carry = (self.step + 1, after)
        self.step += 1

    def drop_carried_sample(self) -> None:
        """Take the next step's receiver sample ``before`` afresh (after the state was
        set from outside the time loop, as :func:`parmca.output.checkpoint.restore` does)."""
        self._carry = None

    def _phase(self, method, *args, regions=None):
        for r in self.model.regions if regions is None else regions:
            c0 = time.perf_counter()
            getattr(r, method)(*args)
            self.timers[r.name] += time.perf_counter() - c0

    def _couple(self, method):
        c0 = time.perf_counter()
        for line in self.model.couplings:
            getattr(line, method)()
        self.timers["coupling"] += time.perf_counter() - c0

    def _coupled_step(self, t: float) -> None:
        dt = self.dt
        self._phase("compute_forces", t)
        self._couple("exchange_forces")
        self._phase("advance_velocity", dt)
        self._couple("exchange_velocities")
        self._phase("advance_position", dt)
        self._phase("update_internal", dt)

    def _subcycled_step(self, t: float, sampling: bool):
        """One grid step with ``substeps`` automaton steps (see the module docstring).

        Returns this rank's part of the receiver sample taken after the first sub-step
        (the half steps after ``t`` are ``t + dt/2`` for the coarse grid and ``t + h/2``
        for the automata and the grid's edge; :meth:`parmca.receivers.Receiver.local`),
        or None when not ``sampling``.
        """
        m, dt = self.model, self.dt
        ns = m.substeps
        h = dt / ns
        grid, fine = self._coarse_regions, self._fine_regions
        self._phase("compute_forces", t, regions=grid)
        self._phase("advance_velocity", dt, regions=grid)
        self._phase("advance_position", dt, regions=grid)
        after = None
        for k in range(ns):
            self._phase("compute_forces", t + k * h, regions=fine)
            self._couple("exchange_forces")
            self._phase("advance_velocity", h, regions=fine)
            self._couple("exchange_velocities")
            self._phase("advance_position", h, regions=fine)
            self._phase("update_internal", h, regions=fine)
            if k == 0 and sampling:
                after = self.receiver.local(m.regions)
        self._phase("update_internal", dt, regions=grid)
        return after

    def _record(self, k: int, t: float, before, before_local, after_local):
        """Receivers at whole steps: the mean of the half-step velocities around ``t``.

        One reduction (collective) sums this rank's part of the sample after the step,
        of the sample before it unless ``before`` is given (rank 0's reduced sample), and
        of the sources' forces at ``t``. Returns rank 0's reduced sample after the step
        (None elsewhere)."""
        m = self.model
        parts = [after_local] if before_local is None else [before_local, after_local]
        velocities, forces = self.receiver.reduce(parts, m.local_source_forces(t))
        if velocities is None:
            return None
        after = velocities[-1]
        if before_local is not None:
            before = velocities[0]
        self.trace[:, k] = 0.5 * (before + after)
        self.trace_time[k] = t
        self.source_force[:, k] = forces
        return after

    # -- output --------------------------------------------------------------------
    def write_snapshot(self) -> None:
        if self.runfile is None:
            return
        idx = self.step // self.cadence.snapshot_every
        self.runfile.write_snapshot_meta(idx, self.step * self.dt, self.step)
        self.model.write_snapshot(self.runfile, idx)
        self.runfile.write_energy(idx, self.step * self.dt, self.model.energy_terms())

    def _samples_done(self) -> int:
        done = (self.step - 1) // self.cadence.sample_every + 1 if self.step > 0 else 0
        return min(done, self.cadence.n_samples)

    def _reduce_broken(self) -> None:
        """Sum the ranks' broken-pair counts of the samples taken since the last call into
        :attr:`broken_pairs` on rank 0 (collective; integers, so rank-invariant)."""
        first, stop = self._reduced, self._samples_done()
        if stop <= first:
            return
        out = np.zeros(stop - first, np.int64)
        self.model.comm.Reduce(self._broken_local[first:stop], out, op=MPI.SUM, root=0)
        if self.broken_pairs is not None:
            self.broken_pairs[first:stop] = out
        self._reduced = stop

    def flush(self) -> None:
        """Write receiver samples taken since the last flush and mark the file valid;
        warn when damage has reached the automata next to a matching line."""
        self._reduce_broken()
        watch = getattr(self.model, "edge_watch", None)
        if watch is not None:
            watch.check(self.model.solvers.get("mca"))
        if self.runfile is None:
            return
        first, stop = self._flushed, self._samples_done()
        root = self.trace is not None
        self.runfile.write_receivers(first, self.trace_time[first:stop] if root else None,
                                     self.trace[:, first:stop] if root else None,
                                     self.source_force[:, first:stop] if root else None,
                                     self.broken_pairs[first:stop] if root else None)
        self._flushed = stop
        self.runfile.mark_valid(self.step, self.step * self.dt)

    # -- the loop ------------------------------------------------------------------
    def run(self) -> bool:
        """Run to the end (or to a checkpoint-and-stop request). Returns True if finished."""
        wall0 = time.perf_counter()
        last_print = wall0
        step0 = self.step
        if self.step % self.cadence.snapshot_every == 0:
            self.write_snapshot()
        stop_early = False
        while self.step < self.n_steps:
            self.advance()
            o0 = time.perf_counter()
            if self.step % self.cadence.snapshot_every == 0:
                self.write_snapshot()
                self.flush()
            if self.checkpointer is not None and self.checkpointer(self):
                stop_early = True
            self.timers["output"] += time.perf_counter() - o0
            now = time.perf_counter()
            if now - last_print >= self.progress_interval or self.step == self.n_steps or stop_early:
                rate = (self.step - step0) / max(now - wall0, 1e-9)
                eta = (self.n_steps - self.step) / rate if rate > 0 else math.inf
                log.info("step %d/%d  t = %.5g s  dt = %.4g s  %.1f steps/s  remaining %s",
                         self.step, self.n_steps, self.step * self.dt, self.dt, rate, format_seconds(eta))
                last_print = now
            if stop_early:
                break
        self.flush()
        return self.step >= self.n_steps
