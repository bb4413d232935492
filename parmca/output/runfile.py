"""The one HDF5 file of a run: receivers, sources, snapshots and provenance.

The layout is documented in ``docs/output.md``; the names under ``/receivers`` and
``/sources`` are a public contract read by ``postprocess/`` and by users' scripts.
"""
from __future__ import annotations

import datetime as _dt
import json
import platform
import subprocess
import sys
from pathlib import Path

import h5py
import numba
import numpy as np
from mpi4py import MPI

from .. import __version__
from . import hdf5

FORMAT_VERSION = "1.0"


def git_revision() -> str:
    """Git revision of the parmca source tree, or 'unknown' outside a checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=5)
        rev = out.stdout.strip()
        if out.returncode != 0 or not rev:
            return "unknown"
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def library_versions() -> dict:
    return {"python": platform.python_version(), "numpy": np.__version__, "numba": numba.__version__,
            "h5py": h5py.__version__, "hdf5": h5py.version.hdf5_version,
            "mpi4py": __import__("mpi4py").__version__, "mpi": MPI.Get_library_version().splitlines()[0].strip()}


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


class RunFile:
    """Create and fill the output file of a run (every method is collective).

    Parameters
    ----------
    path : path-like
        File to create.
    comm : MPI.Comm
        Communicator of the whole run.
    case_toml : str
        The resolved case as TOML text.
    layout_text : str
        Human-readable rank layout.
    receiver_names, receiver_positions : list, ndarray (nrec, 2)
    source_positions : ndarray (nsrc, 2)
    n_samples : int
        Length of the receiver time axis.
    n_snapshots : int
    grid_nodes : tuple (nx+1, nz+1) or None
    mca_count : int or None
        Number of automata (of lattice sites: the global ids).
    mca_sites_empty : bool
        Some sites hold no automaton (several zones share one packing,
        :attr:`parmca.mca.MCASpec.present`): their entries of the automata's fields are NaN.
    """

    def __init__(self, path, comm, *, case_toml: str, case_name: str, layout_text: str, receiver_names,
                 receiver_positions, source_positions, n_samples: int, n_snapshots: int, grid_nodes=None,
                 grid_zones=None, mca_count=None, dt: float, command_line: str | None = None, extra_attrs=None,
                 energy_terms=(), mca_sites_empty: bool = False):
        self.comm = comm
        self.path = Path(path)
        self.f = f = hdf5.open_parallel(self.path, "w", comm)
        a = f.attrs
        a["format"] = "parmca-run"
        a["format_version"] = FORMAT_VERSION
        a["parmca_version"] = __version__
        a["git_revision"] = comm.bcast(git_revision() if comm.Get_rank() == 0 else None, root=0)
        a["case_name"] = case_name
        a["case_toml"] = case_toml
        a["mpi_size"] = comm.Get_size()
        a["layout"] = layout_text
        a["library_versions"] = json.dumps(library_versions())
        a["command_line"] = command_line if command_line is not None else " ".join(sys.argv)
        a["start_time"] = comm.bcast(_now(), root=0)
        a["end_time"] = ""
        a["finished"] = False
        a["last_valid_step"] = -1
        a["last_valid_time"] = -1.0
        a["dt"] = dt
        a["status"] = "running: the run has not finished, data are valid up to last_valid_step"
        a["units"] = "SI: m, s, kg, Pa; forces per unit thickness N/m; z up, free surface z = 0"
        for k, v in (extra_attrs or {}).items():
            a[k] = v
        r = f.create_group("receivers")
        nrec = len(receiver_names)
        self.rec_time = hdf5.create(r, "time", (n_samples,), units="s", description="sample times", dims=("time",))
        self.rec_pos = hdf5.create(r, "position", (nrec, 2), units="m", description="receiver (x, z)",
                                   dims=("receiver", "component"))
        self.rec_vel = hdf5.create(r, "velocity", (nrec, n_samples, 2), units="m/s",
                                   description="particle velocity (vx, vz) at the receivers",
                                   dims=("receiver", "time", "component"))
        # fixed-length strings: parallel HDF5 cannot write variable-length data
        width = max([len(n.encode()) for n in receiver_names] + [1])
        names = r.create_dataset("name", (nrec,), dtype=h5str(width))
        names.attrs["description"] = "receiver labels (UTF-8)"
        s = f.create_group("sources")
        nsrc = len(source_positions)
        self.src_pos = hdf5.create(s, "position", (nsrc, 2), units="m", description="source (x, z): a force's point, a cavity's centre, "
                                   "the centre of a plane wave's side", dims=("source", "component"))
        self.src_force = hdf5.create(s, "force", (nsrc, n_samples, 2), units="N/m",
                                     description="total load (fx, fz) applied by each source, per unit thickness, "
                                                 "on the receiver time axis (a cavity's pressure: zero to round-off)",
                                     dims=("source", "time", "component"))
        snap = f.create_group("snapshots")
        self.snap_time = hdf5.create(snap, "time", (n_snapshots,), units="s", description="snapshot times",
                                     dims=("snapshot",))
        self.snap_step = hdf5.create(snap, "step", (n_snapshots,), dtype="i8", description="step of each snapshot",
                                     dims=("snapshot",))
        self.fields = {}
        if grid_nodes is not None:
            g = snap.create_group("grid")
            g.attrs["description"] = "continuum region: node fields (nx+1, nz+1), zone fields (nx, nz); x leading"
            nn, nzn = grid_nodes
            for name, units, desc in (("x", "m", "initial node x"), ("z", "m", "initial node z")):
                self.fields[f"grid/{name}"] = hdf5.create(g, name, (nn, nzn), units=units, description=desc,
                                                          dims=("node_x", "node_z"))
            for name, desc in (("vx", "node velocity, x component"), ("vz", "node velocity, z component")):
                self.fields[f"grid/{name}"] = hdf5.create(g, name, (n_snapshots, nn, nzn), units="m/s",
                                                          description=desc, dims=("snapshot", "node_x", "node_z"))
            znx, znz = grid_zones
            for name, units, desc in (("pressure", "Pa", "zone pressure (compression positive)"),
                                      ("von_mises", "Pa", "zone von Mises equivalent stress")):
                self.fields[f"grid/{name}"] = hdf5.create(g, name, (n_snapshots, znx, znz), units=units,
                                                          description=desc, dims=("snapshot", "zone_x", "zone_z"))
        if mca_count is not None:
            m = snap.create_group("mca")
            m.attrs["description"] = "discrete region: one column per automaton, indexed by its global id"
            for name, units, desc in (("x", "m", "automaton centre x"), ("z", "m", "automaton centre z"),
                                      ("vx", "m/s", "automaton velocity x"), ("vz", "m/s", "automaton velocity z"),
                                      ("omega", "rad/s", "automaton angular velocity"),
                                      ("mean_stress", "Pa", "automaton mean stress (tension positive)"),
                                      ("broken", "1", "number of unlinked (broken) pairs of the automaton"),
                                      ("damage", "1", "damage of the automaton: its broken pairs over its lattice "
                                                      "pairs (0 intact .. 1 every pair broken; slots at a free "
                                                      "surface or a matching line are not pairs)")):
                self.fields[f"mca/{name}"] = hdf5.create(m, name, (n_snapshots, mca_count), units=units,
                                                         description=desc, dims=("snapshot", "automaton"),
                                                         fill=np.nan if mca_sites_empty else None)
        diag = f.create_group("diagnostics/energy")
        diag.attrs["description"] = ("energy of the medium at the snapshot times (J/m per unit thickness); "
                                     "see parmca.model.Model.energy_terms for each term")
        self.energy = {"time": hdf5.create(diag, "time", (n_snapshots,), units="s", description="snapshot times",
                                           dims=("snapshot",))}
        for name in energy_terms:
            self.energy[name] = hdf5.create(diag, name, (n_snapshots,), units="J/m",
                                            description=name.replace("_", " ") + " energy", dims=("snapshot",))
        self.broken_pairs = hdf5.create(f["diagnostics"], "broken_pairs", (n_samples,), dtype="i8", units="1",
                                        description="number of broken (unlinked by fracture) pairs of the whole "
                                                    "medium at the receiver sample times (/receivers/time)",
                                        dims=("time",))
        f.flush()
        root = comm.Get_rank() == 0
        hdf5.write_slab(self.rec_pos, (0, 0), np.asarray(receiver_positions).reshape(-1, 2) if root else None)
        hdf5.write_slab(self.src_pos, (0, 0), np.asarray(source_positions).reshape(-1, 2) if root else None)
        hdf5.write_slab(names, (0,), np.array([n.encode() for n in receiver_names], dtype=f"S{width}")
                        if root and nrec else None)

    @classmethod
    def reopen(cls, path, comm) -> "RunFile":
        """Open the file of an interrupted run to continue writing it (restart)."""
        self = cls.__new__(cls)
        self.comm = comm
        self.path = Path(path)
        self.f = f = hdf5.open_parallel(self.path, "r+", comm)
        self.rec_time, self.rec_vel = f["receivers/time"], f["receivers/velocity"]
        self.src_force = f["sources/force"]
        self.snap_time, self.snap_step = f["snapshots/time"], f["snapshots/step"]
        self.energy = dict(f["diagnostics/energy"].items())
        # files of runs before /diagnostics/broken_pairs continue without it
        self.broken_pairs = f["diagnostics/broken_pairs"] if "broken_pairs" in f["diagnostics"] else None
        self.fields = {}
        for region in ("grid", "mca"):
            if region in f["snapshots"]:
                for name, d in f["snapshots"][region].items():
                    self.fields[f"{region}/{name}"] = d
        f.attrs["finished"] = False
        f.attrs["status"] = "running (restarted): data are valid up to last_valid_step"
        f.attrs["restarts"] = int(f.attrs.get("restarts", 0)) + 1
        return self

    # -- time-dependent data ---------------------------------------------------------
    def write_receivers(self, first: int, times, velocity, forces, broken_pairs=None) -> None:
        """Write samples ``first .. first+len(times)`` (arrays valid on rank 0 only):
        receiver velocities, source loads and the broken-pair count."""
        root = self.comm.Get_rank() == 0
        hdf5.write_slab(self.rec_time, (first,), times if root else None)
        hdf5.write_slab(self.rec_vel, (0, first, 0), velocity if root and velocity.size else None)
        hdf5.write_slab(self.src_force, (0, first, 0), forces if root and forces.size else None)
        if self.broken_pairs is not None:
            hdf5.write_slab(self.broken_pairs, (first,), broken_pairs if root else None)

    def write_grid_static(self, column_start: int, x, z, row_start: int = 0) -> None:
        """Every rank: the initial node positions of its owned block (``None``: none)."""
        hdf5.write_slab(self.fields["grid/x"], (column_start, row_start), x)
        hdf5.write_slab(self.fields["grid/z"], (column_start, row_start), z)

    def write_snapshot_meta(self, index: int, time: float, step: int) -> None:
        root = self.comm.Get_rank() == 0
        hdf5.write_slab(self.snap_time, (index,), np.array([time]) if root else None)
        hdf5.write_slab(self.snap_step, (index,), np.array([step]) if root else None)

    def write_energy(self, index: int, time: float, terms: dict) -> None:
        """Energy terms of snapshot ``index`` (the same values on every rank)."""
        root = self.comm.Get_rank() == 0
        hdf5.write_slab(self.energy["time"], (index,), np.array([time]) if root else None)
        for name, value in terms.items():
            hdf5.write_slab(self.energy[name], (index,), np.array([value]) if root else None)

    def write_grid_field(self, name: str, index: int, column_start: int, data, row_start: int = 0) -> None:
        """Every rank: its owned columns (x rows, on a block) of a grid field, the
        hyperslab at ``(column_start, row_start)`` (``data=None`` if it owns none)."""
        hdf5.write_slab(self.fields[f"grid/{name}"], (index, column_start, row_start),
                        None if data is None else np.asarray(data)[None])

    def write_mca_field(self, name: str, index: int, gid, values) -> None:
        """Every rank: the values of the automata it owns, at their global ids."""
        gid = np.asarray(gid, dtype=np.int64)
        coords = np.stack([np.full(gid.size, index, np.int64), gid], axis=1)
        hdf5.write_points(self.fields[f"mca/{name}"], coords, values)

    def mark_valid(self, step: int, time: float) -> None:
        """Record that everything up to ``step`` is on disk, and flush."""
        self.f.attrs["last_valid_step"] = step
        self.f.attrs["last_valid_time"] = time
        self.f.flush()

    def close(self, finished: bool, status: str | None = None) -> None:
        a = self.f.attrs
        a["finished"] = bool(finished)
        a["end_time"] = self.comm.bcast(_now(), root=0)
        a["status"] = status or ("finished" if finished else
                                 "incomplete: the run stopped early; data are valid up to last_valid_step")
        self.f.close()


def h5str(length: int):
    return h5py.string_dtype("utf-8", length)
