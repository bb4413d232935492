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

FREE_BLOCK = ("medium.x_min=-100.0", "medium.x_max=100.0", "medium.depth=100.0", "boundaries.left=free",
              "boundaries.right=free", "boundaries.bottom=free", "boundaries.top=free", "sources=[]",
              "receivers=[]", "time.duration=0.25")


def momentum(model):
    g, a = model.solvers["grid"], model.solvers["mca"]
    return g.momentum() + (a.mass[:, None] * a.velocity).sum(axis=0)


@pytest.mark.parametrize("packing, mass", [("square", "lumped"), ("hex", "lumped"), ("square", "corrected")])
def test_momentum_is_conserved_to_round_off(packing, mass):
    """Also with the corrected grid mass, whose ``M_L - M_C`` has zero column sums."""
    case = load_case("plane-p-grid-to-mca", FREE_BLOCK + (f"mca.packing={packing}", f"grid.mass={mass}"))
    model = Model(case, MPI.COMM_SELF)
    rng = np.random.default_rng(7)
    g, a = model.solvers["grid"], model.solvers["mca"]
    g.node_velocity[g.owned_node_slice] = rng.normal(0, 1e-3, g.node_velocity[g.owned_node_slice].shape)
    g.refresh_ghosts()
    a.velocity[:] = rng.normal(0, 1e-3, a.velocity.shape)
    a.omega[:] = rng.normal(0, 1e-3, a.omega.shape)
    a.exchange_ghosts()
    st = Stepper(model, progress_interval=1e9)
    p0 = momentum(model)
    scale = np.abs(g.node_mass).sum() * 1e-3
    assert st.n_steps >= 300
    while st.step < st.n_steps:
        st.advance()
    p1 = momentum(model)
    assert np.all(np.abs(p1 - p0) < 1e-12 * scale), f"momentum change {p1 - p0} of scale {scale:.3g}"


def test_energy_crossing_the_line_is_conserved():
    """A plane P pulse passes from the grid into the automata of a closed block (free
    sides, nothing absorbs). Between a time when the pulse is wholly in the grid and one
    when it is wholly in the automata, the energy the grid loses is what the automata and
    the contacts gain, within 0.1% of the transmitted energy.

    Energies at whole steps t_n: kinetic energies time-centred (1/2 m v(n-1/2).v(n+1/2)),
    grid strain energy and the automata's exact stored energy (pairs, mean stress,
    contacts) of the state at t_n.
    """
    case = load_case("plane-p-grid-to-mca", ("medium.x_min=-900.0", "medium.x_max=900.0", "medium.depth=400.0",
                                             "boundaries.right=free", "receivers=[]", "time.duration=0.62"))
    model = Model(case, MPI.COMM_SELF)
    g, a = model.solvers["grid"], model.solvers["mca"]
    line = model.couplings[0]
    model.track_energy = lambda on: None  # the stepper would evaluate it at snapshots only
    st = Stepper(model, progress_interval=1e9)
    o = g.owned_node_slice
    mass = g.node_mass[o]
    history = []
    strain_prev = g.strain_energy()
    contact_prev = line.stored_energy()
    while st.step < st.n_steps:
        v_before = g.node_velocity[o].copy()
        st.advance()
        v_after = g.node_velocity[o]
        ke = 0.5 * float(np.sum(mass * np.einsum("ikc,ikc->ik", v_before, v_after)))
        e_mca = a.energies()
        history.append((st.step - 1, ke + strain_prev, e_mca["total"], contact_prev))
        strain_prev = g.strain_energy()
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
    assert abs(balance) < 1e-3 * transmitted, f"energy balance {balance:.4g} of {transmitted:.4g} J/m"
