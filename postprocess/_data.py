"""Reading a parmca run file (``docs/output.md``) for the postprocessing scripts.

Everything the scripts draw comes from the HDF5 file alone: the data sets, and the
resolved case (attribute ``case_toml``) for material speeds, matching lines and
sources. The file does not depend on how many ranks wrote it, so neither does this.

Incomplete runs (``finished = false``) are read up to ``last_valid_step`` /
``last_valid_time``: later snapshots and samples were never written.
"""
from __future__ import annotations

import math
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

#: Case defaults used when a key is absent from ``case_toml`` (mirrors parmca.case.schema).
SOURCE_DEFAULTS = dict(kind="force", x=0.0, z=0.0, width=0.0, direction=(0.0, -1.0), side="left",
                       component="normal", magnitude=1.0e6, time_function="ricker", frequency=10.0,
                       duration=0.1, delay=-1.0)
BOUNDARY_DEFAULTS = dict(left="absorbing", right="absorbing", bottom="absorbing", top="free")


@dataclass
class Material:
    name: str
    rho: float
    vp: float
    vs: float


@dataclass
class Source:
    """One ``[[sources]]`` entry of the case, with defaults filled in."""

    kind: str
    x: float
    z: float
    direction: tuple
    side: str
    component: str
    magnitude: float
    time_function: str
    frequency: float
    duration: float
    delay: float
    radius: float = 0.0  #: a cavity's (m)

    @property
    def centre_time(self) -> float:
        """Time of the centre of the load pulse (s): what the theoretical fronts are drawn for.

        Ricker and Gaussian pulses peak at ``delay`` (``1.2/frequency`` when ``delay < 0``);
        a ``sin2`` pulse at half its duration; a smoothed step is half-way up at half its rise time.
        """
        if self.time_function in ("ricker", "gaussian"):
            return self.delay if self.delay >= 0.0 else 1.2 / self.frequency
        return 0.5 * self.duration

    @property
    def half_width(self) -> float:
        """Half-length of the pulse (s), used for time windows around arrivals."""
        if self.time_function in ("ricker", "gaussian"):
            return 1.0 / self.frequency
        return 0.5 * self.duration


@dataclass
class RunData:
    """Everything in a run file that the scripts use (arrays are numpy, SI units).

    ``grid`` and ``mca`` are dicts of snapshot arrays (only valid snapshots), or None
    when the case has no such region. ``case`` is the parsed ``case_toml``.
    """

    path: Path
    attrs: dict
    case: dict
    finished: bool
    rec_time: np.ndarray
    rec_position: np.ndarray
    rec_velocity: np.ndarray
    rec_names: list
    src_position: np.ndarray
    src_force: np.ndarray
    snap_time: np.ndarray
    snap_step: np.ndarray
    grid: dict | None = None
    mca: dict | None = None
    energy: dict | None = None
    #: ``/diagnostics/broken_pairs`` on the receiver time axis (None: not in the file)
    broken_pairs: np.ndarray | None = None
    notes: list = field(default_factory=list)

    # -- case-derived quantities --------------------------------------------------
    @property
    def medium(self) -> dict:
        return self.case.get("medium", {})

    @property
    def x_range(self) -> tuple:
        m = self.medium
        return float(m.get("x_min", -1000.0)), float(m.get("x_max", 1000.0))

    @property
    def depth(self) -> float:
        return float(self.medium.get("depth", 1000.0))

    @property
    def regions(self) -> list:
        return list(self.medium.get("regions", ["grid"]))

    @property
    def stacking(self) -> str:
        """'x': regions left to right, vertical matching lines; 'z': top down, horizontal."""
        return str(self.medium.get("stacking", "x"))

    @property
    def matching_lines(self) -> list:
        return [float(v) for v in self.medium.get("matching_lines", [])]

    def region_rectangles(self) -> list:
        """``(name, x_min, x_max, z_min, z_max)`` of every region of the medium: the
        regions side by side (``stacking = "x"``) or from the top down (``"z"``), split at
        the matching lines; with ``"zones"`` the background over the whole medium and
        each zone's rectangle."""
        x0, x1 = self.x_range
        edges = self.matching_lines
        if self.stacking == "zones":
            return [(self.regions[0], x0, x1, -self.depth, 0.0)] + [(self.regions[-1], *z) for z in self.zones]
        out = []
        for k, name in enumerate(self.regions):
            if self.stacking == "z":
                top = 0.0 if k == 0 else edges[k - 1]
                bottom = -self.depth if k == len(self.regions) - 1 else edges[k]
                out.append((name, x0, x1, bottom, top))
            else:
                left = x0 if k == 0 else edges[k - 1]
                right = x1 if k == len(self.regions) - 1 else edges[k]
                out.append((name, left, right, -self.depth, 0.0))
        return out

    @property
    def zones(self) -> list:
        """(x_min, x_max, z_min, z_max) of every automata zone (``stacking = "zones"``)."""
        return [tuple(float(z[k]) for k in ("x_min", "x_max", "z_min", "z_max"))
                for z in self.medium.get("zones", [])]

    @property
    def material(self) -> Material:
        """The material of the medium (``[medium] material``)."""
        name = self.medium.get("material", "rock")
        mats = self.case.get("materials", {})
        m = mats.get(name)
        if m is None:
            raise KeyError(f"material {name!r} of [medium] is not in [materials] of the case")
        return Material(name, float(m.get("rho", 2500.0)), float(m.get("vp", 3000.0)), float(m.get("vs", 1732.0508)))

    @property
    def homogeneous(self) -> bool:
        """True when the whole medium is the one material (no inclusions of another one,
        no model file: docs/models.md)."""
        if self.case.get("model", {}).get("file"):
            return False
        name = self.medium.get("material", "rock")
        return all(inc.get("material", "rock") == name for inc in self.case.get("inclusions", []))

    @property
    def boundaries(self) -> dict:
        return {**BOUNDARY_DEFAULTS, **self.case.get("boundaries", {})}

    @property
    def sources(self) -> list:
        out = []
        for s in self.case.get("sources", []):
            d = {**SOURCE_DEFAULTS, **s}
            out.append(Source(d["kind"], float(d["x"]), float(d["z"]), tuple(float(v) for v in d["direction"]),
                              d["side"], d["component"], float(d["magnitude"]), d["time_function"],
                              float(d["frequency"]), float(d["duration"]), float(d["delay"]),
                              float(d.get("radius", 0.0))))
        return out

    @property
    def dt(self) -> float:
        return float(self.attrs.get("dt", 0.0))

    @property
    def has_snapshots(self) -> bool:
        return self.snap_time.size > 0 and (self.grid is not None or self.mca is not None)

    def region_of(self, x) -> np.ndarray:
        """Region name at abscissae ``x`` (regions left to right, split at the matching lines)."""
        edges = np.asarray(self.matching_lines, dtype=float)
        idx = np.searchsorted(edges, np.asarray(x, dtype=float))
        regs = np.asarray(self.regions, dtype=object)
        return regs[np.clip(idx, 0, len(regs) - 1)]

    def snapshot_index(self, t: float) -> int:
        """Index of the snapshot nearest to time ``t``."""
        return int(np.argmin(np.abs(self.snap_time - t)))

    def describe(self) -> str:
        ns = self.snap_time.size
        return (f"{self.path}: case {self.attrs.get('case_name', '?')}, {self.attrs.get('mpi_size', '?')} rank(s), "
                f"{self.rec_position.shape[0]} receivers x {self.rec_time.size} samples, {ns} snapshots"
                + ("" if self.finished else f" (INCOMPLETE: {self.attrs.get('status', '')})"))


def _attr(value):
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_run(path, *, snapshots: bool = True) -> RunData:
    """Read a run file; ``snapshots=False`` skips the (large) snapshot fields.

    Raises
    ------
    ValueError
        If the file is not a parmca run file.
    """
    path = Path(path)
    with h5py.File(path, "r") as f:
        attrs = {k: _attr(v) for k, v in f.attrs.items()}
        if attrs.get("format") != "parmca-run":
            raise ValueError(f"{path} is not a parmca run file (attribute format={attrs.get('format')!r})")
        case = tomllib.loads(attrs.get("case_toml", "") or "")
        finished = bool(attrs.get("finished", False))
        notes = []
        last_step = int(attrs.get("last_valid_step", -1))
        last_time = float(attrs.get("last_valid_time", -1.0))

        rec_time = f["/receivers/time"][:] if "receivers/time" in f else np.zeros(0)
        n_valid = rec_time.size
        if not finished:
            notes.append(f"the run did not finish ({attrs.get('status', '')}); "
                         f"data valid up to step {last_step}, t = {last_time:.6g} s")
            n_valid = _leading_valid(rec_time, last_time) if last_step >= 0 else 0
        # samples never written read as 0: keep the leading increasing run (warn if that cuts a finished file)
        n_inc = _leading_valid(rec_time[:n_valid], np.inf)
        if n_inc < n_valid:
            notes.append(f"/receivers/time stops increasing after sample {n_inc} of {n_valid} "
                         f"(t = {rec_time[n_inc - 1] if n_inc else 0:.6g} s): later samples are treated as unwritten")
            n_valid = n_inc
        rec_time = rec_time[:n_valid]
        rec_pos = f["/receivers/position"][:] if "receivers/position" in f else np.zeros((0, 2))
        rec_vel = f["/receivers/velocity"][:, :n_valid] if "receivers/velocity" in f else np.zeros((0, 0, 2))
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["/receivers/name"][:]] \
            if "receivers/name" in f else []
        src_pos = f["/sources/position"][:] if "sources/position" in f else np.zeros((0, 2))
        src_force = f["/sources/force"][:, :n_valid] if "sources/force" in f else np.zeros((0, 0, 2))

        snap_time = f["/snapshots/time"][:] if "snapshots/time" in f else np.zeros(0)
        snap_step = f["/snapshots/step"][:] if "snapshots/step" in f else np.zeros(0, dtype=int)
        ns = snap_time.size
        if not finished:
            ns = _leading_valid(snap_step, last_step) if last_step >= 0 else 0
        n_inc = _leading_valid(snap_step[:ns], np.inf)
        if n_inc < ns:
            notes.append(f"/snapshots/step stops increasing after snapshot {n_inc} of {ns}: "
                         "later snapshots are treated as unwritten")
            ns = n_inc
        snap_time, snap_step = snap_time[:ns], snap_step[:ns]
        grid = mca = None
        if "snapshots/grid" in f:
            g = f["/snapshots/grid"]
            grid = {"x": g["x"][:], "z": g["z"][:]}
            for name in ("vx", "vz", "pressure", "von_mises"):
                if name in g:
                    grid[name] = g[name][:ns] if snapshots else None
        if "snapshots/mca" in f:
            m = f["/snapshots/mca"]
            mca = {}
            for name in ("x", "z", "vx", "vz", "omega", "mean_stress", "broken", "damage"):
                if name in m:
                    mca[name] = m[name][:ns] if snapshots or name in ("x", "z") else None
        broken_pairs = None
        if "diagnostics/broken_pairs" in f:
            broken_pairs = f["/diagnostics/broken_pairs"][:n_valid]
        energy = None
        if "diagnostics/energy" in f and isinstance(f["/diagnostics/energy"], h5py.Group):
            e = f["/diagnostics/energy"]
            energy = {k: e[k][:] for k in e if isinstance(e[k], h5py.Dataset)}
            if "time" not in energy:
                notes.append("/diagnostics/energy has no 'time' dataset; energy budget not drawn")
                energy = None
    for n in notes:
        warnings.warn(n, stacklevel=2)
    return RunData(path=path, attrs=attrs, case=case, finished=finished, rec_time=rec_time, rec_position=rec_pos,
                   rec_velocity=rec_vel, rec_names=names, src_position=src_pos, src_force=src_force,
                   snap_time=snap_time, snap_step=snap_step, grid=grid, mca=mca, energy=energy,
                   broken_pairs=broken_pairs, notes=notes)


def _leading_valid(values, last) -> int:
    """Length of the leading run of strictly increasing values ``<= last``.

    Unwritten entries of an incomplete file read as 0, so they break the run.
    """
    n = 0
    prev = -np.inf
    tol = 1e-9 * max(abs(float(last)), 1e-300) if np.isfinite(last) else 0.0
    for v in values:
        if not (v > prev and v <= last + tol):
            break
        prev = v
        n += 1
    return n


# -- fields -----------------------------------------------------------------------------
FIELDS = ("v", "vx", "vz", "pressure")
FIELD_LABELS = {"v": "|v| (m/s)", "vx": "vx (m/s)", "vz": "vz (m/s)", "pressure": "pressure (Pa)"}


def grid_field(run: RunData, name: str, index: int):
    """Grid values of field ``name`` at snapshot ``index``: (values, on_nodes).

    ``v`` is the velocity magnitude; ``pressure`` is a zone (cell) field,
    compression positive. Returns (None, True) if the run has no grid.
    """
    g = run.grid
    if g is None:
        return None, True
    if name == "v":
        return np.hypot(g["vx"][index], g["vz"][index]), True
    if name in ("vx", "vz"):
        return g[name][index], True
    if name == "pressure":
        return g["pressure"][index], False
    raise ValueError(f"unknown field {name!r}; choose from {', '.join(FIELDS)}")


def mca_field(run: RunData, name: str, index: int):
    """Automaton values of field ``name`` at snapshot ``index`` (``pressure = -mean_stress``)."""
    m = run.mca
    if m is None:
        return None
    if name == "v":
        return np.hypot(m["vx"][index], m["vz"][index])
    if name in ("vx", "vz"):
        return m[name][index]
    if name == "pressure":
        return -m["mean_stress"][index]
    raise ValueError(f"unknown field {name!r}; choose from {', '.join(FIELDS)}")


def automaton_size(run: RunData) -> float:
    """Automaton size (m): ``[mca] d`` of the case, else the median nearest-neighbour distance."""
    d = run.case.get("mca", {}).get("d")
    if d:
        return float(d)
    if run.mca is None or run.mca["x"].shape[1] < 2:
        return 1.0
    from scipy.spatial import cKDTree

    pts = np.stack([run.mca["x"][0], run.mca["z"][0]], axis=1)
    dist, _ = cKDTree(pts).query(pts, k=2)
    return float(np.median(dist[:, 1]))


def grid_spacing(run: RunData) -> float:
    d = run.case.get("grid", {}).get("dx")
    if d:
        return float(d)
    if run.grid is None:
        return math.nan
    return float(np.median(np.abs(np.diff(run.grid["x"][:, 0]))))
