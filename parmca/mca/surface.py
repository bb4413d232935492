"""Free-surface correction of boundary automata (missing lattice slots).

An automaton of the outer layer of the packing lacks the pairs whose partner sites
lie outside the region ("missing slots"). Two automaton-level quantities are sums over
pairs that assume all slots are present:

* the volumetric strain ``d theta_i = (S/A) sum_j w_ij dr_ij``. For a uniform strain
  ``eps`` this is ``M_i : eps`` with ``M_i = (q S/A) sum_present n n``; ``M = I`` only
  in the bulk. Top row: square ``M = diag(1, 1/2)``, hex ``M = diag(5/6, 1/2)``.
* the averaged stress ``(1/A) sum_j q S t_j (x) n_j`` (t_j the pair traction): for
  exact pair tractions ``t_j = sigma n_j`` it equals ``sigma M_i``.

Volumetric strain (conservative scalar correction)
--------------------------------------------------
Write the automaton's mean-stress energy as a function of ``P_i = sum_j w_ij dr_ij``:
``W_i = (D K A / 2) theta_i^2 / alpha_i`` with ``theta_i = alpha_i (S/A) P_i``. Then
``dW_i/d dr_ij = S w_ij D K theta_i``: the pair response keeps exactly its bulk form
``d sigma = k dr + w_ij D_i K_i d theta_i + w_ji D_j K_j d theta_j`` (sigma_ij =
sigma_ji), the forces stay the gradient of one stored energy for ANY ``alpha_i > 0``
(the model stays conservative; the stored energy reported by :meth:`energies` carries
the ``1/alpha`` factor), and the bulk (``alpha = 1``) is unchanged bit for bit.

``alpha_i`` is fixed by the traction-free condition: with outward surface normal
``nu`` (direction of the sum of the missing slots' unit vectors) and tangent ``t``, the
uniform plane strains that leave the surface traction-free (``sigma nu = 0``) are
``eps = e (t t - kappa nu nu)``, ``kappa = lambda/(lambda + 2G)`` (``lambda = K - 2G/3``);
requiring ``theta = tr eps`` for them gives

    ``alpha_i = (1 - kappa) / (M_i : t t - kappa M_i : nu nu)``.

Derivation as a static condensation (square top row, where it is exact without
assumption): give the missing face a virtual half pair of stiffness ``2G/q`` whose
elongation ``e`` is a free internal degree of freedom of the cell; minimising
``(S/2)(2G/q) e^2 + (D K A/2) theta^2`` with ``theta = (S/A)(P + e)`` gives zero
normal traction on the face and ``theta = (S/A) P / (1 + beta)``,
``beta = S D K q / (2 G A)``, i.e. ``alpha = 1/(1+beta) = 4G/(lambda + 4G)``, which is
the formula above for ``M = diag(1, 1/2)``. For the hex top row the free surface of
the continuum is flat, not the zigzag of the missing faces, so the condition is
imposed on the flat surface (the formula above); at ``nu = 1/4`` it gives
``alpha = 1`` (the uncorrected sum happens to be exact there).

Averaged stress (output, plasticity, fracture)
----------------------------------------------
``sigma_i = sym(T_i M_i^{-1})`` with ``T_i = (q S/A) sum_present t_j (x) n_j``: the
present pairs are mapped to the identity in the directions that exist; for exact pair
tractions it returns ``sigma`` whatever the missing slots (``M_i`` is invertible for
every automaton of a region at least two automata wide and high). For a traction-free
uniform state both packings' top rows then report the continuum stress exactly.

Slots that a matching-line coupling fills with its contacts
(:meth:`MCASolver.register_interface_slots`) are present, not missing. An automaton
with registered slots is left uncorrected (``alpha = 1``, ``C = I``), except an
automaton at the corner of a free side and a matching line (where a vertical line, or
an automata zone's edge, meets the free surface), or inside a free side beside a
matching edge that meets it (a grid zone inside automata on that side, or one of
several automata zones whose edge is not the packing's): it has one free face, like the
rest of its row, and is corrected as they are, on either packing. Its contacts add their
volumetric strain with the same ``alpha``
(:meth:`parmca.coupling.contacts.ContactSet.on_mean_strain`), which keeps the
conservative form (``theta = alpha sum_j (S/A) dr_j`` over all its present slots, pairs
and contacts alike); their averaged stress goes through the same ``C`` as its pairs' on
the hexagonal packing (a row's end automaton may have a slanted contact, which ``C``
changes), and is added with coefficient 1 on the square, which is what ``C`` gives a
contact normal to the line. Left uncorrected, that automaton's mean stress came out 20%
high under a Rayleigh wave (square; tests/physics/test_zone_impact.py), enough to break
its pairs before the continuum's strength is reached; beside a grid zone at the surface,
the patch test's traction-free uniform strain accelerated it and the grid's node at the
edge by 0.02-0.06 of one contact's force (1e-8 corrected; tests/physics/
test_coupling_zone.py). A hexagonal row's end automaton, uncorrected, was exact under
that strain only at Poisson's ratio 1/4 (where the row's ``alpha`` is 1): it
accelerated by 0.012 and 0.050 of one contact's force at 0.33 and 0.44, its averaged
stress 0.035 and 0.27 of ``sigma_xx`` off; corrected, both are round-off at every ratio
(tests/physics/test_coupling_zone_hex.py). Its in-row contact to the grid also takes the
row's membrane factor (below; :func:`parmca.coupling.contacts.membrane_contacts`):
without it the row's end automaton, pulled by a stiffer pair on one side than on the
other, came out 12-15% high in mean stress under a Rayleigh wave at a hexagonal surface
zone's corners, with it 3-6%.

Membrane force of the hexagonal rows (pairs along the surface)
--------------------------------------------------------------
With the volumetric strain right, every present pair of a surface row carries its bulk
force in a traction-free state, so what the row lacks is the force of its missing
slots. On the square packing the missing slot is normal to the surface and carries
``sigma nu = 0``: nothing is lost. On the hexagonal packing the two missing slots of
a top (bottom) row point at +-60 deg from the surface and carry ``sigma n``, whose
component along the surface is part of the layer's membrane (in-plane) force: for
``sigma = E' e t t`` (``E' = 4G(lambda+G)/(lambda+2G)``) the row transmits 1/6 of a
row's force less than the bulk through any cut across it, i.e. the surface row has
the mass of a full row but the in-plane stiffness of 5/6 of one. That makes the
Rayleigh wave slow with an error of order ``d / wavelength`` (first order in ``d``;
the other discretisation errors are second order).

The missing force is put back into the pairs that lie along the surface, the linked
pairs between neighbours of the same surface row (:func:`membrane_pairs`): their
spring (the ``k dr`` term) is stiffer by the factor ::

    f = 1 + (1 + kappa) s2 / 2,   s2 = sum_missing (n . t)^2

(``s2 = 1/2`` for hexagonal rows, 0 for square ones; ``f = 4/3`` at ``nu = 1/4``). For
the traction-free state ``eps = e (t t - kappa nu nu)`` the surface pair's extra force
``(f - 1) 2 G e S`` is then exactly the missing slots' in-plane force
``(q S / d) s2 E' e`` (``E' = 2 G (1 + kappa)``). It is a stiffer linear spring: the
model stays conservative (the stored energy of those pairs is ``S p^2 / (2 f k)``) and,
acting on pair forces only, keeps momentum to round-off. The averaged stress of the
row still reports the continuum stress: the extra pair force is part of ``T``, and
``C`` is the inverse of ``M + M_t`` with ``M_t = (q S/A) s2 t t`` (the present slots
plus the in-plane share the surface pairs now carry). With the correction the
Rayleigh wave's phase error on the hexagonal packing converges at second order (in
parmca's Lamb tests its vz lag falls 3.9x when ``d`` halves, against 2.4x without).
The vertical sides of the hexagonal packing have no pairs along the side (their
in-column neighbours are at +-60 deg); what they lack is put back as below.

The stiffer springs stay where the automata can yield or break (plasticity, fracture),
and the strength criteria read a surface pair's own stress: its spring part over ``f``
(:func:`parmca.mca.pair_kernels.plastic_fracture`), since the rest is the missing
slots' force, carried for them; the averaged stress (``C`` above) is the continuum's
already. A pair that breaks leaves the list and takes the plain contact law. Before,
breakable or plastic automata kept plain springs there while ``C`` still divided by the
stiffened rows' share: under the traction-free uniform tension the top row reported
``sigma_xx`` 5/6 of the continuum's and ``sigma_yy`` 5/3 of it (nu = 1/4) and its pairs
broke at 0.99 of the strength (tests/physics/test_mca_surface.py), and under
``impact-mca``'s Rayleigh wave the surface's peak Drucker-Prager value came out 16% above
the grid's (1.21 against 1.04 of the strength 40-80 m from the load; 1.09 now, the
square packing 1.07). The hexagonal packing's vertical free sides, exact since their
``alpha`` may reach 2 (:data:`ALPHA_MAX`), break their pairs under the tension that leaves
them unloaded (``sigma_zz``) at 0.99-1.01 of the continuum's strength as the bulk does;
with ``alpha`` capped at 1.2 it was 1.01-1.1 (nu 0.1, 0.25) and 0.99-1.2 (nu 0.4)
(tests/physics/test_mca_surface.py).

The vertical free sides of the hexagonal packing
------------------------------------------------
Rows of ``N`` automata alternate a quarter cell either way, so ``2N - 1`` slanted pairs
cross each gap between two rows where the width holds ``2N``: the pairs' midpoints run
from ``d/2`` to ``W - d/2``, and under the traction-free state of the side, ``sigma =
sigma_zz z z`` (every present pair carrying ``sigma n``, the corrections above
exact), each gap carries ``sigma_zz`` over ``W - d/2``: a quarter automaton short at
each side. In a medium all of automata that only narrows the side; beside a grid, which
carries ``sigma_zz`` over ``W``, it left the grid's node where a zone's edge meets the
side with 0.29 of one contact's force (``nu = 1/4``) and made such zones scatter at
first order in ``d`` (docs/zones.md, "Zones on the sides of the medium").

The missing quarter goes into the pair of each gap that joins the two rows' end
automata, the one nearest the side (:func:`side_pairs`), and into a zone edge's contact
that is half such a pair (:func:`side_slots`): that pair's normal spring (``k dr``) is
stiffer by ``f_n`` and its shear spring (``k dl``) by ``f_t`` (:func:`side_factors`)::

    f_n = 1 + 3 (1 + kappa) / (2 (3 - kappa)),   f_t = 3/2.

For the side's state ``eps = e (z z - kappa x x)`` the two extra spring forces,
``(f_n - 1) 2 G eps_nn`` along ``n`` and ``(f_t - 1) 2 G eps_nt`` along ``t`` (``n``
at +-60 deg), add up to ``(sqrt(3)/4) sigma_zz`` vertical per unit contact length and
nothing horizontal: half a pair's vertical force, a quarter automaton's width of
``sigma_zz``. An end automaton has two such pairs (contacts), one towards each
neighbouring row, whose extra forces and torques cancel: every automaton stays in
equilibrium under the uniform state and each gap carries ``sigma_zz`` over ``W``. The
springs are linear (the stored energy of such a pair is ``S (p^2 / f_n + tau^2 / f_t)
/ (2 k)``), act on pair forces only and keep momentum to round-off. The averaged
stress of an end automaton takes the extra traction into ``C``: ``M_t = (q S / A)
(3/8) z z`` per stiffened pair or contact (:data:`SIDE_MT`). The strength criteria read
the pair's own stress, the springs over their factors. Free sides only: an absorbing side
damps the waves beside it anyway, and a roller side, whose held layer is a plane of
symmetry, is not calibrated this way (its zones still scatter at first order,
docs/zones.md).

Sides
-----
Only free and absorbing sides are corrected (both are traction-free in a uniform
state); fixed sides and slots on a matching line (registered slots) are not. A roller
side (:func:`roller_constraints`: the normal velocity of its outer layer held at 0, a
plane of symmetry through the layer's centres) gets the averaged-stress correction
``C = M^{-1}`` only: the pairs of its missing slots would be the mirror images, whose
elongation is twice the held normal displacement, 0, so the volumetric sum is exact
as it stands (``alpha = 1``), and the uniform states a roller allows (``eps = e t t``)
are reproduced exactly. A corner with a roller side is its other side's automaton
with the roller's slots mirrored: those count as present for ``alpha`` (which is then
that side's factor, 1 at a matching line or a second roller) and as missing for ``C``.

Corner automata (on a column side and a row side of the region) are left uncorrected:
with two free faces there is no uniform traction-free state to calibrate on. Crack
faces (pairs broken by fracture) are NOT corrected: the slots are those of the
initial lattice.
"""
from __future__ import annotations

import math

import numpy as np

from .records import KIN_VX, KIN_VZ, MAT_G, MAT_K


#: cap on alpha: a factor above 1 stiffens the automaton's volumetric term and raises the
#: highest eigenfrequency. The vertical sides of the hexagonal packing, where half the
#: slots are missing in every other row, need 2, the largest any side needs; the
#: hexagonal time-step rule's translational constant covers it (parmca/stability.py,
#: ``DT_RULE``). Capped at 1.2 before 2026-12-25, which left those sides inexact.
ALPHA_MAX = 2.0


def lattice_angles(packing: str) -> np.ndarray:
    """Angles (rad) of the lattice slots: square 0, 90, 180, 270 deg; hex 0, 60, .. 300."""
    step = 90.0 if packing == "square" else 60.0
    return np.deg2rad(np.arange(0.0, 360.0, step))


def slot_index(packing: str, directions) -> np.ndarray:
    """Slot number of each unit vector (n, 2) (nearest lattice direction)."""
    d = np.atleast_2d(np.asarray(directions, float))
    ns = 4 if packing == "square" else 6
    ang = np.arctan2(d[:, 1], d[:, 0])
    return np.mod(np.rint(ang / (2 * math.pi / ns)).astype(np.int64), ns)


def neighbour_site(packing: str, col, row, slot):
    """(col, row) of the lattice site in direction ``slot`` (rows counted from the top)."""
    col = np.asarray(col, np.int64)
    row = np.asarray(row, np.int64)
    if packing == "square":
        dc = np.array([1, 0, -1, 0])[slot]
        dr = np.array([0, -1, 0, 1])[slot]
        return col + dc, row + dr
    odd = row % 2
    # 0: right, 1: up-right, 2: up-left, 3: left, 4: down-left, 5: down-right
    dc = np.select([slot == 0, slot == 3, (slot == 1) | (slot == 5)], [1, -1, odd], odd - 1)
    dr = np.select([(slot == 1) | (slot == 2), (slot == 4) | (slot == 5)], [-1, 1], 0)
    return col + dc, row + dr


def lattice_pairs(packing: str, ncols: int, nrows: int, gid, present=None) -> np.ndarray:
    """Number of lattice pairs of each automaton ``gid``: the slots of the initial lattice
    whose partner site lies in the region (4 square, 6 hexagonal in the bulk; fewer at a
    free surface, a side or a matching line, where the slot is missing or filled by a
    contact). These are the pairs the initial search links (:func:`.neighbours.new_pairs`,
    within ``d (1 + skin)``, skin < sqrt(2) - 1), the ones fracture can break.
    ``present(col, row)``: which sites hold an automaton (None: all;
    :attr:`.spec.MCASpec.present`)."""
    gid = np.asarray(gid, np.int64)
    col, row = gid // nrows, gid % nrows
    count = np.zeros(gid.shape, np.int64)
    for s in range(lattice_angles(packing).size):
        c2, r2 = neighbour_site(packing, col, row, np.full(gid.shape, s))
        inside = (c2 >= 0) & (c2 < ncols) & (r2 >= 0) & (r2 < nrows)
        if present is not None and inside.any():
            inside[inside] = present(c2[inside], r2[inside])
        count += inside
    return count


#: boundary kinds whose uniform states are traction-free (see "Sides" above)
CORRECTED_KINDS = ("free", "absorbing")


def roller_sides(sides=None, coupled=()) -> set:
    """The roller sides (left/right/top/bottom) that are not on a matching line."""
    sides = sides or {}
    return {s for s in ("left", "right", "top", "bottom") if sides.get(s) == "roller" and s not in coupled}


def roller_constraints(sides, ncols, nrows, gid):
    """Local indices (into ``gid``) and velocity columns (``KIN_VX`` or ``KIN_VZ``) held
    at 0 by roller sides: the normal component of the side's outer layer (an automaton
    in a corner of two roller sides appears twice, once per component)."""
    gid = np.asarray(gid, np.int64)
    col, row = gid // nrows, gid % nrows
    idx, comp = [], []
    for side in sorted(roller_sides(sides)):
        on = {"left": col == 0, "right": col == ncols - 1, "top": row == 0, "bottom": row == nrows - 1}[side]
        k = np.nonzero(on)[0]
        idx.append(k)
        comp.append(np.full(k.size, KIN_VX if side in ("left", "right") else KIN_VZ, np.int64))
    if not idx:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(idx).astype(np.int64), np.concatenate(comp)


def correctable_sides(sides=None, coupled=()) -> set:
    """The sides (left/right/top/bottom) that are corrected, from ``side -> kind`` and
    the sides on a matching line (``coupled``, never corrected)."""
    sides = sides or {}
    return {s for s in ("left", "right", "top", "bottom")
            if sides.get(s, "free") in CORRECTED_KINDS and s not in coupled}


def kappa(mat):
    """``lambda / (lambda + 2G)`` of material rows ``mat`` (columns G, K, ...)."""
    G, Kb = mat[..., MAT_G], mat[..., MAT_K]
    lam = Kb - 2.0 * G / 3.0
    return lam / (lam + 2.0 * G)


def row_side_s2(packing: str) -> float:
    """``sum_missing (n . t)^2`` of a top (or bottom) row automaton: 1/2 hex, 0 square."""
    ang = lattice_angles(packing)
    up = np.sin(ang) > 1e-9
    s2 = float((np.cos(ang[up]) ** 2).sum())
    return s2 if s2 > 1e-12 else 0.0  # square: cos^2(90 deg) is round-off


def membrane_factor(packing: str, mat_a, mat_b):
    """Spring factor ``f`` of linked pairs along a surface row (module docstring) for
    pairs between material rows ``mat_a`` and ``mat_b``: the mean of the two ends' factors."""
    return membrane_factor_of(packing, kappa(mat_a), kappa(mat_b))


def membrane_factor_of(packing: str, kappa_a, kappa_b):
    """:func:`membrane_factor` from the two ends' ``kappa = lambda / (lambda + 2G)``
    (a matching line's contact is half a pair whose ends share one material)."""
    s2 = row_side_s2(packing)
    return 1.0 + 0.25 * s2 * ((1.0 + kappa_a) + (1.0 + kappa_b))


def membrane_pairs(packing, nrows, ga, gb, linked, sides=None, coupled=()):
    """Mask of the pairs (end gids ``ga``, ``gb``) along a corrected surface row: linked,
    both ends in the top (bottom) row of a free or absorbing side that is not on a
    matching line (``coupled``), neighbouring columns. All False for the square packing
    (nothing to put back, see the module docstring).

    A row's end automaton on a vertical matching line keeps its pair: its upward slots
    are missing like those of the rest of the row (the coupling fills only the slots
    towards the grid). The selection uses the lattice only (gids, sides), so every rank
    that holds a pair makes the same choice."""
    ga = np.asarray(ga, np.int64)
    gb = np.asarray(gb, np.int64)
    if row_side_s2(packing) == 0.0 or nrows < 2:
        return np.zeros(ga.shape, bool)
    ok = correctable_sides(sides, coupled)
    rows = [r for r, side in ((0, "top"), (nrows - 1, "bottom")) if side in ok]
    ra, rb = ga % nrows, gb % nrows
    ca, cb = ga // nrows, gb // nrows
    return np.isin(ra, rows) & (ra == rb) & (np.abs(ca - cb) == 1) & np.asarray(linked, bool)


#: the shear spring factor of a hexagonal free side's end pairs (module docstring, "The
#: vertical free sides of the hexagonal packing")
SIDE_SHEAR_FACTOR = 1.5
#: what a stiffened end pair or contact carries of ``sigma_zz n_z`` under the side's
#: uniform state: its own and the quarter automaton's half pair (the corner fit's
#: ``S n``, :func:`parmca.coupling.corner_fit.fit_directions`)
SIDE_ZZ_FACTOR = 1.5
#: ``M_t`` of a side automaton per stiffened pair or contact, in units of ``q S / A``:
#: its extra traction ``(sqrt(3)/4) sigma_zz`` vertical times ``|n_z| = sqrt(3)/2``
SIDE_MT = 0.375


def free_columns(packing: str, ncols: int, sides=None, coupled=()) -> list:
    """The lattice columns on a free vertical side that is no matching line (0 left,
    ``ncols - 1`` right) whose end pairs are stiffened: hexagonal packing only."""
    sides = sides or {}
    if packing != "hex" or ncols < 2:
        return []
    return [c for c, side in ((0, "left"), (ncols - 1, "right"))
            if sides.get(side, "free") == "free" and side not in coupled]


def side_factors(kappa_a, kappa_b):
    """Normal and shear spring factors ``(f_n, f_t)`` of the pair between two rows' end
    automata on a hexagonal free side, for ends of ``kappa = lambda / (lambda + 2G)``
    ``kappa_a`` and ``kappa_b`` (their mean; a contact is half a pair of one material):
    ``f_n = 1 + 3 (1 + kappa) / (2 (3 - kappa))``, ``f_t = 3/2`` (module docstring)."""
    k = 0.5 * (np.asarray(kappa_a, float) + np.asarray(kappa_b, float))
    return 1.0 + 1.5 * (1.0 + k) / (3.0 - k), np.full(k.shape, SIDE_SHEAR_FACTOR)


def side_pairs(packing, ncols, nrows, ga, gb, linked, sides=None, coupled=()):
    """Mask of the pairs (end gids ``ga``, ``gb``) between the end automata of two
    neighbouring rows on a hexagonal free side (:func:`free_columns`): linked, both
    ends in that column. From the lattice alone (gids, sides), so every rank that holds a
    pair makes the same choice."""
    ga = np.asarray(ga, np.int64)
    gb = np.asarray(gb, np.int64)
    cols = free_columns(packing, ncols, sides, coupled)
    if not cols or nrows < 2:
        return np.zeros(ga.shape, bool)
    ca, cb = ga // nrows, gb // nrows
    return (np.isin(ca, cols) & (ca == cb) & (np.abs(ga % nrows - gb % nrows) == 1)
            & np.asarray(linked, bool))


def side_slots(packing, ncols, nrows, gid, slot, sides=None, coupled=()):
    """Mask of the slots ``slot`` of automata ``gid`` (a matching line's contacts) that
    join an end automaton of a hexagonal free side to the site of the same column in the
    next row (across a zone's top or bottom edge): the contact is half a
    :func:`side_pairs` pair and takes its factors."""
    gid = np.asarray(gid, np.int64)
    cols = free_columns(packing, ncols, sides, coupled)
    if not cols:
        return np.zeros(gid.shape, bool)
    col, row = gid // nrows, gid % nrows
    c2, r2 = neighbour_site(packing, col, row, np.asarray(slot, np.int64))
    return np.isin(col, cols) & (c2 == col) & (r2 != row)


def surface_terms(packing, geo, ncols, nrows, gid, mat, registered=None, sides=None, coupled=()):
    """Per-automaton correction of the automata ``gid`` (owned, local order).

    Returns ``alpha`` (n,) (1 in the bulk), ``sidx`` (m,) local indices of the corrected
    automata and ``cinv`` (m, 3) xx, zz, xz of their ``(M + M_t)^{-1}``.
    ``registered``: set of (gid, slot) filled by a coupling; ``sides``: side -> boundary
    kind (default free): only free and absorbing sides are corrected, and none of the
    ``coupled`` ones (on a matching line).
    """
    n = gid.size
    alpha = np.ones(n)
    cinv = np.zeros((n, 3))
    cinv[:, 0] = 1.0
    cinv[:, 1] = 1.0
    flag = np.zeros(n, np.int8)
    if n == 0:
        return alpha, np.nonzero(flag)[0], cinv[flag == 1]
    col = gid // nrows
    row = gid % nrows
    side_c = (col == 0) | (col == ncols - 1)
    side_r = (row == 0) | (row == nrows - 1)
    ok = correctable_sides(sides, coupled)
    col_ok = ((col == 0) & ("left" in ok)) | ((col == ncols - 1) & ("right" in ok))
    row_ok = ((row == 0) & ("top" in ok)) | ((row == nrows - 1) & ("bottom" in ok))
    on_ok = col_ok | row_ok
    rol = roller_sides(sides, coupled)
    on_roller = (((col == 0) & ("left" in rol)) | ((col == ncols - 1) & ("right" in rol))
                 | ((row == 0) & ("top" in rol)) | ((row == nrows - 1) & ("bottom" in rol)))
    coupled = set(coupled)
    coupled_c = ((col == 0) & ("left" in coupled)) | ((col == ncols - 1) & ("right" in coupled))
    coupled_r = ((row == 0) & ("top" in coupled)) | ((row == nrows - 1) & ("bottom" in coupled))
    on_coupled = coupled_c | coupled_r
    # corners (on a column side and a row side) have two free faces: no uniform
    # traction-free state to calibrate on, left uncorrected; but a corner with a roller
    # side is its other side's automaton mirrored (see below), and is corrected like it,
    # and a corner whose other side is a matching line has one free face, as any
    # automaton of its row (column): corrected, its contacts adding their strain with the
    # same alpha (see the docstring)
    col_roller = ((col == 0) & ("left" in rol)) | ((col == ncols - 1) & ("right" in rol))
    row_roller = ((row == 0) & ("top" in rol)) | ((row == nrows - 1) & ("bottom" in rol))
    corner = side_c & side_r
    mixed = corner & ((col_ok & coupled_r) | (row_ok & coupled_c))
    # the same inside a side: an automaton of a free (absorbing) row or column whose
    # neighbour along it lies across a matching edge that meets the side (a grid zone on
    # the side, or one of several automata zones whose edge is not the packing's), its
    # slots towards the edge filled by contacts
    mixed |= ~corner & on_ok
    cand = np.nonzero((~corner & (on_ok | on_roller))
                      | (corner & (col_roller | row_roller) & (on_ok | on_roller | on_coupled)) | mixed)[0]
    if cand.size == 0:
        return alpha, np.nonzero(flag)[0], cinv[flag == 1]
    ang = lattice_angles(packing)
    nvec = np.column_stack([np.cos(ang), np.sin(ang)])
    ns = ang.size
    missing = np.zeros((cand.size, ns), bool)
    # slots outside through roller sides only: their pairs would be the mirror images,
    # which a held normal velocity leaves unstretched
    mirror = np.zeros((cand.size, ns), bool)
    for s in range(ns):
        c2, r2 = neighbour_site(packing, col[cand], row[cand], np.full(cand.size, s))
        out = {"left": c2 < 0, "right": c2 >= ncols, "top": r2 < 0, "bottom": r2 >= nrows}
        missing[:, s] = out["left"] | out["right"] | out["top"] | out["bottom"]
        through_other = np.zeros(cand.size, bool)
        for side, o in out.items():
            if side not in rol:
                through_other |= o
        mirror[:, s] = missing[:, s] & ~through_other
    reg = np.zeros(cand.size, bool)
    if registered:
        gset = {}
        for g, s in registered:
            gset.setdefault(int(g), set()).add(int(s))
        for k, g in enumerate(gid[cand]):
            ss = gset.get(int(g))
            if ss:
                reg[k] = True
                for s in ss:
                    missing[k, s] = False
    w = geo.q * geo.contact / geo.area
    # the stiffened end pairs and contacts of each end automaton of a hexagonal free side
    # (side_pairs, side_slots): its slots to the same column's site in the next row,
    # inside the lattice (a pair) or filled by a contact
    side_n = np.zeros(n)
    fcols = free_columns(packing, ncols, sides, coupled)
    if fcols:
        regd = {(int(g), int(sl)) for g, sl in registered} if registered else set()
        k = np.nonzero(np.isin(col, fcols))[0]
        for s in range(ns):
            slot = np.full(k.size, s)
            same = side_slots(packing, ncols, nrows, gid[k], slot, sides, coupled)
            _, r2 = neighbour_site(packing, col[k], row[k], slot)
            inside = (r2 >= 0) & (r2 < nrows)
            filled = np.array([(int(g), s) in regd for g in gid[k]], bool) if regd else np.zeros(k.size, bool)
            side_n[k] += same & (inside | filled)
    # an automaton with a registered slot is left uncorrected (module docstring), but on
    # a roller side its averaged stress takes C (alpha stays 1): the coupling adds its
    # contacts' share after C, which is exact for the uniform states a roller allows; and
    # a corner of a free side and a matching line is corrected as its row (column)
    sel = missing.any(axis=1) & (~reg | on_roller[cand] | mixed[cand])
    code = (missing[sel] * (1 << np.arange(ns))).sum(axis=1) + (mirror[sel] * (1 << np.arange(ns, 2 * ns))).sum(
        axis=1)
    idx = cand[sel]
    for c in np.unique(code):
        pres = ((c >> np.arange(ns)) & 1) == 0
        # the slots the volumetric sum lacks: missing, not mirrored through a roller side
        lacks = ~pres & (((c >> np.arange(ns, 2 * ns)) & 1) == 0)
        nn = nvec[pres]
        M = w * (nn[:, :, None] * nn[:, None, :]).sum(axis=0)
        if abs(np.linalg.det(M)) < 1e-12:
            continue  # a one-automaton-wide region: left uncorrected
        ii = idx[code == c]
        Mc = M.copy()
        if side_r[ii[0]] and pres[0] and pres[ns // 2] and not on_roller[ii[0]]:
            # a surface row with both in-row pairs, which carry the missing slots'
            # in-plane force (membrane_pairs): T gains (q S/A) s2 sigma_tt t t
            s2 = float((nvec[~pres, 0] ** 2).sum())
            if s2 > 1e-12:  # square rows: the missing slot is normal to the row
                Mc[0, 0] += w * s2
        if side_n[ii].any():
            # an end automaton of a hexagonal free side: its stiffened end pairs and
            # contacts (side_pairs, side_slots) carry a quarter automaton's sigma_zz more
            Mc = np.broadcast_to(Mc, (ii.size, 2, 2)).copy()
            Mc[:, 1, 1] += w * SIDE_MT * side_n[ii]
            Minv = np.linalg.inv(Mc)
            cinv_ii = np.column_stack([Minv[:, 0, 0], Minv[:, 1, 1], Minv[:, 0, 1]])
        else:
            Minv = np.linalg.inv(Mc)
            cinv_ii = (Minv[0, 0], Minv[1, 1], Minv[0, 1])
        kap = kappa(mat[ii])
        nu = nvec[lacks].sum(axis=0)
        # a roller side holds its layer's normal velocity: the mirrored slots' pairs would
        # not stretch, so the volumetric sum lacks only the others (none: alpha = 1)
        na = nvec[~lacks]
        Ma = w * (na[:, :, None] * na[:, None, :]).sum(axis=0)
        if not lacks.any():
            a = np.ones(ii.size)
        elif np.hypot(*nu) < 1e-9:
            a = np.full(ii.size, 2.0 / np.trace(Ma))  # no outward direction: isotropic estimate
        else:
            nu = nu / np.hypot(*nu)
            t = np.array([-nu[1], nu[0]])
            a = (1.0 - kap) / (t @ Ma @ t - kap * (nu @ Ma @ nu))
        alpha[ii] = np.minimum(a, ALPHA_MAX)
        cinv[ii] = cinv_ii
        flag[ii] = 1
    return alpha, np.nonzero(flag)[0], np.ascontiguousarray(cinv[flag == 1])
