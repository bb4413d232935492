"""The postprocess scripts draw what is in the run file.

Synthetic files from ``tests/postprocess_fixtures.py`` (written with the real
``RunFile`` on ``MPI.COMM_SELF``); each test inspects the matplotlib objects the
script made (QuadMesh arrays, scatter offsets, line data) against the file's data.
The Lamb overlay is checked against the analytic solution of
``parmca.reference.lamb`` written as the traces themselves: misfit ~ 0.
"""
from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent.parent))

import postprocess_fixtures as pf  # noqa: E402

from postprocess import animate, figures, interface, seismograms, snapshots  # noqa: E402
from postprocess import _data  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    (d / "lamb").mkdir()
    return {"lamb": pf.make_lamb_run(d / "lamb" / "parmca.h5", energy=True),
            "part": pf.make_lamb_run(d / "part.h5", n_written=3),
            "plane": pf.make_plane_run(d / "plane.h5")}


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def read(path, name):
    with h5py.File(path, "r") as f:
        return f[name][:]


def test_snapshot_panel_draws_the_grid_and_automata_of_the_file(files, tmp_path):
    path = files["lamb"]
    out = tmp_path / "snap.png"
    res = snapshots.main([str(path), "--field", "vz", "--times", "0.16,0.32", "--clip", "100", "-o", str(out)])
    assert res["paths"] == [out] and out.stat().st_size > 0
    t = read(path, "/snapshots/time")
    vz = read(path, "/snapshots/grid/vz")
    mx, mz, mvz = (read(path, f"/snapshots/mca/{n}") for n in ("x", "z", "vz"))
    assert res["indices"] == [int(np.argmin(abs(t - 0.16))), int(np.argmin(abs(t - 0.32)))]
    top = max(np.abs(vz[res["indices"]]).max(), np.abs(mvz[res["indices"]]).max())
    for idx, panel in zip(res["indices"], res["panels"]):
        mesh = panel["mesh"]
        arr = np.asarray(mesh.get_array())
        assert arr.size == vz[idx].size == 31 * 21
        np.testing.assert_array_equal(arr.reshape(vz[idx].shape), vz[idx])
        sc = panel["scatter"]
        np.testing.assert_array_equal(sc.get_offsets(), np.stack([mx[idx], mz[idx]], axis=1))
        np.testing.assert_array_equal(np.asarray(sc.get_array()), mvz[idx])
        # one colour scale for both, symmetric for a component
        assert mesh.norm is sc.norm
        assert mesh.norm.vmin == pytest.approx(-top) and mesh.norm.vmax == pytest.approx(top)
        # automata discs have their real size: diameter ~ D_MCA in data units
        ax = sc.axes
        # the cell, a tenth wider (snapshots.CELL_OVERLAP: no background between cells)
        px = ax.transData.transform([(0, 0), (snapshots.CELL_OVERLAP * pf.D_MCA, 0)])
        assert math.sqrt(sc.get_sizes()[0]) == pytest.approx(abs(px[1, 0] - px[0, 0]) * 72 / ax.figure.dpi,
                                                               rel=0.05)


def test_snapshot_magnitude_default_pressure_cells_and_count(files, tmp_path):
    path = files["lamb"]
    res = snapshots.main([str(path), "--count", "3", "-o", str(tmp_path / "a.png")])
    vx, vz = read(path, "/snapshots/grid/vx"), read(path, "/snapshots/grid/vz")
    assert len(res["indices"]) == 3 and 0 not in res["indices"]
    for idx, panel in zip(res["indices"], res["panels"]):
        np.testing.assert_allclose(np.asarray(panel["mesh"].get_array()).reshape(vx[idx].shape),
                                   np.hypot(vx[idx], vz[idx]))
        assert panel["mesh"].norm.vmin == 0.0
    res = snapshots.main([str(path), "--field", "pressure", "--times", "0.24", "--pdf", "-o",
                          str(tmp_path / "p.pdf")])
    p = read(path, "/snapshots/grid/pressure")[res["indices"][0]]
    ms = read(path, "/snapshots/mca/mean_stress")[res["indices"][0]]
    assert np.asarray(res["panels"][0]["mesh"].get_array()).size == 30 * 20
    np.testing.assert_array_equal(np.asarray(res["panels"][0]["scatter"].get_array()), -ms)
    np.testing.assert_array_equal(np.asarray(res["panels"][0]["mesh"].get_array()).reshape(p.shape), p)
    assert (tmp_path / "p.pdf").read_bytes()[:4] == b"%PDF"


def test_theoretical_fronts_have_the_material_radii(files, tmp_path):
    path = files["lamb"]
    res = snapshots.main([str(path), "--times", "0.24", "--fronts", "-o", str(tmp_path / "f.png")])
    t = read(path, "/snapshots/time")[res["indices"][0]]
    tau = t - pf.T0
    labels = {}
    for label, ln in res["panels"][0]["fronts"]:
        labels.setdefault(label, []).append(ln)
    assert set(labels) == {"P", "S", "H", "R"}
    for label, v in (("P", pf.VP), ("S", pf.VS)):
        x, z = labels[label][0].get_xdata(), labels[label][0].get_ydata()
        ok = np.isfinite(x)
        assert ok.sum() > 10
        np.testing.assert_allclose(np.hypot(x[ok], z[ok]), v * tau, rtol=1e-12)
        assert np.all(z[ok] <= 1e-9)
    from parmca.reference import rayleigh_speed
    r = sorted(float(ln.get_xdata()[0]) for ln in labels["R"])
    np.testing.assert_allclose(r, [-rayleigh_speed(pf.VP, pf.VS) * tau, rayleigh_speed(pf.VP, pf.VS) * tau])
    # head wave starts where P meets the surface and ends on the S circle
    h = labels["H"][0]
    hx, hz = h.get_xdata(), h.get_ydata()
    ok = np.isfinite(hx)
    assert abs(hx[ok][0]) == pytest.approx(pf.VP * tau)
    assert np.hypot(hx[ok][-1], hz[ok][-1]) == pytest.approx(pf.VS * tau, rel=1e-9)


def test_seismogram_section_traces_arrivals_and_lamb_misfit(files, tmp_path, capsys):
    path = files["lamb"]
    res = seismograms.main([str(path), "-o", str(tmp_path / "s.png")])
    printed = capsys.readouterr().out
    t = read(path, "/receivers/time")
    pos = read(path, "/receivers/position")
    vel = read(path, "/receivers/velocity")
    assert len(res["traces"]) == pos.shape[0] == 10
    for i, ln in enumerate(res["traces"]):
        np.testing.assert_array_equal(ln.get_xdata(), t)
        np.testing.assert_allclose(ln.get_ydata(), pos[i, 0] + res["gain"][i] * vel[i, :, 1])
    # the largest swing is 0.8 receiver spacings
    assert np.max(np.abs(res["gain"][:, None] * vel[:, :, 1])) == pytest.approx(0.8 * 100.0)
    # analytic overlay of the file's own analytic traces: misfit ~ 0
    assert len(res["lamb_lines"]) == 10
    assert res["overall_misfit"] < 1e-10
    assert all(r["vz"] < 1e-10 and r["vx"] < 1e-10 for r in res["misfits"])
    assert "overall normalised L2 misfit" in printed and "surface009" in printed
    # arrival lines: pulse-centre arrivals |x|/v + t0
    p = res["arrivals"]["P"]
    order = np.argsort(pos[:, 0])
    np.testing.assert_allclose(p.get_xdata(), np.abs(pos[order, 0]) / pf.VP + pf.T0)
    np.testing.assert_allclose(res["arrivals"]["S"].get_xdata(), np.abs(pos[order, 0]) / pf.VS + pf.T0)
    assert "R" in res["arrivals"]


def test_lamb_misfit_sees_a_wrong_trace(files, tmp_path):
    """The overlay is computed from /sources/force, not copied from the traces."""
    import shutil

    bad = tmp_path / "bad.h5"
    shutil.copy(files["lamb"], bad)
    with h5py.File(bad, "a") as f:
        f["/receivers/velocity"][3] *= 1.1  # one receiver 10 % too strong
    res = seismograms.main([str(bad), "-o", str(tmp_path / "b.png")])
    assert res["misfits"][3]["both"] == pytest.approx(0.1, rel=1e-6)
    assert all(r["both"] < 1e-10 for k, r in enumerate(res["misfits"]) if k != 3)


def test_no_lamb_overlay_for_a_plane_wave(files, tmp_path, capsys):
    res = seismograms.main([str(files["plane"]), "--component", "vx", "--each", "-o", str(tmp_path / "p.png")])
    assert res["misfits"] is None and res["lamb_lines"] == []
    assert "no Lamb overlay: the source is a plane_wave" in capsys.readouterr().out
    vel = read(files["plane"], "/receivers/velocity")
    pos = read(files["plane"], "/receivers/position")
    # --each: every trace has the same peak excursion
    swings = [np.max(np.abs(ln.get_ydata() - pos[i, 0])) for i, ln in enumerate(res["traces"])]
    assert np.ptp(swings) < 1e-9 * max(swings)
    assert res["axis"] == "x" and vel.shape[0] == len(res["traces"])


def test_incomplete_file_is_read_up_to_its_last_valid_step(files, tmp_path):
    path = files["part"]
    with pytest.warns(UserWarning, match="did not finish"):
        run = _data.read_run(path)
    assert not run.finished and run.snap_time.size == 3
    assert run.rec_time.size == 161 and run.rec_time[-1] == pytest.approx(0.16)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = snapshots.main([str(path), "--count", "10", "-o", str(tmp_path / "x.png")])
        assert max(res["indices"]) == 2
        res = seismograms.main([str(path), "-o", str(tmp_path / "y.png")])
    assert res["traces"][0].get_xdata().size == 161


def test_interface_plane_wave_coefficients(files, tmp_path, capsys):
    res = interface.main([str(files["plane"]), "--out-dir", str(tmp_path)])
    plane = res["plane"]
    assert plane["line"] == 0.0
    assert plane["R"] == pytest.approx(pf.PLANE_R, abs=2e-3)
    assert plane["T"] == pytest.approx(pf.PLANE_T, abs=5e-3)
    assert res["symmetry"] is None and res["energy"] is None
    assert [p.name for p in res["paths"]] == ["plane_interface_plane.png"]
    out = capsys.readouterr().out
    assert "mean reflection coefficient R = 0.05" in out
    vel = read(files["plane"], "/receivers/velocity")
    for k, ln in enumerate(res["plane_artists"]["traces"]):
        np.testing.assert_allclose(ln.get_ydata(), vel[k, :, 0] / abs(plane["incident"]) + 2.5 * k)


def test_interface_mirror_symmetry_and_energy(files, tmp_path, capsys):
    path = files["lamb"]
    res = interface.main([str(path), "--times", "0.16,0.32", "--out-dir", str(tmp_path)])
    assert res["plane"] is None
    maps = res["symmetry"]
    assert len(maps) == 2
    for _, m, qm in maps:
        assert m["eps"] < 0.05  # the synthetic field is symmetric; interpolation error only
        # all but the raster points outside the samples' hull (the band above the
        # automata's top centres and beside the outermost samples of this coarse file)
        assert m["coverage"] > 0.9
        assert np.asarray(qm.get_array()).size == m["X"].size
    assert res["receiver_symmetry"]["eps"] < 1e-12  # analytic traces are exactly mirror-symmetric
    assert len(res["receiver_symmetry"]["pairs"]) == 5
    # a wrong mirror line is detected
    res2 = interface.main([str(path), "--axis", "100", "--times", "0.32", "--out-dir", str(tmp_path / "o")])
    assert res2["symmetry"][0][1]["eps"] > 0.3
    # energy budget lines are the file's datasets
    e = res["energy"]
    t = read(path, "/diagnostics/energy/time")
    for name in ("kinetic", "strain", "source_work"):
        np.testing.assert_array_equal(e[name].get_xdata(), t)
        np.testing.assert_array_equal(e[name].get_ydata(), read(path, f"/diagnostics/energy/{name}"))
    np.testing.assert_allclose(e["balance"].get_ydata(), 0.0, atol=1e-9)
    names = sorted(p.name for p in res["paths"])
    assert names == ["parmca_energy.png", "parmca_interface_symmetry.png"]
    assert "eps =" in capsys.readouterr().out


@pytest.mark.filterwarnings("ignore:the run did not finish")
def test_interface_without_energy_skips_it(files, tmp_path):
    res = interface.main([str(files["part"]), "--out-dir", str(tmp_path)])
    assert res["energy"] is None and "energy" not in res["figures"]


def test_animation_frames_follow_the_snapshots(files, tmp_path):
    from PIL import Image

    path = files["lamb"]
    res = animate.main([str(path), "--field", "vx", "--fronts", "--dpi", "40", "-o", str(tmp_path / "a.gif")])
    gif = res["paths"][0]
    assert gif.suffix == ".gif"
    with Image.open(gif) as im:
        assert im.n_frames == 5
    vx = read(path, "/snapshots/grid/vx")
    mx, mz, mvx = (read(path, f"/snapshots/mca/{n}") for n in ("x", "z", "vx"))
    res["update"](3)
    ax = res["figure"].axes[0]
    mesh = [c for c in ax.collections if hasattr(c, "get_coordinates")][0]
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(vx[3].shape), vx[3])
    sc = [c for c in ax.collections if c is not mesh][0]
    np.testing.assert_array_equal(sc.get_offsets(), np.stack([mx[3], mz[3]], axis=1))
    np.testing.assert_array_equal(np.asarray(sc.get_array()), mvx[3])


def test_figures_writes_the_newcomer_set(files, tmp_path, capsys):
    paths = figures.main([str(files["lamb"]), "--out-dir", str(tmp_path)])
    names = sorted(p.name for p in paths)
    assert names == ["parmca_energy.png", "parmca_interface_symmetry.png", "parmca_seismograms.png",
                     "parmca_snapshots.png"]
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)
    out = capsys.readouterr().out
    assert "figures written:" in out and str(tmp_path / "parmca_snapshots.png") in out


def test_default_outputs_go_next_to_the_file(files):
    paths = figures.main([str(files["plane"])])
    assert {p.parent for p in paths} == {files["plane"].parent}
    assert {p.name for p in paths} >= {"plane_snapshots.png", "plane_seismograms.png", "plane_interface_plane.png"}


@pytest.mark.parametrize("module", [snapshots, seismograms, interface, animate, figures])
def test_every_script_has_help(module, capsys):
    with pytest.raises(SystemExit) as exc:
        module.main(["--help"])
    assert exc.value.code == 0
    assert "usage:" in capsys.readouterr().out


def test_scripts_run_from_the_command_line(files, tmp_path):
    """``python postprocess/figures.py FILE`` as ./dev.sh run calls it (Agg, no display)."""
    import os
    import subprocess

    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env["DISPLAY"] = ""
    root = HERE.parent.parent
    proc = subprocess.run([sys.executable, str(root / "postprocess" / "figures.py"), str(files["plane"]),
                           "--out-dir", str(tmp_path)], capture_output=True, text=True, timeout=120, env=env,
                          cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "plane_seismograms.png").exists()


def test_unwritten_trailing_sample_of_a_finished_file_is_dropped(files, tmp_path):
    """A finished file whose last receiver sample was never written (reads as t = 0)."""
    import shutil

    p = tmp_path / "trail.h5"
    shutil.copy(files["plane"], p)
    with h5py.File(p, "a") as f:
        f["/receivers/time"][-1] = 0.0
        n = f["/receivers/time"].shape[0]
    with pytest.warns(UserWarning, match="stops increasing"):
        run = _data.read_run(p, snapshots=False)
    assert run.rec_time.size == n - 1 and run.rec_velocity.shape[1] == n - 1
