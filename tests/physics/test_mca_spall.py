"""Spall: fracture with an analytic answer (built-in cases ``spall-hybrid``, ``spall-mca``).

Reference: the 1D theory of a compressive pulse reflected at a free surface (the
classic spall problem, e.g. Kolsky, *Stress waves in solids*, 1953; Zukas et al.,
*Impact dynamics*, 1982), derived here for the pulse and the pair criterion of the cases.

The problem. A column ``-H <= z <= 0`` with a free top, roller sides (the automata's
``roller``: the normal velocity of the side layer held, a plane of symmetry) and a
normal traction ``p(t) = P f(t)`` on the bottom, ``f(t) = sin^2(pi t / T)`` for
``0 <= t <= T``. The rollers keep every section in **uniaxial strain**
(``eps_xx = eps_yy = 0``), so the column is 1D with the P speed ``c = vp`` and the lateral
stresses ``sigma_xx = sigma_yy = kappa sigma_zz``, ``kappa = lambda / (lambda + 2 G)``
(= nu / (1 - nu) = 1/3 at nu = 1/4). Stresses are tension positive.

The stress. The bottom traction sends up ``sigma = -P f(t - (z + H)/c)``; the free top
(``sigma_zz = 0``) reflects it with the opposite sign. At depth ``h = -z``, with
``tau = t - H/c`` the time since the pulse front reached the surface::

    sigma(h, tau) = P [ f(tau - h/c) - f(tau + h/c) ]   (reflected tension - incident compression)

For the sin^2 pulse, where both terms are inside the pulse
(``h/c <= tau <= T - h/c``), ``sin^2 A - sin^2 B = sin(A + B) sin(A - B)`` gives
``sigma = -P sin(2 pi tau / T) sin(2 pi h / (c T))``: tension for ``tau > T/2``, largest
at ``h = c T / 4``, where it is ``P |sin(2 pi tau / T)|``; elsewhere (incident already
past) ``sigma = P f(tau - h/c) <= P sin^2(2 pi (tau - T/2)/T)``, smaller. So, for a
strength ``sigma_s < P``, the tension first reaches it at

    ``h* = c T / 4``,   ``t* = H/c + T/2 + (T / 2 pi) arcsin(sigma_s / P)``.

The depth is fixed by the pulse length alone, the time by the strength.

The strength. A pair breaks when its Drucker-Prager function reaches ``sigma_c``
(:func:`parmca.mca.pair_kernels.plastic_fracture`):
``0.5 (a + 1) sigma_int + 1.5 (a - 1) sigma_m >= sigma_c``, ``a = sigma_c / sigma_t``,
on the pair tensor (the two automata's mean, its nn and nt parts the pair's own). In
uniaxial strain along z the tensor is ``diag(kappa, 1, kappa) sigma`` for vertical and
horizontal pairs alike (their normal stresses are those of the continuum,
``sigma_nn = (lambda + 2G) eps`` and ``lambda eps``), so
``sigma_int = (1 - kappa) sigma``, ``sigma_m = (1 + 2 kappa) sigma / 3`` and the function
is ``sigma [a + kappa (a - 3)/2]``: the uniaxial-strain tensile strength is

    ``sigma_s = sigma_c / (a + kappa (a - 3) / 2)``

(``sigma_t`` exactly for ``a = 3``; 0.896 ``sigma_t`` for the cases' ``a = 10``,
``kappa = 1/3``). In compression the function is ``P (1 + kappa/2 - 3 a kappa/2) < 0``
for these values: the rising pulse breaks nothing.

Assertions (the task's tolerance): the first pairs to break (all those of the first
step with a break) lie, on average, within two automaton sizes of ``h*``, and that
step within the travel time of two sizes (``2 d / c``) of ``t*``, for the hybrid and the
pure-automata column; the two columns break at the same plane within one size and its
travel time (the same automata layer, only the half-space below differs); the hybrid
does not break at all under ``P = 0.9 sigma_s`` and breaks at ``h*`` under
``P = 1.1 sigma_s`` (the strength mapping above to 10%).

Measured (this version): theory h* = 5.0 m, t* = 17.16 ms; d = 1 m: hybrid 4.71 m,
17.33 ms, pure automata 5.00 m, 17.43 ms; d = 0.5 m: hybrid 5.00 m, 17.25 ms, pure
automata 5.13 m, 17.25 ms (the break is seen at the end of the step whose state
reaches the strength: steps of 0.17 / 0.18 ms at d = 1 m, half that at 0.5 m; the time
lag halves with d). The plane is broad: the maximum of
``sin(2 pi h / (c T))`` is flat, and rows from 3 to 7 m break in the same step.

The automata next to the matching line: with the line at 5 m the spall plane reaches
the row next to it: its pairs break (fracture right up to the line), rank 0 warns once
(:class:`parmca.mca.damage.EdgeDamageWatch`) and the line's contacts, which never break,
keep those automata moving with the grid.

CI: d = 1 m, a column 4 automata wide (a few CPU seconds for the module);
``PARMCA_TEST_FULL=1``: d = 0.5 m.
"""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.model import Model
from parmca.run import simulate
from parmca.sources import time_function
from parmca.stepper import Stepper
from tests.sizes import ci_or_full

#: automaton size (and grid pitch) of the runs
D = ci_or_full(1.0, 0.5)
SIZE = (f"mca.d={D!r}", f"grid.dx={D!r}")


def _overrides(name, extra=()):
    return SIZE[:1] + (() if name == "spall-mca" else SIZE[1:]) + tuple(extra)


def strength(case) -> float:
    """The uniaxial-strain tensile strength of the pairs (module docstring)."""
    mat = case.materials[case.medium.material]
    G = mat.rho * mat.vs ** 2
    lam = mat.rho * mat.vp ** 2 - 2.0 * G
    kappa = lam / (lam + 2.0 * G)
    a = mat.sigma_c / mat.sigma_t
    return mat.sigma_c / (a + kappa * (a - 3.0) / 2.0)


def theory(case, sigma_s):
    """(h*, t*) of the first tension ``>= sigma_s``, from the 1D stress of the module
    docstring evaluated on a fine (h, t) grid with the case's own time function (an
    independent check of the closed form, which the first test compares too)."""
    mat = case.materials[case.medium.material]
    c, H = mat.vp, case.medium.depth
    src = case.sources[0]
    f = time_function(src)
    h = np.linspace(0.0, 0.5 * c * src.duration, 1001)[None, :]
    t = np.linspace(H / c, H / c + 1.5 * src.duration, 3001)[:, None]
    sigma = src.magnitude * (f(t - (H + h) / c) - f(t - (H - h) / c))
    reached = sigma >= sigma_s
    if not reached.any():
        return None, None
    k = int(np.argmax(reached.any(axis=1)))
    return float(h[0, np.argmax(sigma[k])]), float(t[k, 0])


def first_break(stepper):
    """Mean depth of the pairs broken in the first step with a break and the time of
    that state, or (None, None)."""
    m = stepper.model
    s = m.solvers["mca"]
    bp = s.broken_pairs()
    if bp.shape[0] == 0:
        return None, None
    first = bp[:, 2].min()
    sel = bp[bp[:, 2] == first]
    z0 = s.spec.z1 - 0.5 * s.d - (sel[:, :2] % s.nrows) * s.geo.row_spacing
    return float(-z0.mean()), float((first + 1) * m.dt / m.substeps)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in ("spall-hybrid", "spall-mca"):
        case = load_case(name, _overrides(name))
        out[name] = (case, simulate(case, MPI.COMM_WORLD))
    return out


def test_theory_closed_form():
    """The numerical first crossing equals the closed form h* = cT/4, t* = H/c + T/2 + T/(2 pi) asin(s/P)."""
    case = load_case("spall-hybrid", _overrides("spall-hybrid"))
    s = strength(case)
    h, t = theory(case, s)
    c, H, T, P = case.materials["rock"].vp, case.medium.depth, case.sources[0].duration, case.sources[0].magnitude
    assert h == pytest.approx(c * T / 4, abs=1e-3 * c * T)
    assert t == pytest.approx(H / c + T / 2 + T / (2 * np.pi) * np.arcsin(s / P), abs=1e-3 * T)


@pytest.mark.parametrize("name", ["spall-hybrid", "spall-mca"])
def test_spall_plane_and_time_match_the_1d_theory(runs, name):
    case, st = runs[name]
    h_th, t_th = theory(case, strength(case))
    h, t = first_break(st)
    c = case.materials["rock"].vp
    assert h is not None, "the layer did not break"
    assert abs(h - h_th) <= 2 * D, (h, h_th)
    assert abs(t - t_th) <= 2 * D / c, (t, t_th)
    # nothing broke before the plane (the rising compression breaks nothing)
    assert st.broken_pairs[0] == 0 and st.broken_pairs[-1] > 0


def test_hybrid_and_pure_automata_break_at_the_same_plane(runs):
    (case, hyb), (_, pure) = runs["spall-hybrid"], runs["spall-mca"]
    c = case.materials["rock"].vp
    (hh, th), (hm, tm) = first_break(hyb), first_break(pure)
    assert abs(hh - hm) <= D and abs(th - tm) <= D / c, ((hh, th), (hm, tm))


@pytest.mark.parametrize("factor", [0.9, 1.1])
def test_the_layer_breaks_above_its_uniaxial_strain_strength_only(factor):
    case = load_case("spall-hybrid", _overrides("spall-hybrid"))
    s = strength(case)
    case = load_case("spall-hybrid", _overrides("spall-hybrid", [f"sources.0.magnitude={factor * s!r}"]))
    st = simulate(case, MPI.COMM_WORLD)
    h, t = first_break(st)
    if factor < 1:
        assert h is None, f"broke at {h} m, t = {t} s under 0.9 of the strength"
        return
    h_th, t_th = theory(case, s)
    assert h is not None and abs(h - h_th) <= 2 * D and abs(t - t_th) <= 2 * D / case.materials["rock"].vp


def test_fracture_up_to_the_matching_line_warns_once_and_the_contacts_hold():
    """Line at 5 m, the depth of the spall plane: the row next to the line breaks, the
    watch reports that edge once, and that row stays on the grid's line: the gap
    between each automaton and the line point below it changes by no more than a few
    elastic strains times d/2 (contacts that let go would open it at the particle
    velocity, ~1 m/s, some 10 mm over the run)."""
    case = load_case("spall-hybrid", _overrides("spall-hybrid", ["medium.matching_lines=[-5.0]"]))
    model = Model(case, MPI.COMM_WORLD)
    st = Stepper(model, None, progress_interval=1e9)
    s, g = model.solvers["mca"], model.solvers["grid"]
    last_row = s.nrows - 1
    row = np.nonzero(s.gid % s.nrows == last_row)[0]
    x = s.initial_position[row, 0]
    line = np.column_stack([x, np.full(x.size, -5.0)])
    z_line = np.zeros(x.size)
    while st.step < st.n_steps:
        st.advance()
        v, owned = g.sample_velocity(line)  # v(n+1/2): the step's displacement over dt
        assert owned.all()
        z_line += v[:, 1] * model.dt
    st.flush()
    bp = s.broken_pairs()
    assert np.any(bp[:, :2] % s.nrows == last_row), "no pair of the row next to the line broke"
    watch = model.edge_watch
    assert len(watch.labels) == 1 and "z = -5 m" in watch.labels[0]
    assert watch.first_step[0] is not None
    assert watch.check(s) == []  # once
    mat = case.materials["rock"]
    strain = case.sources[0].magnitude / (mat.rho * mat.vp ** 2)
    gap = (s.position[row, 1] - s.initial_position[row, 1]) - z_line
    assert np.abs(gap).max() < 5 * strain * D, (gap, strain * D)
    # the contacts are not lattice pairs: the row's damage counts its lattice pairs only
    assert s.snapshot()["damage"].max() <= 1.0


@pytest.mark.parametrize("name", ["spall-hybrid", "spall-mca"])
def test_roller_sides_keep_the_column_one_dimensional(name):
    """Without strength, up to the theoretical spall time: vx = 0 everywhere and every
    row of automata moves as one (the roller sides' constraint, and their averaged
    stress, make the side columns behave as the interior ones), to round-off."""
    breakable = load_case(name, _overrides(name))
    _, t_th = theory(breakable, strength(breakable))
    case = load_case(name, _overrides(name, ["materials.rock.sigma_t=inf", "materials.rock.sigma_c=inf"]))
    model = Model(case, MPI.COMM_WORLD)
    st = Stepper(model, None, progress_interval=1e9)
    while st.step * model.dt < t_th:
        st.advance()
    s = model.solvers["mca"]
    v = s.velocity.reshape(s.ncols, s.nrows, 2)  # gid = col * nrows + row, owned in gid order
    st5 = s.stress_state[:s.n_own].reshape(s.ncols, s.nrows, -1)
    peak = np.abs(v[..., 1]).max()
    assert peak > 0
    assert np.abs(v[..., 0]).max() <= 1e-9 * peak
    assert np.abs(v[..., 1] - v[:1, :, 1]).max() <= 1e-9 * peak
    assert np.abs(st5 - st5[:1]).max() <= 1e-9 * np.abs(st5).max()
