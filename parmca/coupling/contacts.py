"""The contacts of a matching line: the shared part of the vertical
(:mod:`.line`) and the horizontal (:mod:`.horizontal`) couplings.

A contact replaces a pair of an automaton next to the line whose partner site lies
across it: the automaton's own half of the pair (stiffness ``2G/q``, contact length S,
normal n towards the missing site, contact point at ``q n`` from the centre), whose
other end moves with the grid (the contact-point velocity interpolated from grid
nodes). It reads and adds to the MCA solver through its coupling interface
(:attr:`parmca.mca.MCASolver.kinematics`, ``materials``, ``stress_state``,
``strain_increment``, ``force``, ``torque``, ``surface_alpha``, ``surface_stress_map``).
"""
from __future__ import annotations

import numpy as np

from ..geometry import coupled_sides, material_field, region_boundaries
from ..halo import comm_meter
from ..mca.records import MAT_D, ST_MEAN
from . import kernels as K


def lattice_directions(packing: str) -> np.ndarray:
    """Unit vectors to the linked neighbours of an automaton in the perfect packing."""
    step = 90.0 if packing == "square" else 60.0
    ang = np.deg2rad(np.arange(0.0, 360.0, step))
    return np.column_stack([np.cos(ang), np.sin(ang)])


def pairwise_exchange(comm, outgoing, incoming, tag) -> None:
    """Non-blocking exchange between pairs of ranks of a matching line: ``outgoing`` and
    ``incoming`` are lists of ``(rank, positions, buffer)``; a buffer to this rank itself
    is copied (a rank on both sides of the line)."""
    rank = comm.Get_rank()
    reqs = [comm.Irecv(buf, source=src, tag=tag) for src, _, buf in incoming if src != rank]
    local = {}
    for dest, _, buf in outgoing:
        if dest == rank:
            local[rank] = buf
        else:
            reqs.append(comm.Isend(buf, dest=dest, tag=tag))
            if comm_meter.on:
                comm_meter.sent(buf)
    for src, _, buf in incoming:
        if src == rank:
            buf[...] = local[rank]
    comm_meter.waitall(reqs, "coupling")


def membrane_contacts(case, n, row_from_top, nrows: int) -> np.ndarray:
    """Which contacts lie along a corrected surface row of hexagonal automata: in the top
    (bottom) row of a free or absorbing side that is no matching line, normal along the
    row (towards a grid across a vertical edge). A row's pairs there are stiffer by the
    membrane factor (:func:`parmca.mca.surface.membrane_pairs`: they carry the in-plane
    force of the row's missing slots); the contact is half such a pair and takes the
    same factor, or the row's end automaton, pulled by a stiffer pair on one side than
    on the other, strains more than its row (its mean stress 15% high under a Rayleigh
    wave at a surface zone's corner, docs/zones.md). None on the square packing."""
    from ..mca.surface import correctable_sides, row_side_s2

    row_from_top = np.asarray(row_from_top)
    if row_side_s2(case.mca.packing) == 0.0 or nrows < 2:
        return np.zeros(row_from_top.shape, bool)
    ok = correctable_sides(region_boundaries(case, "mca"), coupled_sides(case, "mca"))
    rows = [r for r, side in ((0, "top"), (nrows - 1, "bottom")) if side in ok]
    return np.isin(row_from_top, rows) & (np.abs(np.asarray(n)[:, 1]) < 1e-9)


def _kappa(case, x, z):
    """``kappa = lambda / (lambda + 2G)`` of the material at points (x, z)."""
    vp, vs = material_field(case, "vp")(x, z), material_field(case, "vs")(x, z)
    return (vp ** 2 - 2.0 * vs ** 2) / vp ** 2


class ContactSet:
    """The contacts of a matching line held by this rank: their springs, their share of
    the interfacial automata's strain and stress, and their stored energy.

    Subclasses set :attr:`gid` (automata), :attr:`n` (unit normals towards the missing
    sites), :attr:`weights`/:attr:`nodes` (interpolation on the rank's node block
    ``_vnode``), :attr:`mca` (the MCA solver or None) and call :meth:`_init_contacts`.
    """

    def _init_contacts(self, case, geo, x, z, row_from_top=None, nrows=0, membrane=False, ncols=0) -> None:
        """Spring constants and state of the contacts of automata centred at (x, z);
        ``row_from_top``: their automata's packing rows (of ``nrows``), which pick the
        contacts along a corrected surface row (:func:`membrane_contacts`), stiffer by the
        membrane factor if ``membrane`` (the automata's pairs there are:
        :attr:`parmca.mca.MCASolver.membrane_springs`; a rank without the automata never
        uses its contacts' springs). With ``membrane`` and the lattice's ``ncols`` and
        ``nrows``, the contacts that are half an end pair of a hexagonal free side
        (:func:`parmca.mca.surface.side_slots`, from :attr:`gid` and :attr:`n`) take that
        pair's normal and shear factors, as the automata's end pairs do."""
        nc = len(x)
        self.nc = nc
        vs = material_field(case, "vs")(x, z)
        G = material_field(case, "rho")(x, z) * vs ** 2
        self.S = np.full(nc, geo.contact)
        self.q = np.full(nc, geo.q)
        self.k = 2.0 * G / geo.q
        #: the normal spring: ``k``, stiffer by the surface row's membrane factor along a
        #: corrected hexagonal surface row (parmca/mca/surface.py)
        self.kn = self.k.copy()
        if membrane and row_from_top is not None and nc:
            along = membrane_contacts(case, self.n, row_from_top, nrows)
            if along.any():
                from ..mca.surface import membrane_factor_of

                kappa = _kappa(case, x, z)[along]
                self.kn[along] *= membrane_factor_of(case.mca.packing, kappa, kappa)
        if membrane and ncols and nrows and nc:
            self._stiffen_side_contacts(case, x, z, ncols, nrows)
        self.qs_over_a = self.q * self.S / geo.area
        self.s_over_a = self.S / geo.area
        self.sig = np.zeros(nc)
        self.tau = np.zeros(nc)
        self.dr = np.zeros(nc)
        self.dl = np.zeros(nc)
        self._cforce = np.zeros((nc, 2))
        self._li = None
        self._li_key = None

    def _stiffen_side_contacts(self, case, x, z, ncols, nrows) -> None:
        """``kn`` and ``k`` of the end contacts of a hexagonal free side times the side's
        factors (:func:`parmca.mca.surface.side_factors`; parmca/mca/surface.py, "The
        vertical free sides of the hexagonal packing")."""
        from ..mca.surface import side_factors, side_slots, slot_index

        packing = case.mca.packing
        side = side_slots(packing, ncols, nrows, self.gid, slot_index(packing, self.n),
                          region_boundaries(case, "mca"), coupled_sides(case, "mca"))
        if not side.any():
            return
        kap = _kappa(case, x, z)[side]
        fn, ft = side_factors(kap, kap)
        self.kn[side] *= fn
        self.k[side] *= ft

    def _local_indices(self):
        key = self.mca.n_searches
        if self._li_key != key:
            li = self.mca.local_index(self.gid)
            if np.any(li < 0):
                raise RuntimeError("an automaton of the matching line left the MCA rank that owned it at the "
                                   "start; the interfacial automata must stay within their strips (blocks)")
            self._li = li.astype(np.int64)
            self._li_key = key
        return self._li

    def on_mean_strain(self, solver, dt: float) -> None:
        """Called by the MCA solver between its volumetric strain and its pair responses."""
        if not self.nc:
            return
        li = self._local_indices()
        dth, st5, mat = solver.strain_increment, solver.stress_state, solver.materials
        K.contact_strain(self.nc, li, self.n, self.q, self.s_over_a, solver.surface_alpha, self.weights, self.nodes,
                         self._vnode, solver.kinematics, mat, dt, self.dr, self.dl, dth, st5)
        K.contact_stress(self.nc, li, self.kn, self.k, mat, dth, self.dr, self.dl, self.sig, self.tau)
        if solver.spec.strip is not None:
            self._damp(solver)

    def on_stress(self, solver) -> None:
        """Called by the MCA solver after the averaged stress of the new pair state, before
        its strength criteria read it (plasticity, fracture): the contacts' share of
        their automata's averaged stress, as :meth:`_apply_contact_forces` adds it after
        the next :meth:`parmca.mca.MCASolver.compute_forces`, which rewrites the pairs'."""
        if not self.nc:
            return
        cfix, ccinv = self._surface_maps()
        K.contact_stress_share(self.nc, self._local_indices(), self.n, self.qs_over_a, self.sig, self.tau,
                               solver.stress_state, cfix, ccinv)

    def _damp(self, solver) -> None:
        """An absorbing strip in the automata (:attr:`parmca.mca.MCASpec.strip`, a zone
        on an absorbing side): the contacts' updated stresses times the strip's factor at
        their contact points (lattice site + q n), as the solver damps its pairs'."""
        if getattr(self, "_strip", None) is None:
            from ..mca.loads import strip_factors

            x, z = solver.lattice_centres(self.gid)
            f = strip_factors(solver.spec, x + self.q * self.n[:, 0], z + self.q * self.n[:, 1])
            c = np.nonzero(f < 1.0)[0]
            self._strip = (c, f[c])
        c, f = self._strip
        self.sig[c] *= f
        self.tau[c] *= f

    def _apply_contact_forces(self) -> None:
        """The contacts' forces on this rank's automata (kept in ``_cforce`` for the grid)."""
        if self.nc:
            m = self.mca
            cfix, ccinv = self._surface_maps()
            K.contact_forces(self.nc, self._local_indices(), self.n, self.S, self.q, self.qs_over_a, self.sig,
                             self.tau, m.force, m.torque, m.stress_state, self._cforce, cfix, ccinv)

    def _surface_maps(self):
        """Which contacts' automata take the free-surface correction's ``C`` for their
        averaged stress (hexagonal packing: a row's end automaton at a free side and the
        matching line, parmca/mca/surface.py), and their ``C``: the contacts' share must go
        through it as the pairs' does. On the square packing ``C`` leaves a contact
        normal to the line as it is, and nothing is mapped (the bits as before)."""
        m = self.mca
        li = self._local_indices()
        version, sidx, cinv = m.surface_stress_map
        key = (m.n_searches, version)
        if getattr(self, "_smap_key", None) != key:
            cfix = np.zeros(self.nc, np.int8)
            ccinv = np.zeros((self.nc, 3))
            ccinv[:, :2] = 1.0
            if m.spec.packing == "hex" and len(sidx):
                row = np.full(int(max(li.max(initial=-1), sidx.max()) + 1), -1, np.int64)
                row[sidx] = np.arange(len(sidx))
                r = row[li]
                cfix[r >= 0] = 1
                ccinv[r >= 0] = cinv[r[r >= 0]]
            self._smap = (cfix, ccinv)
            self._smap_key = key
        return self._smap

    def stored_energy(self) -> float:
        """Elastic energy of this rank's contacts' springs (J/m; 0 off the MCA side).

        ``S (p^2 / kn + tau^2 / k) / 2`` with ``p = sigma - D sigma_mean`` the spring part of
        the normal response, as for the pairs in :func:`parmca.mca.kernels.elastic_energy`
        (the mean-stress part, to which the contacts contribute through the volumetric
        strain, is counted there with the automaton).
        """
        if self.mca is None or self.nc == 0:
            return 0.0
        li = self._local_indices()
        mat, st5 = self.mca.materials, self.mca.stress_state
        p = self.sig - mat[li, MAT_D] * st5[li, ST_MEAN]
        return float(np.sum(self.S * (p ** 2 / self.kn + self.tau ** 2 / self.k) / 2.0))


class NumberedContacts:
    """Restart state of a coupling whose contacts have global numbers: ``mine`` (this
    rank's contacts, into the global list every rank builds), and ``mca`` (the automata
    solver, None on a rank without automata). A restart on other ranks hands every rank
    all old contacts; each takes its own by number."""

    def get_state(self) -> dict:
        if self.mca is None:
            return {}
        return {"contacts": self.mine.copy(), "sig": self.sig.copy(), "tau": self.tau.copy()}

    @staticmethod
    def redistribute_state(states: list) -> dict:
        """The contacts of every old rank together (each rank takes its own in :meth:`set_state`)."""
        held = [s for s in states if s]
        if not held:
            return {}
        return {key: np.concatenate([s[key] for s in held]) for key in ("contacts", "sig", "tau")}

    def set_state(self, state: dict) -> None:
        if self.mca is None or not self.nc:
            return
        where = {int(c): p for p, c in enumerate(state["contacts"])}
        idx = np.array([where[int(c)] for c in self.mine], dtype=np.int64)
        self.sig[...] = state["sig"][idx]
        self.tau[...] = state["tau"][idx]
