"""The XDMF sidecar references only datasets that exist, with their real dimensions."""
from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import postprocess_fixtures as pf  # noqa: E402

from parmca.output.xdmf import write_xdmf  # noqa: E402


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("xdmf")
    return {"full": pf.make_plane_run(d / "parmca.h5"), "part": pf.make_lamb_run(d / "part.h5", nt=200,
                                                                                   n_written=2)}


def dims(el):
    return tuple(int(v) for v in el.get("Dimensions").split())


def check_items(xml_path: Path):
    """Every HDF DataItem: file exists, dataset exists with the declared shape; every hyperslab fits."""
    root = ET.parse(xml_path).getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    n_checked = 0
    for item in root.iter("DataItem"):
        if item.get("Format") == "HDF":
            fname, dset = item.text.strip().split(":", 1)
            h5 = (xml_path.parent / fname)
            assert h5.exists(), fname
            with h5py.File(h5, "r") as f:
                assert dset in f, dset
                assert f[dset].shape == dims(item), (dset, f[dset].shape, dims(item))
                prec = int(item.get("Precision"))
                assert f[dset].dtype.itemsize == prec
            n_checked += 1
        if item.get("ItemType") == "HyperSlab":
            sel, src = list(item)
            sel_vals = np.array(sel.text.split(), dtype=int).reshape(dims(sel))
            start, stride, count = sel_vals
            shape = np.array(dims(src))
            assert np.all(start >= 0) and np.all(start + (count - 1) * stride < shape)
            assert np.prod(count) == np.prod(dims(item))
            assert tuple(count[1:]) == dims(item)
    return root, n_checked


def test_xdmf_references_existing_datasets_with_their_dimensions(runs):
    h5 = runs["full"]
    path = write_xdmf(h5)
    assert path == h5.with_suffix(".xdmf")
    root, n = check_items(path)
    assert n > 0
    with h5py.File(h5, "r") as f:
        times = f["/snapshots/time"][:]
        node_shape = f["/snapshots/grid/x"].shape
        na = f["/snapshots/mca/x"].shape[1]
    colls = {g.get("Name"): g for g in root.find("Domain").findall("Grid")}
    assert set(colls) == {"grid", "mca"}
    for name, coll in colls.items():
        assert coll.get("GridType") == "Collection" and coll.get("CollectionType") == "Temporal"
        steps = coll.findall("Grid")
        assert len(steps) == times.size
        np.testing.assert_allclose([float(g.find("Time").get("Value")) for g in steps], times)
    g0 = colls["grid"].findall("Grid")[2]
    topo = g0.find("Topology")
    assert topo.get("TopologyType") == "2DSMesh" and dims(topo) == node_shape
    geo = g0.find("Geometry")
    assert geo.get("GeometryType") == "X_Y"
    assert [d.text.split(":")[1] for d in geo.findall("DataItem")] == ["/snapshots/grid/x", "/snapshots/grid/z"]
    atts = {a.get("Name"): a for a in g0.findall("Attribute")}
    assert set(atts) == {"vx", "vz", "pressure", "von_mises"}
    assert atts["vx"].get("Center") == "Node" and dims(atts["vx"].find("DataItem")) == node_shape
    assert atts["pressure"].get("Center") == "Cell"
    assert dims(atts["pressure"].find("DataItem")) == (node_shape[0] - 1, node_shape[1] - 1)
    # snapshot 2 selects entry 2 of the snapshot axis
    sel = atts["vz"].find("DataItem").find("DataItem").text.split()
    assert int(sel[0]) == 2
    m0 = colls["mca"].findall("Grid")[2]
    topo = m0.find("Topology")
    assert topo.get("TopologyType") == "Polyvertex" and int(topo.get("NumberOfElements")) == na
    geo_items = m0.find("Geometry").findall("DataItem")
    assert [d.find("DataItem[@Format='HDF']").text.split(":")[1] for d in geo_items] == \
        ["/snapshots/mca/x", "/snapshots/mca/z"]
    assert {a.get("Name") for a in m0.findall("Attribute")} == {"vx", "vz", "omega", "mean_stress", "broken", "damage"}


def test_incomplete_run_lists_only_valid_snapshots(runs):
    path = write_xdmf(runs["part"])
    root, _ = check_items(path)
    for coll in root.find("Domain").findall("Grid"):
        assert len(coll.findall("Grid")) == 2


def test_xdmf_elsewhere_uses_a_relative_path(runs, tmp_path):
    out = tmp_path / "sub" / "view.xdmf"
    out.parent.mkdir()
    write_xdmf(runs["full"], out)
    check_items(out)  # resolves FILE relative to the XDMF file


def test_postprocess_xdmf_script_rewrites_it(runs):
    h5 = runs["full"]
    target = h5.with_suffix(".xdmf")
    target.write_text("stale")
    proc = subprocess.run([sys.executable, str(HERE.parent.parent / "postprocess" / "xdmf.py"), str(h5)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(target)
    check_items(target)
