"""Heterogeneous media from a gridded model file: ``vp``, ``vs``, ``rho`` (and strengths) on x-z.

The format, the sampling and the checks are described in ``docs/models.md``. In short:

* an HDF5 (``.h5``, ``.hdf5``) or numpy (``.npz``) file with the 1D axes ``x`` and
  ``z`` (metres, z up as in the case: the free surface is z = 0, the medium lies at
  z < 0; strictly increasing and regularly spaced, at least two samples each) and the
  2D fields ``vp``, ``vs`` (m/s) and ``rho`` (kg/m^3) of shape ``(len(x), len(z))``:
  ``vp[i, j]`` is the value at ``(x[i], z[j])``, the first array axis is x. Optional
  fields of the same shape: ``yield_stress``, ``sigma_c``, ``sigma_t`` (Pa, ``inf``:
  elastic / unbreakable) and ``friction``; where the file has none, the material
  ``medium.material`` gives them.
* Each sample stands for a cell of one spacing around it, so the model covers its
  sample range widened by half a spacing on every side; that must contain the medium.
  Points in the outer half cell take the value of the edge samples.
* ``model.interpolation = "linear"`` (bilinear between the four surrounding samples,
  what finite-difference codes such as SOFI2D or Devito do with smooth models) or
  ``"nearest"`` (the nearest sample, which keeps sharp interfaces; a point midway
  between two samples takes the one at the larger coordinate).
* ``[[inclusions]]`` override the model where they lie; the model overrides the
  background material ``medium.material`` everywhere else.

The solvers see the model only through :func:`parmca.geometry.material_field`, which
samples it at zone centres and automaton centres.
"""
from __future__ import annotations

import functools
import hashlib
import math
from pathlib import Path

import numpy as np

from .settings import CaseError

#: Fields every model file holds, with their units.
REQUIRED = {"vp": "m/s", "vs": "m/s", "rho": "kg/m^3"}
#: Fields a model file may hold; the others come from ``medium.material``.
OPTIONAL = {"yield_stress": "Pa", "sigma_c": "Pa", "sigma_t": "Pa", "friction": ""}
AXES = ("x", "z")
INTERPOLATIONS = ("linear", "nearest")
SUFFIXES = (".h5", ".hdf5", ".npz")


class VelocityModel:
    """Fields on a regular x-z grid, read from a model file (:func:`read_model`).

    Parameters
    ----------
    path : str
        Where the model came from (named in error messages).
    x, z : ndarray
        Strictly increasing, regularly spaced sample coordinates (m), at least two each.
    fields : dict of str to ndarray
        ``vp``, ``vs``, ``rho`` and any of :data:`OPTIONAL`, each of shape ``(len(x), len(z))``.
    """

    def __init__(self, path: str, x, z, fields: dict):
        self.path = path
        self.x = np.asarray(x, dtype=float)
        self.z = np.asarray(z, dtype=float)
        self.fields = {k: np.ascontiguousarray(v, dtype=float) for k, v in fields.items()}
        self.hx = (self.x[-1] - self.x[0]) / (len(self.x) - 1)
        self.hz = (self.z[-1] - self.z[0]) / (len(self.z) - 1)

    @functools.cached_property
    def digest(self) -> str:
        """SHA-256 of what the run uses of the file: the axes and the fields, names and
        values (a restart compares it with the checkpoint's, ``docs/models.md``).

        Computed once: every checkpoint stores it, and the fields are not changed after
        the model is read."""
        h = hashlib.sha256()
        for name, a in (("x", self.x), ("z", self.z), *sorted(self.fields.items())):
            h.update(name.encode() + b"\0" + str(a.shape).encode() + b"\0")
            h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
        return h.hexdigest()

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.x), len(self.z)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, z_min, z_max) covered: the samples widened by half a spacing."""
        return (self.x[0] - 0.5 * self.hx, self.x[-1] + 0.5 * self.hx,
                self.z[0] - 0.5 * self.hz, self.z[-1] + 0.5 * self.hz)

    def _t(self, coord, axis: int):
        """Fractional sample index of ``coord`` along ``axis``, clamped to the samples
        (the outer half cell takes the edge value)."""
        c, h = (self.x, self.hx) if axis == 0 else (self.z, self.hz)
        return np.clip((coord - c[0]) / h, 0.0, len(c) - 1.0)

    def sample(self, key: str, x, z, interpolation: str = "linear"):
        """Field ``key`` at points ``(x, z)`` (broadcast arrays).

        ``"linear"`` weights the four surrounding samples bilinearly; a sample of weight
        zero is left out, so that an infinite strength (elastic, unbreakable) does not
        spread to a neighbour it does not touch, and an infinite sample of positive
        weight makes the point infinite. ``"nearest"``: the nearest sample (midway: the
        one at the larger coordinate).
        """
        f = self.fields[key]
        x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
        tx, tz = self._t(x, 0), self._t(z, 1)
        nx, nz = self.shape
        if interpolation == "nearest":
            i = np.minimum(np.floor(tx + 0.5), nx - 1).astype(np.int64)
            j = np.minimum(np.floor(tz + 0.5), nz - 1).astype(np.int64)
            return f[i, j]
        if interpolation != "linear":
            raise ValueError(f"interpolation = {interpolation!r}; allowed: {', '.join(INTERPOLATIONS)}")
        i = np.minimum(np.floor(tx), nx - 2).astype(np.int64)
        j = np.minimum(np.floor(tz), nz - 2).astype(np.int64)
        wx, wz = tx - i, tz - j
        out = np.zeros(x.shape)
        with np.errstate(invalid="ignore"):
            for di, dj, w in ((0, 0, (1.0 - wx) * (1.0 - wz)), (1, 0, wx * (1.0 - wz)),
                              (0, 1, (1.0 - wx) * wz), (1, 1, wx * wz)):
                out += np.where(w > 0.0, w * f[i + di, j + dj], 0.0)
        return out

    def index_box(self, x0: float, x1: float, z0: float, z1: float, interpolation: str):
        """(slice along x, slice along z) of every sample that points in the rectangle
        ``[x0, x1] x [z0, z1]`` can draw on with ``interpolation``."""
        out = []
        for axis, (a, b) in enumerate(((x0, x1), (z0, z1))):
            n = self.shape[axis]
            ta, tb = self._t(a, axis), self._t(b, axis)
            if interpolation == "nearest":
                lo, hi = math.floor(ta + 0.5), math.floor(tb + 0.5)
            else:
                lo, hi = math.floor(ta), math.floor(tb) + 1
            out.append(slice(max(0, min(lo, n - 1)), min(hi, n - 1) + 1))
        return tuple(out)

    def point(self, i: int, j: int) -> str:
        return f"x = {self.x[i]:g} m, z = {self.z[j]:g} m (sample [{i}, {j}])"


def resolve_model_path(data: dict, folder) -> None:
    """Make a relative ``model.file`` of the raw case table ``data`` absolute, against
    ``folder`` (the case file's folder). Anything else is left to the schema's checks."""
    model = data.get("model")
    if isinstance(model, dict) and isinstance(model.get("file"), str) and model["file"]:
        path = Path(model["file"]).expanduser()
        if not path.is_absolute():
            model["file"] = str((Path(folder) / path).resolve())


def read_model(path, where: str = "model.file") -> VelocityModel:
    """Read and check the format of a model file (cached while the file is unchanged).

    Raises
    ------
    CaseError
        For a missing or unreadable file, a missing dataset, bad axes or a shape that
        does not match the axes; the message names ``where`` and the file.
    """
    p = Path(path)
    if not p.is_file():
        raise CaseError(f"{where} = {str(path)!r}: no such file (a relative path in a case file is taken from "
                        f"the case file's folder, one given with --set from the working directory)")
    if p.suffix.lower() not in SUFFIXES:
        raise CaseError(f"{where} = {str(path)!r}: unknown format {p.suffix!r}; give an HDF5 file (.h5, .hdf5) or "
                        f"a numpy archive (.npz)")
    st = p.stat()
    return _read_cached(str(p.resolve()), st.st_mtime_ns, st.st_size, where)


@functools.lru_cache(maxsize=4)
def _read_cached(path: str, mtime_ns: int, size: int, where: str) -> VelocityModel:
    known = (*AXES, *REQUIRED, *OPTIONAL)
    raw, names = _read_arrays(path, where, known)
    for name in names:
        if name not in known and name.lower() in known:
            raise CaseError(f"{where} = {path!r}: dataset {name!r}: the names are lower case ({name.lower()!r})")
    missing = [k for k in (*AXES, *REQUIRED) if k not in raw]
    if missing:
        raise CaseError(f"{where} = {path!r}: missing dataset(s) {', '.join(missing)} at the top of the file (it "
                        f"holds: {', '.join(sorted(names)) or 'nothing'}; needed: x, z, vp, vs, rho; optional: "
                        f"{', '.join(OPTIONAL)})")
    axes = {k: _axis(raw[k], k, path, where) for k in AXES}
    shape = (len(axes["x"]), len(axes["z"]))
    fields = {}
    for k in (*REQUIRED, *OPTIONAL):
        if k not in raw:
            continue
        a = np.asarray(raw[k])
        if a.shape != shape:
            hint = ""
            if a.shape == shape[::-1]:
                hint = f"; it looks like (len(z), len(x)): store {k}.T"
            raise CaseError(f"{where} = {path!r}: {k} has shape {a.shape}, but the axes need (len(x), len(z)) = "
                            f"{shape} (the first array axis is x, the second z){hint}")
        if not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
            raise CaseError(f"{where} = {path!r}: {k} must hold real numbers, got {a.dtype}")
        fields[k] = a
    if ("sigma_c" in fields) != ("sigma_t" in fields):
        have, lack = ("sigma_c", "sigma_t") if "sigma_c" in fields else ("sigma_t", "sigma_c")
        raise CaseError(f"{where} = {path!r}: the file has {have} but no {lack}; give both strengths (or neither: "
                        f"medium.material's are used)")
    return VelocityModel(path, axes["x"], axes["z"], fields)


def _read_arrays(path: str, where: str, known) -> tuple[dict, list]:
    """The file's top-level datasets named in ``known`` (``.npz``: its arrays), and the
    names of everything at its top (HDF5 groups marked with a trailing ``/``); the other
    datasets (Q models, say) are not read."""
    try:
        if path.lower().endswith(".npz"):
            with np.load(path, allow_pickle=False) as f:
                return {k: f[k] for k in f.files if k in known}, list(f.files)
        import h5py

        with h5py.File(path, "r") as f:
            names = [k if isinstance(f[k], h5py.Dataset) else f"{k}/" for k in f]
            return {k: f[k][()] for k in f if k in known and isinstance(f[k], h5py.Dataset)}, names
    except CaseError:
        raise
    except Exception as exc:  # noqa: BLE001 - any reader failure is the file's fault here
        raise CaseError(f"{where} = {path!r}: cannot read it ({type(exc).__name__}: {exc})") from None


def _axis(a, name: str, path: str, where: str):
    a = np.asarray(a)
    if a.ndim != 1 or len(a) < 2 or not np.issubdtype(a.dtype, np.number):
        raise CaseError(f"{where} = {path!r}: axis {name} must be a 1D array of at least 2 coordinates (m), got "
                        f"shape {a.shape}, dtype {a.dtype}")
    a = a.astype(float)
    if not np.all(np.isfinite(a)):
        raise CaseError(f"{where} = {path!r}: axis {name} holds a non-finite coordinate at index "
                        f"{int(np.argmin(np.isfinite(a)))}")
    step = np.diff(a)
    if not np.all(step > 0):
        k = int(np.argmin(step > 0))
        hint = (" (z is up: the surface is z = 0, the medium lies at z < 0; from depths give z = -depth[::-1] "
                "and reverse the fields along their second axis)" if name == "z" else "")
        raise CaseError(f"{where} = {path!r}: axis {name} must increase strictly; {name}[{k}] = {a[k]:g} m, "
                        f"{name}[{k + 1}] = {a[k + 1]:g} m{hint}")
    h = (a[-1] - a[0]) / (len(a) - 1)
    dev = np.abs(step - h)
    if dev.max() > 1e-6 * h:
        k = int(np.argmax(dev))
        raise CaseError(f"{where} = {path!r}: axis {name} must be regularly spaced (mean spacing {h:g} m), but "
                        f"{name}[{k + 1}] - {name}[{k}] = {step[k]:g} m")
    return a


def velocity_model(case) -> VelocityModel | None:
    """The case's model (``[model] file``), or None when the case has none."""
    if not case.model.file:
        return None
    return read_model(case.model.file)


def region_boxes(case) -> dict:
    """{region name: (x0, x1, z0, z1)} of the regions of the case."""
    m = case.medium
    return {name: (*m.region_extent(name), *m.region_depths(name)) for name in m.regions}


def medium_speeds(case):
    """(vp, vs) arrays of every speed the medium may hold, the bound of the time step and
    of the wavelengths: every material's (used or not), or with a model the model
    samples the medium draws on and the inclusions' materials (the model replaces
    ``medium.material``'s speeds)."""
    vm = velocity_model(case)
    if vm is None:
        mats = case.material_list()
        return np.array([mat.vp for mat in mats]), np.array([mat.vs for mat in mats])
    m = case.medium
    box = vm.index_box(m.x_min, m.x_max, -m.depth, 0.0, case.model.interpolation)
    inc = [case.materials[i.material] for i in case.inclusions]
    return (np.concatenate([vm.fields["vp"][box].ravel(), [mat.vp for mat in inc]]),
            np.concatenate([vm.fields["vs"][box].ravel(), [mat.vs for mat in inc]]))


#: Poisson ratio each region accepts, as a bound on vp / vs: (ratio, strict, text).
_POISSON = {"grid": (2.0 / math.sqrt(3.0), True, "-1 < nu < 0.5, i.e. vp > 2/sqrt(3) vs"),
            "mca": (math.sqrt(2.0), False, "0 <= nu < 0.5, i.e. vp >= sqrt(2) vs (the many-body automata model)")}


def check_model(case, where: str = "model") -> None:
    """Check the case's model against its medium: coverage, and physical values at every
    sample a region draws on (inclusions or not).

    Raises
    ------
    CaseError
        Naming ``model.file``, the first bad sample's position and values and what is allowed.
    """
    vm = read_model(case.model.file, f"{where}.file")
    key = f"{where}.file = {vm.path!r}"
    m = case.medium
    ax0, ax1, az0, az1 = vm.extent
    tol = 1e-9 * max(abs(m.x_min), abs(m.x_max), m.depth, abs(vm.hx), abs(vm.hz))
    if ax0 > m.x_min + tol or ax1 < m.x_max - tol or az0 > -m.depth + tol or az1 < -tol:
        raise CaseError(f"{key}: the model covers x in [{ax0:g}, {ax1:g}] m, z in [{az0:g}, {az1:g}] m (its samples "
                        f"and half a spacing around them), but the medium spans x in [{m.x_min:g}, {m.x_max:g}] m, "
                        f"z in [{-m.depth:g}, 0] m; extend the model or shrink the medium")
    interp = case.model.interpolation
    for region, (x0, x1, z0, z1) in region_boxes(case).items():
        box = vm.index_box(x0, x1, z0, z1, interp)
        f = {k: v[box] for k, v in vm.fields.items()}

        def fail(mask, what):
            i, j = np.argwhere(mask)[0]
            i, j = i + box[0].start, j + box[1].start
            values = ", ".join(f"{k} = {vm.fields[k][i, j]:g}" for k in vm.fields)
            raise CaseError(f"{key}: at {vm.point(i, j)}: {what}; the sample holds {values}")

        for k, v in f.items():
            if np.isnan(v).any():
                fail(np.isnan(v), f"{k} is NaN")
        for k in REQUIRED:
            bad = ~(f[k] > 0) | ~np.isfinite(f[k])
            if bad.any():
                fail(bad, f"{k} must be > 0 and finite ({REQUIRED[k]})")
        ratio, strict, text = _POISSON[region]
        vp, vs = f["vp"], f["vs"]
        bad = ~(vp > ratio * vs) if strict else ~(vp >= ratio * vs)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            r2 = (vp[i, j] / vs[i, j]) ** 2
            nu = (r2 - 2.0) / (2.0 * (r2 - 1.0)) if r2 > 1.0 else float("nan")
            fail(bad, f"Poisson ratio {nu:.4f} (vp/vs = {vp[i, j] / vs[i, j]:.4f}) in the {region} region "
                      f"(x in [{x0:g}, {x1:g}] m, z in [{z0:g}, {z1:g}] m), which needs {text}")
        for k in ("yield_stress", "sigma_c", "sigma_t"):
            if k in f and (~(f[k] > 0)).any():
                fail(~(f[k] > 0), f"{k} must be > 0 (Pa; inf: {'elastic' if k == 'yield_stress' else 'unbreakable'})")
        if "friction" in f:
            bad = ~(f["friction"] >= 0) | ~np.isfinite(f["friction"])
            if bad.any():
                fail(bad, "friction must be >= 0 and finite")
        if "sigma_c" in f:
            bad = np.isfinite(f["sigma_c"]) != np.isfinite(f["sigma_t"])
            if bad.any():
                fail(bad, "sigma_c and sigma_t must be both finite (breakable) or both inf (unbreakable)")
        if case.grid.kinematics == "small":
            if region == "grid" and "yield_stress" in f and np.isfinite(f["yield_stress"]).any():
                fail(np.isfinite(f["yield_stress"]), "grid.kinematics = 'small' is elastic only, but yield_stress "
                     "is finite; use grid.kinematics = 'large' for plasticity")
            if region == "mca" and case.medium.stacking != "zones" and "sigma_c" in f \
                    and np.isfinite(f["sigma_c"]).any():
                fail(np.isfinite(f["sigma_c"]), "grid.kinematics = 'small' assumes small motion of the matching "
                     "line, but the automata are breakable (finite sigma_c); use grid.kinematics = 'large'")


def describe(case) -> str:
    """One paragraph for ``parmca check``: the model's file, grid and the ranges of its
    fields over the medium."""
    vm = velocity_model(case)
    m = case.medium
    box = vm.index_box(m.x_min, m.x_max, -m.depth, 0.0, case.model.interpolation)
    nx, nz = vm.shape
    lines = [f"{vm.path}: {nx} x {nz} samples, spacing {vm.hx:g} x {vm.hz:g} m, x in [{vm.x[0]:g}, {vm.x[-1]:g}] "
             f"m, z in [{vm.z[0]:g}, {vm.z[-1]:g}] m; {case.model.interpolation} interpolation"]
    for k, v in vm.fields.items():
        a = v[box]
        unit = (REQUIRED | OPTIONAL)[k]
        lines.append(f"{k} {a.min():g} .. {a.max():g}{' ' + unit if unit else ''} over the medium")
    if case.inclusions:
        lines.append(f"{len(case.inclusions)} inclusion(s) override the model where they lie")
    return "\n".join(lines)
