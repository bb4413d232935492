"""GridSpec validation, source weights, receivers, snapshots (no physics reference needed)."""
import math

import numpy as np
import pytest

from parmca.grid import Force, GridSolver, GridSpec, PlaneWave, serial_strip
from parmca.grid.fpu import enable_flush_to_zero, flush_to_zero_enabled


@pytest.mark.parametrize("kw, field", [
    (dict(rho=-1.0), "rho"),
    (dict(vp=0.0), "vp"),
    (dict(vp=1000.0, vs=900.0), "vs"),  # nu < -1 impossible: K < 0
    (dict(yield_stress=0.0), "yield_stress"),
    (dict(boundaries={"top": "sticky"}), "boundaries"),
    (dict(boundaries={"front": "free"}), "boundaries"),
    (dict(hourglass=2.0), "hourglass"),
    (dict(viscosity_linear=-0.1), "viscosity_linear"),
    (dict(absorbing_width=9), "absorbing_width"),
    (dict(dx=0.0), "dx"),
    (dict(rho=np.ones((3, 3))), "rho"),
    (dict(mass="consistent"), "mass"),
    (dict(mass="corrected", mass_blend=1.5), "mass_blend"),
])
def test_spec_rejects_bad_values_naming_the_field(kw, field):
    base = dict(nx=10, nz=8, dx=1.0, absorbing_width=2)
    base.update(kw)
    with pytest.raises(ValueError, match=field):
        GridSpec(**base)


def test_spec_material_fields():
    s = GridSpec(nx=4, nz=3, dx=1.0, rho=2000.0, vp=np.sqrt(3.0) * 1000, vs=1000.0, absorbing_width=1)
    np.testing.assert_allclose(s.poisson_ratio, 0.25)
    np.testing.assert_allclose(s.shear_modulus, 2e9)
    np.testing.assert_allclose(s.bulk_modulus, 2000 * (3e6 - 4e6 / 3))
    assert s.boundaries == {"left": "absorbing", "right": "absorbing", "bottom": "absorbing", "top": "free"}


def test_force_weights_sum_to_one_and_are_trapezoidal():
    spec = GridSpec(nx=20, nz=4, dx=1.0, absorbing_width=0)

    def one(t):
        return 1.0

    f = Force(x=10.0, z=4.0, width=4.0, direction=(0.0, -1.0), magnitude=7.0, stf=one)
    s = GridSolver(spec, serial_strip(spec), forces=[f])
    w = s._ext_w[0, :, 1] / -7.0
    assert math.fsum(w) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(w, [1 / 8, 1 / 4, 1 / 4, 1 / 4, 1 / 8])
    np.testing.assert_allclose(s.applied_source_force(0.3), [[0.0, -7.0]], rtol=1e-15)
    g = Force(x=10.3, z=4.0, width=0.0, magnitude=2.0, stf=one)
    s2 = GridSolver(spec, serial_strip(spec), forces=[g])
    assert s2._ext_idx.tolist() == [(10 + 1) * 5 + 4]


def test_plane_wave_total_force_is_traction_times_length():
    spec = GridSpec(nx=10, nz=6, dx=0.5, absorbing_width=0)
    pw = PlaneWave("top", "normal", 3.0, stf=lambda t: 2.0)
    s = GridSolver(spec, serial_strip(spec), plane_waves=[pw])
    np.testing.assert_allclose(s.applied_source_force(0.0), [[0.0, -3.0 * 2.0 * 5.0]])


def test_sample_velocity_is_exact_for_linear_fields_and_owned_once():
    spec = GridSpec(nx=8, nz=6, dx=1.0, x0=2.0, z0=-6.0, absorbing_width=0)
    s = GridSolver(spec, serial_strip(spec))
    x = s.node_position
    s.node_velocity[..., 0] = 1.0 + 2.0 * x[..., 0] - 3.0 * x[..., 1]
    s.node_velocity[..., 1] = 0.5 * x[..., 0] * x[..., 1]  # bilinear: also exact
    pts = np.array([[2.0, -6.0], [10.0, 0.0], [5.3, -2.7], [6.0, -3.0]])
    v, owned = s.sample_velocity(pts)
    assert owned.all()
    np.testing.assert_allclose(v[:, 0], 1 + 2 * pts[:, 0] - 3 * pts[:, 1])
    np.testing.assert_allclose(v[:, 1], 0.5 * pts[:, 0] * pts[:, 1])
    with pytest.raises(ValueError):
        s.sample_velocity([[0.0, 0.0]])


def test_snapshot_shapes_and_offsets():
    spec = GridSpec(nx=8, nz=6, dx=1.0, absorbing_width=0)
    s = GridSolver(spec, serial_strip(spec))
    snap = s.snapshot()
    assert snap["vx"].shape == (9, 7) and snap["pressure"].shape == (8, 6)
    assert snap["node_column_offset"] == 0 and snap["zone_column_offset"] == 0
    assert s.owned_node_columns == (0, 9)
    assert s.local_node_index(0) == 1


def test_flush_to_zero_switch():
    ok = enable_flush_to_zero()
    if ok:
        assert flush_to_zero_enabled()
        enable_flush_to_zero(False)
        assert not flush_to_zero_enabled()
