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

from ..stability import DEFAULT_MASS_BLEND
from . import inertia_kernels as IK
from . import kernels as K
from .records import KIN_VX, KIN_VZ, MAT_RHO

__all__ = ["COORDINATION", "DEFAULT_MASS_BLEND", "CorrectedMass", "all_masses", "laplacian_scale"]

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


class CorrectedMass:
    """The corrected inertia of one :class:`parmca.mca.MCASolver` (``spec.blend > 0``).

    Parameters
    ----------
    blend : float
        The blend ``alpha`` (:attr:`parmca.mca.MCASpec.blend`).
    packing : {"square", "hex"}
    """

    def __init__(self, blend: float, packing: str):
        self.blend = float(blend)
        #: alpha / c_L
        self.coef = self.blend * laplacian_scale(packing)
        # v(n-1/2) of the current step (owned and ghosts) for the kinetic energy; None
        # when energies are not tracked
        self._vprev = None
        self._buf = None
        # the linked neighbours (lptr, lnb) of the fused step, None when they must be
        # rebuilt (see _links)
        self._lnk = None

    def _buffers(self, s):
        """``a0`` (n_tot, 2), the corrected force (n_own, 2), a zero extra force, the
        masses of owned automata and ghosts and whether they are all one number; rebuilt
        whenever the ghost set is (every set-up of the solver makes a new ``_mat``: ghosts
        and migrated automata)."""
        buf = self._buf
        if buf is None or buf[4] is not s._mat:
            mt = all_masses(s._mat, s.geo.area)
            buf = self._buf = (np.zeros((s.n_tot, 2)), np.empty((s.n_own, 2)), np.zeros((s.n_own, 2)), mt, s._mat,
                               bool(IK.uniform_masses(mt)))
            self._lnk = None
        return buf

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
        a0, out, zero, mt, _, _ = self._buffers(s)
        # the phase path: pair states may have changed (see _links)
        self._lnk = None
        IK.accelerations(s.n_own, dt, s.force, s._extra, s._mass, s._kin, s._group, gv, a0)
        s._plan.exchange(a0)
        IK.corrected_forces(s.n_own, s._ptr, s._ent, s._pa, s._pb, s._pstate, mt, a0, self.coef, s.force,
                            s._extra, out)
        self._keep_vprev(s)
        return out, zero

    def kinetic_share(self, s):
        """The blend's share ``-1/2 alpha v(n-1/2) L v(n+1/2)`` of the time-centred kinetic
        energy of the step just taken (0 when energies are not tracked); needs the
        ghosts' v(n+1/2), i.e. call it right after the solver's ghost exchange."""
        if self._vprev is None:
            return 0.0
        e = IK.kinetic_correction(s._npairs, s.n_own, s._pa, s._pb, s._pstate, self._buf[3], self._vprev, s._kin,
                                  self.coef)
        self._vprev = None
        return e

    def step(self, s, dt, src_idx, src_val, gv):
        """The fused part of :meth:`parmca.mca.MCASolver.step` (valid pair sums) with the
        corrected mass: two passes over the automata around the exchange of ``a0``, the
        phases' results to the bit; sets the solver's ``_ke_c, _kr_c, _dmax2`` and
        leaves the pair sums invalid (the solver's ``update_internal`` follows)."""
        g = s.geo
        qs_over_a = g.q * g.contact / g.area
        a0, _, _, mt, _, uniform = self._buffers(s)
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
        s._ke_c, s._kr_c, s._dmax2 = IK.corrected_advance(
            s.n_own, dt, lptr, lnb, mt, uniform, a0, self.coef, s._sums, g.contact, g.q, src_idx, src_val, s._extra,
            s._extra_used, s._kin, s._mass, s._inertia, s._group, gv, s._damp_idx, s._damp_eta, s._theta, s._xref,
            *(s._strip_auts if s._strip_auts is not None else s._strip_none))
