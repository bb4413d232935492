"""Movable cellular automata (MCA) solver, 2D plane strain, many-body elastic-plastic model.

Model (see ``shared/design/physics.md`` section 3; verified by tests/physics/test_mca_*)
-------------------------------------------------------------------------------------
Pair ij (linked or unlinked) carries the specific normal force sigma_ij and tangential
force tau_ij (Pa, TENSION POSITIVE), contact length S and q = d/2. Per step:

* ``dr = r(n+1) - r(n)``, ``dl = [(V_j - V_i) . t - (w_i + w_j) q] dt``.
* automaton volumetric strain ``d theta_i = (S/A) sum_j w_ij dr_ij`` (w = G_j/(G_i+G_j),
  1/2 for equal materials) and ``d sigma_mean_i = K_i d theta_i`` -- solved in the SAME
  step, not lagged (the variant the physics notes mark as exact for one automaton; the
  patch test confirms Hooke's law to round-off, see tests/physics/test_mca_patch.py).
* ``d sigma_ij = 2G d eps_ij + D d sigma_mean`` with ``D = 1 - 2G/(3K) = 3nu/(1+nu)``,
  ``sigma_mean`` the 3D mean stress. The increment ``dr`` is split between i and j
  (two springs 2G_i/q, 2G_j/q in series and the two mean-stress terms weighted by the
  same shares) so that sigma_ij = sigma_ji, tau_ij = tau_ji exactly:
  ``d sigma = k dr + w_ij D_i d sigma_mean_i + w_ji D_j d sigma_mean_j``,
  ``d tau = k dl``, ``k = 2 G_i G_j / (q (G_i + G_j))`` (= 2G/d for equal materials).
  The out-of-plane stress follows from the mean: ``sigma_yy = 3 sigma_mean - sigma_xx -
  sigma_zz`` (= D sigma_mean in elastic plane strain).
* ``F_i = sum_j S (sigma_ij n_ij + tau_ij t_ij)``, ``M_i = sum_j q S tau_ij``; averaged stress
  ``(1/A) sum_j q S (sigma n n + tau sym(n t))``.
* This linear bonded model is conservative, with stored energy
  ``W = sum_pairs S (p^2 + tau^2)/(2k) + sum_i D_i A sigma_mean_i^2/(2 K_i)``
  (p = sigma minus its mean-stress part); that is what :meth:`energies` reports as
  "elastic" (not accumulated work).
* Free surface (``MCASpec.surface_correction``, off by default in the library, on by
  default in case files): automata with missing lattice slots scale their volumetric
  strain by a factor ``alpha_i`` calibrated on the uniform traction-free state (stored
  energy ``D A sigma_mean^2/(2 K alpha)``, still conservative) and report
  ``sym(T C)`` as averaged stress; on the hexagonal packing the linked pairs along a
  free row also carry the missing slots' in-plane force (springs ``f k``, elastic
  regions only). Slots filled by a coupling (:meth:`register_interface_slots`) count
  as present. See :mod:`.surface`.
* Plasticity (von Mises, automaton level), fracture (Drucker-Prager per pair) and
  unlinked contacts (compression only + Coulomb friction): see :mod:`.kernels`.

Staggering (leapfrog, like the grid)
------------------------------------
positions x, angle theta, pair state (sigma, tau, n, r), mean stress: whole steps t_n;
velocities v, omega: half steps. :meth:`step` (dt, t = t_n) does

1. :meth:`compute_forces` (t_n): forces/torques/averaged stress from the pair state at
   t_n, plus sources at t_n -> ``self.force``, ``self.torque``;
2. :meth:`advance_velocity` (dt): v(n-1/2) -> v(n+1/2) with ``force + extra_force``,
   implicit mid-point damping, prescribed velocities;
3. :meth:`advance_position` (dt): x, theta -> t_{n+1};
4. :meth:`update_internal` (dt): ghost exchange of x, v, omega; pair increments; mean stress;
   plasticity, fracture; when any automaton moved more than skin*d/2 since the last
   search (global decision): migration of automata (with their pairs) to the strip
   that owns their current x, ghost rebuild, neighbour search for new contacts.

Coupling hooks: ``self.extra_force`` (n_own, 2) is added in step 2 (zero it yourself;
it is never cleared); ``self.mass`` / ``self.inertia`` are writable views (add the
grid's share of an interface node's mass there); to impose the velocity of given
automata, write ``self.velocity[idx]`` between :meth:`advance_velocity` and
:meth:`advance_position` (use :meth:`local_index` to map gids), or put them in a
prescribed group with :meth:`set_prescribed_velocity`.

Parallel layout: the region is cut into strips of automaton columns
(``parmca.layout.StripDecomposition``); a rank owns the automata whose x (at the last
neighbour search) lies in ``[x0 + start d, x0 + stop d)`` (the outer strips extend to
+-inf). Each owned automaton sums its pair contributions in the order of the
neighbours' gids, and pairs that straddle two strips are held and updated identically
by both ranks, so results are bit-for-bit independent of the rank count.
"""
from __future__ import annotations

import math

import numpy as np
from mpi4py import MPI

from . import kernels as K
from . import inertia as I
from .inertia import laplacian_scale
from .ghosts import GhostPlan
from .packing import centres, geometry, interpolation_stencil
from .surface import membrane_factor, membrane_pairs, slot_index, surface_terms
from .spec import MATERIAL_FIELDS, Force, MCASpec, PlaneWave, evaluate_material

#: columns of the automaton migration record
_AUT_COLS = 33
#: columns of the ghost record (gid, kin 5, mat 8, st5 5)
_GHOST_COLS = 19
#: columns of a pair record (gid_a, gid_b, nx, nz, r, sigma, tau, state)
_PAIR_COLS = 8


def _exchange(comm, left, right, to_left, to_right):
    from ..halo import exchange_records
    return exchange_records(comm, left, right, to_left, to_right)


#: (C_r, C_t) of the time-step rule, per packing (see :meth:`MCASolver.stable_dt`)
DT_RULE = {"square": (24.0, 2.5), "hex": (28.8, 2.0)}
#: safety factor on omega_max^2 for the coupling of rotational and translational modes
DT_SAFETY = 1.1
#: C_s of the corrected mass's rule: the translational maximum's shear bound
#: ``omega^2 d^2 / vs^2`` (16 square, at the zone corner; 11.9 hex), see
#: docs/mca-dispersion.md
DT_RULE_SHEAR = {"square": 16.0, "hex": 12.0}


def rule_dt(packing: str, d: float, vp, vs, courant: float, blend: float = 0.0) -> float:
    """Stable step ``courant * 2 / omega_max`` of :meth:`MCASolver.stable_dt` for speeds
    ``vp``, ``vs`` (scalars or arrays), without building a solver (``parmca check``).

    With the corrected mass of blend ``alpha > 0`` (:mod:`.inertia`) the translational
    maximum grows by at most ``1 + 4 alpha/3`` (the largest symbol of the mass
    Laplacian): ``omega_max^2 = 1.1 max(C_r vs^2, (1 + 4 alpha/3) max(C_t vp^2, C_s vs^2))
    / d^2``; the rotational mode is unchanged (rotations keep their lumped inertia).
    """
    cr, ct = DT_RULE[packing]
    vs = np.asarray(vs, float)
    vp = np.asarray(vp, float)
    if blend:
        tr = (1.0 + 4.0 * blend / 3.0) * np.maximum(ct * vp ** 2, DT_RULE_SHEAR[packing] * vs ** 2)
        w2 = DT_SAFETY * np.maximum(cr * vs ** 2, tr) / d ** 2
    else:
        w2 = DT_SAFETY * np.maximum(cr * vs ** 2, ct * vp ** 2) / d ** 2
    return float(courant * 2.0 / np.sqrt(np.max(w2)))


class MCASolver:
    """Explicit MCA solver on one rank's strip of an MCA region.

    Parameters
    ----------
    spec : MCASpec
    strip : parmca.layout.StripDecomposition
        Strip of AUTOMATON COLUMNS (``strip.columns == spec.ncols``).
    forces : sequence of Force
    plane_waves : sequence of PlaneWave
    """

    def __init__(self, spec: MCASpec, strip, forces=(), plane_waves=()):
        if not isinstance(spec, MCASpec):
            raise TypeError("spec must be an MCASpec")
        if strip.columns != spec.ncols:
            raise ValueError(f"strip has {strip.columns} columns but the MCA region has {spec.ncols} "
                             f"automaton columns ((x1 - x0)/d)")
        self.spec = spec
        self.strip = strip
        self.comm = strip.comm
        self.geo = geometry(spec.packing, spec.d)
        g = self.geo
        self.d = spec.d
        self.nrows = spec.nrows
        self.ncols = spec.ncols
        self.n_global = self.nrows * self.ncols
        self.x_lo = -math.inf if strip.index == 0 else spec.x0 + strip.start * spec.d
        self.x_hi = math.inf if strip.index == strip.size - 1 else spec.x0 + strip.stop * spec.d
        self.r_cut = spec.d * (1.0 + spec.skin)
        self.band = self.r_cut + spec.skin * spec.d
        self.rebuild_move = 0.5 * spec.skin * spec.d
        self.track_energy = True
        self.steps = 0
        self.n_searches = 0
        self._t = 0.0
        self._ke_c = 0.0
        self._kr_c = 0.0
        self._e_el = 0.0
        self._broken_log = []
        self._sample_cache = None
        #: matching-line coupling (``parmca.coupling``) or None; see :meth:`update_internal`
        self.interface = None
        #: (gid, slot) of the lattice slots a coupling fills (see register_interface_slots)
        self._interface_slots = set()
        self._groups = [None, ((0.0, 0.0), None)]  # group 1 = held (fixed)
        # dispersion-corrected mass (.inertia): alpha, alpha / c_L, and v(n-1/2) of the
        # current step (owned and ghosts) for its kinetic energy
        self._blend = spec.blend
        self._mcoef = self._blend * laplacian_scale(spec.packing)
        self._vprev = None

        gid, x, z, col, row = centres(spec.packing, spec.d, spec.x0, spec.x1, spec.z0, spec.z1,
                                      strip.start, strip.stop)
        n = gid.size
        mats = {name: evaluate_material(getattr(spec, name), x, z, name) for name in MATERIAL_FIELDS}
        MCASpec.check_materials(x, z, *(mats[nm] for nm in MATERIAL_FIELDS))
        rho, vp, vs = mats["rho"], mats["vp"], mats["vs"]
        G = rho * vs ** 2
        Kb = rho * (vp ** 2 - 4.0 / 3.0 * vs ** 2)
        D = 1.0 - 2.0 * G / (3.0 * Kb)
        a = {}
        a["gid"] = gid.astype(np.int64)
        a["kin"] = np.zeros((n, 5))
        a["kin"][:, 0] = x
        a["kin"][:, 1] = z
        a["mat"] = np.column_stack([G, Kb, D, mats["yield_stress"], mats["sigma_c"], mats["sigma_t"],
                                    mats["friction"], rho])
        a["st5"] = np.zeros((n, 5))
        a["theta"] = np.zeros(n)
        a["extra"] = np.zeros((n, 2))
        a["mass"] = rho * g.area
        a["inertia"] = g.inertia_factor * a["mass"] * spec.d ** 2
        a["eta"] = self._damping(x, z, col, row, rho, vp, vs, a["mass"])
        grp = np.zeros(n, np.int8)
        for side, sel in (("left", col == 0), ("right", col == self.ncols - 1),
                          ("top", row == 0), ("bottom", row == self.nrows - 1)):
            if spec.boundary(side) == "fixed":
                grp[sel] = 1
        a["group"] = grp
        a["xref"] = a["kin"][:, 0:2].copy()
        a["damage"] = np.zeros(n)
        a["x_init"] = np.column_stack([x, z])
        self._plastic = bool(np.isfinite(mats["yield_stress"]).any())
        self._fracture = bool(np.isfinite(mats["sigma_c"]).any())
        if self.comm.Get_size() > 1:
            self._plastic = self.comm.allreduce(self._plastic, op=MPI.LOR)
            self._fracture = self.comm.allreduce(self._fracture, op=MPI.LOR)
        self._max_vp = self._allmax(float(vp.max()) if n else 0.0)
        self._max_vs = self._allmax(float(vs.max()) if n else 0.0)
        self._set_owned(a)
        self._sources = [self._source_weights(f) for f in forces]
        self._forces = tuple(forces)
        self._plane = [self._plane_weights(pw) for pw in plane_waves]
        self._plane_waves = tuple(plane_waves)
        self._npairs = 0
        self._empty_pairs()
        self._rebuild(initial=True)

    # ------------------------------------------------------------------ set-up helpers
    def _allmax(self, v):
        return self.comm.allreduce(v, op=MPI.MAX) if self.comm.Get_size() > 1 else v

    def _damping(self, x, z, col, row, rho, vp, vs, mass):
        """Damping rates (n, 3): sponge strip + Lysmer dashpots on the boundary layer.

        Sponge: ``eta = eta_max ((W - s)/W)^2`` for a centre at distance ``s < W`` from an
        absorbing edge, ``eta_max = 3 vp ln(1/R) / W`` (round-trip amplitude
        ``exp(-eta_max W / (3 vp)) = R`` at normal incidence). Dashpots: the outermost
        layer gets ``rho vp L / m`` normal and ``rho vs L / m`` tangential to the side
        (L = boundary length the automaton represents).
        """
        sp, g = self.spec, self.geo
        eta = np.zeros((x.size, 3))
        W = sp.absorbing_width
        R = sp.absorbing_reflection
        dist = {"left": x - sp.x0, "right": sp.x1 - x, "top": sp.z1 - z, "bottom": z - sp.z0}
        layer = {"left": col == 0, "right": col == self.ncols - 1, "top": row == 0, "bottom": row == self.nrows - 1}
        for side in ("left", "right", "top", "bottom"):
            if sp.boundary(side) != "absorbing":
                continue
            if W > 0:
                s = np.clip(dist[side], 0.0, None)
                prof = np.where(s < W, ((W - s) / W) ** 2, 0.0)
                e = prof * 3.0 * vp * math.log(1.0 / R) / W
                eta += e[:, None]
            L = g.side_length_z if side in ("left", "right") else g.side_length_x
            sel = layer[side]
            normal = 0 if side in ("left", "right") else 1
            eta[sel, normal] += (rho * vp * L / mass)[sel]
            eta[sel, 1 - normal] += (rho * vs * L / mass)[sel]
        return eta

    def _row_of(self, zq):
        k = int(round((self.spec.z1 - 0.5 * self.d - zq) / self.geo.row_spacing))
        return min(max(k, 0), self.nrows - 1)

    def _row_centres(self, k):
        i = np.arange(self.ncols)
        if self.spec.packing == "square":
            x = self.spec.x0 + (i + 0.5) * self.d
        else:
            x = self.spec.x0 + (i + 0.25 + 0.5 * (k % 2)) * self.d
        return i * self.nrows + k, x

    def _source_weights(self, f: Force):
        k = self._row_of(f.z)
        gids, x = self._row_centres(k)
        h = max(0.5 * f.width, self.d)
        w = np.clip(1.0 - np.abs(x - f.x) / h, 0.0, None)
        if w.sum() == 0:
            w[np.argmin(np.abs(x - f.x))] = 1.0
        w = w / w.sum()
        keep = w > 0
        return gids[keep], w[keep]

    def _plane_weights(self, pw: PlaneWave):
        g = self.geo
        if pw.side in ("top", "bottom"):
            k = 0 if pw.side == "top" else self.nrows - 1
            gids, _ = self._row_centres(k)
            L = np.full(gids.size, g.side_length_x)
            normal = np.array([0.0, -1.0 if pw.side == "top" else 1.0])
            shear = np.array([1.0, 0.0])
        else:
            c = 0 if pw.side == "left" else self.ncols - 1
            gids = c * self.nrows + np.arange(self.nrows)
            L = np.full(gids.size, g.side_length_z)
            normal = np.array([1.0 if pw.side == "left" else -1.0, 0.0])
            shear = np.array([0.0, 1.0])
        direction = normal if pw.component == "normal" else shear
        return gids, L, direction

    # ------------------------------------------------------------------ storage
    _OWNED = ("theta", "extra", "mass", "inertia", "eta", "group", "xref", "damage", "x_init")
    _SHARED = ("gid", "kin", "mat", "st5")

    def _set_owned(self, a):
        """Install owned arrays (sorted by gid); ghosts are appended by _rebuild."""
        order = np.argsort(a["gid"], kind="stable")
        for k in self._SHARED + self._OWNED:
            setattr(self, "_" + k, np.ascontiguousarray(a[k][order]))
        self.n_own = order.size
        self.force = np.zeros((self.n_own, 2))
        self.torque = np.zeros(self.n_own)
        # the damped automata and their rates, for the fused step (the full (n, 3) rate
        # array is zero away from absorbing strips: not streamed there)
        self._damp_idx = np.nonzero(np.any(self._eta != 0.0, axis=1))[0].astype(np.int64)
        self._damp_eta = np.ascontiguousarray(self._eta[self._damp_idx])
        # extra_force is read by the fused step only once it may be non-zero (handed out
        # through the property, or non-zero / negative zero in migrated or restored rows)
        self._extra_used = getattr(self, "_extra_used", False) or bool(
            np.any(self._extra != 0.0) or np.any(np.signbit(self._extra)))

    def _empty_pairs(self):
        self._pa = np.zeros(0, np.int32)
        self._pb = np.zeros(0, np.int32)
        self._pn = np.zeros((0, 2))
        self._pr = np.zeros(0)
        self._psig = np.zeros(0)
        self._ptau = np.zeros(0)
        self._pstate = np.zeros(0, np.int8)

    def _aut_records(self, idx):
        cols = [self._gid[idx, None].astype(float), self._kin[idx], self._mat[idx], self._st5[idx],
                self._theta[idx, None], self._extra[idx], self._mass[idx, None], self._inertia[idx, None],
                self._eta[idx], self._group[idx, None].astype(float), self._xref[idx], self._damage[idx, None],
                self._x_init[idx]]
        return np.concatenate(cols, axis=1) if len(idx) else np.zeros((0, _AUT_COLS))

    @staticmethod
    def _unpack_aut(rec):
        a = {"gid": rec[:, 0].astype(np.int64), "kin": rec[:, 1:6], "mat": rec[:, 6:14], "st5": rec[:, 14:19],
             "theta": rec[:, 19], "extra": rec[:, 20:22], "mass": rec[:, 22], "inertia": rec[:, 23],
             "eta": rec[:, 24:27], "group": rec[:, 27].astype(np.int8), "xref": rec[:, 28:30],
             "damage": rec[:, 30], "x_init": rec[:, 31:33]}
        return a

    @property
    def _pgid(self):
        """(npairs, 2) gids of the pairs' ends (derived from the local indices, not stored)."""
        n = self._npairs
        return np.column_stack([self._gid[self._pa[:n]], self._gid[self._pb[:n]]])

    def _pair_records(self, sel):
        pg = self._pgid[sel]
        return np.column_stack([pg[:, 0].astype(float), pg[:, 1].astype(float),
                                self._pn[sel], self._pr[sel], self._psig[sel], self._ptau[sel],
                                self._pstate[sel].astype(float)])

    # ------------------------------------------------------------------ rebuild
    def _rebuild(self, initial=False):
        """Migration, ghost exchange, neighbour search, CSR and ghost plans (collective)."""
        comm, st = self.comm, self.strip
        left, right = st.left, st.right
        n0 = self.n_own
        if not np.isfinite(self._kin[:n0]).all():
            raise FloatingPointError("MCA state is not finite (unstable: time step above stable_dt?)")
        # pair records with global ids (current ghosts included)
        pairs = self._pair_records(slice(0, self._npairs)) if self._npairs else np.zeros((0, _PAIR_COLS))
        own = {k: getattr(self, "_" + k)[:n0] for k in self._SHARED + self._OWNED}
        if not initial and st.size > 1:
            x = own["kin"][:, 0]
            go_l = np.nonzero(x < self.x_lo)[0]
            go_r = np.nonzero(x >= self.x_hi)[0]
            stay = np.nonzero((x >= self.x_lo) & (x < self.x_hi))[0]
            rec_l, rec_r = self._aut_records(go_l), self._aut_records(go_r)
            pg = pairs[:, 0:2].astype(np.int64)
            gl, gr = own["gid"][go_l], own["gid"][go_r]
            pl = pairs[np.isin(pg[:, 0], gl) | np.isin(pg[:, 1], gl)]
            pr_ = pairs[np.isin(pg[:, 0], gr) | np.isin(pg[:, 1], gr)]
            in_l, in_r = _exchange(comm, left, right, rec_l.reshape(-1, _AUT_COLS), rec_r.reshape(-1, _AUT_COLS))
            pin_l, pin_r = _exchange(comm, left, right, pl.reshape(-1, _PAIR_COLS), pr_.reshape(-1, _PAIR_COLS))
            kept = {k: v[stay] for k, v in own.items()}
            recv = np.concatenate([in_l, in_r])
            if recv.shape[0]:
                ra = self._unpack_aut(recv)
                if np.any((ra["kin"][:, 0] < self.x_lo) | (ra["kin"][:, 0] >= self.x_hi)):
                    raise RuntimeError("an automaton crossed more than one strip between two neighbour searches")
                kept = {k: np.concatenate([kept[k], ra[k]]) for k in kept}
            self._set_owned(kept)
            pairs = np.concatenate([pairs, pin_l, pin_r])
        self._setup(pairs, search=True, initial=initial)
        self._xref[:] = self._kin[:self.n_own, 0:2]
        self.n_searches += 1

    def _setup(self, pairs, search, initial=False):
        """Ghost exchange, pair list (dedupe, drop, optional search), CSR, ghost plan."""
        comm, st = self.comm, self.strip
        left, right = st.left, st.right
        n_own = self.n_own
        # ghosts: owned automata in the band of each neighbour
        x = self._kin[:n_own, 0]
        send_l = np.nonzero(x < self.x_lo + self.band)[0] if left != MPI.PROC_NULL else np.zeros(0, np.int64)
        send_r = np.nonzero(x >= self.x_hi - self.band)[0] if right != MPI.PROC_NULL else np.zeros(0, np.int64)
        if st.size > 1:
            def grec(idx):
                return np.concatenate([self._gid[idx, None].astype(float), self._kin[idx], self._mat[idx],
                                       self._st5[idx]], axis=1)
            g_l, g_r = _exchange(comm, left, right, grec(send_l), grec(send_r))
        else:
            g_l = g_r = np.zeros((0, _GHOST_COLS))
        ghosts = np.concatenate([g_l, g_r])
        ng = ghosts.shape[0]
        self._gid = np.concatenate([self._gid[:n_own], ghosts[:, 0].astype(np.int64)])
        self._kin = np.ascontiguousarray(np.concatenate([self._kin[:n_own], ghosts[:, 1:6]]))
        self._mat = np.ascontiguousarray(np.concatenate([self._mat[:n_own], ghosts[:, 6:14]]))
        self._st5 = np.ascontiguousarray(np.concatenate([self._st5[:n_own], ghosts[:, 14:19]]))
        self._dth = np.zeros(n_own + ng)
        self.n_tot = n_own + ng
        self._plan = GhostPlan(comm, left, right, send_l, send_r, n_own, g_l.shape[0], g_r.shape[0])
        # gid -> local index (owned gids are sorted; with contiguous strips so is the whole)
        if K.strictly_increasing(self._gid):
            order = np.arange(self._gid.size, dtype=np.int64)
            sorted_gid = self._gid
        else:
            order = np.argsort(self._gid, kind="stable")
            sorted_gid = self._gid[order]

        dense = len(sorted_gid) > 0 and sorted_gid[-1] - sorted_gid[0] == len(sorted_gid) - 1
        g0 = int(sorted_gid[0]) if len(sorted_gid) else 0

        def lookup(g, order=order, sorted_gid=sorted_gid, dense=dense, g0=g0):
            if dense:  # a contiguous gid range: direct offset
                pos = g - g0
                ok = (pos >= 0) & (pos < len(sorted_gid))
                return np.where(ok, order[np.where(ok, pos, 0)], -1)
            pos = np.searchsorted(sorted_gid, g)
            pos = np.minimum(pos, max(len(sorted_gid) - 1, 0))
            ok = (len(sorted_gid) > 0) & (sorted_gid[pos] == g) if len(sorted_gid) else np.zeros(g.shape, bool)
            return np.where(ok, order[pos], -1)

        self._lookup = lookup
        self._surface_setup()
        # existing pairs: dedupe (sorted by key, first occurrence kept), keep those
        # touching an owned automaton. The list of the last search is already sorted and
        # unique; only migration appends records (fast paths skip the copies).
        pg = pairs[:, 0:2].astype(np.int64)
        key = pg[:, 0] * self.n_global + pg[:, 1]
        if not K.strictly_increasing(key):
            o = np.argsort(key, kind="stable")
            first = np.empty(o.size, np.int8)
            K.first_of_sorted(key, o, first)
            o = o[first.view(bool)]
            pairs, pg, key = pairs[o], pg[o], key[o]
        la = lookup(pg[:, 0])
        lb = lookup(pg[:, 1])
        touch = ((la >= 0) & (la < n_own)) | ((lb >= 0) & (lb < n_own))
        if not touch.all():
            pairs, la, lb, key = pairs[touch], la[touch], lb[touch], key[touch]
        if np.any((la < 0) | (lb < 0)):
            raise RuntimeError("a pair partner is neither owned nor a ghost: ghost band too narrow for this motion")
        # drop unlinked pairs that are apart beyond the search radius
        if search and len(la):
            xa, xb = self._kin[la, 0:2], self._kin[lb, 0:2]
            dist = np.hypot(*(xb - xa).T)
            keep = (pairs[:, 7] == K.LINKED) | (dist < self.r_cut)
            if not keep.all():
                pairs, la, lb, key = pairs[keep], la[keep], lb[keep], key[keep]
        # neighbour search for new contacts (all pairs on the initial search)
        if not search:
            self._install_pairs(pairs, la, lb, key)
            return
        xs = np.ascontiguousarray(self._kin[:, 0])
        zs = np.ascontiguousarray(self._kin[:, 1])
        dummy = np.zeros(0, np.int64)
        cnt = K.cell_search(xs, zs, self._gid, n_own, self.r_cut, dummy, dummy, False)
        ci = np.empty(cnt, np.int64)
        cj = np.empty(cnt, np.int64)
        K.cell_search(xs, zs, self._gid, n_own, self.r_cut, ci, cj, True)
        ckey = self._gid[ci] * self.n_global + self._gid[cj]
        old = np.empty(cnt, np.int8)
        K.in_sorted(key, ckey, old)
        new = old == 0
        ci, cj, ckey = ci[new], cj[new], ckey[new]
        if ci.size == 0:
            self._install_pairs(pairs, la, lb, key)
            return
        o = np.argsort(ckey, kind="stable")
        ci, cj, ckey = ci[o], cj[o], ckey[o]
        dx = self._kin[cj, 0] - self._kin[ci, 0]
        dz = self._kin[cj, 1] - self._kin[ci, 1]
        r = np.hypot(dx, dz)
        state = np.zeros(ci.size)
        if initial:
            state[r < self.d * (1 + 1e-6)] = K.LINKED
        newrec = np.column_stack([self._gid[ci].astype(float), self._gid[cj].astype(float), dx / np.where(r > 0, r, 1),
                                  dz / np.where(r > 0, r, 1), r, np.zeros(ci.size), np.zeros(ci.size), state])
        merged = np.empty(key.size + ckey.size, np.int64)
        K.merge_order(key, ckey, merged)
        pairs = np.concatenate([pairs, newrec])[merged]
        la = np.concatenate([la, ci])[merged]
        lb = np.concatenate([lb, cj])[merged]
        key = np.concatenate([key, ckey])[merged]
        self._install_pairs(pairs, la, lb, key)

    def _surface_setup(self):
        """Free-surface factors of the owned automata (from their gids; see :mod:`.surface`)."""
        if self.spec.surface_correction:
            self._alpha, self._sidx, self._cinv = surface_terms(
                self.spec.packing, self.geo, self.ncols, self.nrows, self._gid[:self.n_own],
                self._mat[:self.n_own], self._interface_slots, self.spec.boundaries, self.spec.coupled_sides)
        else:
            n = self.n_own
            self._alpha = np.ones(n)
            self._sidx = np.zeros(0, np.int64)
            self._cinv = np.zeros((0, 3))

    def register_interface_slots(self, gids, directions):
        """Declare lattice slots filled by a coupling's contacts (not free surface).

        Parameters
        ----------
        gids : (m,) automaton gids
        directions : (m, 2) unit vectors from each automaton towards the slot

        The free-surface correction (:mod:`.surface`) treats these slots as present; an
        automaton with any registered slot is left uncorrected (the coupling adds its
        contacts' share of ``_dth`` and ``_st5`` with the bulk coefficients). Local
        (non-collective); call it on the rank that owns the automata.
        """
        gids = np.asarray(gids, np.int64).ravel()
        slots = slot_index(self.spec.packing, directions)
        if slots.size != gids.size:
            raise ValueError("register_interface_slots: one direction per gid")
        self._interface_slots.update(zip(gids.tolist(), slots.tolist()))
        self._surface_setup()

    def _install_pairs(self, pairs, la, lb, key):
        """Install the pair list (sorted by key here if it is not yet) and its CSR."""
        n_own = self.n_own
        if not K.strictly_increasing(key):
            order = np.argsort(key, kind="stable")
            pairs, la, lb = pairs[order], la[order], lb[order]
        npairs = pairs.shape[0]
        self._npairs = npairs
        if npairs >= 2 ** 31 - 1:
            raise ValueError("more than 2^31 - 2 pairs on one rank (int32 pair indices)")
        self._pa = la.astype(np.int32)
        self._pb = lb.astype(np.int32)
        self._pn = np.ascontiguousarray(pairs[:, 2:4])
        self._pr = np.ascontiguousarray(pairs[:, 4])
        self._psig = np.ascontiguousarray(pairs[:, 5])
        self._ptau = np.ascontiguousarray(pairs[:, 6])
        self._pstate = pairs[:, 7].astype(np.int8)
        self._pdr = np.zeros(npairs)
        self._pdl = np.zeros(npairs)
        self._pbroke = np.zeros(npairs if (self._plastic or self._fracture) else 0, np.int8)
        # CSR: entries per owned automaton sorted by the neighbour's gid
        self._ptr = np.zeros(n_own + 1, np.int64)
        self._ent = np.empty(int((la < n_own).sum() + (lb < n_own).sum()), np.int32)
        K.build_csr(npairs, n_own, np.ascontiguousarray(la, np.int64), np.ascontiguousarray(lb, np.int64),
                    self._ptr, self._ent)
        # pair cursor of the fused kernels, pair sums handed from update_internal to compute_forces
        self._pend = np.empty(n_own, np.int32)
        K.pair_cursor(n_own, npairs, self._gid, self._pa, self._pend)
        self._pfirst = np.empty(n_own, np.int32)
        K.first_pairs(n_own, self._ptr, self._ent, self._pfirst)
        self._sums = np.zeros((n_own, 6))
        self._sums_valid = False
        self._uniform = bool(K.uniform_material(self.n_tot, self._mat))
        self._map_loads()
        self._sample_cache = None
        self._membrane_setup()

    def _membrane_setup(self):
        """Pairs along a corrected surface row and their spring factors (see :mod:`.surface`);
        linked pairs of an elastic region, which stay linked."""
        self._memb = np.zeros(0, np.int64)
        self._memb_f = np.zeros(0)
        if not self.spec.surface_correction or self._npairs == 0 or self._plastic or self._fracture:
            # an elastic correction: with strength criteria the pairs keep the plain
            # springs, whose stress the criteria compare with the material's strength
            return
        n = self._npairs
        mask = membrane_pairs(self.spec.packing, self.nrows, self._gid[self._pa[:n]],
                              self._gid[self._pb[:n]], self._pstate[:n] == K.LINKED, self.spec.boundaries,
                              self.spec.coupled_sides)
        self._memb = np.nonzero(mask)[0]
        self._memb_f = membrane_factor(self.spec.packing, self._mat[self._pa[self._memb]],
                                       self._mat[self._pb[self._memb]])

    def _membrane_energy(self):
        """Correction of :func:`.kernels.elastic_energy` for the stiffer surface-row springs:
        their stored energy is ``S p^2 / (2 f k)``, not ``S p^2 / (2 k)``."""
        own = self._pa[self._memb] < self.n_own  # each pair counted once, by its a-end's rank
        m, f = self._memb[own], self._memb_f[own]
        if m.size == 0:
            return 0.0
        a, b, mat, st5 = self._pa[m], self._pb[m], self._mat, self._st5
        ga, gb = mat[a, 0], mat[b, 0]
        gs = ga + gb
        k = 2.0 * ga * gb / (self.geo.q * gs)
        p = self._psig[m] - (gb / gs) * mat[a, 2] * st5[a, 4] - (ga / gs) * mat[b, 2] * st5[b, 4]
        return float((self.geo.contact * p * p / (2.0 * k) * (1.0 / f - 1.0)).sum())

    def _map_loads(self):
        self._src_local = []
        for gids, w in self._sources:
            li = self._lookup(gids)
            ok = (li >= 0) & (li < self.n_own)
            self._src_local.append((li[ok], w[ok]))
        self._plane_local = []
        for gids, L, direction in self._plane:
            li = self._lookup(gids)
            ok = (li >= 0) & (li < self.n_own)
            self._plane_local.append((li[ok], L[ok], direction))

    # ------------------------------------------------------------------ public views
    @property
    def gid(self):
        """Global ids of the owned automata (never change), (n_own,) int64."""
        return self._gid[:self.n_own]

    @property
    def position(self):
        """(n_own, 2) view x, z at the whole step."""
        return self._kin[:self.n_own, 0:2]

    @property
    def velocity(self):
        """(n_own, 2) view vx, vz at the half step (writable)."""
        return self._kin[:self.n_own, 2:4]

    @property
    def omega(self):
        """(n_own,) angular velocity (counter-clockwise in the x-z view, x right, z up)."""
        return self._kin[:self.n_own, 4]

    @property
    def theta(self):
        return self._theta

    @property
    def mass(self):
        return self._mass

    @property
    def inertia(self):
        return self._inertia

    @property
    def extra_force(self):
        """(n_own, 2) extra force added in advance_velocity (coupling hook)."""
        self._extra_used = True  # from now on the fused step reads it
        return self._extra

    @property
    def stress(self):
        """(n_own, 4) averaged stress xx, zz, xz, yy (out of plane), tension positive."""
        return self._st5[:self.n_own, 0:4]

    @property
    def mean_stress(self):
        return self._st5[:self.n_own, 4]

    @property
    def initial_position(self):
        return self._x_init

    def local_index(self, gids):
        """Local (owned) index of each gid, -1 where not owned by this rank."""
        li = self._lookup(np.asarray(gids, np.int64))
        return np.where((li >= 0) & (li < self.n_own), li, -1)

    # ------------------------------------------------------------------ loads
    def set_prescribed_velocity(self, select, velocity, ramp=None):
        """Hold a set of automata at a prescribed velocity (and omega = 0).

        Parameters
        ----------
        select : callable (x0, z0) -> bool array on the INITIAL centres, or array of gids
        velocity : (vx, vz) in m/s
        ramp : callable t -> factor, optional (evaluated at the half step t + dt/2)
        """
        if callable(select):
            mask = np.asarray(select(self._x_init[:, 0], self._x_init[:, 1]), bool)
        else:
            mask = np.isin(self.gid, np.asarray(select, np.int64))
        self._groups.append((tuple(float(v) for v in velocity), ramp))
        g = len(self._groups) - 1
        if g > 127:
            raise ValueError("at most 126 prescribed-velocity groups")
        self._group[mask] = g
        v = np.asarray(velocity, float) * (ramp(0.0) if ramp else 1.0)
        self._kin[:self.n_own][mask, 2:4] = v
        self._kin[:self.n_own][mask, 4] = 0.0
        return g

    def _group_velocities(self, t):
        gv = np.zeros((len(self._groups), 2))
        for k, grp in enumerate(self._groups):
            if grp is None:
                continue
            (vx, vz), ramp = grp
            f = ramp(t) if ramp is not None else 1.0
            gv[k] = (vx * f, vz * f)
        return gv

    def applied_source_force(self, t):
        """Total force (N/m) applied at time t by each Force, then each PlaneWave, (nsrc, 2)."""
        out = []
        for f, (gids, w) in zip(self._forces, self._sources):
            out.append(f.magnitude * float(f.stf(t)) * np.asarray(f.direction, float) * w.sum())
        for pw, (gids, L, direction) in zip(self._plane_waves, self._plane):
            out.append(pw.magnitude * float(pw.stf(t)) * L.sum() * np.asarray(direction, float))
        return np.array(out, dtype=float).reshape(-1, 2)

    # ------------------------------------------------------------------ phases
    DT_RULE = DT_RULE
    DT_SAFETY = DT_SAFETY

    def stable_dt(self, courant=0.9):
        """Global stable time step ``courant * 2 / omega_max`` (allreduce min).

        ``omega_max^2 = 1.1 max(C_r vs^2, C_t vp^2) / d^2``: ``C_r vs^2/d^2`` is the
        rotational optical mode of the interior (all automata spinning alike:
        ``24 G/(rho d^2)`` square with I = m d^2/6, ``144 G/(5 rho d^2)`` hex with
        I = 5 m d^2/36), which dominates for vp/vs < ~3; ``C_t = 2.5`` (square), ``2.0``
        (hex) bounds the translational maximum ``omega^2 d^2 / vp^2`` (measured 2.05-2.45
        and 1.6-2.3 for vp/vs = 3.2..8). The eigenvalues of the linearised operator (the
        Jacobian of the forces is symmetric: the model is conservative) stay below the
        rule by >= 1.3% at the crossover (vp/vs ~ 3.2) and by 8-25% elsewhere; the
        extra 10% covers mode coupling. Stability at ``courant = 0.9`` is shown by the
        energy test (tests/physics/test_mca_energy.py); ``courant <= 1`` is stable.
        """
        if self.n_own:
            m = self._mat[:self.n_own]
            vp = np.sqrt((m[:, 1] + 4.0 / 3.0 * m[:, 0]) / m[:, 7])
            vs = np.sqrt(m[:, 0] / m[:, 7])
            dt = rule_dt(self.spec.packing, self.d, vp, vs, courant, self._blend)
        else:
            dt = math.inf
        return self.comm.allreduce(dt, op=MPI.MIN) if self.comm.Get_size() > 1 else dt

    def compute_forces(self, t):
        """Pair forces, torques (``self.force``, ``self.torque``) and averaged stress at t_n.

        Adds the Force sources and plane waves at ``t``; with ``track_energy`` also
        evaluates the stored elastic energy of the pair state at t_n. When the pair state
        is the one the last elastic :meth:`update_internal` left, the pair sums that call
        computed in its last pass are installed (the same values, without another walk
        over the pairs); code that writes ``_psig``, ``_ptau`` or ``_pn`` in between must
        set ``_sums_valid = False``.
        """
        g = self.geo
        self._t = t
        if self._sums_valid:
            # the pair sums of the state update_internal left (computed in its last pass)
            K.install_pair_sums(self.n_own, self._sums, g.contact, g.q, g.q * g.contact / g.area, self.force,
                                self.torque, self._st5)
            self._sums_valid = False
        else:
            K.pair_forces(self.n_own, self._ptr, self._ent, self._pn, self._psig, self._ptau, g.contact, g.q,
                          g.q * g.contact / g.area, self._st5, self.force, self.torque)
        if self._sidx.size:
            K.surface_stress(self._sidx, self._ptr, self._ent, self._pn, self._psig, self._ptau,
                             g.q * g.contact / g.area, self._st5, self._cinv)
        src_idx, src_val = self._source_terms(t)
        if src_idx.size:
            # unbuffered, in list order: each automaton adds its sources in their order
            np.add.at(self.force, src_idx, src_val)
        if self.track_energy:
            self._plan.exchange(self._st5)  # ghosts' mean stress enters the pair energy
            self._e_el = K.elastic_energy(self._npairs, self.n_own, self._pa, self._pb, self._psig, self._ptau,
                                          self._mat, self._st5, g.q, g.contact, g.area, self._alpha)
            if self._memb.size:
                self._e_el += self._membrane_energy()

    def advance_velocity(self, dt):
        """v(n-1/2) -> v(n+1/2) from ``force + extra_force`` (damping, prescribed groups).

        With the corrected mass the force is ``m W (force + extra)`` of :mod:`.inertia`
        (collective: the ghosts' accelerations are exchanged).
        """
        gv = self._group_velocities(self._t + 0.5 * dt)
        force, extra = self.force, self._extra
        if self._blend:
            force, extra = self._corrected_force(dt, gv)
        self._ke_c, self._kr_c = K.advance_velocity(self.n_own, dt, self._kin, force, self.torque, extra,
                                                    self._mass, self._inertia, self._eta, self._group, gv)

    def _corrected_force(self, dt, gv):
        """``F + alpha sum_linked mu (a0_i - a0_j)`` of the owned automata and a zero
        extra force (it is included); keeps v(n-1/2) for the kinetic energy."""
        n = self.n_own
        a0, out, zero = self._mass_buffers()
        I.accelerations(n, dt, self.force, self._extra, self._mass, self._kin, self._group, gv, a0)
        self._plan.exchange(a0)
        I.corrected_forces(n, self._ptr, self._ent, self._pa, self._pb, self._pstate, self._mbuf[3], a0, self._mcoef,
                           self.force, self._extra, out)
        # v(n-1/2) for the kinetic energy, only when energies are tracked
        self._vprev = self._kin[:, 2:4].copy() if self.track_energy else None
        return out, zero

    def advance_position(self, dt):
        """x(n) -> x(n+1), theta(n) -> theta(n+1)."""
        self._dmax2 = K.advance_position(self.n_own, dt, self._kin, self._theta, self._xref)

    def exchange_ghosts(self):
        """Copy x, v, omega of the band automata into the neighbours' ghosts."""
        self._plan.exchange(self._kin)

    def update_internal(self, dt):
        """Pair state t_n -> t_{n+1} from v(n+1/2) and x(n+1); see the module docstring."""
        g = self.geo
        two_q = 2.0 * g.q
        self.exchange_ghosts()
        if self._blend and self._vprev is not None:
            # the blended mass's share of the time-centred kinetic energy (needs the
            # ghosts' v(n+1/2), just exchanged)
            self._ke_c += I.kinetic_correction(self._npairs, self.n_own, self._pa, self._pb, self._pstate,
                                               self._mbuf[3], self._vprev, self._kin, self._mcoef)
            self._vprev = None
        self._sums_valid = False
        K.kinematics_mean_strain(self.n_own, self._npairs, self._pend, self._pa, self._pb, self._kin, self._pn,
                                 self._pr, self._pdr, self._pdl, self._pstate, self._mat, g.q, dt, g.contact / g.area,
                                 two_q, self._alpha, self._dth, self._st5, self._uniform, self._pfirst)
        if self.interface is not None:
            # matching-line contacts add their share to the volumetric strain of the
            # interfacial automata before the pair responses use it
            self.interface.on_mean_strain(self, dt)
        self._plan.exchange(self._dth)
        if self._memb.size:
            # the surface-row springs see f times their elongation (the volumetric strain
            # above has used the plain one): a spring f times stiffer, see .surface
            self._pdr[self._memb] *= self._memb_f
        if not (self._plastic or self._fracture):
            # elastic: the pair responses and, in the same pass, the pair sums of the
            # next compute_forces (nothing changes the pair state in between)
            K.pair_stress_sums(self.n_own, self._npairs, self._pa, self._pb, self._pdr, self._pdl, self._pr,
                               self._pstate, self._pn, self._mat, self._dth, g.q, two_q, self._psig, self._ptau,
                               self._sums, self._uniform, self._pfirst)
            self._sums_valid = True
        else:
            K.pair_stress(self._npairs, self._pa, self._pb, self._pdr, self._pdl, self._pr, self._pstate, self._mat,
                          self._dth, g.q, two_q, self._psig, self._ptau)
            K.averaged_stress(self.n_own, self._ptr, self._ent, self._pn, self._psig, self._ptau,
                              g.q * g.contact / g.area, self._st5)
            if self._sidx.size:
                K.surface_stress(self._sidx, self._ptr, self._ent, self._pn, self._psig, self._ptau,
                                 g.q * g.contact / g.area, self._st5, self._cinv)
            self._plan.exchange(self._st5)
            nb = K.plastic_fracture(self._npairs, self._pa, self._pb, self._pn, self._psig, self._ptau,
                                    self._pstate, self._pbroke, self._st5, self._mat, self._plastic, self._fracture)
            if nb:
                self._record_breaks()
        self.steps += 1
        d2 = getattr(self, "_dmax2", 0.0)
        if self.comm.Get_size() > 1:
            d2 = self.comm.allreduce(d2, op=MPI.MAX)
        if d2 > self.rebuild_move ** 2:
            self._rebuild()

    def _record_breaks(self):
        p = np.nonzero(self._pbroke)[0]
        a, b = self._pa[p], self._pb[p]
        np.add.at(self._damage, a[a < self.n_own], 1.0)
        np.add.at(self._damage, b[b < self.n_own], 1.0)
        mine = a < self.n_own
        if mine.any():
            self._broken_log.append(np.column_stack([self._pgid[p[mine]], np.full(mine.sum(), self.steps)]))

    def step(self, dt, t):
        """One full step from t_n = t to t_n + dt (the four phases in order).

        When the pair sums of the last elastic :meth:`update_internal` are valid (every
        elastic step but the first and those after a neighbour search), the first three
        phases run as one pass over the automata (:func:`.kernels.advance_automata`):
        nothing can act between them here, and the results are those of the phases to
        the bit. ``force`` and ``torque`` are then not filled; the phase API
        (:meth:`compute_forces` ...) does fill them, for couplings that add to them.
        """
        if not self._sums_valid:
            self.compute_forces(t)
            self.advance_velocity(dt)
            self.advance_position(dt)
            self.update_internal(dt)
            return
        g = self.geo
        self._t = t
        src_idx, src_val = self._source_terms(t)
        gv = self._group_velocities(t + 0.5 * dt)
        if self._blend:
            self._step_corrected(dt, src_idx, src_val, gv)
            return
        self._ke_c, self._kr_c, self._dmax2 = K.advance_automata(
            self.n_own, dt, self._sums, g.contact, g.q, g.q * g.contact / g.area, self._st5, src_idx, src_val,
            self._kin, self._extra, self._extra_used, self._mass, self._inertia, self._group, gv, self._damp_idx,
            self._damp_eta, self._theta, self._xref)
        self._sums_valid = False
        # as compute_forces does after the install (independent of the velocities)
        if self._sidx.size:
            K.surface_stress(self._sidx, self._ptr, self._ent, self._pn, self._psig, self._ptau,
                             g.q * g.contact / g.area, self._st5, self._cinv)
        if self.track_energy:
            self._plan.exchange(self._st5)
            self._e_el = K.elastic_energy(self._npairs, self.n_own, self._pa, self._pb, self._psig, self._ptau,
                                          self._mat, self._st5, g.q, g.contact, g.area, self._alpha)
            if self._memb.size:
                self._e_el += self._membrane_energy()
        self.update_internal(dt)

    def _step_corrected(self, dt, src_idx, src_val, gv):
        """:meth:`step` with the corrected mass and valid pair sums: two passes over the
        automata around the exchange of ``a0`` (:mod:`.inertia`), the phases' results to
        the bit."""
        g = self.geo
        n = self.n_own
        a0, fe, _ = self._mass_buffers()
        I.install_accelerations(n, dt, self._sums, g.contact, g.q * g.contact / g.area, self._st5, src_idx, src_val,
                                self._kin, self._extra, self._extra_used, self._mass, self._group, gv, fe, a0)
        self._sums_valid = False
        if self._sidx.size:
            K.surface_stress(self._sidx, self._ptr, self._ent, self._pn, self._psig, self._ptau,
                             g.q * g.contact / g.area, self._st5, self._cinv)
        if self.track_energy:
            self._plan.exchange(self._st5)
            self._e_el = K.elastic_energy(self._npairs, self.n_own, self._pa, self._pb, self._psig, self._ptau,
                                          self._mat, self._st5, g.q, g.contact, g.area, self._alpha)
            if self._memb.size:
                self._e_el += self._membrane_energy()
        self._plan.exchange(a0)
        self._vprev = self._kin[:, 2:4].copy() if self.track_energy else None
        self._ke_c, self._kr_c, self._dmax2 = I.corrected_advance(
            n, dt, self._ptr, self._ent, self._pa, self._pb, self._pstate, self._mbuf[3], a0, self._mcoef, fe,
            self._sums, g.contact, g.q, self._kin, self._mass, self._inertia, self._group, gv, self._damp_idx,
            self._damp_eta, self._theta, self._xref)
        self.update_internal(dt)

    def _mass_buffers(self):
        """``a0`` (n_tot, 2), the corrected force (n_own, 2) and a zero extra force, and
        (``_mbuf[3]``) the masses of owned automata and ghosts; rebuilt whenever the
        ghost set is (every set-up makes a new ``_mat``: ghosts and migrated automata)."""
        buf = getattr(self, "_mbuf", None)
        if buf is None or buf[4] is not self._mat:
            buf = self._mbuf = (np.zeros((self.n_tot, 2)), np.empty((self.n_own, 2)), np.zeros((self.n_own, 2)),
                                I.all_masses(self._mat, self.geo.area), self._mat)
        return buf[:3]

    def _source_terms(self, t):
        """The source forces at ``t`` as (index, value) lists for :func:`.kernels.advance_automata`.

        A stable sort by automaton keeps, for each automaton, the order of the sources
        (Force sources, then plane waves), in which both :meth:`compute_forces` and the
        fused step add them. A few entries per source: the Python loop is over sources,
        not automata.
        """
        idx, val = [], []
        for f, (li, w) in zip(self._forces, self._src_local):
            if li.size:
                amp = f.magnitude * float(f.stf(t))
                idx.append(li)
                val.append(np.column_stack([amp * f.direction[0] * w, amp * f.direction[1] * w]))
        for pw, (li, L, direction) in zip(self._plane_waves, self._plane_local):
            if li.size:
                amp = pw.magnitude * float(pw.stf(t))
                idx.append(li)
                val.append(np.column_stack([amp * direction[0] * L, amp * direction[1] * L]))
        if not idx:
            return np.zeros(0, np.int64), np.zeros((0, 2))
        idx = np.concatenate(idx).astype(np.int64)
        val = np.concatenate(val)
        o = np.argsort(idx, kind="stable")
        return np.ascontiguousarray(idx[o]), np.ascontiguousarray(val[o])

    # ------------------------------------------------------------------ diagnostics
    def _sum(self, v):
        return self.comm.allreduce(v, op=MPI.SUM) if self.comm.Get_size() > 1 else v

    def energies(self):
        """Global energies (J/m) at t_n of the last step: kinetic, rotational, elastic, total.

        Kinetic energies are the time-centred ``1/2 m v(n-1/2).v(n+1/2)`` of the last
        :meth:`advance_velocity`; elastic is the stored energy of the pair state at the
        last :meth:`compute_forces` (see module docstring; needs ``track_energy``).
        """
        v = self.comm.allreduce(np.array([self._ke_c, self._kr_c, self._e_el]), op=MPI.SUM) \
            if self.comm.Get_size() > 1 else np.array([self._ke_c, self._kr_c, self._e_el])
        return {"kinetic": v[0], "rotational": v[1], "elastic": v[2], "total": float(v.sum())}

    def momentum(self):
        """Global linear momentum (kg m/s per m) at the half step, (2,)."""
        p = (self._mass[:, None] * self.velocity).sum(axis=0)
        return self.comm.allreduce(p, op=MPI.SUM) if self.comm.Get_size() > 1 else p

    def angular_momentum(self):
        """Global angular momentum about the origin (uses x(n+1) with v(n+1/2))."""
        x, v = self.position, self.velocity
        L = float((self._mass * (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0]) + self._inertia * self.omega).sum())
        return self._sum(L)

    def pair_counts(self):
        """Global numbers of (linked, unlinked-in-list, broken-ever) pairs."""
        mine = self._pa[:self._npairs] < self.n_own
        st = self._pstate[:self._npairs][mine]
        nb = sum(len(b) for b in self._broken_log)
        v = np.array([(st == K.LINKED).sum(), (st != K.LINKED).sum(), nb], np.int64)
        v = self.comm.allreduce(v, op=MPI.SUM) if self.comm.Get_size() > 1 else v
        return {"linked": int(v[0]), "unlinked": int(v[1]), "broken": int(v[2])}

    def broken_pairs(self):
        """All broken pairs so far, globally, sorted: (n, 3) int64 gid_a, gid_b, step (collective)."""
        loc = np.concatenate(self._broken_log) if self._broken_log else np.zeros((0, 3), np.int64)
        if self.comm.Get_size() > 1:
            loc = np.concatenate(self.comm.allgather(loc))
        if loc.shape[0] == 0:
            return np.zeros((0, 3), np.int64)
        o = np.lexsort((loc[:, 1], loc[:, 0]))
        return loc[o].astype(np.int64)

    def sample_velocity(self, points):
        """Velocity interpolated from the automata around each point (NON-collective).

        Parameters
        ----------
        points : (m, 2) x, z
        Returns
        -------
        values : (m, 2) vx, vz at the half step (NaN where not owned)
        owned : (m,) bool, the point's x lies in this rank's strip x-range

        The lattice interpolant of :func:`.packing.interpolation_stencil` (linear on the
        triangles of the hexagonal lattice, bilinear on the squares of the square one,
        automata owned or ghosts): exact for linear fields, so the receiver reads the
        field at its own position; a point on a centre reads that automaton. The lattice
        is the initial one (receivers move with the material, as on the grid), so the
        stencil depends on nothing but the ids: the same on any number of ranks and
        after a restart. Where a weighted stencil automaton is not held locally (it
        moved away after fracture) the weights are renormalised over the others; in an
        intact lattice the stencil of a point this rank owns lies within its ghost band.
        A lattice of one row or column falls back to the kernel average of
        :func:`.kernels.sample_weights`. The stencil is cached until the local indices
        change at the next neighbour search.
        """
        pts = np.atleast_2d(np.asarray(points, float))
        key = (pts.tobytes(), self.n_searches)
        if self._sample_cache is None or self._sample_cache[0] != key:
            owned = (pts[:, 0] >= self.x_lo) & (pts[:, 0] < self.x_hi)
            if self.ncols >= 2 and self.nrows >= 2:
                sp = self.spec
                gid, w = interpolation_stencil(sp.packing, self.d, sp.x0, sp.z1, self.ncols, self.nrows,
                                               pts[:, 0], pts[:, 1])
                li = self._lookup(np.maximum(gid, 0)) if self.n_tot else np.full(gid.shape, -1)
                idx = np.where((gid >= 0) & (li >= 0) & (li < self.n_tot), li, -1).astype(np.int64)
                missing = np.nonzero(((gid >= 0) & (idx < 0) & (w != 0.0)).any(axis=1))[0]
                if missing.size:
                    w[missing] = np.where(idx[missing] >= 0, w[missing], 0.0)
                    tot = w[missing].sum(axis=1)
                    w[missing] /= np.where(tot == 0.0, 1.0, tot)[:, None]
                idx = np.ascontiguousarray(idx)
                w = np.ascontiguousarray(w)
            else:
                idx = np.full((pts.shape[0], 8), -1, np.int64)
                w = np.zeros((pts.shape[0], 8))
                if self.n_tot:
                    K.sample_weights(np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]),
                                     self._lattice_positions(self._gid[:self.n_tot]), self.n_tot, self.d, idx, w)
            self._sample_cache = (key, owned, idx, w)
        _, owned, idx, w = self._sample_cache
        vals = np.empty((pts.shape[0], 2))
        K.sample_velocity(idx, w, self._kin, vals)
        vals[~owned] = np.nan
        return vals, owned

    def _lattice_positions(self, gid):
        """Initial centres (n, 2) of the automata with global ids ``gid`` (ids are
        column-major, ``gid = i * nrows + k``; see :mod:`.packing`)."""
        sp = self.spec
        i = gid // self.nrows
        k = gid % self.nrows
        if sp.packing == "square":
            x = sp.x0 + (i + 0.5) * self.d
        else:
            x = sp.x0 + (i + 0.25 + 0.5 * (k % 2)) * self.d
        z = sp.z1 - 0.5 * self.d - k * self.geo.row_spacing
        return np.ascontiguousarray(np.column_stack([x, z]))

    def snapshot(self):
        """Local arrays of the owned automata (dict of 1D arrays)."""
        n = self.n_own
        s = self._st5[:n]
        m = s[:, 4]
        dev = np.stack([s[:, 0] - m, s[:, 1] - m, s[:, 3] - m], axis=1)
        sint = np.sqrt(1.5 * ((dev ** 2).sum(axis=1) + 2 * s[:, 2] ** 2))
        return {"gid": self.gid.copy(), "x": self._kin[:n, 0].copy(), "z": self._kin[:n, 1].copy(),
                "vx": self._kin[:n, 2].copy(), "vz": self._kin[:n, 3].copy(), "omega": self._kin[:n, 4].copy(),
                "theta": self._theta.copy(), "mean_stress": m.copy(), "sigma_int": sint,
                "sxx": s[:, 0].copy(), "szz": s[:, 1].copy(), "sxz": s[:, 2].copy(), "syy": s[:, 3].copy(),
                "broken_pairs": self._damage.copy()}

    # ------------------------------------------------------------------ restart
    def get_state(self):
        """Everything needed to continue bit-for-bit on the same rank count (local dict)."""
        n = self.n_own
        return {"aut": self._aut_records(np.arange(n)), "pairs": self._pair_records(slice(0, self._npairs)),
                "steps": self.steps, "t": self._t, "broken_log": [b.copy() for b in self._broken_log],
                "groups": list(self._groups), "ke": (self._ke_c, self._kr_c, self._e_el)}

    def set_state(self, state):
        """Restore a :meth:`get_state` dict (collective; no migration, no new contacts)."""
        a = self._unpack_aut(state["aut"])
        xref = a["xref"].copy()
        self._set_owned(a)
        pairs = state["pairs"]
        self._npairs = pairs.shape[0]
        self._pn = np.ascontiguousarray(pairs[:, 2:4])
        self._pr = np.ascontiguousarray(pairs[:, 4])
        self._psig = np.ascontiguousarray(pairs[:, 5])
        self._ptau = np.ascontiguousarray(pairs[:, 6])
        self._pstate = pairs[:, 7].astype(np.int8)
        self.steps = state["steps"]
        self._t = state["t"]
        self._broken_log = [b.copy() for b in state["broken_log"]]
        self._groups = list(state["groups"])
        self._ke_c, self._kr_c, self._e_el = state["ke"]
        self._setup(pairs, search=False)
        self._xref[:] = xref
