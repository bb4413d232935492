"""Column layouts of the MCA arrays and of the records that carry automata and pairs
between ranks (migration, ghosts) and into checkpoints.

Every array indexed by column number in :mod:`parmca.mca` and :mod:`parmca.coupling`
uses the names below. numba freezes module-level integers into the kernels that
read them, so a named column costs nothing at run time. numba's on-disk cache
(``cache=True``) checks only the source file of a kernel: after changing a value here,
clear the ``__pycache__`` folders of ``parmca/mca`` and ``parmca/coupling``.

Local arrays of one rank hold the owned automata first (sorted by gid), then the
ghosts (copies of the neighbours' automata in the ghost band).
"""
from __future__ import annotations

import numpy as np

# ---------------------------------------------------------------- kin (n_tot, 5)
#: x, z of the centre (m, whole step t_n)
KIN_X = 0
KIN_Z = 1
#: vx, vz (m/s, half step t_{n+1/2})
KIN_VX = 2
KIN_VZ = 3
#: angular velocity (rad/s, half step; counter-clockwise in the x-z view)
KIN_OMEGA = 4
KIN_COLS = 5

# ---------------------------------------------------------------- mat (n_tot, 8)
#: shear modulus G (Pa)
MAT_G = 0
#: bulk modulus K (Pa)
MAT_K = 1
#: D = 1 - 2G/(3K) = 3 nu/(1 + nu), the mean-stress factor of the pair response
MAT_D = 2
#: von Mises yield stress (Pa; inf: elastic)
MAT_YIELD = 3
#: compressive and tensile strength of the pairs (Pa; inf: unbreakable)
MAT_SIGMA_C = 4
MAT_SIGMA_T = 5
#: Coulomb friction coefficient of unlinked pairs
MAT_FRICTION = 6
#: density rho (kg/m^3)
MAT_RHO = 7
MAT_COLS = 8

# ---------------------------------------------------------------- st5 (n_tot, 5)
#: averaged stress xx, zz, xz, yy (out of plane) (Pa, tension positive)
ST_XX = 0
ST_ZZ = 1
ST_XZ = 2
ST_YY = 3
#: 3D mean stress (sxx + szz + syy)/3 (Pa)
ST_MEAN = 4
ST_COLS = 5

# ---------------------------------------------------------------- eta (n_own, 3)
#: damping rates (1/s) of vx, vz and omega
ETA_X = 0
ETA_Z = 1
ETA_OMEGA = 2

# ---------------------------------------------------------------- pair state (pstate)
#: unlinked pair (compression and friction only while in contact)
CONTACT = 0
#: linked (bonded) pair
LINKED = 1
#: was linked and broke (behaves as CONTACT)
BROKEN = 2

# ---------------------------------------------------------------- pair sums (n_own, 6)
#: unscaled sums of :func:`.pair_kernels.pair_stress_sums`: force x, z (along n, t),
#: tau (torque), averaged stress xx, zz, xz
SUM_FX = 0
SUM_FZ = 1
SUM_TAU = 2
SUM_XX = 3
SUM_ZZ = 4
SUM_XZ = 5
SUM_COLS = 6

# ---------------------------------------------------------------- automaton record
#: fields of the automaton record (migration and checkpoints), in column order:
#: (name, columns, dtype of the solver's array). The record is float64; integer fields
#: are stored as floats (exact below 2^53).
AUT_FIELDS = (("gid", 1, np.int64), ("kin", KIN_COLS, float), ("mat", MAT_COLS, float), ("st5", ST_COLS, float),
              ("theta", 1, float), ("extra", 2, float), ("mass", 1, float), ("inertia", 1, float),
              ("eta", 3, float), ("group", 1, np.int8), ("xref", 2, float), ("damage", 1, float),
              ("x_init", 2, float))


def _slices(fields):
    out, c = {}, 0
    for name, w, _ in fields:
        out[name] = c if w == 1 else slice(c, c + w)
        c += w
    return out, c


#: name -> column (an int for one-column fields, else a slice) of the automaton record
AUT_SLICES, AUT_COLS = _slices(AUT_FIELDS)
#: the ghost record (gid, kin, mat, st5): the first columns of the automaton record
GHOST_FIELDS = AUT_FIELDS[:4]
GHOST_SLICES, GHOST_COLS = _slices(GHOST_FIELDS)

# ---------------------------------------------------------------- pair record
#: columns of a pair record: gids of the two ends (gid_a < gid_b), unit vector a -> b,
#: distance, sigma, tau (Pa), state (CONTACT, LINKED, BROKEN), all float64
PR_GID_A = 0
PR_GID_B = 1
PR_N = slice(2, 4)
PR_R = 4
PR_SIGMA = 5
PR_TAU = 6
PR_STATE = 7
PAIR_COLS = 8


def pack(fields, arrays, idx):
    """Records (len(idx), ncols) of rows ``idx`` of the named ``arrays`` (dict or object
    with ``_name`` attributes), in the column order of ``fields``."""
    get = arrays.__getitem__ if isinstance(arrays, dict) else (lambda k: getattr(arrays, "_" + k))
    cols = []
    for name, w, dtype in fields:
        v = get(name)[idx]
        if w == 1:
            v = v[:, None]
        if dtype is not float:
            v = v.astype(float)
        cols.append(v)
    return np.concatenate(cols, axis=1)


def unpack(fields, rec):
    """The named arrays (dict of views into ``rec``, integer fields converted) of records
    packed by :func:`pack`."""
    sl, _ = _slices(fields)
    out = {}
    for name, _w, dtype in fields:
        v = rec[:, sl[name]]
        out[name] = v if dtype is float else v.astype(dtype)
    return out
