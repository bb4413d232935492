"""XDMF (version 3) description of a run file, so that ParaView opens it directly.

Two temporal collections, one grid per snapshot:

* ``grid``: the continuum region as a 2D structured mesh (``2DSMesh``) whose
  geometry is ``/snapshots/grid/x`` and ``/snapshots/grid/z`` (initial node
  coordinates, ``X_Y``); node attributes ``vx``, ``vz`` and cell attributes
  ``pressure``, ``von_mises``, each a hyperslab (one snapshot) of its dataset;
* ``mca``: the automata as a ``Polyvertex`` point set at their current centres
  (``/snapshots/mca/x``, ``z`` of that snapshot) with node attributes ``vx``, ``vz``,
  ``omega``, ``mean_stress``, ``broken``, ``damage``.

The heavy data stay in the HDF5 file, referenced by its file name relative to the
XDMF file (keep the two side by side). Only snapshots up to ``last_valid_step`` are
listed for a run that did not finish. Serial: call it on one rank after the file is
closed.
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np

GRID_NODE_FIELDS = ("vx", "vz")
GRID_CELL_FIELDS = ("pressure", "von_mises")
MCA_FIELDS = ("vx", "vz", "omega", "mean_stress", "broken", "damage")


def _dims(shape) -> str:
    return " ".join(str(int(n)) for n in shape)


def _number_type(dtype):
    dtype = np.dtype(dtype)
    if dtype.kind == "f":
        return "Float", str(dtype.itemsize)
    if dtype.kind == "u":
        return "UInt", str(dtype.itemsize)
    return "Int", str(dtype.itemsize)


def _hdf_item(parent, fname: str, dset) -> ET.Element:
    nt, prec = _number_type(dset.dtype)
    item = ET.SubElement(parent, "DataItem", Dimensions=_dims(dset.shape), NumberType=nt, Precision=prec,
                         Format="HDF")
    item.text = f"{fname}:{dset.name}"
    return item


def _slab(parent, fname: str, dset, index: int) -> ET.Element:
    """Hyperslab: entry ``index`` of the leading (snapshot) axis of ``dset``."""
    rest = dset.shape[1:]
    nt, prec = _number_type(dset.dtype)
    outer = ET.SubElement(parent, "DataItem", ItemType="HyperSlab", Dimensions=_dims(rest), NumberType=nt,
                          Precision=prec, Type="HyperSlab")
    sel = ET.SubElement(outer, "DataItem", Dimensions=f"3 {len(dset.shape)}", NumberType="Int", Format="XML")
    start = [index] + [0] * len(rest)
    stride = [1] * len(dset.shape)
    count = [1] + list(rest)
    sel.text = " ".join(map(str, start)) + "  " + " ".join(map(str, stride)) + "  " + " ".join(map(str, count))
    _hdf_item(outer, fname, dset)
    return outer


def _valid_snapshots(f) -> int:
    times = f["/snapshots/time"][:] if "snapshots/time" in f else np.zeros(0)
    if bool(f.attrs.get("finished", False)):
        return times.size
    last = int(f.attrs.get("last_valid_step", -1))
    if last < 0:
        return 0
    steps = f["/snapshots/step"][:]
    n, prev = 0, -1
    for s in steps:  # unwritten entries read as 0 and break the increasing run
        if not (s > prev and s <= last):
            break
        prev, n = s, n + 1
    return n


def xdmf_tree(h5_path, xdmf_dir=None) -> ET.ElementTree:
    """The XDMF document for ``h5_path`` (data referenced relative to ``xdmf_dir``)."""
    h5_path = Path(h5_path)
    xdmf_dir = Path(xdmf_dir) if xdmf_dir is not None else h5_path.parent
    fname = os.path.relpath(h5_path.resolve(), xdmf_dir.resolve())
    root = ET.Element("Xdmf", Version="3.0")
    domain = ET.SubElement(root, "Domain")
    with h5py.File(h5_path, "r") as f:
        ns = _valid_snapshots(f)
        times = f["/snapshots/time"][:ns] if ns else np.zeros(0)
        if "snapshots/grid" in f:
            g = f["/snapshots/grid"]
            coll = ET.SubElement(domain, "Grid", Name="grid", GridType="Collection", CollectionType="Temporal")
            node_shape = g["x"].shape
            for s in range(ns):
                grid = ET.SubElement(coll, "Grid", Name=f"grid_{s:05d}", GridType="Uniform")
                ET.SubElement(grid, "Time", Value=repr(float(times[s])))
                ET.SubElement(grid, "Topology", TopologyType="2DSMesh", Dimensions=_dims(node_shape))
                geo = ET.SubElement(grid, "Geometry", GeometryType="X_Y")
                _hdf_item(geo, fname, g["x"])
                _hdf_item(geo, fname, g["z"])
                for name, centre in [(n, "Node") for n in GRID_NODE_FIELDS] + [(n, "Cell") for n in GRID_CELL_FIELDS]:
                    if name in g:
                        att = ET.SubElement(grid, "Attribute", Name=name, AttributeType="Scalar", Center=centre)
                        _slab(att, fname, g[name], s)
        if "snapshots/mca" in f:
            m = f["/snapshots/mca"]
            na = m["x"].shape[1]
            coll = ET.SubElement(domain, "Grid", Name="mca", GridType="Collection", CollectionType="Temporal")
            for s in range(ns):
                grid = ET.SubElement(coll, "Grid", Name=f"mca_{s:05d}", GridType="Uniform")
                ET.SubElement(grid, "Time", Value=repr(float(times[s])))
                ET.SubElement(grid, "Topology", TopologyType="Polyvertex", NumberOfElements=str(na),
                              NodesPerElement="1")
                geo = ET.SubElement(grid, "Geometry", GeometryType="X_Y")
                _slab(geo, fname, m["x"], s)
                _slab(geo, fname, m["z"], s)
                for name in MCA_FIELDS:
                    if name in m:
                        att = ET.SubElement(grid, "Attribute", Name=name, AttributeType="Scalar", Center="Node")
                        _slab(att, fname, m[name], s)
    tree = ET.ElementTree(root)
    ET.indent(tree, space=" ")
    return tree


def write_xdmf(h5_path, xdmf_path=None) -> Path:
    """Write the XDMF file for ``h5_path`` (default: same name, ``.xdmf``, beside it); returns its path."""
    h5_path = Path(h5_path)
    xdmf_path = Path(xdmf_path) if xdmf_path is not None else h5_path.with_suffix(".xdmf")
    tree = xdmf_tree(h5_path, xdmf_path.parent)
    tmp = xdmf_path.with_name(xdmf_path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(b'<?xml version="1.0" ?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n')
        tree.write(fh, encoding="utf-8", xml_declaration=False)
        fh.write(b"\n")
    os.replace(tmp, xdmf_path)
    return xdmf_path
