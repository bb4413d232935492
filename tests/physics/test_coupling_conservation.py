"""Conservation across the matching line.

Reference: Newton's third law. The contacts act on the automata and, with the transposed
interpolation weights, oppositely on the grid nodes, so with free boundaries and no
loads the total momentum of nodes and automata (each mass counted once) stays constant
to round-off, whatever the motion; and the contacts exchange the same power on both
sides, so the total energy of a closed hybrid block (grid kinetic + strain, automata
kinetic + rotational + elastic, contacts' stored energy) is conserved to the accuracy of
the leapfrog scheme.
"""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.model import Model
from parmca.stepper import Stepper
from tests.physics.coupling_helpers import energy_and_momentum_drift, momentum_change, randomise_velocities

FREE_BLOCK = ("medium.x_min=-100.0", "medium.x_max=100.0", "medium.depth=100.0", "boundaries.left=free",
              "boundaries.right=free", "boundaries.bottom=free", "boundaries.top=free", "sources=[]",
              "receivers=[]", "time.duration=0.25")


@pytest.mark.parametrize("packing, mass", [("square", "lumped"), ("hex", "lumped"), ("square", "corrected")])
def test_momentum_is_conserved_to_round_off(packing, mass):
    """Also with the corrected grid mass, whose ``M_L - M_C`` has zero column sums."""
    case = load_case("plane-p-grid-to-mca", FREE_BLOCK + (f"mca.packing={packing}", f"grid.mass={mass}"))
    dp, scale, steps = momentum_change(Model(case, MPI.COMM_SELF))
    assert steps >= 300
    assert np.all(np.abs(dp) < 1e-12 * scale), f"momentum change {dp} of scale {scale:.3g}"


@pytest.mark.parametrize("d, packing", [(5.0, "square"), (2.5, "square"), (5.0, "hex")],
                         ids=["equal-size", "substeps", "hex"])
def test_energy_crossing_the_line_is_conserved(d, packing):
    """A plane P pulse passes from the grid into the automata of a closed block (free
    sides, nothing absorbs), with automata of the grid's pitch or half of it (two
    sub-steps per grid step). Between a time when the pulse is wholly in the grid and one
    when it is wholly in the automata, the energy the grid loses is what the automata and
    the contacts gain, within 0.1% of the transmitted energy.

    Energies at whole steps t_n: kinetic energies time-centred (1/2 m v(n-1/2).v(n+1/2)),
    grid strain energy and the automata's exact stored energy (pairs, mean stress,
    contacts) of the state at t_n. Measured: -5.2e-4 (equal size) and 3.6e-4 (two
    sub-steps) of the transmitted energy; -5.2e-4 with hexagonal rows (the line's
    contacts with their two-row windows, the top row's in-row contact with the surface
    row's membrane factor).
    """
    case = load_case("plane-p-grid-to-mca", ("medium.x_min=-900.0", "medium.x_max=900.0", "medium.depth=400.0",
                                             "boundaries.right=free", "receivers=[]", "time.duration=0.62",
                                             f"mca.d={d!r}", f"mca.packing={packing}"))
    model = Model(case, MPI.COMM_SELF)
    g, a = model.solvers["grid"], model.solvers["mca"]
    line = model.couplings[0]
    model.track_energy = lambda on: None  # the stepper would evaluate it at snapshots only
    st = Stepper(model, progress_interval=1e9)
    o = g.owned_node_slice
    mass = g.node_mass[o]
    history = []
    strain_prev = g.energies()["strain"]
    contact_prev = line.stored_energy()
    while st.step < st.n_steps:
        v_before = g.node_velocity[o].copy()
        st.advance()
        v_after = g.node_velocity[o]
        ke = 0.5 * float(np.sum(mass * np.einsum("ikc,ikc->ik", v_before, v_after)))
        e_mca = a.energies()
        history.append((st.step - 1, ke + strain_prev, e_mca["total"], contact_prev))
        strain_prev = g.energies()["strain"]
        contact_prev = line.stored_energy()
    h = np.array(history)
    t = h[:, 0] * st.dt
    vp = case.materials["rock"].vp
    delay = 1.2 / case.sources[0].frequency
    # pulse centre at x = -450 (wholly in the grid) and at x = +450 (wholly in the automata)
    n1 = int(np.argmin(np.abs(t - (450.0 / vp + delay))))
    n2 = int(np.argmin(np.abs(t - (1350.0 / vp + delay))))
    e_grid, e_mca, e_c = h[:, 1], h[:, 2], h[:, 3]
    transmitted = e_mca[n2] - e_mca[n1]
    assert transmitted > 0.5 * e_grid[n1], "the pulse did not cross"
    balance = (e_grid[n2] - e_grid[n1]) + (e_mca[n2] - e_mca[n1]) + (e_c[n2] - e_c[n1])
    print(f"d = {d:g} m: energy balance {balance / transmitted:.2e} of the transmitted energy")
    assert abs(balance) < 1e-3 * transmitted, f"energy balance {balance:.4g} of {transmitted:.4g} J/m"


#: the same block stacked from the top down: automata over the grid, a horizontal line
HORIZONTAL = ('medium.stacking="z"', 'medium.regions=["mca", "grid"]', "medium.matching_lines=[-50.0]")


def _random_block(packing, ratio, extra=()):
    """A closed hybrid block (free sides) with random velocities on every node and automaton:
    all modes up to the grid's and the automata's highest are excited."""
    case = load_case("plane-p-grid-to-mca", FREE_BLOCK + (f"mca.packing={packing}", f"mca.d={5.0 / ratio!r}",
                                                          "time.duration=4.0") + tuple(extra))
    model = Model(case, MPI.COMM_SELF)
    randomise_velocities(model)
    model.track_energy(True)
    return model


@pytest.mark.parametrize("packing, ratio, line", [("square", 2, "vertical"), ("hex", 3, "vertical"),
                                                 ("square", 2, "horizontal")])
def test_substeps_are_stable_and_keep_energy_and_momentum(packing, ratio, line):
    """Automata ``1/ratio`` of the pitch take ``ratio`` sub-steps per grid step, with the
    grid's two node columns at the line (:meth:`parmca.grid.GridSolver.subcycle_edge`).
    Multi-time-step schemes can be weakly unstable where the coarse step resonates with
    fast modes, so the test excites every mode (random velocities) in a closed block with
    no damping at all (hourglass viscosity 0) and runs 3000 grid steps.

    Reference: energy and momentum conservation. The energy (grid kinetic + strain,
    automata kinetic + rotational + stored, contacts) stays within 5% of its value after
    100 steps and shows no growth: measured 3.2% (square, 2 sub-steps), 2.4% (hex, 3)
    and 3.4% (square, 2, horizontal line), while the common step (``mca.substeps=1``)
    gives 3.7%: this is the fluctuation of the energy measure for a field at the highest
    frequencies, not a drift. Over 12000 steps (by hand) the largest deviation in the
    last quarter is below that of the first (square 2: 2.6% against 3.2%; hex 3: 2.2%
    against 2.7%; horizontal: 2.6% against 3.4%). Momentum is exact: the first coarse
    node column takes each fine zone's impulse at the zone's own sub-steps, so every
    impulse has its opposite; measured 5e-16 to 1.1e-15 of ``sum m |v|`` (the same
    bound as the common step's test above).
    """
    model = _random_block(packing, ratio, ("grid.hourglass=0.0",) + (HORIZONTAL if line == "horizontal" else ()))
    assert model.substeps == ratio
    dev, dp = energy_and_momentum_drift(model, Stepper(model, progress_interval=1e9))
    print(f"{packing}, {ratio} sub-steps, {line} line: energy within {dev:.2%}, momentum error {dp:.2e}")
    assert dev < 0.05, f"energy deviates by {dev:.3%} over 3000 steps"
    assert dp < 1e-12, f"momentum changes by {dp:.3g} of sum m|v|"
