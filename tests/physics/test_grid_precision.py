"""Single-precision storage of the grid's wave state (``GridSpec.precision = "single"``).

References: the analytic Lamb solution (:mod:`parmca.reference`) and the same run in
double precision.  The kernels widen every value they load to float64 and round it
to float32 once when they store it, so the single-precision run is the double one
plus a round-off of ``2^-24`` (6e-8) of each stored value per step; over the few
hundred steps of a run that stays far below the scheme's discretisation error.
Issue 14's criterion: on the Lamb test at the CI size the misfit against the analytic
solution stays within 0.1% of that of float64.

Measured (AMD EPYC VM): Lamb at 20 zones per S wavelength, 5 lambda, corrected mass,
hourglass 0 (the run of tests/physics/test_grid_smallstrain.py): misfit vx 0.0194117 in
both precisions (relative difference 7e-7), vz 0.0097935 / 0.0097935 (4e-6); the
single-precision traces differ from the double ones by 3.7e-7 (vx) and 2.8e-7 (vz),
normalised L2.  At the size of the test below (12 zones per lambda, 3 lambda): see
its printout.  Bit-for-bit 1/2/4-rank invariance: tests/mpi/test_grid_parallel.py.
"""
import numpy as np
import pytest

from parmca.case import CaseError, case_toml, load_case
from parmca.check import check_report
from parmca.grid import Force, GridSolver, GridSpec, serial_strip
from parmca.reference import normalised_l2_misfit
from tests.physics.test_grid_lamb import simulate
from tests.unit.test_grid_kernels import _assert_fused_step_equals_phases


def _ricker(t, f0=60.0, t0=0.025):
    a = (np.pi * f0 * (t - t0)) ** 2
    return (1.0 - 2.0 * a) * np.exp(-a)


@pytest.fixture(scope="module")
def lamb_runs():
    """Lamb at 12 zones per S wavelength, 3 lambda, corrected mass without hourglass
    viscosity, small strain, in both precisions (a few CPU seconds each)."""
    return {p: simulate(12, mass="corrected", blend=0.275, distances=(3,), hourglass=0.0, kinematics="small",
                        precision=p) for p in ("double", "single")}


def test_lamb_single_precision_within_a_tenth_of_a_percent_of_double(lamb_runs):
    t, tr_d, vx, vz = lamb_runs["double"]
    _, tr_s, _, _ = lamb_runs["single"]
    assert not np.array_equal(tr_s, tr_d)  # the state really was float32
    for c, ref in ((0, vx), (1, vz)):
        err_d = normalised_l2_misfit(tr_d[:, c], ref)
        err_s = normalised_l2_misfit(tr_s[:, c], ref)
        diff = normalised_l2_misfit(tr_s[:, c], tr_d[:, c])
        print(f"{'xz'[c]}: misfit vs Lamb double {err_d:.6f}, single {err_s:.6f}; single vs double {diff:.2e}")
        assert err_s == pytest.approx(err_d, rel=1e-3)  # issue 14's criterion
        # round-off of 6e-8 per store over the ~500 steps, random in sign: ~1e-6
        assert diff < 1e-5


def test_single_precision_state_is_float32_and_the_rest_float64():
    spec = GridSpec(nx=8, nz=6, dx=0.1, rho=2200.0, vp=2400.0, vs=1300.0, absorbing_width=2,
                    kinematics="small", precision="single")
    s = GridSolver(spec, serial_strip(spec), forces=[Force(x=0.4, z=0.6, magnitude=1e3, stf=_ricker)])
    assert s.single_precision
    assert s.node_velocity.dtype == np.float32 and s.zone_state.dtype == np.float32
    assert s.node_position.dtype == np.float64 and s.node_force.dtype == np.float64
    # the reference coordinates stay exact in float64 (0.1 has no float32 twin)
    assert np.array_equal(s.node_position[1:-1, :, 0],
                          np.broadcast_to((np.arange(9) * 0.1)[:, None], (9, 7)))
    dt = s.stable_dt(0.5)
    d = GridSpec(**{**{f: getattr(spec, f) for f in ("nx", "nz", "dx", "absorbing_width", "kinematics")},
                    "rho": 2200.0, "vp": 2400.0, "vs": 1300.0})
    assert dt == GridSolver(d, serial_strip(d)).stable_dt(0.5)  # the same step as in double
    for n in range(20):
        s.step(dt, n * dt)
    assert np.abs(s.node_velocity).max() > 0
    assert s.snapshot()["vx"].dtype == np.float64
    assert all(np.isfinite(v) for v in s.energies().values())


@pytest.mark.parametrize("mass", ["lumped", "corrected"])
def test_single_precision_fused_step_equals_phases_bit_for_bit(mass):
    """The fused :meth:`GridSolver.step` and the four phases round the same values."""
    _assert_fused_step_equals_phases(
        dict(rho=2200.0, vp=2400.0, vs=1300.0, absorbing_width=3,
             boundaries=dict(left="absorbing", right="roller", bottom="fixed", top="free"),
             viscosity_quadratic=2.0, viscosity_linear=0.1, mass=mass, kinematics="small", precision="single"),
        [Force(x=1.0, z=6.0, width=5.0, direction=(0.6, -0.8), magnitude=1e6, stf=_ricker)])


def test_single_precision_restart_continues_bit_for_bit():
    spec = GridSpec(nx=10, nz=8, dx=1.0, rho=2200.0, vp=2400.0, vs=1300.0, absorbing_width=3, mass="corrected",
                    kinematics="small", precision="single")
    forces = [Force(x=5.0, z=8.0, magnitude=1e5, stf=_ricker)]
    a = GridSolver(spec, serial_strip(spec), forces=forces)
    dt = a.stable_dt()
    for n in range(30):
        a.step(dt, n * dt)
    b = GridSolver(spec, serial_strip(spec), forces=forces)
    b.set_state({k: v.copy() for k, v in a.get_state().items()})
    for n in range(30, 60):
        a.step(dt, n * dt)
        b.step(dt, n * dt)
    assert np.abs(a.node_velocity).max() > 0
    assert np.array_equal(a.node_velocity, b.node_velocity) and np.array_equal(a.zone_state, b.zone_state)


def test_single_precision_refused_where_it_does_not_hold():
    with pytest.raises(ValueError, match="GridSpec.precision = 'half'; allowed: double, single"):
        GridSpec(nx=4, nz=4, dx=1.0, absorbing_width=0, kinematics="small", precision="half")
    with pytest.raises(ValueError, match="precision = 'single' needs kinematics = 'small'"):
        GridSpec(nx=4, nz=4, dx=1.0, absorbing_width=0, precision="single")
    with pytest.raises(CaseError, match="grid.precision = 'single' needs grid.kinematics = 'small'"):
        load_case("lamb-grid", ["grid.precision=single"])
    with pytest.raises(CaseError, match="grid.precision = 'single' is for media without automata"):
        load_case("lamb-hybrid", ["grid.kinematics=small", "grid.precision=single"])
    with pytest.raises(CaseError, match="grid.precision.*'double', 'single'"):
        load_case("lamb-grid", ["grid.precision=half"])


def test_single_precision_is_printed_by_check_and_recorded_in_the_case_toml():
    from mpi4py import MPI
    case = load_case("lamb-grid", ["grid.kinematics=small", "grid.precision=single"])
    report = check_report(case, MPI.COMM_SELF)
    assert "grid precision   single (float32 storage" in report
    double = check_report(load_case("lamb-grid", ["grid.kinematics=small"]), MPI.COMM_SELF)
    assert "grid precision   double (float64)" in double
    mib = [float(r.split("memory estimate")[1].split()[0]) for r in (report, double)]
    assert mib[0] < mib[1]
    # the run file's case_toml attribute is this text (parmca.run)
    assert 'precision = "single"' in case_toml(case)
