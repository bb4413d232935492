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


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_momentum_is_conserved_to_round_off(packing):
    case = load_case("plane-p-grid-to-mca", FREE_BLOCK + (f"mca.packing={packing}",))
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
