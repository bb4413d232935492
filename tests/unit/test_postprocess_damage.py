"""The damage figure (postprocess/damage.py) and the region outlines of every snapshot figure.

A synthetic file (``tests/postprocess_fixtures.py``, the hybrid medium with automata at
x > 0) with a known damage field and broken-pair count written into it; the tests
inspect the matplotlib objects the script made against the file's data.
"""
from __future__ import annotations

import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent.parent))

import postprocess_fixtures as pf  # noqa: E402

from postprocess import _data, animate, damage, figures, snapshots  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402


def _add_damage(path):
    """Damage from snapshot 2 on: the automata within 60 m of (100, -100) m, growing."""
    with h5py.File(path, "a") as f:
        x, z = f["/snapshots/mca/x"][0], f["/snapshots/mca/z"][0]
        ns = f["/snapshots/time"].size
        near = np.hypot(x - 100.0, z + 100.0) < 60.0
        dmg = np.zeros((ns, x.size))
        for s in range(2, ns):
            dmg[s, near] = min(1.0, 0.25 * (s - 1))
        f["/snapshots/mca/damage"][...] = dmg
        t = f["/receivers/time"][:]
        count = np.where(t >= f["/snapshots/time"][2], 3 * near.sum(), 0).astype(np.int64)
        d = f.require_group("diagnostics").create_dataset("broken_pairs", data=count)
        d.attrs["units"] = "1"
    return path


@pytest.fixture(scope="module")
def damaged(tmp_path_factory):
    d = tmp_path_factory.mktemp("damage")
    return _add_damage(pf.make_lamb_run(d / "parmca.h5"))


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_damaged_automata_are_marked_with_their_damage(damaged, tmp_path):
    out = tmp_path / "damage.png"
    res = damage.main([str(damaged), "--dpi", "40", "-o", str(out)])
    assert res["paths"] == [out] and out.stat().st_size > 1000
    with h5py.File(damaged, "r") as f:
        dmg, mx, mz = (f[f"/snapshots/mca/{n}"][:] for n in ("damage", "x", "z"))
        t, count = f["/receivers/time"][:], f["/diagnostics/broken_pairs"][:]
    # by default the snapshots from the first damaged one to the last
    assert res["indices"][0] == 2 and res["indices"][-1] == dmg.shape[0] - 1
    for idx, panel in zip(res["indices"], res["panels"]):
        sc = panel["damage"]
        hit = dmg[idx] > 0
        np.testing.assert_array_equal(sc.get_offsets(), np.stack([mx[idx][hit], mz[idx][hit]], axis=1))
        np.testing.assert_array_equal(np.asarray(sc.get_array()), dmg[idx][hit])
        # the wave field is drawn under the marks: the grid mesh and every automaton
        assert panel["mesh"] is not None and panel["scatter"].get_offsets().shape[0] == mx.shape[1]
    line = [ln for ln in res["count_axis"].lines if ln.get_gid() == "broken_pairs"][0]
    np.testing.assert_array_equal(line.get_xdata(), t)
    np.testing.assert_array_equal(line.get_ydata(), count)


def test_no_marks_before_the_damage(damaged, tmp_path):
    res = damage.main([str(damaged), "--times", "0.0,0.08", "--dpi", "40", "-o", str(tmp_path / "d.png")])
    assert [p["damage"] for p in res["panels"]] == [None, None]


def _outline(ax):
    rects = [p for p in ax.patches if p.get_gid() == "outline:mca"]
    assert len(rects) == 1
    r = rects[0]
    return r.get_x(), r.get_x() + r.get_width(), r.get_y(), r.get_y() + r.get_height()


def test_every_snapshot_figure_outlines_the_automata_region(damaged, tmp_path):
    # the fixture's medium: grid for x < 0, automata for 0 < x < X_MAX, -DEPTH < z < 0
    expected = (0.0, pf.X_MAX, -pf.DEPTH, 0.0)
    res = snapshots.main([str(damaged), "--count", "2", "--dpi", "40", "-o", str(tmp_path / "s.png")])
    for panel in res["panels"]:
        assert _outline(panel["outlines"][0].axes) == expected
    res = damage.main([str(damaged), "--count", "2", "--dpi", "40", "-o", str(tmp_path / "d.png")])
    for panel in res["panels"]:
        assert _outline(panel["ax"]) == expected
    fig, _, _ = animate.make_animation(_data.read_run(damaged))
    assert _outline(fig.axes[0]) == expected


def test_figures_adds_the_damage_figure_only_when_pairs_broke(damaged, tmp_path, monkeypatch):
    """(figures.py without damage: test_postprocess.py's newcomer set has no damage figure;
    the seismogram and interface figures, tested there, are skipped here for time.)"""
    plain = pf.make_lamb_run(tmp_path / "plain.h5")
    assert damage.has_damage(_data.read_run(damaged)) and not damage.has_damage(_data.read_run(plain))
    for module in (figures.seismograms, figures.interface):
        monkeypatch.setattr(module, "main", lambda argv: {"paths": []})
    paths = figures.main([str(damaged), "--out-dir", str(tmp_path), "--count", "2", "--dpi", "40"])
    assert "parmca_damage.png" in {p.name for p in paths}
