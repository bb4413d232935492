"""Shared set-up of the hybrid-medium tests: run a case and its single-region references."""
from __future__ import annotations

import numpy as np
from mpi4py import MPI

from parmca.case import load_case
from parmca.timestep import substeps, time_step
from parmca.run import simulate

_cache: dict = {}


def run(name: str, overrides=(), dt: float | None = None):
    """Run a built-in case in memory on one rank (cached per set of overrides).

    Returns (case, times, traces (nrec, nt, 2), stepper).
    """
    over = tuple(overrides) + ((f"time.dt={dt!r}",) if dt else ())
    key = (name, over)
    if key not in _cache:
        case = load_case(name, over)
        st = simulate(case, MPI.COMM_SELF)
        _cache[key] = (case, st.trace_time.copy(), st.trace.copy(), st)
    return _cache[key]


def hybrid_and_reference(name: str, overrides=(), region: str | None = None, reference_overrides=()):
    """The hybrid run and the same case with the whole medium made of one region
    (default: the region holding the source), both with the hybrid's time step so that
    the traces compare sample by sample. With sub-steps an automata reference takes the
    automata's step and is sampled at the hybrid's (grid) steps. ``reference_overrides``
    apply to the reference alone (e.g. a depth the single region can fill)."""
    case = load_case(name, overrides)
    dt, _ = time_step(case)
    region = region or case.medium.regions[0]
    hyb = run(name, overrides, dt)
    alone = (f'medium.regions=["{region}"]', "medium.matching_lines=[]", *reference_overrides)
    m = substeps(case) if region == "mca" else 1
    if m > 1:
        ref = run(name, tuple(overrides) + alone + (f"output.receiver_interval={dt!r}",), dt / m)
        assert np.allclose(ref[1], hyb[1], rtol=0, atol=1e-9 * dt)
        ref = (ref[0], hyb[1], ref[2], ref[3])
    else:
        ref = run(name, tuple(overrides) + alone, dt)
    return hyb, ref


def line_misfits(names, got, ref, lines=("behind", "beside", "before")) -> dict:
    """Normalised L2 of ``got - ref`` over each receiver line (both components, the whole
    trace): the receivers whose names start with the line's name."""
    names = np.asarray(names)
    return {line: float(np.sqrt(np.sum((got[sel] - ref[sel]) ** 2) / np.sum(ref[sel] ** 2)))
            for line in lines for sel in [np.char.startswith(names, line)]}


def window(t, centre, half_width):
    return np.abs(t - centre) < half_width


def randomise_velocities(model, seed: int = 7, scale: float = 1e-3) -> None:
    """Random velocities on every grid node and automaton (and automaton spins), ghosts
    filled: a field with every mode up to the highest excited. The grid's nodes inside an
    automata zone (no part of the grid) stay at rest."""
    rng = np.random.default_rng(seed)
    g, a = model.solvers["grid"], model.solvers["mca"]
    o = g.owned_node_slice
    v = rng.normal(0, scale, g.node_velocity[o].shape)
    v[g.hole_nodes[o]] = 0.0
    g.node_velocity[o] = v
    g.refresh_ghosts()
    a.velocity[:] = rng.normal(0, scale, a.velocity.shape)
    a.omega[:] = rng.normal(0, scale, a.omega.shape)
    a.exchange_ghosts()


def momentum(model):
    """Total momentum (kg m/s per m) of grid nodes and automata."""
    g, a = model.solvers["grid"], model.solvers["mca"]
    return g.momentum() + (a.mass[:, None] * a.velocity).sum(axis=0)


def momentum_change(model):
    """Random velocities (:func:`randomise_velocities`), then a run to the end. Returns
    the change of the total momentum, its scale (the material nodes' mass times the
    velocities' size) and the number of steps."""
    from parmca.stepper import Stepper

    randomise_velocities(model)
    g = model.solvers["grid"]
    st = Stepper(model, progress_interval=1e9)
    p0 = momentum(model)
    while st.step < st.n_steps:
        st.advance()
    return momentum(model) - p0, np.abs(g.node_mass[~g.hole_nodes]).sum() * 1e-3, st.n_steps


def energy_and_momentum_drift(model, stepper, steps: int = 3000, settle: int = 100):
    """Advance ``stepper`` by ``settle`` steps, then by ``steps``, sampling every 100: the
    largest relative deviation of the total energy (grid kinetic + strain, automata
    kinetic + strain) from its value after ``settle`` steps, and the largest change of
    the total momentum over the grid's ``sum m |v|`` scale of 1e-3 velocities."""
    g = model.solvers["grid"]
    p0 = momentum(model)
    scale = np.abs(g.node_mass).sum() * 1e-3
    for _ in range(settle):
        stepper.advance()
    terms = model.energy_terms()
    assert all(np.isfinite(v) for v in terms.values()), terms
    e0 = sum(terms.values())
    dev, dp = 0.0, 0.0
    for n in range(steps):
        stepper.advance()
        if (n + 1) % 100 == 0:
            dev = max(dev, abs(sum(model.energy_terms().values()) / e0 - 1.0))
            dp = max(dp, float(np.abs(momentum(model) - p0).max()) / scale)
    return dev, dp
