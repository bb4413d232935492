"""Lamb's problem on the hybrid medium (the paper's test 2), square and hexagonal packing.

References: the analytic 2D Lamb solution (:func:`parmca.reference.lamb_surface_velocity`
for exactly the load applied, ``/sources/force``) and the same case run with the whole
half-space on the grid alone and on the automata alone.

Case 1, source on the matching line (``lamb-hybrid``, ``lamb-hybrid-hex``; the case
files resolve 2.5 m (square) and 1.25 m (hex), where each is within 2%; the tests
below run them at 5 m, ``SMALL``, 2.5 m, ``MEDIUM``, and 10 m, ``COARSE``):

* the grid half of the hybrid propagates like the pure grid, and only the load's
  radiation can differ, since the medium around the load is half grid, half automata:
  200 m and more from the source the grid-side traces differ from the pure-grid run
  (peak ratio and normalised L2) by no more than the pure-automata run differs from the
  pure grid in its own radiation 200 m from the source, plus 1% (at 5 m this allowance
  is 7.3% square, 10.5% hex);
* the surface seismograms match the analytic solution as well as the pure runs do,
  5 to 9 wavelengths from the source: the misfit exceeds that of the pure run of the
  side's method (on the grid side the pure grid) by at most what the radiation
  allowance above permits (``eps (1 + m)`` for traces within a factor ``1 + eps``).
  At equal cell size the automata are the less accurate method (their lattice
  disperses more: at 5 m their side's misfit is 0.41-0.64 against the grid's
  0.26-0.41 at 600-1000 m, square; at 1.25 m 0.027-0.039 against 0.016-0.027, by
  hand). With automata half the grid pitch (``grid.dx=2.5 mca.d=1.25``, by hand) the
  automata side is the more accurate one: square 0.028-0.041, hex 0.045-0.065 against
  the grid side's 0.063-0.105 (pure grid 0.064-0.106); the mirror error at 0.45 s is
  then 0.052 (square) and 0.051 (hex), the grid's own phase error;
* mirror symmetry. With the automata's free-surface correction (``mca.surface_correction``,
  parmca/mca/surface.py) both methods' phase errors are second order in the cell size,
  and so is the mirror error, which is their difference (the matching line adds no
  asymmetry of its own: the hybrid's mirror error stays within the radiation allowance
  of the error between the pure-grid field on the left and the pure-automata field on
  the right, at 5 m and t = 0.45 s square 0.114 against 0.1145, hex 0.220 against
  0.200). Measured, normalised over the whole sampled field
  (x within +-900 m, 10 m raster to 700 m depth):

  ======  ========================  ========================
  size    square, t = 0.35 / 0.45   hex, t = 0.35 / 0.45
  ======  ========================  ========================
  5 m     0.084 / 0.114             0.161 / 0.220
  2.5 m   0.0195 / 0.026            0.044 / 0.060
  1.25 m  0.0047 / 0.0063           0.0123 / 0.0165
  ======  ========================  ========================

  At 2.5 m (the square case file) the square field is symmetric within 2% at every
  snapshot from 0.1 to 0.35 s (0.008-0.0195, tested below); the hexagonal lattice
  disperses more and needs 1.25 m (its case file; by hand: 0.0053-0.0165 at every
  snapshot from 0.05 to 0.45 s, the square 0.0018-0.0063). Without the correction the mirror error did not converge
  (square 0.084 -> 0.051 at 0.45 s from 5 to 2.5 m, its top 100 m 0.059 -> 0.063; hex
  0.49 at 5 m): the plain surface rows have a first-order error (hexagonal rows too
  soft, square rows too stiff, test_mca_lamb) that the grid does not share. The pure
  hexagonal field is itself 0.1-0.7% asymmetric about the source line (rows offset by
  a quarter cell).

The case files correct both masses (``grid.mass`` and ``mca.mass = "corrected"``,
docs/mca-dispersion.md, section 8); the figures above are those of the lumped masses,
and the bounds are the same physics. Measured with the case files as they are (serial,
2026-12-18): at 5 m the radiation allowance is 7.5% (square) and 10.2% (hex), the
mirror error at 0.45 s 0.104 (square; grid/automata 0.107) and 0.202 (hex; 0.212); at
0.35 s the mirror error falls from 10 to 5 m as 0.373 -> 0.079 (4.7x, square) and 0.532
-> 0.145 (3.7x, hex); at 2.5 m (square) it is 0.0076-0.0192 over the snapshots 0.1-0.35
s. The case file's own run (2.5 m, 2 ranks) is within 0.9% of the analytic solution on
the grid side and 2.2% on the automata side at 100-1000 m.

Case 2, source shifted 300 m into one region (``lamb-shifted-grid``,
``lamb-shifted-mca`` and their ``-hex`` variants, 2.5 m): on the source side, where every wave comes straight
from the source, any difference from the single-region run of the source's method is
a wave sent back by the matching line; it stays below 1% of the direct Rayleigh wave
(measured on the case files' domain, 2400 m x 800 m for 0.8 s: square at most 0.41%,
hex 0.54%; at 5 m up to 1.06%, from the two methods' different dispersion). In CI the
same cases run at the same 2.5 m on a window of them (:func:`shifted_window`: 1125 m x
550 m, 0.55 s, the source 300 m from the line as in the files, 9 receivers on the source
side), a fifth of the cost; the criterion is the same 1%, and the window's largest
ratios are those of the receivers between the source and the line (2026-12-18: square,
grid side 0.49%, automata side 0.47%; hexagonal, grid side 0.50%, automata side 0.48%;
the receivers 100-150 m behind the source 0.25-0.47%; the same largest ratios as on
the earlier 1350 m window, whose receivers 200-450 m behind the source added nothing
larger). ``PARMCA_TEST_FULL=1`` (tests/sizes.py) runs the
case files' domain.
"""
import numpy as np
import pytest
from mpi4py import MPI

from parmca.case import load_case
from parmca.model import Model
from parmca.timestep import time_step
from parmca.reference import lamb_surface_velocity, normalised_l2_misfit
from parmca.stepper import Stepper
from tests.sizes import FULL, ci_or_full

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


def run(name, extra=(), dt=None, probe=True):
    """A case run in memory on one rank (cached), with its :func:`field` at ``PROBE_TIME``
    when ``probe``."""
    key = (name, tuple(extra), probe)
    if key not in _cache:
        case = load_case(name, tuple(extra) + ((f"time.dt={dt!r}",) if dt else ()))
        model = Model(case, MPI.COMM_SELF)
        st = Stepper(model, progress_interval=1e9)
        snap = None
        while st.step < st.n_steps:
            st.advance()
            if probe and snap is None and st.step * st.dt >= PROBE_TIME:
                snap = field(model)
        _cache[key] = (case, st, snap)
    return _cache[key]


#: the CI size of case 1 (its files resolve 2.5 m square, 1.25 m hex): 23 cells per S
#: wavelength
SMALL = ("grid.dx=5.0", "mca.d=5.0")
#: twice as coarse: the coarse end of the CI convergence study of the mirror error
COARSE = ("grid.dx=10.0", "mca.d=10.0")
#: twice as fine (the square case file's size; the hexagonal one resolves 1.25 m)
MEDIUM = ("grid.dx=2.5", "mca.d=2.5")


def runs(name):
    dt, _ = time_step(load_case(name, SMALL))
    single = lambda region: (SMALL + (f'medium.regions=["{region}"]', "medium.matching_lines=[]"), dt)
    return run(name, SMALL, dt), run(name, *single("grid")), run(name, *single("mca"))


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
            # on the automata side this is the pure automata's misfit: at this size they
            # are less accurate than the grid (their lattice disperses more; both
            # converge at second order, test_mca_lamb), so the grid's is only reported
            print(f"x = {xk}: hybrid {m_h:.3f}, pure {'grid' if xk < 0 else 'automata'} {m_own:.3f}, "
                  f"pure grid {m_grid:.3f}")
    e_hyb = mirror_error(fh, fh)
    e_methods = mirror_error(fg, fm)
    print(f"{name}: allowance {allowed:.4f}, mirror error hybrid {e_hyb:.4f}, grid/automata {e_methods:.4f}")
    assert mirror_error(fg, fg) < 1e-12  # the pure grid is symmetric: the metric is sound
    # by the triangle inequality the halves may each move by the radiation allowance
    assert e_hyb <= e_methods + allowed, f"hybrid asymmetry {e_hyb:.4f} vs grid/automata difference {e_methods:.4f}"


_snaps = {}


def snapshots(name, extra, times):
    """Velocity fields (:func:`field`) of a run at the given times (s)."""
    key = (name, tuple(extra), tuple(times))
    if key not in _snaps:
        case = load_case(name, tuple(extra) + (f"time.duration={max(times) + 1e-3!r}",))
        model = Model(case, MPI.COMM_SELF)
        st = Stepper(model, progress_interval=1e9)
        out = {}
        while st.step < st.n_steps:
            st.advance()
            for t in times:
                if t not in out and st.step * st.dt >= t - 1e-9:
                    out[t] = field(model)
        _snaps[key] = out
    return _snaps[key]


#: snapshots while P, S, head and Rayleigh waves cross the sampled field (P reaches the
#: absorbing strips at 0.35 s)
SNAP_TIMES = (0.1, 0.15, 0.2, 0.25, 0.3, 0.35)


@pytest.mark.parametrize("name", ["lamb-hybrid", "lamb-hybrid-hex"])
def test_mirror_symmetry_converges_at_second_order(name):
    """Case 1's mirror error is the difference of the two methods' phase errors (both
    second order in the cell size with the automata's surface correction), so it falls
    about 4x when grid pitch and automaton size halve together; the bound 3 separates
    second from first order. Measured (t = 0.35 s): from 5 to 2.5 m square 0.086 ->
    0.020, hex 0.16 -> 0.044 (case domain; by hand with x = +-1300 m, depth 1100 m:
    0.084 -> 0.020 and 0.16 -> 0.044, and at 1.25 m see the module docstring); from 10
    to 5 m, the CI sizes (``PARMCA_TEST_FULL=1``, tests/sizes.py, runs 5 -> 2.5 m), square
    0.414 -> 0.0845 (4.9x), hex 0.597 -> 0.161 (3.7x), and at 0.25 s 5.4x and 3.9x."""
    sizes = ci_or_full((COARSE, SMALL), (SMALL, MEDIUM))
    coarse, fine = (snapshots(name, size, SNAP_TIMES)[0.35] for size in sizes)
    e1, e2 = mirror_error(coarse, coarse), mirror_error(fine, fine)
    print(f"{name}: mirror error at 0.35 s, {sizes[0][0]} {e1:.4f}, {sizes[1][0]} {e2:.4f}")
    assert e1 / e2 > 3.0


def test_mirror_symmetric_within_two_percent():
    """The paper's case 1 criterion on the square packing as the case file sets it up
    (2.5 m, 46 cells per S wavelength at the Ricker's peak frequency):
    the velocity field is mirror-symmetric about the matching line within 2% at every
    snapshot while P, S, head and Rayleigh waves cross the sampled field (``SNAP_TIMES``).
    The hexagonal packing, whose lattice disperses more, needs a finer size for the same
    bound (module docstring)."""
    snaps = snapshots("lamb-hybrid", MEDIUM, SNAP_TIMES)
    errs = {t: mirror_error(f, f) for t, f in snaps.items()}
    print("lamb-hybrid at 2.5 m, mirror error:", {t: round(e, 4) for t, e in errs.items()})
    assert max(errs.values()) < 0.02


def shifted_window(xs):
    """The CI window of a case-2 file whose source is at ``xs`` (+-300 m, line at 0): 375 m
    of medium behind the source, 450 m beyond the line, 550 m deep (each with its 150 m
    absorbing strip), 0.55 s, enough for the Rayleigh wave sent back by the line to reach
    the receivers up to 100 m behind the source; 9 receivers 50 m apart on the source side
    from 150 m behind the source (75 m before the absorbing strip) to 50 m before the line
    (5 of them 100 m or more from both)."""
    xs = float(xs)
    lo, hi = sorted((2.25 * xs, -1.5 * xs))
    r0, r1 = sorted((1.5 * xs, float(np.copysign(50.0, xs))))
    return (f"medium.x_min={lo!r}", f"medium.x_max={hi!r}", "medium.depth=550.0", "time.duration=0.55",
            f'receiver_lines=[{{name="surface", x_start={r0!r}, x_end={r1!r}, z_start=0.0, z_end=0.0, count=9}}]')


@pytest.mark.parametrize("name, region", [("lamb-shifted-grid", "grid"), ("lamb-shifted-mca", "mca"),
                                          ("lamb-shifted-grid-hex", "grid"), ("lamb-shifted-mca-hex", "mca")])
def test_shifted_source_sees_no_waves_from_the_line(name, region):
    window = () if FULL else shifted_window(load_case(name).sources[0].x)
    case = load_case(name, window)
    dt, _ = time_step(case)
    _, hyb, _ = run(name, window, dt, probe=False)
    _, ref, _ = run(name, window + (f'medium.regions=["{region}"]', "medium.matching_lines=[]"), dt, probe=False)
    names, pos = case.receiver_points()
    xs = case.sources[0].x
    side = np.sign(xs)
    # receivers on the source's side, 100 m or more from the source and from the line
    sel = (np.sign(pos[:, 0]) == side) & (np.abs(pos[:, 0] - xs) >= 100) & (np.abs(pos[:, 0]) >= 100)
    assert sel.sum() >= 5
    rayleigh = np.abs(ref.trace[sel, :, 1]).max(axis=1)
    diff = np.abs(hyb.trace[sel] - ref.trace[sel]).max(axis=(1, 2))
    print(f"{name}: waves from the line / direct Rayleigh at x = {pos[sel, 0]}: {np.round(diff / rayleigh, 4)}")
    assert np.all(diff < 0.01 * rayleigh), f"waves from the line / direct Rayleigh: {diff / rayleigh}"
