"""Collective parallel HDF5 writes that never hang on ranks with nothing to write.

h5py's high-level ``with dset.collective:`` path hangs when a rank's selection is
empty (h5py issue 965). Every write here goes through the low-level API: every rank
calls ``H5Dwrite`` with a collective transfer property list, and a rank with nothing
to write passes an empty (``select_none``) selection.
"""
from __future__ import annotations

import h5py
import numpy as np
from mpi4py import MPI


class ParallelH5Missing(RuntimeError):
    """h5py was built without MPI."""


def require_parallel_h5py() -> None:
    """Raise a clear error if h5py cannot write through MPI-IO."""
    if not h5py.get_config().mpi:
        raise ParallelH5Missing(
            "this h5py has no MPI support (h5py.get_config().mpi is False); "
            "rebuild it with './dev.sh setup' (it builds h5py against parallel HDF5) or "
            "HDF5_MPI=ON CC=mpicc HDF5_PKGCONFIG_NAME=hdf5-openmpi pip install --no-binary=h5py "
            "--no-build-isolation h5py")


def _collective_dxpl():
    dxpl = h5py.h5p.create(h5py.h5p.DATASET_XFER)
    dxpl.set_dxpl_mpio(h5py.h5fd.MPIO_COLLECTIVE)
    return dxpl


def write_slab(dset, start, data) -> None:
    """Collectively write ``data`` into ``dset`` at offset ``start`` (a hyperslab).

    Every rank of the file's communicator must call this for the same dataset; a rank
    with nothing to write passes ``data=None``.
    """
    if dset.size == 0:  # no storage to write into; the same on every rank
        return
    fspace = dset.id.get_space()
    if data is None or np.asarray(data).size == 0:
        fspace.select_none()
        mspace = h5py.h5s.create_simple((1,))
        mspace.select_none()
        buf = np.zeros(1, dtype=dset.dtype)
    else:
        buf = np.ascontiguousarray(data, dtype=dset.dtype)
        fspace.select_hyperslab(tuple(int(s) for s in start), buf.shape)
        mspace = h5py.h5s.create_simple(buf.shape)
    dset.id.write(mspace, fspace, buf, dxpl=_collective_dxpl())


def write_points(dset, coords, values) -> None:
    """Collectively write scattered elements: ``coords`` (n, ndim) integer indices.

    Used for automata, whose owners change as they migrate: each rank writes the
    rows of the automata it owns at their global ids.
    """
    if dset.size == 0:
        return
    fspace = dset.id.get_space()
    values = np.ascontiguousarray(values, dtype=dset.dtype).reshape(-1)
    if values.size == 0:
        fspace.select_none()
        mspace = h5py.h5s.create_simple((1,))
        mspace.select_none()
        values = np.zeros(1, dtype=dset.dtype)
    else:
        fspace.select_elements(np.ascontiguousarray(coords, dtype=np.uint64))
        mspace = h5py.h5s.create_simple((values.size,))
    dset.id.write(mspace, fspace, values, dxpl=_collective_dxpl())


def open_parallel(path, mode: str, comm: MPI.Comm) -> h5py.File:
    """Open ``path`` with the MPI-IO driver on ``comm`` (collective)."""
    require_parallel_h5py()
    return h5py.File(path, mode, driver="mpio", comm=comm)


def create(group, name: str, shape, dtype="f8", units: str = "", description: str = "", dims=(), fill=None):
    """Create a dataset with its units, meaning and axis names as attributes (collective);
    ``fill``: the value of entries never written (None: HDF5's default, zero)."""
    dset = group.create_dataset(name, shape=tuple(int(s) for s in shape), dtype=dtype, fillvalue=fill)
    dset.attrs["units"] = units
    dset.attrs["description"] = description
    if dims:
        dset.attrs["dims"] = ", ".join(dims)
    return dset
