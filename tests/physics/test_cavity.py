"""A pressurised cavity in the automata against the analytic cylindrical P wave.

``cavity-mca`` (a 10 m hole deep in elastic automata, a Ricker pressure of 100 Hz on its
wall, receivers 20-60 m from its axis along a lattice axis and a diagonal) against
:func:`parmca.reference.cavity.cavity_velocity`, each receiver compared up to the first
arrival of a wave reflected by a side of the medium (the mirror images of the hole).
The reference itself is checked first: Lame's static limit, causality, the radial
equation of motion and the wall's traction by finite differences.

Measured (this version, normalised L2 of the radial velocity, receivers 20-60 m):
square, corrected mass, d = 1 m (10 automata across the radius, 30 per P wavelength):
0.039-0.086; d = 0.5 m: 0.019-0.046, each receiver 1.9-2.4x closer: first order in
d / a. That is the wall: a staircase of lattice faces whose automata miss one or two
pairs and are not corrected as a straight free side is (parmca/mca/surface.py; crack
faces are not either), an O(d) layer of another stiffness around the hole; their
peaks are 2-5% high at 20 m, 1-4% at d = 0.5 m. Hexagonal, d = 1 m: 0.022-0.077;
nu = 0.35 and rho = 1800: 0.028-0.074.
"""
import math

import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import CaseError, load_case
from parmca.loads import Cavity
from parmca.mca import MCASpec
from parmca.mca.loads import cavity_wall
from parmca.mca.packing import centre, geometry, n_columns, n_rows
from parmca.reference.cavity import cavity_velocity
from parmca.run import simulate
from parmca.sources import RickerSource, StepSource, time_function

RHO, VP, VS = 2500.0, 3000.0, 1732.0508


# -- the reference ----------------------------------------------------------------------
def test_reference_static_limit_and_causality():
    """A step pressure leaves Lame's ``u_r = p a^2 / (2 mu r)`` (to 1e-3 at 0.4 s: the
    cylindrical wave's tail decays like 1/t); nothing moves before ``(r - a) / vp``
    (measured 1.6e-7 of the peak: the spectrum is cut where it falls below 1e-7)."""
    a, p = 10.0, 1e6
    t = np.arange(0.0, 0.4, 1e-4)
    r = np.array([10.0, 20.0, 40.0])
    u = cavity_velocity(r, t, rho=RHO, vp=VP, vs=VS, radius=a, pressure=p, stf=StepSource(0.002),
                        output="displacement")
    assert np.allclose(u[:, -1], p * a * a / (2.0 * RHO * VS ** 2 * r), rtol=1e-3)
    for row, rr in zip(u, r):
        early = t < (rr - a) / VP - 2e-4
        assert np.abs(row[early]).max(initial=0.0) < 1e-6 * np.abs(row).max()


def test_reference_satisfies_the_equation_of_motion_and_the_wall_traction():
    """Finite differences of the returned field: ``rho u_tt = (lambda + 2 mu)(u_rr + u_r /
    r - u / r^2)`` at 30 m and ``sigma_rr(a) = -p(t)`` at the wall, both to 1e-3 of their
    scale (measured 1.3e-4 and 3e-5: the differences' own error)."""
    a, p, stf = 10.0, 1e6, RickerSource(100.0, 0.012)
    t = np.arange(0.0, 0.06, 2e-5)
    h = 0.1
    U = cavity_velocity(np.array([30.0 - h, 30.0, 30.0 + h]), t, rho=RHO, vp=VP, vs=VS, radius=a, pressure=p,
                        stf=stf, output="displacement")
    u_rr = (U[2] - 2 * U[1] + U[0]) / h ** 2
    u_r = (U[2] - U[0]) / (2 * h)
    lhs = RHO * np.gradient(np.gradient(U[1], t), t)
    rhs = RHO * VP ** 2 * (u_rr + u_r / 30.0 - U[1] / 900.0)
    assert np.abs(lhs - rhs)[5:-5].max() < 1e-3 * np.abs(lhs).max()
    h = 0.05
    W = cavity_velocity(np.array([a, a + h, a + 2 * h]), t, rho=RHO, vp=VP, vs=VS, radius=a, pressure=p, stf=stf,
                        output="displacement")
    lam = RHO * (VP ** 2 - 2 * VS ** 2)
    s_rr = RHO * VP ** 2 * (-3 * W[0] + 4 * W[1] - W[2]) / (2 * h) + lam * W[0] / a
    assert np.abs(s_rr + p * stf(t)).max() < 1e-3 * p


# -- the wall load ----------------------------------------------------------------------
@pytest.mark.parametrize("packing", ["square", "hex"])
def test_wall_load_closes_on_itself_and_pushes_outwards(packing):
    """The wall's face vectors sum to zero (a uniform pressure puts no net force on the
    medium: momentum is the other loads'), every wall automaton is pushed away from the
    hole, and the outward push ``sum L n . e_r`` is the circle's ``2 pi a`` within 5%
    (the staircase of faces, its automata half a size outside the circle: measured
    +1.4% to +2.7% at 9.3-10 automata across the radius) for a centre off the lattice."""
    d = 1.0
    g = geometry(packing, d)
    ncols, nrows = n_columns(d, -40.0, 40.0), n_rows(packing, d, -80.0, 0.0)
    cav = Cavity(x=0.37, z=-40.21, radius=9.3, magnitude=1.0, stf=StepSource(1.0))
    spec = MCASpec(packing=packing, d=d, x0=-40.0, x1=40.0, z0=-80.0, z1=0.0, rho=RHO, vp=VP, vs=VS,
                   present=lambda x, z: ~cav.contains(x, z))
    gids, vec = cavity_wall(spec, g, ncols, nrows, cav)
    x, z = centre(packing, d, spec.x0, spec.z1, gids // nrows, gids % nrows)
    er = np.column_stack([x - cav.x, z - cav.z]) / np.hypot(x - cav.x, z - cav.z)[:, None]
    assert np.abs(vec.sum(axis=0)).max() < 1e-12 * np.abs(vec).sum()
    assert np.all((vec * er).sum(axis=1) > 0)
    push = (vec * er).sum()
    assert abs(push / (2 * math.pi * cav.radius) - 1) < 0.05
    assert not cav.contains(x, z).any()


# -- the automata against the reference ---------------------------------------------------
def misfits(extra=()):
    """Normalised L2 misfits of the radial velocity at each receiver, each up to the
    first arrival from a mirror image of the hole across a side of the medium."""
    case = load_case("cavity-mca", extra)
    st = simulate(case, MPI.COMM_SELF)
    _, pts = case.receiver_points()
    src, mat, md = case.sources[0], case.materials["rock"], case.medium
    t = np.asarray(st.trace_time)
    dxy = pts - np.array([src.x, src.z])
    r = np.hypot(dxy[:, 0], dxy[:, 1])
    vr = (st.trace[:, :, 0] * dxy[:, :1] + st.trace[:, :, 1] * dxy[:, 1:]) / r[:, None]
    ref = cavity_velocity(r, t, rho=mat.rho, vp=mat.vp, vs=mat.vs, radius=src.radius, pressure=src.magnitude,
                          stf=time_function(src))
    images = [(2 * md.x_min - src.x, src.z), (2 * md.x_max - src.x, src.z), (src.x, -src.z),
              (src.x, -2 * md.depth - src.z)]
    out = []
    for i in range(r.size):
        far = min(math.hypot(pts[i, 0] - ix, pts[i, 1] - iz) for ix, iz in images)
        # the Ricker starts some 1/f before its centre, 1.2/f
        w = t < (far - src.radius) / mat.vp + 0.2 / src.frequency
        out.append(np.sqrt(((vr[i, w] - ref[i, w]) ** 2).sum() / (ref[i, w] ** 2).sum()))
    return np.array(out)


_runs = {}


def run_misfits(extra):
    if extra not in _runs:
        _runs[extra] = misfits(extra)
    return _runs[extra]


@pytest.mark.parametrize("extra", [(), ("mca.packing=hex",), ("materials.rock.vp=3605.55", "materials.rock.rho=1800")],
                         ids=["square", "hex", "nu0.35-rho1800"])
def test_cavity_wave_matches_the_analytic_solution(extra):
    """Below 10% at every receiver at 10 automata across the radius (measured: square
    0.039-0.086, hex 0.022-0.077, nu 0.35 and rho 1800 0.028-0.074; the residual is the
    wall's, next test)."""
    e = run_misfits(extra)
    assert e.max() < 0.10, e


def test_cavity_wave_converges_at_first_order():
    """Half the automaton size: every receiver at least 1.6x closer (measured 1.9-2.4x:
    the wall's first-order error, module docstring) and below 5% (0.019-0.046)."""
    coarse, fine = run_misfits(()), run_misfits(("mca.d=0.5",))
    assert fine.max() < 0.05, fine
    assert np.all(coarse / fine > 1.6), coarse / fine


def test_off_centre_cavity_keeps_momentum_zero():
    """A hole off the lattice's symmetry (hexagonal, centre moved by a fraction of d): the
    medium's momentum stays zero to round-off of its scale ``sum m |v|``."""
    case = load_case("cavity-mca", ("mca.packing=hex", "sources.0.x=0.37", "sources.0.z=-79.71",
                                    "time.duration=0.02"))
    m = simulate(case, MPI.COMM_SELF).model.solvers["mca"]
    scale = (m._mass[:, None] * np.abs(m.velocity)).sum()
    assert scale > 0 and np.abs(m.momentum()).max() < 1e-13 * scale


# -- the case ---------------------------------------------------------------------------
@pytest.mark.parametrize("override, words", [
    (("sources.0.radius=1.5",), "at least 2 mca.d"),
    (("sources.0.x=70",), "side of the medium"),
    (("medium.regions=['grid']",), "has none"),
    (("receivers=[{name = 'in', x = 3.0, z = -80.0}]",), r"lies inside sources\[0\]"),
    (("sources.0.kind='force'",), "for kind = 'cavity' only"),
])
def test_case_errors_name_the_cavity(override, words):
    with pytest.raises(CaseError, match=words):
        load_case("cavity-mca", override)


@pytest.mark.parametrize("override, words", [
    (("sources.0.x=89",), "closer than 2 mca.d = 4 m to the grid"),
    (("sources=[{kind = 'cavity', x = 0.0, z = -50.0, radius = 8.0}, {kind = 'cavity', x = 19.0, z = -50.0, "
      "radius = 8.0}]",), r"and sources\[0\].*may not overlap"),
])
def test_case_errors_keep_a_cavity_off_the_zone_edges_and_the_others(override, words):
    """In a zone (blast-hybrid: x in [-100, 100] m, 2 m automata): a wall within 2 d of
    the zone's edge, or of another cavity, is refused."""
    with pytest.raises(CaseError, match=words):
        load_case("blast-hybrid", override)
