"""Dispersion-corrected inertia of the automata (``MCASpec.mass = "corrected"``).

The lumped mass of the automata makes P, S and Rayleigh waves late by a phase error of
second order in ``d`` (docs/mca-dispersion.md). The correction replaces the inverse
mass of the translations by

    ``W = M^-1 + alpha M^-1 L M^-1``,  ``(L a)_i = sum_j mu_ij (a_i - a_j)``,

the sum over the LINKED pairs of automaton i (unlinked contacts and broken pairs couple
no inertia), ``mu_ij = (m_i + m_j) / (2 c_L)``, ``c_L = 3 z / 2`` (z = 4 square, 6 hex),
so that the symbol of ``M^-1 L`` is ``B(k) = (k d)^2/6 + O(k^4)`` on both packings (the
normalisation of the grid's ``M_L^-1 (M_L - M_C)``, :mod:`parmca.grid.kernels`). The step
is ``v(n+1/2) = v(n-1/2) + dt W F``: with ``a0 = F/m`` it adds
``(alpha / m_i) sum_j mu_ij (a0_i - a0_j)`` to the acceleration of automaton i, i.e.
``F_i`` becomes ``F_i + alpha sum_j mu_ij (a0_i - a0_j)``. The rows of ``L`` sum to
zero and ``mu_ij = mu_ji``, so the pair terms cancel in ``sum_i F_i``: linear momentum is
exact. ``W`` is symmetric positive definite, so leapfrog conserves
``1/2 v(n-1/2) W^-1 v(n+1/2) + E_el`` exactly; :meth:`MCASolver.energies` reports the
first-order form ``W^-1 ~ M - alpha L`` (as the grid does with its corrected mass).
Rotations keep their lumped inertia (the analysis: the blend of the rotation does not
change the acoustic branches at (k d)^2).

The blend is each automaton's: ``mass_blend``, or by default the packing's Rayleigh blend
at the automaton's Poisson's ratio (:func:`parmca.stability.rayleigh_blend`, the blend that
makes the Rayleigh wave's phase error fourth order in that material). A pair takes
``alpha_ij mu_ij = (alpha_i m_i + alpha_j m_j) / (2 c_L)``, still symmetric, so all of
the above holds with ``alpha L`` read as that weighted Laplacian; the kernels get the
products ``alpha_i m_i`` in place of the masses and ``coef = 1 / c_L``.

The surface blend ``alpha_s`` (``MCASpec.surface_blend``) adds ``alpha_s n n`` (``n`` along
the row) to the blend of the linked in-row pairs of the top row of a free top:
``F_i,x`` gains ``(alpha_s / c_L) sum_j mu_ij (a0_i,x - a0_j,x)`` over those pairs. It is
one more symmetric positive semi-definite pair term of ``W``, so momentum stays exact
(the pair terms cancel), ``W`` stays symmetric positive definite (the energy is kept as
above, its share in :meth:`CorrectedMass.kinetic_share`), a broken pair couples nothing,
and which automata form the top row follows from their global ids (the same on any
number of ranks, after migration and restart). What it is for (the top row's horizontal
amplitude and the Rayleigh wave's upper-band phase) and its stability factor:
docs/mca-dispersion.md, section 6b, :func:`parmca.stability.surface_blend_factor`.

``a0`` of a prescribed automaton (``group > 0``) is its prescribed acceleration
``(v_g - v)/dt`` (0 for a fixed one): what its neighbours' correction must see.

The kernels are in :mod:`.inertia_kernels`; :class:`CorrectedMass` drives them for
:class:`parmca.mca.MCASolver` (the phase path's force, the blend's share of the kinetic
energy and the fused step), so that the solver only hands over to it. The blends and
the time-step rule, which ``parmca check`` needs without numba, are in
:mod:`parmca.stability`.
"""
from __future__ import annotations

import numpy as np

from ..stability import DEFAULT_MASS_BLEND, automata_blends
from . import inertia_kernels as IK
from . import kernels as K
from .records import KIN_VX, KIN_VZ, MAT_G, MAT_K, MAT_RHO
from .surface import correctable_sides

__all__ = ["COORDINATION", "DEFAULT_MASS_BLEND", "CorrectedMass", "all_masses", "automaton_blends",
           "laplacian_scale", "needs_correction"]

#: coordination of each packing (``c_L = 3 z / 2``)
COORDINATION = {"square": 4, "hex": 6}


def laplacian_scale(packing: str) -> float:
    """``1 / c_L``: mu_ij = (m_i + m_j)/2 times this."""
    return 1.0 / (1.5 * COORDINATION[packing])


def all_masses(mat, area):
    """``rho A`` of every local automaton (owned and ghosts) from the ``MAT_RHO`` column:
    the same product as the solver's masses, so a pair's ``mu`` is the same number on
    both ranks."""
    return mat[:, MAT_RHO] * area


def automaton_blends(spec, mat):
    """The blend ``alpha`` of each automaton of material rows ``mat``
    (:func:`parmca.stability.automata_blends`: ``spec.mass_blend`` or the packing's
    Rayleigh blend at the automaton's Poisson's ratio)."""
    vp = np.sqrt((mat[:, MAT_K] + 4.0 / 3.0 * mat[:, MAT_G]) / mat[:, MAT_RHO])
    vs = np.sqrt(mat[:, MAT_G] / mat[:, MAT_RHO])
    return automata_blends(spec.packing, spec.mass, spec.mass_blend, vp, vs)


def needs_correction(spec) -> bool:
    """Whether ``spec`` asks for the corrected inertia (a blend or a surface blend)."""
    return spec.mass == "corrected" and (spec.mass_blend is None or spec.mass_blend > 0 or spec.surface_blend > 0)


class CorrectedMass:
    """The corrected inertia of one :class:`parmca.mca.MCASolver` (:func:`needs_correction`).

    Parameters
    ----------
    spec : MCASpec
        The blends: ``mass_blend`` (None: each automaton's Rayleigh blend,
        :func:`automaton_blends`) and ``surface_blend`` (``alpha_s`` of the top row's
        in-row pairs).
    """

    def __init__(self, spec):
        self.spec = spec
        #: 1 / c_L (the blends are in the pair masses, see _buffers)
        self.coef = laplacian_scale(spec.packing)
        #: alpha_s / c_L
        self.coef_s = float(spec.surface_blend) * laplacian_scale(spec.packing)
        # the top row (set with the buffers, see _surface_rows)
        self._top = np.zeros(0, np.bool_)
        self._sidx = np.zeros(0, np.int64)
        self._sterm = np.zeros(0)
        # v(n-1/2) of the current step (owned and ghosts) for the kinetic energy; None
        # when energies are not tracked
        self._vprev = None
        self._buf = None
        # the linked neighbours (lptr, lnb) of the fused step, None when they must be
        # rebuilt (see _links)
        self._lnk = None

    def _buffers(self, s):
        """``a0`` (n_tot, 2), the corrected force (n_own, 2), a zero extra force, the
        blend-weighted masses ``alpha_i m_i`` of owned automata and ghosts (a pair's
        ``alpha_ij mu_ij`` is their mean over ``c_L``: symmetric, one number on both
        ranks), ``_mat``, whether they are all one number, and the plain masses; rebuilt
        whenever the ghost set is (every set-up of the solver makes a new ``_mat``: ghosts
        and migrated automata)."""
        buf = self._buf
        if buf is None or buf[4] is not s._mat:
            mt = all_masses(s._mat, s.geo.area)
            mtb = automaton_blends(self.spec, s._mat) * mt
            buf = self._buf = (np.zeros((s.n_tot, 2)), np.empty((s.n_own, 2)), np.zeros((s.n_own, 2)), mtb, s._mat,
                               bool(IK.uniform_masses(mtb)), mt)
            self._lnk = None
            self._surface_rows(s)
        return buf

    def _surface_rows(self, s):
        """The top row of a free top (owned and ghosts, from the global ids): ``_top``
        (n_tot,) flags, ``_sidx`` the owned ones in local order, ``_sterm`` their
        surface-blend terms."""
        top = np.zeros(s.n_tot, np.bool_)
        if self.coef_s and "top" in correctable_sides(s.spec.boundaries, s.spec.coupled_sides):
            top[:] = s._gid[:s.n_tot] % s.nrows == 0
        self._top = top
        self._sidx = np.ascontiguousarray(np.nonzero(top[:s.n_own])[0], dtype=np.int64)
        self._sterm = np.zeros(self._sidx.size)

    def _surface_terms(self, s, a0, mt):
        """``_sterm``: the surface blend's x-force on each top-row automaton ``_sidx``
        (needs the ghosts' ``a0``; ``mt`` the plain masses)."""
        if self._sidx.size:
            IK.surface_row_terms(self._sidx, self._top, s._ptr, s._ent, s._pa, s._pb, s._pstate, mt, a0,
                                 self.coef_s, self._sterm)

    def _links(self, s):
        """The linked neighbours ``(lptr, lnb)`` of the owned automata
        (:func:`.inertia_kernels.linked_neighbours`) for the fused step. Pair states change
        only in steps that take the phase path (a set-up of the pairs, fracture: the
        solver's fused step runs only in elastic steps after a valid pair update), and the
        phase path's :meth:`force` drops the list, so it is rebuilt at most once after each
        of these (code that writes ``_pstate`` between two fused steps must set ``_lnk``
        to None)."""
        if self._lnk is None:
            lptr = np.empty(s.n_own + 1, np.int64)
            lnb = np.empty(s._ent.size, np.int32)
            IK.linked_neighbours(s.n_own, s._ptr, s._ent, s._pa, s._pb, s._pstate, lptr, lnb)
            self._lnk = (lptr, lnb)
        return self._lnk

    def _keep_vprev(self, s):
        self._vprev = s._kin[:, KIN_VX:KIN_VZ + 1].copy() if s.track_energy else None

    def force(self, s, dt, gv):
        """``(F + extra + alpha sum_linked mu (a0_i - a0_j), 0)`` of the owned automata:
        the force and (zero) extra force for the phase path's velocity update
        (collective: the ghosts' ``a0`` are exchanged). Keeps v(n-1/2) for
        :meth:`kinetic_share`."""
        a0, out, zero, mt, _, _, mplain = self._buffers(s)
        # the phase path: pair states may have changed (see _links)
        self._lnk = None
        IK.accelerations(s.n_own, dt, s.force, s._extra, s._mass, s._kin, s._group, gv, a0)
        s._plan.exchange(a0)
        IK.corrected_forces(s.n_own, s._ptr, s._ent, s._pa, s._pb, s._pstate, mt, a0, self.coef, s.force,
                            s._extra, out)
        if self._sidx.size:
            self._surface_terms(s, a0, mplain)
            out[self._sidx, 0] += self._sterm
        self._keep_vprev(s)
        return out, zero

    def kinetic_share(self, s):
        """The blend's share ``-1/2 alpha v(n-1/2) L v(n+1/2)`` of the time-centred kinetic
        energy of the step just taken (0 when energies are not tracked); needs the
        ghosts' v(n+1/2), i.e. call it right after the solver's ghost exchange."""
        if self._vprev is None:
            return 0.0
        e = IK.kinetic_correction(s._npairs, s.n_own, s._pa, s._pb, s._pstate, self._buf[3], self._vprev, s._kin,
                                  self.coef, self._top, self._buf[6], self.coef_s)
        self._vprev = None
        return e

    def step(self, s, dt, src_idx, src_val, gv):
        """The fused part of :meth:`parmca.mca.MCASolver.step` (valid pair sums) with the
        corrected mass: two passes over the automata around the exchange of ``a0``, the
        phases' results to the bit; sets the solver's ``_ke_c, _kr_c, _dmax2`` and
        leaves the pair sums invalid (the solver's ``update_internal`` follows)."""
        g = s.geo
        qs_over_a = g.q * g.contact / g.area
        a0, _, _, mt, _, uniform, mplain = self._buffers(s)
        lptr, lnb = self._links(s)
        IK.install_accelerations(s.n_own, dt, s._sums, g.contact, qs_over_a, s._st5, src_idx, src_val, s._kin,
                                 s._extra, s._extra_used, s._mass, s._group, gv, a0)
        s._sums_valid = False
        if s._sidx.size:
            K.surface_stress(s._sidx, s._ptr, s._ent, s._pn, s._psig, s._ptau, qs_over_a, s._st5, s._cinv)
        if s.track_energy:
            s._elastic_energy()
        s._plan.exchange(a0)
        self._keep_vprev(s)
        self._surface_terms(s, a0, mplain)
        s._ke_c, s._kr_c, s._dmax2 = IK.corrected_advance(
            s.n_own, dt, lptr, lnb, mt, uniform, a0, self.coef, self._sidx, self._sterm, s._sums, g.contact, g.q,
            src_idx, src_val, s._extra,
            s._extra_used, s._kin, s._mass, s._inertia, s._group, gv, s._damp_idx, s._damp_eta, s._theta, s._xref,
            *(s._strip_auts if s._strip_auts is not None else s._strip_none))
