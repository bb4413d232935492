"""Lamb's problem on the hybrid medium (the paper's test 2), square and hexagonal packing.

References: the analytic 2D Lamb solution (:func:`parmca.reference.lamb_surface_velocity`
for exactly the load applied, ``/sources/force``) and the same case run with the whole
half-space on the grid alone and on the automata alone.

Case 1, source on the matching line (``lamb-hybrid``, ``lamb-hybrid-hex``):

* the grid half of the hybrid propagates like the pure grid, and only the load's
  radiation can differ, since the medium around the load is half grid, half automata:
  200 m and more from the source the grid-side traces differ from the pure-grid run
  (peak ratio and normalised L2) by no more than the pure-automata run differs from the
  pure grid in its own radiation 200 m from the source, plus 1%. Measured: square 1.9%
  against 3.4%, hex 9.5% against 12.1% (the hexagonal packing's free surface answers
  a point load more softly);
* the surface seismograms match the analytic solution as well as the pure runs do,
  5 to 9 wavelengths from the source: the misfit exceeds that of the pure run of the
  side's method, and that of the pure grid, by at most what the radiation allowance
  above permits (``eps (1 + m)`` for traces within a factor ``1 + eps``);
* the velocity field at t = 0.45 s is as mirror-symmetric as the two methods allow: its
  mirror error exceeds the mirror error between the pure-grid field on the left and the
  pure-automata field on the right by at most the radiation allowance (measured square
  0.100 against 0.103, hex 0.494 against 0.464; the pure hexagonal field is itself
  0.7% asymmetric about the source line, its rows being offset by a quarter cell; it
  read 6% while automata receivers took a kernel average whose centroid lay off the
  point). The absolute asymmetry at 23 cells per
  S wavelength is the difference in numerical dispersion of the two methods, not the
  matching line; it falls with refinement. Measured by hand (square, domain widened to
  x = +-1300 m, depth 1100 m so that the absorbing strips send nothing back into the
  sampled field by 0.45 s): hybrid 0.027, 0.044, 0.065, 0.084 at t = 0.15, 0.25, 0.35,
  0.45 s against 0.035, 0.049, 0.067, 0.086 for pure grid versus pure automata, growing
  with the distance travelled as a phase-speed difference does; the hybrid's grid half
  stays within 1.5-1.8% of the pure grid throughout. With the grid's dispersion-corrected
  mass the difference grows (0.16 at 0.45 s, 0.19 in the top 100 m): the square
  automata's own Rayleigh and body-wave phase errors are the larger ones, and the lumped
  grid's partly cancel them.

Case 2, source shifted 300 m into one region (``lamb-shifted-grid``,
``lamb-shifted-mca``): on the source side, where every wave comes straight from the
source, any difference from the single-region run of the source's method is a wave
sent back by the matching line; it stays below 1% of the direct Rayleigh wave.
"""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.model import Model, time_step
from parmca.reference import lamb_surface_velocity, normalised_l2_misfit
from parmca.stepper import Stepper

PROBE_TIME = 0.45
_cache = {}


def field(model):
    """Velocity on a 10 m lattice of the medium away from the absorbing strips."""
    xs = np.arange(-900.0, 901.0, 10.0)
    zs = np.arange(-700.0, -0.1, 10.0)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    pts = np.column_stack([X.ravel(), Z.ravel()])
    out = np.zeros((len(pts), 2))
    got = np.zeros(len(pts), bool)
    for r in model.regions:
        v, owned = r.sample_velocity(pts)
        out[owned] = v[owned]
        got |= owned
    assert got.all()
    return out.reshape(len(xs), len(zs), 2)


def mirror_error(left, right):
    n = left.shape[0]
    a = left[: n // 2]
    b = right[::-1][: n // 2].copy()
    b[..., 0] *= -1.0  # vx is odd about the source line, vz even
    return np.linalg.norm(a - b) / np.linalg.norm(a)


def run(name, extra=(), dt=None):
    key = (name, tuple(extra))
    if key not in _cache:
        case = load_case(name, tuple(extra) + ((f"time.dt={dt!r}",) if dt else ()))
        model = Model(case, MPI.COMM_SELF)
        st = Stepper(model, progress_interval=1e9)
        snap = None
        while st.step < st.n_steps:
            st.advance()
            if snap is None and st.step * st.dt >= PROBE_TIME:
                snap = field(model)
        _cache[key] = (case, st, snap)
    return _cache[key]


def runs(name):
    dt, _ = time_step(load_case(name))
    single = lambda region: ((f'medium.regions=["{region}"]', "medium.matching_lines=[]"), dt)
    return run(name, (), dt), run(name, *single("grid")), run(name, *single("mca"))


def analytic(case, st):
    src = case.sources[0]
    names, pos = case.receiver_points()
    x = pos[:, 0] - src.x
    mat = case.materials[case.medium.material]
    fz = st.source_force[0, :, 1]
    keep = np.abs(x) > 1.0
    vx, vz = lamb_surface_velocity(x[keep], st.trace_time, rho=mat.rho, vp=mat.vp, vs=mat.vs, force=1.0, stf=-fz)
    ref = np.zeros((len(x), len(st.trace_time), 2))
    ref[keep, :, 0], ref[keep, :, 1] = vx, vz
    return pos[:, 0], ref


@pytest.mark.parametrize("name", ["lamb-hybrid", "lamb-hybrid-hex"])
def test_source_on_the_matching_line(name):
    (case, hyb, fh), (_, grid, fg), (_, mca, fm) = runs(name)
    x, ref = analytic(case, hyb)
    lam = case.materials[case.medium.material].vs / case.sources[0].frequency
    peak = lambda tr: np.abs(tr[:, 1]).max()
    near = int(np.argmin(np.abs(x + 200.0)))
    allowed = abs(peak(mca.trace[near]) / peak(grid.trace[near]) - 1.0) + 0.01
    for k, xk in enumerate(x):
        if xk <= -200.0:
            assert abs(peak(hyb.trace[k]) / peak(grid.trace[k]) - 1.0) <= allowed, f"grid side at x = {xk}"
            assert normalised_l2_misfit(hyb.trace[k], grid.trace[k]) <= allowed, f"grid side at x = {xk}"
        if 5 * lam <= abs(xk) <= 9 * lam:
            own = grid if xk < 0 else mca
            m_h = normalised_l2_misfit(hyb.trace[k], ref[k])
            m_own = normalised_l2_misfit(own.trace[k], ref[k])
            m_grid = normalised_l2_misfit(grid.trace[k], ref[k])
            # a trace within a factor (1 + eps) of the pure run's is at most
            # eps (1 + m) further from the reference than the pure run's misfit m
            assert m_h <= m_own + allowed * (1 + m_own), f"x = {xk}: hybrid {m_h:.3f} vs pure {m_own:.3f}"
            if name == "lamb-hybrid":
                # square automata are at least as accurate as the grid here; hexagonal
                # ones are not (their free surface slows the Rayleigh wave, see
                # parmca/mca/surface.py), so for hex only the comparison above holds
                assert m_h <= m_grid + allowed * (1 + m_grid), f"x = {xk}: hybrid {m_h:.3f} vs grid {m_grid:.3f}"
    e_hyb = mirror_error(fh, fh)
    e_methods = mirror_error(fg, fm)
    assert mirror_error(fg, fg) < 1e-12  # the pure grid is symmetric: the metric is sound
    # by the triangle inequality the halves may each move by the radiation allowance
    assert e_hyb <= e_methods + allowed, f"hybrid asymmetry {e_hyb:.4f} vs grid/automata difference {e_methods:.4f}"


@pytest.mark.parametrize("name, region", [("lamb-shifted-grid", "grid"), ("lamb-shifted-mca", "mca")])
def test_shifted_source_sees_no_waves_from_the_line(name, region):
    case = load_case(name)
    dt, _ = time_step(case)
    _, hyb, _ = run(name, (), dt)
    _, ref, _ = run(name, (f'medium.regions=["{region}"]', "medium.matching_lines=[]"), dt)
    names, pos = case.receiver_points()
    xs = case.sources[0].x
    side = np.sign(xs)
    # receivers on the source's side, 100 m or more from the source and from the line
    sel = (np.sign(pos[:, 0]) == side) & (np.abs(pos[:, 0] - xs) >= 100) & (np.abs(pos[:, 0]) >= 100)
    assert sel.sum() >= 5
    rayleigh = np.abs(ref.trace[sel, :, 1]).max(axis=1)
    diff = np.abs(hyb.trace[sel] - ref.trace[sel]).max(axis=(1, 2))
    assert np.all(diff < 0.01 * rayleigh), f"waves from the line / direct Rayleigh: {diff / rayleigh}"
