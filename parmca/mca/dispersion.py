"""Bloch-wave (dispersion) analysis of the MCA packings, read off the solver's own kernels.

The method and the results are written up in ``docs/mca-dispersion.md``; this module is
the machinery that produces them (and that tests/physics/test_mca_dispersion.py checks).

Method
------
1. :func:`coupling_blocks` linearises the pair law of the code itself: on a small patch
   of automata (unit size ``d = 1``) one degree of freedom (x, z or rotation) of one
   automaton is moved by ``h`` in one kinematic update from rest, and the solver's
   forces and torques on all automata, divided by ``-h``, are one column of the
   stiffness matrix ``K`` (the forces are linear in the increment: the geometric terms
   are ``O(h^2)``). A bulk automaton gives the couplings of the infinite lattice (up to
   the second neighbours that the many-body term reaches), automata of the top rows
   those of the free surface with whatever surface correction the case uses.
2. :func:`bulk_omegas`: plane waves ``u_i = U exp(i k . x_i)`` on the infinite lattice;
   ``omega^2`` are the eigenvalues of ``W D(k)``, ``D(k) = sum_j K_0j exp(i k . x_j)``
   (3 x 3: two translations and the rotation), ``W`` the inverse mass of the scheme.
3. :func:`rayleigh_omega`: a slab of rows, Bloch-periodic along x with ``k_x``, free at
   the top (the surface rows' own couplings) and fixed far below; its lowest mode is
   the Rayleigh wave.
4. Time: leapfrog maps the semi-discrete ``omega`` to ``(2/dt) asin(omega dt/2)``
   (:func:`leapfrog`), ``dt`` the solver's step (:func:`parmca.stability.mca_dt`,
   with the blend: :func:`step_for`).

Inverse mass
------------
``blend = 0`` is the lumped mass, ``W = M^-1`` (``m`` for the translations, ``I`` for
the rotation). A scalar ``blend = alpha > 0`` is the corrected mass of
``MCASpec(mass="corrected", mass_blend=alpha)`` (:mod:`parmca.mca.inertia`): the
translational inverse mass ``W = M^-1 + alpha M^-1 L M^-1``, ``L`` the mass Laplacian of
the linked pairs, ``(L a)_i = sum_j mu_ij (a_i - a_j)``, ``mu_ij = (m_i + m_j) / (2 c_L)``,
``c_L = 3 z / 2`` (``z`` the coordination, 4 square, 6 hex), so that its symbol
``B(k) = (1/c_L) sum_j (1 - cos k . r_j)`` is ``(k d)^2 / 6 + O(k^4)`` on both packings,
as the grid's ``M_L^-1 (M_L - M_C)``. A pair ``(alpha_n, alpha_t)`` weighs the pair-normal
and tangential parts of ``L`` apart (``alpha_n n n + alpha_t t t``): an analysis tool
only (docs/mca-dispersion.md, section 3), not a solver option.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..stability import mca_dt
from .packing import geometry
from .records import KIN_VX
from .spec import MCASpec

#: density of the analysis (the phase errors do not depend on it)
RHO = 2000.0


@dataclass
class CouplingBlocks:
    """Linearised couplings of one packing (unit ``d``).

    ``bulk``: list of ``(dx, dz, B)`` with ``B`` (3 x 3) the force/torque on the
    reference automaton per unit DOF of its neighbour at ``(dx, dz)`` (the rows of
    ``-K``, read as ``K_0j``), ``surface[r]``: the same list for an automaton of row
    ``r`` (0 = top) of a free surface, ``(dx, dz, drow, B)`` with ``drow`` the
    neighbour's row offset. ``mass``, ``inertia``: ``m`` and ``I`` of an automaton;
    ``dt``: the solver's step at ``courant``; ``nbr``: the lattice neighbour vectors;
    ``row_spacing``.
    """

    packing: str
    vp: float
    vs: float
    courant: float
    bulk: list
    surface: list
    mass: float
    inertia: float
    dt: float
    nbr: np.ndarray
    row_spacing: float


def neighbour_vectors(packing: str) -> np.ndarray:
    """Unit vectors to the linked neighbours of the perfect packing (z, 2)."""
    n = 4 if packing == "square" else 6
    a = 2.0 * math.pi * np.arange(n) / n
    return np.column_stack([np.cos(a), np.sin(a)])


def _patch_solver(packing, vp, vs, surface_correction, ncols, depth):
    from .testing import make_solver
    spec = MCASpec(packing=packing, d=1.0, x0=0.0, x1=float(ncols), z0=-depth, z1=0.0, rho=RHO, vp=vp, vs=vs,
                   surface_correction=surface_correction)
    s = make_solver(spec)
    s.track_energy = False
    return s


def _forces_after(packing, vp, vs, surface_correction, ncols, depth, j_gid, c, h):
    """Forces and torques (n, 3) after moving DOF ``c`` of automaton ``j_gid`` by ``h``
    (``c = None``: the same update without a move), and the patch solver."""
    s = _patch_solver(packing, vp, vs, surface_correction, ncols, depth)
    j = int(np.nonzero(s.gid == j_gid)[0][0])
    if c is not None:
        s._kin[j, KIN_VX + c] = 1.0  # vx, vz, omega: consecutive columns
    s.advance_position(h)
    s.update_internal(h)
    s.compute_forces(0.0)
    return np.column_stack([s.force, s.torque]), s, j


def _column(packing, vp, vs, surface_correction, ncols, depth, col, row, h):
    """Couplings of automaton (col, row) of a patch: ``{(dx, dz, drow): B}``, ``B`` the
    force/torque on it per unit DOF of the automaton at offset (dx, dz), drow rows down."""
    f0, s, j = _forces_after(packing, vp, vs, surface_correction, ncols, depth, 0, None, h)
    nrows = s.nrows
    jg = col * nrows + row
    cols = []
    for c in range(3):
        f, s, j = _forces_after(packing, vp, vs, surface_correction, ncols, depth, jg, c, h)
        # the unmoved update's forces (rounding of the recomputed distances, ~1e-16 d)
        # are subtracted, so that only the response to the move is left
        cols.append((f - f0) / h)
    fmax = max(np.abs(f).max() for f in cols)
    x0 = s.initial_position
    rows = s.gid % nrows
    blocks = {}
    for c, f in enumerate(cols):
        for i in np.nonzero(np.abs(f).max(axis=1) > 1e-7 * fmax)[0]:
            key = (round(x0[i, 0] - x0[j, 0], 9), round(x0[i, 1] - x0[j, 1], 9), int(rows[i] - row))
            blocks.setdefault(key, np.zeros((3, 3)))[:, c] = f[i]
    # f[i] is -K[i, j] (forces are -K u); K is symmetric (the model is conservative), so
    # the force on j per unit DOF of i is -K[j, i] = f[i]^T, i at x_i - x_j from j
    return {k: b.T.copy() for k, b in blocks.items()}


def coupling_blocks(packing: str, vp: float, vs: float, surface_correction: bool = True, courant: float = 0.8,
                    surface_rows: int = 4, h: float = 1e-7) -> CouplingBlocks:
    """Linearised couplings of ``packing`` from the solver's kernels (see the module doc).

    Parameters
    ----------
    packing : {"square", "hex"}
    vp, vs : float
        Wave speeds (m/s); the density is :data:`RHO`, the size ``d = 1``.
    surface_correction : bool
        The free-surface correction of :mod:`parmca.mca.surface` on the top rows.
    courant : float
        Fraction of the solver's stable step (``mca.courant`` of a case, 0.8 default).
    surface_rows : int
        Rows below the surface whose couplings are read separately (deeper rows take
        the bulk ones; the many-body term reaches two rows, so 4 leaves margin: the
        test checks that the last of them equals the bulk).
    """
    g = geometry(packing, 1.0)
    ncols = 13
    depth = 16.0 * g.row_spacing + 1.0
    mid = 7 if packing == "square" else 8  # an even row: hex rows of the same parity share x offsets
    raw = _column(packing, vp, vs, surface_correction, ncols, depth, ncols // 2, mid, h)
    bulk = [(k[0], k[1], b) for k, b in raw.items()]
    surface = []
    for r in range(surface_rows):
        raw = _column(packing, vp, vs, surface_correction, ncols, depth, ncols // 2, r, h)
        surface.append([(k[0], k[1], k[2], b) for k, b in raw.items()])
    m = RHO * g.area
    inertia = g.inertia_factor * m
    dt = mca_dt(packing, 1.0, vp, vs, courant)
    return CouplingBlocks(packing, vp, vs, courant, bulk, surface, m, inertia, dt, neighbour_vectors(packing),
                          g.row_spacing)


def _blends(blend):
    """``(alpha_n, alpha_t)`` from a scalar blend (both alike) or a pair."""
    if np.ndim(blend) == 0:
        return float(blend), float(blend)
    an, at = blend
    return float(an), float(at)


def pair_projector(n, blend):
    """``alpha_n n n + alpha_t t t`` (2 x 2) of a pair of unit vector ``n``."""
    an, at = _blends(blend)
    n = np.asarray(n, float)
    t = np.array([-n[1], n[0]])
    return an * np.outer(n, n) + at * np.outer(t, t)


def mass_symbol(packing: str, kx: float, kz: float, blend=1.0) -> np.ndarray:
    """Symbol (2 x 2) of ``M^-1 L`` with the blends folded in (unit d):
    ``(1/c_L) sum_j (1 - cos k . r_j) (alpha_n n_j n_j + alpha_t t_j t_j)``, ``c_L = 3z/2``.

    With a scalar blend ``alpha`` it is ``alpha B(k) I``, ``B = (k d)^2/6 + O(k^4)``.
    """
    nb = neighbour_vectors(packing)
    out = np.zeros((2, 2))
    for n in nb:
        out += (1.0 - math.cos(kx * n[0] + kz * n[1])) * pair_projector(n, blend)
    return out / (1.5 * nb.shape[0])


def _bulk_inverse_mass(cb, kx, kz, blend):
    w = np.zeros((3, 3))
    w[:2, :2] = (np.eye(2) + mass_symbol(cb.packing, kx, kz, blend)) / cb.mass
    w[2, 2] = 1.0 / cb.inertia
    return w


def _sqrtm(w):
    lam, vec = np.linalg.eigh(0.5 * (w + w.conj().T))
    return vec @ np.diag(np.sqrt(lam)) @ vec.conj().T


def step_for(cb: CouplingBlocks, blend) -> float:
    """The solver's step for ``blend`` (:func:`parmca.stability.mca_dt`, which knows
    the corrected mass's rule); a pair ``(alpha_n, alpha_t)`` (analysis only, no solver
    option) takes the lumped step."""
    if np.ndim(blend) == 0 and blend:
        return mca_dt(cb.packing, 1.0, cb.vp, cb.vs, cb.courant, float(blend))
    return cb.dt


def leapfrog(omega, dt):
    """Frequency of leapfrog for a semi-discrete mode of frequency ``omega`` (NaN above 2/dt)."""
    x = np.asarray(omega, float) * dt / 2.0
    with np.errstate(invalid="ignore"):
        return np.where(x <= 1.0, 2.0 / dt * np.arcsin(np.minimum(x, 1.0)), np.nan)


def bulk_matrix(cb: CouplingBlocks, kx: float, kz: float) -> np.ndarray:
    """``D(k)`` (3 x 3 Hermitian): ``-force = D U`` for ``u_i = U exp(i k . x_i)``."""
    D = np.zeros((3, 3), complex)
    for dx, dz, B in cb.bulk:
        D -= B * np.exp(1j * (kx * dx + kz * dz))
    return D


def bulk_mode(cb: CouplingBlocks, kx: float, kz: float, blend=0.0, time: bool = True):
    """Frequencies (sorted) and eigenvectors (columns: x, z, rotation) of the three
    branches for wavenumber ``(kx, kz)`` (1/d). The two lowest are the acoustic (S, P)
    branches at long wavelength, the highest the rotational optical one. ``time``:
    leapfrog at the step of ``cb`` (else the semi-discrete frequencies)."""
    sq = _sqrtm(_bulk_inverse_mass(cb, kx, kz, blend))
    lam, vec = np.linalg.eigh(sq @ bulk_matrix(cb, kx, kz) @ sq)
    om = np.sqrt(np.maximum(lam, 0.0))
    return (leapfrog(om, step_for(cb, blend)) if time else om), sq @ vec


def bulk_omegas(cb: CouplingBlocks, kx: float, kz: float, blend=0.0, time: bool = True):
    """The three frequencies of :func:`bulk_mode`."""
    return bulk_mode(cb, kx, kz, blend, time)[0]


def body_phase_errors(cb: CouplingBlocks, ppw: float, angle_deg: float, blend=0.0, time: bool = True):
    """Relative phase-speed errors ``(S, P)`` at ``ppw`` automata per wavelength of that
    wave, along ``angle_deg`` from x. Of the two acoustic branches, P is the one whose
    translation is the more nearly along k."""
    a = math.radians(angle_deg)
    e = np.array([math.cos(a), math.sin(a)])
    out = []
    for mode, c in (("S", cb.vs), ("P", cb.vp)):
        k = 2.0 * math.pi / ppw
        om, vec = bulk_mode(cb, k * e[0], k * e[1], blend, time)
        tr = vec[:2, :2]  # the acoustic branches (the optical one is far above)
        lon = np.abs(e @ tr) ** 2 / np.sum(np.abs(tr) ** 2, axis=0)
        idx = int(np.argmax(lon)) if mode == "P" else int(np.argmin(lon))
        out.append(float(om[idx]) / (k * c) - 1.0)
    return tuple(out)


def _rayleigh_slab(cb: CouplingBlocks, kx: float, blend, wavelengths: float, top_mass: float = 1.0,
                   top_spring: float = 0.0, top_inertia: float = 1.0, top_blend=(0.0, 0.0)):
    """Stiffness ``S`` and inverse mass ``W`` (Hermitian, 3 dofs per row: x, z, rotation)
    of the Bloch slab of :func:`rayleigh_omega`.

    ``top_mass``, ``top_spring``, ``top_inertia``, ``top_blend``: surface-row parameters
    of the analysis (:func:`surface_response`): the top row's translational mass is
    ``top_mass m`` (also in the ``mu`` of its pairs), its in-row pairs' normal springs
    are stiffer by ``top_spring`` times the plain pair spring ``S k`` (``k = 2 G / d``,
    :func:`parmca.mca.formulas.pair_law`; on top of the hexagonal membrane factor the
    couplings already hold), its rotational inertia is ``top_inertia I``, and its in-row
    pairs add ``(alpha_n, alpha_t) = top_blend`` to the blend of their mass Laplacian."""
    nrows = int(math.ceil(wavelengths * 2.0 * math.pi / kx / cb.row_spacing)) + 1
    n = 3 * nrows
    S = np.zeros((n, n), complex)
    ns = len(cb.surface)
    for r in range(nrows):
        if r < ns:
            blocks = cb.surface[r]
        else:
            blocks = [(dx, dz, int(round(-dz / cb.row_spacing)), B) for dx, dz, B in cb.bulk]
        for dx, dz, dr, B in blocks:
            rr = r + dr
            if 0 <= rr < nrows:
                S[3 * r:3 * r + 3, 3 * rr:3 * rr + 3] -= B * np.exp(1j * kx * dx)
    if top_spring:
        # two in-row neighbours at +-d along x: a spring along the row, Bloch sum 2 - 2 cos k d
        g = geometry(cb.packing, 1.0)
        S[0, 0] += top_spring * g.contact * 2.0 * RHO * cb.vs ** 2 * (2.0 - 2.0 * math.cos(kx))
    S = 0.5 * (S + S.conj().T)  # symmetric to rounding already; removes the h-noise
    # inverse mass: lumped plus M^-1 L M^-1 over the present (linked) pairs
    winv = np.zeros((n, n), complex)
    mr = np.full(nrows, cb.mass)
    mr[0] *= top_mass
    for r in range(nrows):
        for c in range(2):
            winv[3 * r + c, 3 * r + c] = 1.0 / mr[r]
        winv[3 * r + 2, 3 * r + 2] = 1.0 / cb.inertia
    winv[2, 2] = 1.0 / (top_inertia * cb.inertia)
    if np.any(np.array(_blends(blend)) != 0.0) or np.any(np.array(_blends(top_blend)) != 0.0):
        cl = 1.5 * cb.nbr.shape[0]
        for r in range(nrows):
            for nv in cb.nbr:
                rr = r + int(round(-nv[1] / cb.row_spacing))
                if rr < 0:
                    continue  # beyond the free surface: no pair
                mj = mr[rr] if rr < nrows else cb.mass
                mu = 0.5 * (mr[r] + mj) / cl
                Pn = pair_projector(nv, blend)
                if r == 0 and rr == 0:  # an in-row pair of the top row
                    Pn = Pn + pair_projector(nv, top_blend)
                winv[3 * r:3 * r + 2, 3 * r:3 * r + 2] += Pn * (mu / mr[r] ** 2)
                if rr < nrows:  # (below the slab: a fixed automaton, zero acceleration)
                    winv[3 * r:3 * r + 2, 3 * rr:3 * rr + 2] -= Pn * (mu / (mr[r] * mj)) * np.exp(1j * kx * nv[0])
    return S, winv


def rayleigh_omega(cb: CouplingBlocks, kx: float, blend: float = 0.0, wavelengths: float = 4.0,
                   time: bool = True) -> float:
    """Frequency of the Rayleigh mode of wavenumber ``kx`` (1/d) of a half-space.

    A slab of rows Bloch-periodic along x, free at the top (the surface rows' couplings
    of ``cb``), fixed ``wavelengths`` Rayleigh wavelengths down; the lowest mode.
    """
    S, winv = _rayleigh_slab(cb, kx, blend, wavelengths)
    sq = _sqrtm(winv)
    om = math.sqrt(max(np.linalg.eigvalsh(sq @ S @ sq)[0], 0.0))
    return float(leapfrog(om, step_for(cb, blend))) if time else om


def rayleigh_mode(cb: CouplingBlocks, kx: float, blend: float = 0.0, wavelengths: float = 4.0, **surface):
    """The semi-discrete Rayleigh mode of :func:`rayleigh_omega`: ``(omega, U)``.

    ``U`` (nrows, 3): x, z and rotation amplitudes of row ``r``'s automaton of one cell
    of the row (each at its own centre, ``u_i = U_r exp(i kx x_i)``), normalised to unit
    mass per cell (``U^H W^-1 U = 1``, ``W`` the scheme's inverse mass, corrected or
    lumped) and phased so that ``U[0, 1]`` is real and positive. Under that
    normalisation a force ``F exp(i kx x_i)`` on each top-row automaton excites
    ``U conj(U[0, 1]) F / (omega^2 - omega_drive^2)`` of the mode. ``surface``: the
    surface-row parameters ``top_mass``, ``top_spring`` of :func:`surface_response`.
    """
    S, winv = _rayleigh_slab(cb, kx, blend, wavelengths, **surface)
    sq = _sqrtm(winv)
    w, y = np.linalg.eigh(sq @ S @ sq)
    u = (sq @ y[:, 0]).reshape(-1, 3)
    u *= abs(u[0, 1]) / u[0, 1]
    return math.sqrt(max(w[0], 0.0)), u


def rayleigh_excitation(cb: CouplingBlocks, ppw: float, blend: float = 0.0) -> dict:
    """How strongly a vertical line load on the top row excites the lattice's Rayleigh
    wave, against the continuum (``docs/mca-dispersion.md``, section 6).

    Modal superposition: the response of the top row to a vertical force on it is
    ``G = U_r conj(U_0z) / a`` per unit length (``a = d``, the automata's spacing
    along a row) for the lattice mode of :func:`rayleigh_mode`, and ``u(z)
    conj(u_z(z_0))`` for the continuum's (:func:`parmca.reference.rayleigh_eigenfunction`),
    both normalised to unit mass per unit length.

    Where the continuum's surface lies: each row of automata carries the mass of a band
    one row spacing thick, so the lattice's material ends half a row spacing above the
    top row's centres: ``h = d/2`` on the square packing, ``h = sqrt(3)/4 d`` on the
    hexagonal one, whose material surface therefore lies ``(1/2 - sqrt(3)/4) d = 0.067 d``
    below the region's top ``z1`` (where the automata's discs touch it). Measured against
    the continuum at depth ``h`` the top row's mode shape converges at second order on both
    packings; at depth ``d/2`` the hexagonal one has a first-order error (tests/physics/
    test_mca_dispersion.py).

    Returns ratios lattice / continuum at ``ppw`` automata per Rayleigh wavelength:
    ``zz`` and ``xz`` (vertical and horizontal response to the vertical load) with the
    continuum's load and receiver both at the centres' depth ``h`` (the lattice's own
    error), ``zz_surface_load`` and ``xz_surface_load`` with the continuum's load on its
    surface (what a surface load on the top automaton is meant to be), and ``hv``, the
    top row's ``|U_x / U_z|`` against the continuum's at ``h``.
    """
    from ..reference import rayleigh_eigenfunction
    k = 2.0 * math.pi / ppw
    _, U = rayleigh_mode(cb, k, blend)
    # the automata's mass is RHO times their area (coupling_blocks), so the continuum of density RHO
    h = 0.5 * cb.row_spacing
    ux_c, uz_c = rayleigh_eigenfunction(cb.vp, cb.vs, RHO, k, np.array([-h, 0.0]))
    a = 1.0
    gz, gx = U[0, 1] * np.conj(U[0, 1]) * a, U[0, 0] * np.conj(U[0, 1]) * a
    return {
        "zz": float(abs(gz) / abs(uz_c[0] * np.conj(uz_c[0]))),
        "xz": float(abs(gx) / abs(ux_c[0] * np.conj(uz_c[0]))),
        "zz_surface_load": float(abs(gz) / abs(uz_c[0] * np.conj(uz_c[1]))),
        "xz_surface_load": float(abs(gx) / abs(ux_c[0] * np.conj(uz_c[1]))),
        "hv": float(abs(U[0, 0] / U[0, 1]) / abs(ux_c[0] / uz_c[0])),
    }


def surface_response(cb: CouplingBlocks, ppw: float, blend: float = 0.0, top_mass: float = 1.0,
                     top_spring: float = 0.0, load_row1: float = 0.0, top_inertia: float = 1.0,
                     top_blend=(0.0, 0.0), load_rows=None, load_spread: float = 0.0) -> dict:
    """The top row's response to a vertical surface line load, against the continuum's,
    with surface-row parameters (docs/mca-dispersion.md, section 6).

    As :func:`rayleigh_excitation` (``zz_surface_load``, ``xz_surface_load``: the
    receiver at the top row's centre, half a row spacing below the material surface, the
    continuum's load on its surface, the comparison of the Lamb runs), with three
    candidate parameters of the surface rows:

    * ``top_mass``: the top row's translational mass is ``top_mass rho A`` (a first-order
      term in ``k d`` of the mode's normalisation and of the Rayleigh speed: extra mass on
      the surface slows the wave);
    * ``top_spring``: the top row's in-row pair springs stiffer by ``top_spring S k``
      (first order too: an extra membrane stiffness speeds the wave);
    * ``load_row1``: a share ``w`` of the load moved to the second row (hexagonal: the
      two automata at ``+-d/2``, half each), ``1 - w`` left on the top automaton; the
      total force is unchanged. ``w < 0`` extrapolates the load towards the surface;
    * ``top_inertia``: the top row's rotational inertia ``top_inertia I``;
    * ``top_blend``: ``(alpha_n, alpha_t)`` added to the mass-Laplacian blend of the top
      row's in-row pairs (a second-order symbol: third order in the mode);
    * ``load_rows``: the load's shares on the rows 0, 1, 2 ... (summing to 1; replaces
      ``load_row1``), e.g. ``(15/8, -5/4, 3/8)``, the quadratic extrapolation of the
      three top rows to the material surface half a row spacing above the first
      (hexagonal odd rows: the two automata at ``+-d/2``, half each);
    * ``load_spread``: each row's share spread along the row as ``(1 - 2 a, a, a)`` on
      the automata at ``0, -d, +d`` (a factor ``1 - 2 a (1 - cos k d)`` on the excitation).

    Returns ``zz``, ``xz`` (ratios lattice / continuum of the vertical and horizontal
    response, minus 1) and ``phase`` (the Rayleigh wave's semi-discrete phase-speed
    error) at ``ppw`` automata per Rayleigh wavelength.
    """
    from ..reference import rayleigh_eigenfunction, rayleigh_speed
    k = 2.0 * math.pi / ppw
    om, U = rayleigh_mode(cb, k, blend, top_mass=top_mass, top_spring=top_spring, top_inertia=top_inertia,
                          top_blend=top_blend)
    h = 0.5 * cb.row_spacing
    ux_c, uz_c = rayleigh_eigenfunction(cb.vp, cb.vs, RHO, k, np.array([-h, 0.0]))
    # the second row's load automata: below the top one (square), at +-d/2 (hex)
    bloch1 = 1.0 if cb.packing == "square" else math.cos(0.5 * k)
    if load_rows is None:
        load_rows = (1.0 - load_row1, load_row1)
    e = sum(w * (bloch1 if r % 2 else 1.0) * np.conj(U[r, 1]) for r, w in enumerate(load_rows))
    e = e * (1.0 - 2.0 * load_spread * (1.0 - math.cos(k)))
    return {
        "zz": float(abs(U[0, 1] * e) / abs(uz_c[0] * uz_c[1])) - 1.0,
        "xz": float(abs(U[0, 0] * e) / abs(ux_c[0] * uz_c[1])) - 1.0,
        "phase": om / (k * rayleigh_speed(cb.vp, cb.vs)) - 1.0,
    }


def rayleigh_phase_error(cb: CouplingBlocks, ppw: float, blend: float = 0.0, time: bool = True, **kw) -> float:
    """Relative phase-speed error of the Rayleigh wave at ``ppw`` automata per Rayleigh wavelength."""
    from ..reference import rayleigh_speed
    k = 2.0 * math.pi / ppw
    return rayleigh_omega(cb, k, blend, time=time, **kw) / (k * rayleigh_speed(cb.vp, cb.vs)) - 1.0


def max_omega(cb: CouplingBlocks, blend: float = 0.0, n: int = 41) -> float:
    """Largest semi-discrete frequency over the Brillouin zone (sampled, ``n`` x ``n``)."""
    th = np.linspace(-math.pi, math.pi, n)
    best = 0.0
    for a in th:
        for b in th:
            best = max(best, float(bulk_omegas(cb, a, b, blend, time=False)[-1]))
    return best
