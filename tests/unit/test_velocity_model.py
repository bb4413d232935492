"""Model files (``[model]``, :mod:`parmca.case.velocity_model`): reading, sampling, errors.

References: a bilinear function is reproduced exactly (to round-off) by bilinear
interpolation of its samples; the nearest sample of a point is the sample itself at
sample points and within half a spacing of them; the precedence inclusions > model >
``medium.material`` (docs/models.md); every bad input gives a CaseError naming
``model.file`` and what is wrong.
"""
import math
import os

import h5py
import numpy as np
import pytest

from parmca.case import CaseError, load_case
from parmca.case.schema import Case
from parmca.case.settings import build
from parmca.check import check_report
from parmca.geometry import material_field
from parmca.timestep import region_dts, time_step

#: a linear-in-x, linear-in-z and bilinear model: vp = 3000 + x + 2 z + 0.01 x z on
#: x in [-100, 100], z in [-100, 0]; vs = vp / 1.8, rho = 2500 - z
A, B, C, D = 3000.0, 1.0, 2.0, 0.01


def exact_vp(x, z):
    return A + B * x + C * z + D * x * z


def axes(h=10.0):
    """Samples at the centres of the cells of pitch h of the medium below."""
    return np.arange(-100 + h / 2, 100, h), np.arange(-100 + h / 2, 0, h)


def fields(x, z):
    X, Z = np.meshgrid(x, z, indexing="ij")
    vp = exact_vp(X, Z)
    return {"x": x, "z": z, "vp": vp, "vs": vp / 1.8, "rho": 2500.0 - Z}


def write(path, data):
    if str(path).endswith(".npz"):
        np.savez(path, **data)
    else:
        with h5py.File(path, "w") as f:
            for k, v in data.items():
                f[k] = v
    return str(path)


def case(file, interpolation="linear", regions=("grid",), **extra):
    """A 200 m x 100 m medium of pitch 10 m with the model ``file``."""
    data = {"medium": {"x_min": -100.0, "x_max": 100.0, "depth": 100.0, "regions": list(regions),
                       "matching_lines": [0.0] if len(regions) > 1 else []},
            "grid": {"dx": 10.0}, "mca": {"d": 10.0},
            "boundaries": {"absorbing_width": 20.0},
            "model": {"file": str(file), "interpolation": interpolation}}
    for key, value in extra.items():
        data[key] = value
    return build(Case, data)


@pytest.fixture(scope="module")
def smooth(tmp_path_factory):
    return write(tmp_path_factory.mktemp("model") / "smooth.npz", fields(*axes()))


def test_linear_model_sampled_bilinearly_is_exact(smooth):
    c = case(smooth)
    rng = np.random.default_rng(3)
    # inside the samples' range (the outer half cell is clamped, tested below)
    x, z = rng.uniform(-95, 95, 500), rng.uniform(-95, -5, 500)
    np.testing.assert_allclose(material_field(c, "vp")(x, z), exact_vp(x, z), rtol=1e-13)
    np.testing.assert_allclose(material_field(c, "rho")(x, z), 2500.0 - z, rtol=1e-13)
    # the outer half cell takes the edge samples' values: clamped, not extrapolated
    np.testing.assert_allclose(material_field(c, "vp")(np.array([-100.0, 98.0]), np.array([-1.0, -100.0])),
                               [exact_vp(-95, -5), exact_vp(95, -95)], rtol=1e-13)


def test_nearest_sample_at_and_near_cell_centres(smooth):
    c = case(smooth, "nearest")
    x, z = axes()
    X, Z = np.meshgrid(x, z, indexing="ij")
    ref = fields(x, z)
    assert np.array_equal(material_field(c, "vp")(X, Z), ref["vp"])
    rng = np.random.default_rng(4)
    dx, dz = rng.uniform(-4.99, 4.99, X.shape), rng.uniform(-4.99, 4.99, X.shape)
    assert np.array_equal(material_field(c, "vs")(X + dx, Z + dz), ref["vs"])
    # midway between two samples: the one at the larger coordinate
    assert material_field(c, "vp")(np.array([10.0]), np.array([-50.0]))[0] == exact_vp(15, -45)


def test_hdf5_and_npz_give_the_same_medium(smooth, tmp_path):
    h5 = write(tmp_path / "smooth.h5", fields(*axes()))
    x, z = np.meshgrid(np.linspace(-99, 99, 31), np.linspace(-99, -1, 17), indexing="ij")
    for key in ("vp", "vs", "rho"):
        assert np.array_equal(material_field(case(h5), key)(x, z), material_field(case(smooth), key)(x, z))


def test_inclusions_override_the_model_and_strengths_come_from_the_material(smooth, tmp_path):
    c = case(smooth, materials={"rock": {"sigma_c": 5e6, "sigma_t": 1e6},
                                "lens": {"vp": 2000.0, "vs": 1000.0, "rho": 2000.0}},
             inclusions=[{"shape": "circle", "material": "lens", "x": 0.0, "z": -50.0, "radius": 20.0}])
    x, z = np.array([0.0, 15.0, 50.0]), np.array([-50.0, -50.0, -50.0])
    np.testing.assert_allclose(material_field(c, "vp")(x, z), [2000.0, 2000.0, exact_vp(50, -50)], rtol=1e-13)
    assert np.array_equal(material_field(c, "sigma_c")(x, z), [math.inf, math.inf, 5e6])
    # strengths from the file where it has them; an infinite sample spreads only where it weighs
    data = fields(*axes())
    data["sigma_c"] = np.where(data["vp"] > 0, 4e6, 0.0)
    data["sigma_t"] = np.full_like(data["vp"], 1e6)
    data["sigma_c"][10:, :] = math.inf
    data["sigma_t"][10:, :] = math.inf
    c = case(write(tmp_path / "strong.npz", data))
    got = material_field(c, "sigma_c")(np.array([-5.0, 0.0, 4.0, 5.0]), np.array([-50.0] * 4))
    assert np.array_equal(got, [4e6, math.inf, math.inf, math.inf])


def test_time_step_and_check_see_the_model(tmp_path):
    data = fields(*axes())
    data["vp"] = data["vp"] * 2.0  # faster than the default material (3000 m/s)
    data["vs"] = data["vp"] / 1.8
    c = case(write(tmp_path / "fast.npz", data), regions=("grid", "mca"))
    vp_max = data["vp"].max()
    assert c.vp_max == vp_max > c.materials["rock"].vp
    assert region_dts(c)["grid"] == c.grid.courant * c.grid.dx / vp_max
    plain = case("", regions=("grid", "mca"))
    assert time_step(c)[0] < time_step(plain)[0]
    text = check_report(c, None, ranks=1)
    assert f"vp {data['vp'].min():g} .. {vp_max:g} m/s over the medium" in text
    assert "fast.npz: 20 x 10 samples, spacing 10 x 10 m" in text


def test_relative_model_file_is_taken_from_the_case_folder(smooth, tmp_path, monkeypatch):
    folder = tmp_path / "cases"
    folder.mkdir()
    write(folder / "m.npz", fields(*axes()))
    (folder / "c.toml").write_text('[medium]\nx_min = -100.0\nx_max = 100.0\ndepth = 100.0\n'
                                   '[boundaries]\nabsorbing_width = 20.0\n[model]\nfile = "m.npz"\n')
    monkeypatch.chdir(tmp_path)
    c = load_case(str(folder / "c.toml"))
    assert c.model.file == str((folder / "m.npz").resolve())
    # an override's relative path is taken from the working directory
    write(tmp_path / "other.npz", fields(*axes()))
    other = load_case(str(folder / "c.toml"), ["model.file=other.npz"])
    assert other.model.file == str((tmp_path / "other.npz").resolve())


def bad(tmp_path, change, name="bad.npz"):
    data = fields(*axes())
    change(data)
    return write(tmp_path / name, data)


def set_at(key, value, i=3, j=2):
    def change(data):
        data[key] = data[key].copy()
        data[key][i, j] = value
    return change


@pytest.mark.parametrize("change, message", [
    (lambda d: d.pop("vs"), "missing dataset(s) vs"),
    (lambda d: d.update(VP=d.pop("vp")), "dataset 'VP': the names are lower case"),
    (lambda d: d.update(x=d["x"][::-1]), "axis x must increase strictly"),
    (lambda d: d.update(z=-d["z"]), "z is up"),
    (lambda d: d.update(x=d["x"] ** 3 / 1e4), "axis x must be regularly spaced"),
    (lambda d: d.update(z=d["z"][:1], vp=d["vp"][:, :1]), "axis z must be a 1D array of at least 2"),
    (lambda d: d.update(rho=d["rho"].T), "it looks like (len(z), len(x)): store rho.T"),
    (lambda d: d.update(vp=d["vp"][:-1]), "vp has shape (19, 10), but the axes need (len(x), len(z)) = (20, 10)"),
    (lambda d: d.update(x=d["x"][1:], vp=d["vp"][1:], vs=d["vs"][1:], rho=d["rho"][1:]),
     "the model covers x in [-90, 100] m, z in [-100, 0] m (its samples and half a spacing around them), but "
     "the medium spans x in [-100, 100] m, z in [-100, 0] m"),
    (set_at("vp", -1.0), "at x = -65 m, z = -75 m (sample [3, 2]): vp must be > 0 and finite (m/s); the sample "
                         "holds vp = -1, "),
    (set_at("vs", -1.0), "vs must be > 0 and finite"),
    (set_at("rho", 0.0), "rho must be > 0 and finite (kg/m^3)"),
    (set_at("vs", np.nan), "at x = -65 m, z = -75 m (sample [3, 2]): vs is NaN"),
    (set_at("vs", 2600.0), "in the grid region (x in [-100, 100] m, z in [-100, 0] m), which needs -1 < nu < 0.5"),
    (lambda d: d.update(sigma_c=np.full_like(d["vp"], 1e6)), "has sigma_c but no sigma_t"),
    (lambda d: d.update(friction=np.full_like(d["vp"], -0.1)), "friction must be >= 0 and finite"),
])
def test_bad_model_files_name_the_key_and_the_problem(tmp_path, change, message):
    with pytest.raises(CaseError) as err:
        case(bad(tmp_path, change))
    assert "model.file" in str(err.value) and message in str(err.value), str(err.value)


def test_poisson_ratio_bounds_per_region(tmp_path):
    """nu = -0.2 (vp/vs = 1.29): fine for the grid (-1 < nu), not for automata (0 <= nu);
    the region's samples are checked, with the one-sample reach of the interpolation."""
    def soft_left(d):
        d["vs"] = d["vs"].copy()
        d["vs"][:5] = d["vp"][:5] / 1.29  # x <= -55 m
    path = bad(tmp_path, soft_left)
    case(path, regions=("grid", "mca"))  # the automata (x > 0) never see these samples
    with pytest.raises(CaseError, match=r"in the mca region .*needs 0 <= nu < 0.5") as err:
        case(path, regions=("mca", "grid"))
    assert "sample [0, 0]" in str(err.value)


def test_other_errors(tmp_path, smooth):
    with pytest.raises(CaseError, match="model.file = '.*nothere.npz': no such file"):
        case(tmp_path / "nothere.npz")
    (tmp_path / "m.txt").write_text("1 2 3")
    with pytest.raises(CaseError, match="unknown format '.txt'; give an HDF5 file"):
        case(tmp_path / "m.txt")
    (tmp_path / "broken.h5").write_text("not hdf5")
    with pytest.raises(CaseError, match="broken.h5': cannot read it"):
        case(tmp_path / "broken.h5")
    with h5py.File(tmp_path / "grouped.h5", "w") as f:
        for k, v in fields(*axes()).items():
            f[f"model/{k}"] = v
    with pytest.raises(CaseError, match=r"missing dataset\(s\) x, z, vp, vs, rho at the top of the file \(it holds: "
                                        r"model/;"):
        case(tmp_path / "grouped.h5")
    with pytest.raises(CaseError, match="model.interpolation = 'cubic' is not allowed; choose one of 'linear', "
                                        "'nearest'"):
        case(smooth, "cubic")
    strong = bad(tmp_path, lambda d: d.update(yield_stress=np.full_like(d["vp"], 1e8)), "plastic.npz")
    with pytest.raises(CaseError, match="grid.kinematics = 'small' is elastic only, but yield_stress is finite"):
        case(strong, grid={"dx": 10.0, "kinematics": "small"})


def test_postprocess_draws_no_analytic_lamb_solution_over_a_model():
    """The figures' Lamb overlay holds for a homogeneous medium only (postprocess/_theory.py)."""
    from postprocess._data import RunData

    e = np.zeros(0)
    run = RunData(path=None, attrs={}, case={"medium": {"material": "rock"}, "model": {"file": ""}}, finished=True,
                  rec_time=e, rec_position=e, rec_velocity=e, rec_names=[], src_position=e, src_force=e,
                  snap_time=e, snap_step=e)
    assert run.homogeneous
    run.case["model"]["file"] = "/data/marmousi.h5"
    assert not run.homogeneous


def test_padding_beyond_the_reach_of_the_medium_is_not_checked(tmp_path):
    """Samples farther than one sample beyond the medium are never drawn on: NaN there is
    accepted; one sample closer, it is refused."""
    x, z = np.arange(-95.0, 150.0, 10.0), axes()[1]  # up to x = 145 m, the medium ends at 100 m
    data = fields(x, z)
    for k in ("vp", "vs", "rho"):
        data[k][21:] = np.nan  # x >= 115 m
    c = case(write(tmp_path / "padded.npz", data))
    assert np.isfinite(c.vp_max)
    data["vp"][20, 4] = np.nan  # x = 105 m: the bilinear neighbour of the last zone centres
    with pytest.raises(CaseError, match=r"at x = 105 m, z = -55 m \(sample \[20, 4\]\): vp is NaN"):
        case(write(tmp_path / "padded2.npz", data))
