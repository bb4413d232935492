"""Movable cellular automata (MCA) solver, 2D plane strain, many-body elastic-plastic model.

Model (see ``docs/physics.md``; verified by tests/physics/test_mca_*)
--------------------------------------------------------------------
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
* Free surface (``MCASpec.surface_correction``, on by default, the default of the case
  setting ``mca.surface_correction``): automata with missing lattice slots scale their volumetric
  strain by a factor ``alpha_i`` calibrated on the uniform traction-free state (stored
  energy ``D A sigma_mean^2/(2 K alpha)``, still conservative) and report
  ``sym(T C)`` as averaged stress; on the hexagonal packing the linked pairs along a
  free row also carry the missing slots' in-plane force (springs ``f k``; the strength
  criteria read their own stress, ``1/f`` of the spring part). Slots filled by a
  coupling (:meth:`register_interface_slots`) count as present. See :mod:`.surface`.
* Plasticity (von Mises, automaton level), fracture (Drucker-Prager per pair) and
  unlinked contacts (compression only + Coulomb friction): see :mod:`.kernels`.

Staggering (leapfrog, like the grid)
------------------------------------
positions x, angle theta, pair state (sigma, tau, n, r), mean stress: whole steps t_n;
velocities v, omega: half steps. :meth:`step` (dt, t = t_n) does

1. :meth:`compute_forces` (t_n): forces/torques/averaged stress from the pair state at
   t_n, plus sources at t_n -> ``self.force``, ``self.torque``;
2. :meth:`advance_velocity` (dt): v(n-1/2) -> v(n+1/2) with ``force`` (+ the extra force),
   implicit mid-point damping, prescribed velocities;
3. :meth:`advance_position` (dt): x, theta -> t_{n+1};
4. :meth:`update_internal` (dt): ghost exchange of x, v, omega; pair increments; mean stress;
   plasticity, fracture; when any automaton moved more than skin*d/2 since the last
   search (global decision): migration of automata (with their pairs) to the strip
   that owns their current x, ghost rebuild, neighbour search for new contacts.

Coupling interface: a coupling running the phases adds its forces to ``self.force`` and
``self.torque`` after :meth:`compute_forces`, or to the extra force of
:meth:`enable_extra_force` (added in step 2, never cleared); it reads the local arrays
:attr:`kinematics`, :attr:`materials`, :attr:`stress_state` and adds its share to
:attr:`stress_state` and :attr:`strain_increment` in the ``on_mean_strain`` hook of
step 4 (``self.interface``), and with strength criteria its share of the averaged stress
in the ``on_stress`` hook, before the criteria read it; ``self.mass`` / ``self.inertia``
are writable views;
to impose the velocity of given automata, write ``self.velocity[idx]`` between
:meth:`advance_velocity` and :meth:`advance_position` (use :meth:`local_index` to map
gids), or put them in a prescribed group with :meth:`set_prescribed_velocity`.

Code by job: :mod:`.records` (column layouts and records), :mod:`.migration`,
:mod:`.neighbours` (search and pair lists), :mod:`.surface` (free-surface terms),
:mod:`.loads` (sources, plane waves, prescribed velocities, absorbing damping),
:mod:`.sampling` (receivers), :mod:`.inertia` (the dispersion-corrected mass and its
step), :mod:`.kernels` (the numba kernels); this module holds the solver: its state,
the phases and the fused step.

Why one module: it is longer than the others (~850 lines, a third of them
docstrings) because it is one class whose state every method shares: the pair-list
install after a search, the phases, the fused step, the coupling interface, the
diagnostics and the checkpoint state; what does not touch that state lives in the
modules above.

Parallel layout: the region is cut into strips of automaton columns
(``parmca.layout.StripDecomposition``) or, in a pure-automata case, into ``px x pz``
blocks of columns and rows (``parmca.layout.BlockDecomposition``, docs/decomposition.md);
a rank owns the automata whose centre (at the last neighbour search) lies in its box
(:func:`.migration.owned_box`): ``[x0 + start d, x0 + stop d)``, on blocks times a
z-range whose edges lie half-way between two rows (the outer edges extend to +-inf). Its
ghosts are the automata of its up to eight neighbours (edges and corners) within the
band around the box. Each owned automaton sums its pair contributions in the order of
the neighbours' gids, and pairs that straddle two strips or blocks are held and updated
identically by both ranks, so results are bit-for-bit independent of the decomposition.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from mpi4py import MPI

from ..sources import LastValue
from ..stability import automata_blends, mca_dt
from . import kernels as K
from .formulas import pair_law
from .ghosts import GhostPlan
from .inertia import CorrectedMass, needs_correction
from .loads import (applied_source_force, cavity_wall, damping_rates, group_velocities, local_loads,
                    plane_wave_weights, source_terms, source_weights, strip_factors)
from .migration import aut_records, exchange_ghosts, ghost_sends, migrate, owned_box
from .neighbours import dedupe_pairs, gid_lookup, keep_pairs, merge_pairs, new_pairs
from .packing import centre, centres, geometry, interpolation_stencil
from .records import (AUT_FIELDS, GHOST_COLS, GHOST_FIELDS, KIN_OMEGA, KIN_VX, KIN_VZ, KIN_X, KIN_Z, LINKED, MAT_D,
                      MAT_G, MAT_K, MAT_RHO, PAIR_COLS, PR_N, PR_R, PR_SIGMA, PR_STATE, PR_TAU, ST_MEAN, ST_XX, ST_XZ, ST_YY,
                      ST_ZZ, SUM_COLS, unpack)
from .sampling import stencil
from .spec import MATERIAL_FIELDS, MCASpec, evaluate_material
from .surface import (kappa, lattice_pairs, membrane_factor, membrane_pairs, roller_constraints, side_factors,
                      side_pairs, slot_index, surface_terms)


class MCASolver:
    """Explicit MCA solver on one rank's strip of an MCA region.

    Parameters
    ----------
    spec : MCASpec
    strip : parmca.layout.StripDecomposition or parmca.layout.BlockDecomposition
        Strip of AUTOMATON COLUMNS (``strip.columns == spec.ncols``), or block of
        columns times rows (rows counted from the bottom, ``strip.rows == spec.nrows``).
    forces : sequence of Force
    plane_waves : sequence of PlaneWave
    cavities : sequence of Cavity
        Pressurised holes: their sites must be empty in ``spec.present`` (the model
        removes them), their walls carry the pressure (:func:`.loads.cavity_wall`).

    Attributes
    ----------
    force : (n_own, 2) ndarray
        Force on each owned automaton (N/m) at t_n: filled by :meth:`compute_forces`
        (pairs and sources), to which a coupling adds; not filled by the fused path of
        :meth:`step`.
    torque : (n_own,) ndarray
        Torque on each owned automaton (N m/m), like ``force``.
    """

    #: the fused kernels' strip arguments (automata, factors) on a rank without a strip
    _strip_none = (np.zeros(0, np.int64), np.ones(0))

    def __init__(self, spec: MCASpec, strip, forces=(), plane_waves=(), cavities=()):
        if not isinstance(spec, MCASpec):
            raise TypeError("spec must be an MCASpec")
        if strip.columns != spec.ncols:
            raise ValueError(f"strip has {strip.columns} columns but the MCA region has {spec.ncols} "
                             f"automaton columns ((x1 - x0)/d)")
        if getattr(strip, "rows", spec.nrows) != spec.nrows:
            raise ValueError(f"block decomposition has {strip.rows} rows but the MCA region has {spec.nrows} "
                             f"rows of automata")
        self.spec = spec
        self.strip = strip
        self.comm = strip.comm
        self.geo = geometry(spec.packing, spec.d)
        g = self.geo
        self.d = spec.d
        self.nrows = spec.nrows
        self.ncols = spec.ncols
        self.n_global = self.nrows * self.ncols
        #: the centres this rank owns: [x_lo, x_hi) x [z_lo, z_hi) (z unbounded on strips)
        self.box = owned_box(strip, spec)
        self.x_lo, self.x_hi, self.z_lo, self.z_hi = self.box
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
        #: pairs in ``_broken_log`` (this rank's share of the broken pairs, see broken_count)
        self._n_broken = 0
        self._sample_cache = None
        #: matching-line coupling (``parmca.coupling``) or None; see :meth:`update_internal`
        self.interface = None
        #: (gid, slot) of the lattice slots a coupling fills (see register_interface_slots)
        self._interface_slots = set()
        self._groups = [None, ((0.0, 0.0), None)]  # group 1 = held (fixed)
        #: the dispersion-corrected mass (:mod:`.inertia`), None for the lumped one
        self._cmass = CorrectedMass(spec) if needs_correction(spec) else None

        gid, x, z, col, row = centres(spec.packing, spec.d, spec.x0, spec.x1, spec.z0, spec.z1,
                                      strip.start, strip.stop)
        if getattr(strip, "zbounds", None) is not None and len(strip.zbounds) > 1:
            # a block: its rows [c, e) counted from the bottom (rows k count from the top)
            keep = (row >= self.nrows - strip.row_stop) & (row < self.nrows - strip.row_start)
            gid, x, z, col, row = gid[keep], x[keep], z[keep], col[keep], row[keep]
        #: which lattice sites (col, row) hold an automaton (None: all; see MCASpec.present)
        self._site_present = None
        if spec.present is not None:
            self._site_present = lambda c, r: np.asarray(
                spec.present(*centre(spec.packing, spec.d, spec.x0, spec.z1, c, r)), dtype=bool)
            keep = np.asarray(spec.present(x, z), dtype=bool)
            gid, x, z, col, row = gid[keep], x[keep], z[keep], col[keep], row[keep]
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
        a["kin"][:, KIN_X] = x
        a["kin"][:, KIN_Z] = z
        a["mat"] = np.column_stack([G, Kb, D, mats["yield_stress"], mats["sigma_c"], mats["sigma_t"],
                                    mats["friction"], rho])
        a["st5"] = np.zeros((n, 5))
        a["theta"] = np.zeros(n)
        a["extra"] = np.zeros((n, 2))
        a["mass"] = rho * g.area
        a["inertia"] = g.inertia_factor * a["mass"] * spec.d ** 2
        outer = (("left", col == 0), ("right", col == self.ncols - 1),
                 ("top", row == 0), ("bottom", row == self.nrows - 1))
        if spec.strip is not None:
            # the grid's strip (MCASpec.strip): the outer layer of an absorbing side has
            # half its translational mass, a quarter at a corner, as the grid's edge nodes
            for side, sel in outer:
                if spec.boundary(side) == "absorbing":
                    a["mass"][sel] *= 0.5
        a["eta"] = damping_rates(spec, g, self.ncols, self.nrows, x, z, col, row, rho, vp, vs, a["mass"])
        grp = np.zeros(n, np.int8)
        for side, sel in outer:
            if spec.boundary(side) == "fixed":
                grp[sel] = 1
        a["group"] = grp
        a["xref"] = a["kin"][:, KIN_X:KIN_Z + 1].copy()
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
        self._sources = [source_weights(spec, g, self.ncols, self.nrows, f) for f in forces]
        # each load's time function keeps its last value: compute_forces and the
        # receivers' record of the sources' forces ask for it at the same t
        self._forces = tuple(replace(f, stf=LastValue(f.stf)) for f in forces)
        self._plane = [plane_wave_weights(spec, g, self.ncols, self.nrows, pw) for pw in plane_waves]
        self._plane_waves = tuple(replace(pw, stf=LastValue(pw.stf)) for pw in plane_waves)
        self._walls = [cavity_wall(spec, g, self.ncols, self.nrows, c) for c in cavities]
        self._cavities = tuple(replace(c, stf=LastValue(c.stf)) for c in cavities)
        self._npairs = 0
        self._d2_buf = np.zeros(1)  # the rebuild test's reduction (update_internal)
        self._empty_pairs()
        self._rebuild(initial=True)

    # ------------------------------------------------------------------ set-up helpers
    def _allmax(self, v):
        return self.comm.allreduce(v, op=MPI.MAX) if self.comm.Get_size() > 1 else v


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
        # the extra force is read by the fused step only once it may be non-zero (handed
        # out by enable_extra_force, or non-zero / negative zero in migrated or restored rows)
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
        """Automaton records (:data:`.records.AUT_FIELDS`) of the owned rows ``idx``."""
        return aut_records(self, idx)

    @staticmethod
    def _unpack_aut(rec):
        """The named arrays (dict) of automaton records."""
        return unpack(AUT_FIELDS, rec)

    @property
    def _pgid(self):
        """(npairs, 2) gids of the pairs' ends (derived from the local indices, not stored)."""
        n = self._npairs
        return np.column_stack([self._gid[self._pa[:n]], self._gid[self._pb[:n]]])

    def _pair_records(self, sel):
        """Pair records (:mod:`.records`, ``PAIR_COLS`` columns) of the local pairs ``sel``."""
        pg = self._pgid[sel]
        return np.column_stack([pg[:, 0].astype(float), pg[:, 1].astype(float),
                                self._pn[sel], self._pr[sel], self._psig[sel], self._ptau[sel],
                                self._pstate[sel].astype(float)])

    # ------------------------------------------------------------------ rebuild
    def _rebuild(self, initial=False):
        """Migration, ghost exchange, neighbour search, CSR and ghost plans (collective)."""
        st = self.strip
        n0 = self.n_own
        if not np.isfinite(self._kin[:n0]).all():
            raise FloatingPointError("MCA state is not finite (unstable: time step above stable_dt?)")
        # pair records with global ids (current ghosts included)
        pairs = self._pair_records(slice(0, self._npairs)) if self._npairs else np.zeros((0, PAIR_COLS))
        if not initial and st.size > 1:
            own = {k: getattr(self, "_" + k)[:n0] for k in self._SHARED + self._OWNED}
            kept, pairs = migrate(self.comm, st.links, own, pairs, self.box)
            self._set_owned(kept)
        self._setup(pairs, search=True, initial=initial)
        self._xref[:] = self._kin[:self.n_own, KIN_X:KIN_Z + 1]
        self.n_searches += 1

    def _setup(self, pairs, search, initial=False):
        """Ghost exchange, pair list (dedupe, drop, optional search), CSR, ghost plan."""
        comm, links = self.comm, self.strip.links
        n_own = self.n_own
        # ghosts: owned automata in the band of each neighbour (corners included)
        sends = ghost_sends(self._kin[:n_own, KIN_X], self._kin[:n_own, KIN_Z], self.box, self.band, links)
        got = exchange_ghosts(comm, links, self, sends)
        ghosts = unpack(GHOST_FIELDS, np.concatenate(got) if got else np.zeros((0, GHOST_COLS)))
        ng = sum(g.shape[0] for g in got)
        self._gid = np.concatenate([self._gid[:n_own], ghosts["gid"]])
        self._kin = np.ascontiguousarray(np.concatenate([self._kin[:n_own], ghosts["kin"]]))
        self._mat = np.ascontiguousarray(np.concatenate([self._mat[:n_own], ghosts["mat"]]))
        self._st5 = np.ascontiguousarray(np.concatenate([self._st5[:n_own], ghosts["st5"]]))
        self._dth = np.zeros(n_own + ng)
        self.n_tot = n_own + ng
        self._plan = GhostPlan(comm, links, sends, n_own, [g.shape[0] for g in got])
        self._lookup = gid_lookup(self._gid)
        self._surface_setup()
        pairs, pg, key = dedupe_pairs(pairs, self.n_global)
        pairs, la, lb, key = keep_pairs(pairs, pg, key, self._lookup, n_own, self._kin, self.r_cut, search)
        # neighbour search for new contacts (all pairs on the initial search)
        if search:
            new = new_pairs(self._kin, self._gid, n_own, self.n_global, self.r_cut, key, self.d, initial)
            if new is not None:
                pairs, la, lb, key = merge_pairs(pairs, la, lb, key, new)
        self._install_pairs(pairs, la, lb, key)

    def _surface_setup(self):
        """Free-surface factors and roller constraints of the owned automata (from their
        gids; see :mod:`.surface`)."""
        self._roller_idx, self._roller_comp = roller_constraints(self.spec.boundaries, self.ncols, self.nrows,
                                                                 self._gid[:self.n_own])
        if self.spec.surface_correction:
            self._alpha, self._sidx, self._cinv = surface_terms(
                self.spec.packing, self.geo, self.ncols, self.nrows, self._gid[:self.n_own],
                self._mat[:self.n_own], self._interface_slots, self.spec.boundaries, self.spec.coupled_sides)
        else:
            n = self.n_own
            self._alpha = np.ones(n)
            self._sidx = np.zeros(0, np.int64)
            self._cinv = np.zeros((0, 3))
        self._surface_version = getattr(self, "_surface_version", 0) + 1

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
        self._pn = np.ascontiguousarray(pairs[:, PR_N])
        self._pr = np.ascontiguousarray(pairs[:, PR_R])
        self._psig = np.ascontiguousarray(pairs[:, PR_SIGMA])
        self._ptau = np.ascontiguousarray(pairs[:, PR_TAU])
        self._pstate = pairs[:, PR_STATE].astype(np.int8)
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
        self._sums = np.zeros((n_own, SUM_COLS))
        self._sums_valid = False
        self._uniform = bool(K.uniform_material(self.n_tot, self._mat))
        self._src_local, self._plane_local, self._wall_local = local_loads(self._lookup, n_own, self._sources,
                                                                           self._plane, self._walls)
        self._sample_cache = None
        self._membrane_setup()
        self._strip_setup()

    def _strip_setup(self):
        """The pairs and owned automata inside ``spec.strip`` and their factors per step:
        the pair's at the midpoint of its two ends' lattice sites, the automaton's at its
        site (:meth:`lattice_centres`: from global ids, so the same on every rank, for
        ghosts too, and after a restart)."""
        self._strip_pairs = self._strip_auts = None
        #: every pair's factor for the elastic walk (empty: none in a strip)
        self._strip_pfac = np.ones(0)
        if self.spec.strip is None:
            return
        x, z = self.lattice_centres(self._gid)
        la, lb = self._pa[:self._npairs], self._pb[:self._npairs]
        f = strip_factors(self.spec, 0.5 * (x[la] + x[lb]), 0.5 * (z[la] + z[lb]))
        p = np.nonzero(f < 1.0)[0]
        n = self.n_own
        g = strip_factors(self.spec, x[:n], z[:n])
        i = np.nonzero(g < 1.0)[0]
        if p.size or i.size:
            # (otherwise nothing to damp on this rank: the fused pass and the pair sums stay)
            self._strip_pairs, self._strip_auts = (p, f[p]), (i, g[i])
            self._strip_pfac = np.ascontiguousarray(f)

    def lattice_centres(self, gids):
        """The initial centres ``(x, z)`` of the lattice sites of ``gids``."""
        gids = np.asarray(gids, np.int64)
        return centre(self.spec.packing, self.spec.d, self.spec.x0, self.spec.z1, gids // self.nrows,
                      gids % self.nrows)

    def _membrane_setup(self):
        """Pairs along a corrected surface row and the end pairs of a hexagonal free side,
        and their spring factors (see :mod:`.surface`): the linked ones (a pair that breaks
        leaves the lists, :meth:`_record_breaks`)."""
        self._memb = np.zeros(0, np.int64)
        self._memb_f = np.zeros(0)
        # the end pairs of a hexagonal free side and their normal and shear spring factors
        self._side = np.zeros(0, np.int64)
        self._side_fn = np.zeros(0)
        self._side_ft = np.zeros(0)
        # the pairs' own share of their spring forces, which the strength criteria read
        # (plastic_fracture): 1, 1/f along a corrected surface row, 1/f_n and 1/f_t on a
        # hexagonal free side's end pairs
        self._pmf = np.ones(self._psig.shape[0])
        self._ptf = np.ones(self._psig.shape[0])
        if not self.membrane_springs or self._npairs == 0:
            return
        n = self._npairs
        ga, gb, linked = self._gid[self._pa[:n]], self._gid[self._pb[:n]], self._pstate[:n] == LINKED
        mask = membrane_pairs(self.spec.packing, self.nrows, ga, gb, linked, self.spec.boundaries,
                              self.spec.coupled_sides)
        self._memb = np.nonzero(mask)[0]
        self._memb_f = membrane_factor(self.spec.packing, self._mat[self._pa[self._memb]],
                                       self._mat[self._pb[self._memb]])
        self._pmf[self._memb] = 1.0 / self._memb_f
        side = side_pairs(self.spec.packing, self.ncols, self.nrows, ga, gb, linked, self.spec.boundaries,
                          self.spec.coupled_sides)
        self._side = np.nonzero(side)[0]
        self._side_fn, self._side_ft = side_factors(kappa(self._mat[self._pa[self._side]]),
                                                    kappa(self._mat[self._pb[self._side]]))
        self._pmf[self._side] = 1.0 / self._side_fn
        self._ptf[self._side] = 1.0 / self._side_ft

    @property
    def membrane_springs(self) -> bool:
        """Whether the linked pairs along a corrected surface row are stiffened by the
        membrane factor (:mod:`.surface`): with ``spec.surface_correction``, elastic or
        not. The strength criteria then read the pair's own stress, its spring force over
        ``f`` (the rest is the missing slots' in-plane force, which the pair carries for
        them), and a pair that breaks takes the plain contact law. The same switch
        stiffens the end pairs of a hexagonal free side (:func:`.surface.side_pairs`)."""
        return bool(self.spec.surface_correction)

    def _membrane_energy(self):
        """Correction of :func:`.kernels.elastic_energy` for the stiffer springs: a surface
        row's store ``S p^2 / (2 f k)``, not ``S p^2 / (2 k)``, a hexagonal free side's end
        pairs ``S (p^2 / f_n + tau^2 / f_t) / (2 k)``."""
        e = 0.0
        for m, fn, ft in ((self._memb, self._memb_f, None), (self._side, self._side_fn, self._side_ft)):
            own = self._pa[m] < self.n_own  # each pair counted once, by its a-end's rank
            m, fn = m[own], fn[own]
            if m.size == 0:
                continue
            a, b, mat, st5 = self._pa[m], self._pb[m], self._mat, self._st5
            k, wa, wb = pair_law(mat[a, MAT_G], mat[b, MAT_G], self.geo.q)
            p = self._psig[m] - wa * mat[a, MAT_D] * st5[a, ST_MEAN] - wb * mat[b, MAT_D] * st5[b, ST_MEAN]
            de = p * p * (1.0 / fn - 1.0)
            if ft is not None:
                tau = self._ptau[m]
                de = de + tau * tau * (1.0 / ft[own] - 1.0)
            e += float((self.geo.contact * de / (2.0 * k)).sum())
        return e

    # ------------------------------------------------------------------ public views
    @property
    def gid(self):
        """Global ids of the owned automata (never change), (n_own,) int64."""
        return self._gid[:self.n_own]

    @property
    def position(self):
        """(n_own, 2) view x, z at the whole step."""
        return self._kin[:self.n_own, KIN_X:KIN_Z + 1]

    @property
    def velocity(self):
        """(n_own, 2) view vx, vz at the half step (writable)."""
        return self._kin[:self.n_own, KIN_VX:KIN_VZ + 1]

    @property
    def omega(self):
        """(n_own,) angular velocity (counter-clockwise in the x-z view, x right, z up)."""
        return self._kin[:self.n_own, KIN_OMEGA]

    @property
    def theta(self):
        return self._theta

    @property
    def mass(self):
        return self._mass

    @property
    def inertia(self):
        return self._inertia

    def enable_extra_force(self):
        """Switch on the extra force and return it: (n_own, 2) N/m, writable.

        It is added to ``force`` in :meth:`advance_velocity` and in the fused step of
        :meth:`step`, every step, and never cleared (zero it yourself). Until this is
        called (or rows with a non-zero extra force arrive by migration or restart) the
        fused step does not read the array (16 B per automaton less per step). The
        array is replaced at each neighbour search (``n_searches`` changes): call
        again after one.
        """
        self._extra_used = True
        return self._extra

    @property
    def stress(self):
        """(n_own, 4) averaged stress xx, zz, xz, yy (out of plane), tension positive."""
        return self._st5[:self.n_own, ST_XX:ST_YY + 1]

    @property
    def mean_stress(self):
        return self._st5[:self.n_own, ST_MEAN]

    @property
    def initial_position(self):
        return self._x_init

    # ------------------------------------------------------------------ coupling interface
    # The local arrays a matching-line coupling (parmca.coupling) reads and adds to: owned
    # automata first (rows < n_own, sorted by gid), then the ghosts. The arrays are
    # replaced at each neighbour search (``n_searches`` changes): fetch them anew each
    # time, do not keep them. Columns: parmca.mca.records.

    @property
    def kinematics(self):
        """(n_tot, 5) x, z (m, whole step t_n; t_{n+1} after :meth:`advance_position`),
        vx, vz (m/s), omega (rad/s) (half step), columns ``KIN_*``; read-only for a
        coupling (use :attr:`velocity` to impose velocities)."""
        return self._kin

    @property
    def materials(self):
        """(n_tot, 8) G, K (Pa), D = 1 - 2G/(3K), yield stress, sigma_c, sigma_t (Pa),
        friction, rho (kg/m^3), columns ``MAT_*``; read-only."""
        return self._mat

    @property
    def stress_state(self):
        """(n_tot, 5) averaged stress xx, zz, xz, yy and mean stress (Pa, tension
        positive), columns ``ST_*``. The averaged stress of the owned rows is that of
        the last :meth:`compute_forces` (a coupling adds its contacts' share there, after
        it); the mean stress is updated in :meth:`update_internal` (a coupling adds its
        contacts' share in its ``on_mean_strain`` hook)."""
        return self._st5

    @property
    def strain_increment(self):
        """(n_tot,) volumetric strain increment of the current step (dimensionless):
        valid from the ``on_mean_strain`` hook of :meth:`update_internal` (a coupling
        adds its contacts' share there) to the end of that call."""
        return self._dth

    @property
    def surface_alpha(self):
        """(n_own,) free-surface factor of each automaton's volumetric strain (1 in the
        bulk; :mod:`.surface`): a coupling scales its contacts' strain share by it."""
        return self._alpha

    @property
    def surface_stress_map(self):
        """``(version, sidx, cinv)``: the owned automata whose averaged stress the
        free-surface correction maps (local indices) and their ``C`` (xx, zz, xz;
        :mod:`.surface`), a coupling mapping its contacts' stress share of those automata
        by it; ``version`` counts the correction's set-ups (a new neighbour search, slots
        registered), so a coupling knows when to look again."""
        return self._surface_version, self._sidx, self._cinv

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
        self._kin[:self.n_own][mask, KIN_VX:KIN_VZ + 1] = v
        self._kin[:self.n_own][mask, KIN_OMEGA] = 0.0
        return g

    def _group_velocities(self, t):
        return group_velocities(self._groups, t)

    def applied_source_force(self, t):
        """Total force (N/m) applied at time t by each Force, then each PlaneWave, (nsrc, 2)."""
        return applied_source_force(self._forces, self._sources, self._plane_waves, self._plane, t,
                                    self._cavities, self._walls)

    # ------------------------------------------------------------------ phases
    def stable_dt(self, courant=0.9):
        """Global stable time step ``courant * 2 / omega_max`` (allreduce min).

        ``omega_max^2 = 1.1 max(C_r vs^2, C_t vp^2) / d^2``: ``C_r vs^2/d^2`` is the
        rotational optical mode of the interior (all automata spinning alike:
        ``24 G/(rho d^2)`` square with I = m d^2/6, ``144 G/(5 rho d^2)`` hex with
        I = 5 m d^2/36), which dominates for vp/vs < ~3; ``C_t = 2.5`` (square), ``2.15``
        (hex) bounds the translational maximum ``omega^2 d^2 / vp^2`` (measured 2.05-2.45
        and, with the hexagonal free sides' ``alpha = 2``, 2.22-2.31 for vp/vs = 4..10;
        :data:`parmca.stability.DT_RULE`). The eigenvalues of the linearised operator (the
        Jacobian of the forces is symmetric: the model is conservative) stay below the
        rule by >= 1.3% at the crossover (vp/vs ~ 3.2) and by 8-25% elsewhere (a
        hexagonal block with free sides by 2.4% at vp/vs = 4); the
        extra 10% covers mode coupling. Stability at ``courant = 0.9`` is shown by the
        energy test (tests/physics/test_mca_energy.py); ``courant <= 1`` is stable.
        """
        if self.n_own:
            m = self._mat[:self.n_own]
            vp = np.sqrt((m[:, MAT_K] + 4.0 / 3.0 * m[:, MAT_G]) / m[:, MAT_RHO])
            vs = np.sqrt(m[:, MAT_G] / m[:, MAT_RHO])
            alpha = automata_blends(self.spec.packing, self.spec.mass, self.spec.mass_blend, vp, vs)
            dt = mca_dt(self.spec.packing, self.d, vp, vs, courant, float(alpha.max()), self.spec.surface_blend)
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
            self._elastic_energy()

    def _elastic_energy(self):
        """The stored elastic energy of the pair state at t_n into ``_e_el`` (collective:
        the ghosts' mean stress, which enters the pair energy, is exchanged first)."""
        g = self.geo
        self._plan.exchange(self._st5)
        self._e_el = K.elastic_energy(self._npairs, self.n_own, self._pa, self._pb, self._psig, self._ptau,
                                      self._mat, self._st5, g.q, g.contact, g.area, self._alpha)
        if self._memb.size or self._side.size:
            self._e_el += self._membrane_energy()

    def advance_velocity(self, dt):
        """v(n-1/2) -> v(n+1/2) from ``force`` + the extra force (damping, prescribed groups).

        With the corrected mass the force is ``m W (force + extra)`` of :mod:`.inertia`
        (collective: the ghosts' accelerations are exchanged).
        """
        gv = self._group_velocities(self._t + 0.5 * dt)
        force, extra = self.force, self._extra
        if self._cmass is not None:
            force, extra = self._cmass.force(self, dt, gv)
        self._ke_c, self._kr_c = K.advance_velocity(self.n_own, dt, self._kin, force, self.torque, extra,
                                                    self._mass, self._inertia, self._eta, self._group, gv)
        if self._strip_auts is not None:
            self._damp_velocities()
        if self._roller_idx.size:
            # roller sides: the normal velocity of their outer layer stays 0 (its v(n-1/2)
            # was 0, so the time-centred kinetic energy above has no share of it)
            self._kin[self._roller_idx, self._roller_comp] = 0.0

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
        if self._cmass is not None:
            # the blended mass's share of the time-centred kinetic energy (needs the
            # ghosts' v(n+1/2), just exchanged)
            self._ke_c += self._cmass.kinetic_share(self)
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
        if self._side.size:
            # a hexagonal free side's end pairs: normal and shear springs f_n and f_t
            # times stiffer (the volumetric strain has used the plain elongation)
            self._pdr[self._side] *= self._side_fn
            self._pdl[self._side] *= self._side_ft
        if not (self._plastic or self._fracture):
            # elastic: the pair responses and, in the same pass, the pair sums of the
            # next compute_forces (nothing changes the pair state in between)
            # (a strip's pair factors applied in the walk, before the sums: its stress half
            # then only scales the mean stresses, and the sums stay valid)
            K.pair_stress_sums(self.n_own, self._npairs, self._pa, self._pb, self._pdr, self._pdl, self._pr,
                               self._pstate, self._pn, self._mat, self._dth, g.q, two_q, self._psig, self._ptau,
                               self._sums, self._uniform, self._pfirst, self._strip_pfac)
            if self._strip_auts is not None:
                i, f = self._strip_auts
                self._st5[i, ST_MEAN] *= f
            self._sums_valid = True
        else:
            K.pair_stress(self._npairs, self._pa, self._pb, self._pdr, self._pdl, self._pr, self._pstate, self._mat,
                          self._dth, g.q, two_q, self._psig, self._ptau)
            K.averaged_stress(self.n_own, self._ptr, self._ent, self._pn, self._psig, self._ptau,
                              g.q * g.contact / g.area, self._st5)
            if self._sidx.size:
                K.surface_stress(self._sidx, self._ptr, self._ent, self._pn, self._psig, self._ptau,
                                 g.q * g.contact / g.area, self._st5, self._cinv)
            if self.interface is not None:
                # the matching line's share of its automata's averaged stress, which the
                # criteria read (without it an automaton beside the grid reported half
                # its sigma_xx, tests/physics/test_coupling_zone.py)
                self.interface.on_stress(self)
            self._plan.exchange(self._st5)
            nb = K.plastic_fracture(self._npairs, self._pa, self._pb, self._pn, self._psig, self._ptau,
                                    self._pstate, self._pbroke, self._st5, self._mat, self._pmf, self._ptf, g.q,
                                    self._plastic, self._fracture)
            if nb:
                self._record_breaks()
            if self._strip_pairs is not None:
                self._damp_stresses()
        self.steps += 1
        d2 = getattr(self, "_dmax2", 0.0)
        if self.comm.Get_size() > 1:
            # every step: a buffer, not a pickled float (no pickling both ways)
            d2s = self._d2_buf
            d2s[0] = d2
            self.comm.Allreduce(MPI.IN_PLACE, d2s, op=MPI.MAX)
            d2 = d2s[0]
        if d2 > self.rebuild_move ** 2:
            self._rebuild()

    def _damp_stresses(self):
        """The stress half of ``spec.strip`` on the plastic or breakable path: the pair
        stresses and mean stresses at t_{n+1} times their factors, after this step's
        increments, as the grid's Cerjan strip multiplies its updated zone stresses
        (:mod:`parmca.grid.boundaries`); :meth:`compute_forces` sums the pairs from them.
        (The elastic walk applies the pair factors itself, before its sums.)"""
        p, f = self._strip_pairs
        self._psig[p] *= f
        self._ptau[p] *= f
        i, f = self._strip_auts
        self._st5[i, ST_MEAN] *= f
        self._sums_valid = False

    def _damp_velocities(self):
        """The velocity half of ``spec.strip``: v(n+1/2) and the spin of the owned
        automata times their factors, after the update, as the grid multiplies its node
        velocities (the time-centred kinetic energy of the update is the undamped one's)."""
        i, f = self._strip_auts
        self._kin[i, KIN_VX] *= f
        self._kin[i, KIN_VZ] *= f
        self._kin[i, KIN_OMEGA] *= f

    def _record_breaks(self):
        p = np.nonzero(self._pbroke)[0]
        if self._memb.size:
            # a broken surface-row pair takes the plain contact law (membrane_springs)
            keep = self._pstate[self._memb] == LINKED
            self._memb, self._memb_f = self._memb[keep], self._memb_f[keep]
        if self._side.size:
            keep = self._pstate[self._side] == LINKED
            self._side, self._side_fn, self._side_ft = self._side[keep], self._side_fn[keep], self._side_ft[keep]
        a, b = self._pa[p], self._pb[p]
        np.add.at(self._damage, a[a < self.n_own], 1.0)
        np.add.at(self._damage, b[b < self.n_own], 1.0)
        mine = a < self.n_own
        if mine.any():
            self._broken_log.append(np.column_stack([self._pgid[p[mine]], np.full(mine.sum(), self.steps)]))
            self._n_broken += int(mine.sum())

    def step(self, dt, t):
        """One full step from t_n = t to t_n + dt (the four phases in order).

        When the pair sums of the last elastic :meth:`update_internal` are valid (every
        elastic step but the first and those after a neighbour search), the first three
        phases run as one pass over the automata (:func:`.kernels.advance_automata`):
        nothing can act between them here, and the results are those of the phases to
        the bit. ``force`` and ``torque`` are then not filled; the phase API
        (:meth:`compute_forces` ...) does fill them, for couplings that add to them.
        """
        strip = self._strip_auts is not None
        if not self._sums_valid or self._roller_idx.size:
            # (roller sides act on velocities between the phases: no fused pass)
            self.compute_forces(t)
            self.advance_velocity(dt)
            self.advance_position(dt)
            self.update_internal(dt)
            return
        g = self.geo
        self._t = t
        src_idx, src_val = self._source_terms(t)
        gv = self._group_velocities(t + 0.5 * dt)
        if self._cmass is not None:
            self._cmass.step(self, dt, src_idx, src_val, gv)
            self.update_internal(dt)
            return
        self._ke_c, self._kr_c, self._dmax2 = K.advance_automata(
            self.n_own, dt, self._sums, g.contact, g.q, g.q * g.contact / g.area, self._st5, src_idx, src_val,
            self._kin, self._extra, self._extra_used, self._mass, self._inertia, self._group, gv, self._damp_idx,
            self._damp_eta, self._theta, self._xref, *(self._strip_auts if strip else self._strip_none))
        self._sums_valid = False
        # as compute_forces does after the install (independent of the velocities)
        if self._sidx.size:
            K.surface_stress(self._sidx, self._ptr, self._ent, self._pn, self._psig, self._ptau,
                             g.q * g.contact / g.area, self._st5, self._cinv)
        if self.track_energy:
            self._elastic_energy()
        self.update_internal(dt)

    def _source_terms(self, t):
        """The source forces at ``t`` as sorted (index, value) lists (:func:`.loads.source_terms`)."""
        return source_terms(self._forces, self._src_local, self._plane_waves, self._plane_local, t,
                            self._cavities, self._wall_local)

    # ------------------------------------------------------------------ diagnostics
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

    def pair_counts(self):
        """Global numbers of (linked, unlinked-in-list, broken-ever) pairs."""
        mine = self._pa[:self._npairs] < self.n_own
        st = self._pstate[:self._npairs][mine]
        nb = self._n_broken
        v = np.array([(st == LINKED).sum(), (st != LINKED).sum(), nb], np.int64)
        v = self.comm.allreduce(v, op=MPI.SUM) if self.comm.Get_size() > 1 else v
        return {"linked": int(v[0]), "unlinked": int(v[1]), "broken": int(v[2])}

    @property
    def broken_count(self) -> int:
        """This rank's share of the pairs broken so far (NOT collective): the pairs whose
        first end it held when they broke (a pair that straddles two strips is held by
        both, and counted by one), so the sum over the ranks is the region's count."""
        return self._n_broken

    def local_broken_pairs(self, start: int = 0):
        """This rank's share of the broken pairs (NOT collective), from entry ``start`` of
        its record on: (n, 3) int64 gid_a, gid_b, step, in the order they broke."""
        loc = np.concatenate(self._broken_log) if self._broken_log else np.zeros((0, 3), np.int64)
        return loc[start:].astype(np.int64)

    def broken_pairs(self):
        """All broken pairs so far, globally, sorted: (n, 3) int64 gid_a, gid_b, step (collective)."""
        loc = np.concatenate(self._broken_log) if self._broken_log else np.zeros((0, 3), np.int64)
        if self.comm.Get_size() > 1:
            loc = np.concatenate(self.comm.allgather(loc))
        if loc.shape[0] == 0:
            return np.zeros((0, 3), np.int64)
        o = np.lexsort((loc[:, 1], loc[:, 0]))
        return loc[o].astype(np.int64)

    def _sample_owned(self, pts):
        """Which of the points ``pts`` (m, 2) this rank samples (see :meth:`sample_velocity`)."""
        if self.ncols < 2 or self.nrows < 2:
            return self.owns(pts[:, 0], pts[:, 1])
        g, w = interpolation_stencil(self.spec.packing, self.d, self.spec.x0, self.spec.z1, self.ncols, self.nrows,
                                     pts[:, 0], pts[:, 1])
        heaviest = g[np.arange(g.shape[0]), np.argmax(w, axis=1)]
        return self.local_index(heaviest) >= 0

    def owns(self, x, z):
        """Does this rank own a centre at ``(x, z)`` (arrays)? Its strip's x-range, on
        blocks times the block's z-range (:func:`.migration.owned_box`); ownership
        follows the position at the last neighbour search."""
        x, z = np.asarray(x, float), np.asarray(z, float)
        return (x >= self.x_lo) & (x < self.x_hi) & (z >= self.z_lo) & (z < self.z_hi)

    def sample_velocity(self, points):
        """Velocity interpolated from the automata around each point (NON-collective).

        Parameters
        ----------
        points : (m, 2) x, z
        Returns
        -------
        values : (m, 2) vx, vz at the half step (NaN where not owned)
        owned : (m,) bool, this rank samples the point (one rank for each point, below)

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
        :func:`.automaton_kernels.sample_weights` (see :mod:`.sampling`). The stencil is cached until the local indices
        change at the next neighbour search.

        A point belongs to the rank that owns its stencil's heaviest automaton (the
        first of equal weights), so it follows the material across strips and blocks:
        the stencil's other automata are that automaton's lattice neighbours, within its
        rank's ghost band while the lattice holds, and the sample is the one rank's
        sample even where the material has drifted far (a point fixed to a rank's box
        would lose the stencil automata that left it). On a lattice of one row or
        column a point belongs to the rank whose box holds it.
        """
        pts = np.atleast_2d(np.asarray(points, float))
        key = (pts.tobytes(), self.n_searches)
        if self._sample_cache is None or self._sample_cache[0] != key:
            owned = self._sample_owned(pts)
            idx, w = stencil(self.spec, self.ncols, self.nrows, self._gid, self.n_tot, self._lookup, pts)
            self._sample_cache = (key, owned, idx, w)
        _, owned, idx, w = self._sample_cache
        vals = np.empty((pts.shape[0], 2))
        K.sample_velocity(idx, w, self._kin, vals)
        vals[~owned] = np.nan
        return vals, owned

    def snapshot(self):
        """Local arrays of the owned automata (dict of 1D arrays).

        ``broken_pairs`` counts the automaton's broken pairs; ``damage`` is their share
        of its lattice pairs (:func:`.surface.lattice_pairs`: the slots of the initial
        lattice with a partner in the region; slots at a free surface, a side or across
        a matching line, whose contacts never break, are not pairs), 0 intact, 1 when
        every pair is broken.
        """
        n = self.n_own
        s = self._st5[:n]
        m = s[:, ST_MEAN]
        dev = np.stack([s[:, ST_XX] - m, s[:, ST_ZZ] - m, s[:, ST_YY] - m], axis=1)
        sint = np.sqrt(1.5 * ((dev ** 2).sum(axis=1) + 2 * s[:, ST_XZ] ** 2))
        kin = self._kin
        return {"gid": self.gid.copy(), "x": kin[:n, KIN_X].copy(), "z": kin[:n, KIN_Z].copy(),
                "vx": kin[:n, KIN_VX].copy(), "vz": kin[:n, KIN_VZ].copy(), "omega": kin[:n, KIN_OMEGA].copy(),
                "theta": self._theta.copy(), "mean_stress": m.copy(), "sigma_int": sint,
                "sxx": s[:, ST_XX].copy(), "szz": s[:, ST_ZZ].copy(), "sxz": s[:, ST_XZ].copy(),
                "syy": s[:, ST_YY].copy(),
                "broken_pairs": self._damage.copy(),
                "damage": self._damage / np.maximum(lattice_pairs(self.spec.packing, self.ncols, self.nrows,
                                                                  self.gid, self._site_present), 1)}

    # ------------------------------------------------------------------ restart
    def get_state(self):
        """Everything needed to continue bit-for-bit on the same rank count (local dict).

        Only arrays and numbers (a checkpoint stores no Python objects): ``aut`` and
        ``pairs`` records, ``steps``, ``t``, ``broken_log`` (n, 3) int64 (gid_a, gid_b,
        step of each pair this rank broke) and ``ke`` (3,) the time-centred kinetic,
        rotational and stored elastic energies. The prescribed-velocity groups and their
        ramps are configuration, set again when the solver is built; each automaton's
        group number travels in ``aut``.
        """
        n = self.n_own
        log = np.concatenate(self._broken_log) if self._broken_log else np.zeros((0, 3), np.int64)
        return {"aut": self._aut_records(np.arange(n)), "pairs": self._pair_records(slice(0, self._npairs)),
                "steps": self.steps, "t": self._t, "broken_log": log.astype(np.int64),
                "ke": np.array([self._ke_c, self._kr_c, self._e_el], dtype=np.float64)}

    def set_state(self, state):
        """Restore a :meth:`get_state` dict (collective; no migration, no new contacts).

        The solver must have been built with the same prescribed-velocity groups
        (:meth:`set_prescribed_velocity`) as the one that gave the state.
        """
        a = self._unpack_aut(state["aut"])
        if a["group"].size and int(a["group"].max()) >= len(self._groups):
            raise ValueError(f"state holds prescribed-velocity group {int(a['group'].max())}, this solver knows "
                             f"groups 0 to {len(self._groups) - 1}: build it with the loads of the run that "
                             f"wrote the state")
        xref = a["xref"].copy()
        self._set_owned(a)
        pairs = state["pairs"]
        self._npairs = pairs.shape[0]
        self._pn = np.ascontiguousarray(pairs[:, PR_N])
        self._pr = np.ascontiguousarray(pairs[:, PR_R])
        self._psig = np.ascontiguousarray(pairs[:, PR_SIGMA])
        self._ptau = np.ascontiguousarray(pairs[:, PR_TAU])
        self._pstate = pairs[:, PR_STATE].astype(np.int8)
        self.steps = state["steps"]
        self._t = state["t"]
        log = np.asarray(state["broken_log"], dtype=np.int64).reshape(-1, 3)
        self._broken_log = [log.copy()] if log.shape[0] else []
        self._n_broken = int(log.shape[0])
        self._ke_c, self._kr_c, self._e_el = (float(v) for v in state["ke"])
        self._setup(pairs, search=False)
        self._xref[:] = xref
