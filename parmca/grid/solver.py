"""The Wilkins plane-strain solver of one rank's strip of zone columns.

Time staggering (leapfrog)
--------------------------
Positions, stresses and forces live at whole steps ``t_n``; velocities at half steps
``t_{n-1/2}``.  One step from ``t_n`` to ``t_{n+1} = t_n + dt``::

    compute_forces(t_n)       F^n  = F(x^n, sigma^n, v^{n-1/2} [hourglass], sources(t_n))
    advance_velocity(dt)      v^{n+1/2} = (v^{n-1/2} + dt (F^n - c v^n) / m) * damping * wall masks,
                              v^n = (v^{n-1/2} + v^{n+1/2}) / 2, c = dashpots of absorbing edges
    advance_position(dt)      x^{n+1} = x^n + dt v^{n+1/2}
    update_internal(dt)       sigma^{n+1} from v^{n+1/2} on the geometry (x^n + x^{n+1})/2

So after ``step(dt, t)`` the velocities are those at ``t + dt/2`` and positions and
stresses those at ``t + dt``.  Initial velocities given to a fresh solver are taken as
``v^{-1/2}``.

Decomposition
-------------
The rank owns zone columns ``[a, b)`` (``strip.start``, ``strip.stop``) and node
columns ``[a, b)`` (``[a, nx+1)`` on the last rank).  Local arrays carry one ghost
column on each side: local zone column ``j`` is global ``a - 1 + j`` and local node
column ``l`` is global ``a - 1 + l``.  Beyond the physical edges the ghost columns are
inert dummies (zero stress, never updated).  The node pass covers the owned nodes and
needs the ghost zone column ``a - 1``, whose stress each rank computes itself (a
redundant but bit-identical copy of its neighbour's work) from the ghost node column
``a - 1`` that :meth:`update_internal` receives; the ghost node column ``b`` is received
too, for zone ``b - 1``.  Only node positions and velocities travel (one column each
way per step), while the interior zones are updated.

On a :class:`parmca.layout.BlockDecomposition` (``layout.grid_blocks``)
the rank owns zone rows ``[c, d)`` too, and node rows ``[c, d)`` (``[c, nz+1)`` on the top
row of blocks).  Local arrays then hold global node rows ``c - 1 .. d`` (from ``c = 0``
on the bottom row of blocks: no ghost row beyond a physical edge, so the kernels' edge
rows, with the bottom and top dashpots, are the physical ones) and zone rows
``c - 1 .. d - 1``; the kernels see a grid of ``nz = d - c + 1`` (or ``d - c``) zone rows.
They also update the ghost node rows, with forces of one side only: throw-away values
that the exchange overwrites.  The zone row below the block and the top owned zone row
need the ghost node rows, so :meth:`update_internal` updates them after the exchange
(:class:`parmca.halo.BlockExchange`: rows, then whole columns, which brings the corner
ghosts), with the edge zone columns.  :meth:`step` sweeps all owned columns at once and
then redoes those two zone rows from their kept state (:meth:`_step_block`); with the
corrected mass it runs the four phases (the fused step's bits).  The node and zone sums
do not depend on where the block edges lie, so results are bit for bit those of one
rank (tests/mpi/test_grid_blocks.py; docs/decomposition.md).

Why one module
--------------
This module is longer than the others (~900 lines, a third of them docstrings) because
it is the one class :class:`GridSolver`, whose state all its methods share: set-up, the
four phases and the fused steps (lumped and corrected mass, large and small strain),
the sub-stepped edge at a matching line, diagnostics, sampling and the checkpoint
state.  What does not touch that state is elsewhere: the kernels (:mod:`.kernels` and
the modules it names), boundaries (:mod:`.boundaries`), load weights (:mod:`.sources`)
and settings (:mod:`.spec`).
"""
from __future__ import annotations

import numpy as np
from mpi4py import MPI

from ..halo import BlockExchange, StripExchange
from ..layout import Layout, RegionExtent
from ..loads import Force, PlaneWave
from . import kernels as K
from . import subcycle_kernels as SK
from .boundaries import dashpots, stress_factors, velocity_factors, wall_masks
from .sources import force_weights, plane_wave_nodes
from .spec import GridSpec


def serial_strip(spec: GridSpec, comm=MPI.COMM_SELF):
    """A 1-rank strip over all of ``spec``'s zone columns (for tests and serial runs)."""
    return Layout(comm, [RegionExtent("grid", spec.nx, spec.nz, spec.x0, spec.x1)]).strip("grid")


#: zone columns of a rank whose material the kernels read as stored rows (the most common ones)
MATERIAL_COLUMNS = 8


def material_columns(zidx, table, limit=MATERIAL_COLUMNS):
    """The material rows of the ``limit`` most common zone columns, and each column's entry.

    Parameters
    ----------
    zidx : ndarray (nzc, nz)
        Material index of each zone into ``table``.
    table : ndarray (nmat, 6)
        Constants per material.

    Returns
    -------
    mcols : ndarray (1 + nc, 6, nz)
        ``mcols[e, r, k] = table[zidx[j, k], r]`` for every zone column ``j`` with
        ``zcol[j] = e >= 1``; ``mcols[0]`` is the scratch into which the kernels gather
        the material of the other columns (:func:`.zone_kernels._material`).
    zcol : ndarray (nzc,) of int64
        Entry of each zone column, 0 for a column that is gathered.
    """
    nzc, nz = zidx.shape
    cols, inverse, counts = np.unique(zidx, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    keep = np.argsort(-counts, kind="stable")[:limit]
    mcols = np.zeros((1 + len(keep), 6, nz))
    zcol = np.zeros(nzc, np.int64)
    for e, c in enumerate(keep, start=1):
        mcols[e] = table[cols[c]].T
        zcol[inverse == c] = e
    return mcols, zcol


def _mask_rects(mask, c0, r0):
    """Rectangles ``((c0, c1), (r0, r1))`` that cover the True entries of ``mask``
    (columns, rows) exactly, its entry ``[0, 0]`` at column ``c0`` and row ``r0``: the runs
    of each column, the same runs of neighbouring columns joined (a ring: four)."""
    out, prev, start = [], None, 0
    for i in range(mask.shape[0] + 1):
        runs = None
        if i < mask.shape[0]:
            m = np.concatenate(([False], mask[i], [False]))
            edges = np.flatnonzero(m[1:] != m[:-1])
            runs = tuple(zip(edges[0::2].tolist(), edges[1::2].tolist()))
        if runs != prev:
            if prev:
                out += [((c0 + start, c0 + i), (r0 + a, r0 + b)) for a, b in prev]
            prev, start = runs, i
    return out


class GridSolver:
    """Explicit Lagrangian Wilkins solver (2D plane strain) on a strip of zone columns.

    Parameters
    ----------
    spec : GridSpec
    strip : parmca.layout.StripDecomposition
        Strip over the ``spec.nx`` zone columns; ``strip.comm`` is the 1D communicator.
    forces : sequence of Force
    plane_waves : sequence of PlaneWave

    Attributes
    ----------
    node_position, node_velocity, node_force : ndarray (nnc, nz+1, 2)
        Local node arrays (x, z components in the last axis), ghost columns included
        (``node_position`` and ``node_velocity`` are views of the internal
        (nnc, 4, nz+1) node state, so that each component is contiguous along z);
        use :meth:`local_node_index` or :attr:`owned_node_slice` for the owned part.
        ``node_force`` is complete on the owned nodes after :meth:`compute_forces`
        (:meth:`step` uses a fused kernel and does not store it).  With
        ``spec.precision = "single"`` ``node_velocity`` (and ``zone_state``,
        ``zone_force_tensor``) are float32; ``node_position`` and ``node_force`` stay
        float64 (``node_position`` is then a separate array of the initial mesh).
    single_precision : bool
        True when ``spec.precision == "single"``.
    node_mass : ndarray (nnc, nz+1)
        Lumped mass ``M_L`` (kg/m): a quarter of each adjacent zone's mass, constant.
        With ``spec.mass = "corrected"`` the scheme's mass is the blend ``M_L - alpha
        (M_L - M_C)`` (not diagonal; see :class:`GridSpec`); ``sum node_mass v`` is
        still the momentum.
    corrected_mass : bool
        True when ``spec.mass == "corrected"``.
    owned_node_columns : (int, int)
        Global ``[start, stop)`` of the owned node columns.
    zone_state : ndarray (nzc, nz, 4)
        ``(S_xx, S_zz, S_xz, P)`` (Pa) per local zone column (ghosts included); a
        view, like ``zone_force_tensor`` (nzc, nz, 6), the zone's corner forces
        ``(f0_x, f0_z, f1_x, f1_z, 2Q_x, 2Q_z)`` (see :mod:`.kernels`).  On the
        small-strain path :meth:`step` does not store the corner forces (its node pass
        computes them from the state); ``zone_force_tensor`` is brought up to date by
        :meth:`compute_forces` and :meth:`get_state`.
    """

    def __init__(self, spec: GridSpec, strip, forces=(), plane_waves=()):
        if strip.columns != spec.nx:
            raise ValueError(f"strip has {strip.columns} columns but GridSpec.nx = {spec.nx}")
        self.spec = spec
        self.strip = strip
        self.comm = strip.comm
        self.forces = tuple(forces)
        self.plane_waves = tuple(plane_waves)
        for f in self.forces:
            if not isinstance(f, Force):
                raise TypeError(f"forces must be Force instances, got {type(f).__name__}")
        for p in self.plane_waves:
            if not isinstance(p, PlaneWave):
                raise TypeError(f"plane_waves must be PlaneWave instances, got {type(p).__name__}")
        nx, h = spec.nx, spec.dx
        # rows: all of them on a strip; on a block the owned ones [c, d), with a ghost
        # row below unless the block is on the bottom row of blocks
        self.blocks = hasattr(strip, "row_start")
        if self.blocks:
            if strip.rows != spec.nz:
                raise ValueError(f"blocks have {strip.rows} rows but GridSpec.nz = {spec.nz}")
            c, d = strip.row_start, strip.row_stop
        else:
            c, d = 0, spec.nz
        self.bottom, self.top = c == 0, d == spec.nz
        g0 = c if self.bottom else c - 1
        self._g0 = g0
        #: local zone rows (the kernels' ``nz``): global rows ``g0 .. d - 1``
        nz = d - g0
        self.nz = nz
        self.owned_zone_rows = (c, d)
        self.owned_node_rows = (c, d + (1 if self.top else 0))
        self._r0 = c - g0  # local index of the first owned node and zone row
        rows, nrows = slice(g0, d), slice(g0, d + 1)
        a, b = strip.start, strip.stop
        self.first = a == 0
        self.last = b == nx
        self.n_zones_owned = b - a
        self.n_nodes_owned = b - a + (1 if self.last else 0)
        self.owned_node_columns = (a, a + self.n_nodes_owned)
        self.owned_zone_columns = (a, b)
        nnc = self.n_nodes_owned + 2
        nzc = self.n_zones_owned + 2
        self._gnodes = np.arange(a - 1, a - 1 + nnc)
        gzones = np.arange(a - 1, a - 1 + nzc)

        # nodes: (x, z, vx, vz) rows per column; the public (nnc, nz+1, 2) arrays are views
        # (float32 with precision = "single", which needs the small-strain path: its
        # kernels read no coordinate, and the float64 reference coordinates are kept in
        # _geo for the diagnostics and node_position)
        self.single_precision = spec.precision == "single"
        self._P = np.zeros((nnc, 4, nz + 1), dtype=spec.dtype)
        geo = np.zeros((nnc, 2, nz + 1)) if self.single_precision else self._P
        geo[:, 0, :] = (spec.x0 + self._gnodes * h)[:, None]
        geo[:, 1, :] = (spec.z0 + np.arange(g0, g0 + nz + 1) * h)[None, :]
        if self.single_precision:
            self._P[:, 0:2, :] = geo
        self._geo = geo
        self.node_position = geo[:, 0:2, :].transpose(0, 2, 1)
        self.node_velocity = self._P[:, 2:4, :].transpose(0, 2, 1)
        self.node_force = np.zeros((nnc, nz + 1, 2))

        # zones: material index per zone into a small table (K, G, Y, rho0, c_p)
        gz = np.clip(gzones, 0, nx - 1)
        kb, gm = spec.bulk_modulus[gz][:, rows], spec.shear_modulus[gz][:, rows]
        # hourglass stiffness of the fully (2x2) integrated bilinear square, (lambda + 3 G) / 12
        khg = spec.hourglass_stiffness * (kb + 7.0 / 3.0 * gm) / 12.0
        props = np.stack([kb, gm, spec.yield_stress[gz][:, rows], spec.rho[gz][:, rows], spec.vp[gz][:, rows], khg],
                         axis=-1)
        # a void zone (GridSpec.void) has no stiffness, density or sound speed, so its
        # stress, viscosity and hourglass forces stay exactly zero and its transit time is inf
        void = np.zeros((nzc, nz), dtype=bool)
        if spec.void is not None:
            void = spec.void[gz][:, rows] & ((gzones >= 0) & (gzones < nx))[:, None]
            props[void] = (0.0, 0.0, np.inf, 0.0, 0.0, 0.0)
        self._void = void
        props = props.reshape(-1, 6)
        table, inverse = np.unique(props, axis=0, return_inverse=True)
        # one index type for homogeneous and heterogeneous media alike: every kernel that reads
        # zidx compiles once per type, and uint8 beside uint16 cost the test session's numba
        # warm-up a fifth of its CPU (1 byte per zone more, no measurable step time)
        itype = np.uint16 if len(table) <= 65536 else np.int32
        self._mtab = np.ascontiguousarray(table, dtype=np.float64)
        self._zidx = np.ascontiguousarray(inverse.reshape(nzc, nz).astype(itype))
        # zone columns with a finite yield stress (the others skip the radial return)
        self._zplastic = np.ascontiguousarray(np.isfinite(self._mtab[self._zidx, 2]).any(axis=1).astype(np.uint8))
        # (S_xx, S_zz, S_xz, P) and the corner forces (A, B, C) per zone; public views
        self._Z = np.zeros((nzc, 12, nz), dtype=spec.dtype)
        self.zone_state = self._Z[:, 0:4, :].transpose(0, 2, 1)
        self.zone_force_tensor = self._Z[:, 4:10, :].transpose(0, 2, 1)
        self._v0 = h * h

        # lumped node masses, gathered SW, SE, NW, NE (fixed order)
        zm = np.zeros((nzc, nz + 2))
        real = (gzones >= 0) & (gzones < nx)
        zm[real, 1:-1] = spec.rho[gzones[real]][:, rows] * self._v0
        zm[:, 1:-1][void] = 0.0
        self.node_mass = np.ones((nnc, nz + 1))
        o = slice(1, 1 + self.n_nodes_owned)
        l = np.arange(1, 1 + self.n_nodes_owned)
        self.node_mass[o] = 0.25 * (((zm[l - 1, :-1] + zm[l, :-1]) + zm[l - 1, 1:]) + zm[l, 1:])
        #: nodes inside a hole (GridSpec.void): no zone of theirs has mass. They keep a
        #: unit mass so that the kernels need no test; every force on them is zero
        #: (void zones have no stress, sources on them are refused), so they stay at rest
        self.hole_nodes = np.zeros((nnc, nz + 1), dtype=bool)
        self.hole_nodes[o] = self.node_mass[o] == 0.0
        self.node_mass[self.hole_nodes] = 1.0
        # 1 / m stored: the kernels multiply instead of dividing (the corrected mass's
        # a0 = F / m had this very 1.0 / m, so its bits are unchanged)
        self._invm = 1.0 / self.node_mass

        # boundary tables
        self._colfac, self._rowfac = velocity_factors(spec, self._gnodes)
        self._rowfac = self._rowfac[nrows]
        self._zcolfac, self._zrowfac = stress_factors(spec, gzones)
        self._zrowfac = np.ascontiguousarray(self._zrowfac[rows])
        # dispersion-corrected mass: zone masses padded with zero rows (and zero for the
        # dummy columns beyond the edges), wall masks, a0 = F/m of the columns around
        # the halo (acc) and the sweep's three-column ring buffer, both with a zero row
        # above and below (see kernels.py)
        self.corrected_mass = spec.mass == "corrected"
        self._alpha36 = spec.blend / 36.0
        # (alpha / 36) / m per node, the factor of the correction: the node loops read it
        # instead of dividing (Lagrangian) or multiplying (small strain, by the stored
        # 1 / m) per node and step; the same expression, so the same bits
        if not self.corrected_mass:
            self._amass = np.zeros((1, 1))
        elif spec.kinematics == "small":
            self._amass = self._alpha36 * self._invm
        else:
            self._amass = self._alpha36 / self.node_mass
        # (the lumped step keeps its memory: small dummies instead)
        full = self.corrected_mass
        self._zmass = np.ascontiguousarray(zm) if full else np.zeros((1, 1))
        self._cmask, rmask = wall_masks(spec, self._gnodes)
        self._rmask = np.ascontiguousarray(rmask[nrows].T)
        self._acc = np.zeros((nnc if full else 1, 2, nz + 3))
        self._ring = np.zeros((3, 2, nz + 3))
        self._dleft, self._dright, self._dbot, self._dtop = dashpots(spec, self._gnodes)
        self._dleft, self._dright = self._dleft[nrows], self._dright[nrows]
        # the kernels add these to their first and last local row: zero where that is a ghost row
        if not self.bottom:
            self._dbot = np.zeros_like(self._dbot)
        if not self.top:
            self._dtop = np.zeros_like(self._dtop)
        self._rowfac = np.ascontiguousarray(self._rowfac.T)
        self._dleft = np.ascontiguousarray(self._dleft.T)
        self._dright = np.ascontiguousarray(self._dright.T)
        self._dzero = np.zeros((2, nz + 1))
        self._dzero_edge = np.zeros_like(self._dbot)  # no bottom/top dashpot for a band of inner rows
        self._ecol = np.zeros((2, nz + 1))  # scratch: source forces of one column
        self._colkind = np.zeros(nnc, np.int64)
        if spec.boundaries["left"] == "absorbing":
            self._colkind[self._gnodes == 0] = 1
        if spec.boundaries["right"] == "absorbing":
            self._colkind[self._gnodes == nx] = 2

        self._setup_sources()
        if self.blocks:
            self._halo = BlockExchange(self.comm, strip.left, strip.right, strip.below, strip.above)
            self._ahalo = BlockExchange(self.comm, strip.left, strip.right, strip.below, strip.above)
            # node rows both ways; the zone row below the block from below (the top owned
            # zone row is the one above's ghost row); F/m behind its zero padding row
            self._halo.register(self._P, send_down=1, recv_down=0, send_up=nz - 1, recv_up=nz)
            self._halo.register(self._Z, recv_down=0, send_up=nz - 1)
            self._ahalo.register(self._acc, send_down=2, recv_down=1, send_up=nz, recv_up=nz + 1)
        else:
            self._halo = StripExchange(self.comm, strip.left, strip.right)
            self._ahalo = StripExchange(self.comm, strip.left, strip.right)
        self._c0sq = spec.viscosity_quadratic ** 2
        self._c1 = spec.viscosity_linear
        self._kappa4 = 0.25 * spec.hourglass
        # small-strain path: geometry fixed at the initial mesh of squares, per-material
        # constants (K, 2G, rho0 c0^2 h^2, rho0 c1 c_p h, -(kappa/4) rho0 c_p h, K_hg) so
        # that the stress update has no division and no square root (kernels._zone_column_small)
        self.small_strain = spec.kinematics == "small"
        mt = self._mtab
        self._stab = np.ascontiguousarray(np.stack(
            [mt[:, 0], 2.0 * mt[:, 1], mt[:, 3] * self._c0sq * h * h, mt[:, 3] * self._c1 * mt[:, 4] * h,
             -self._kappa4 * mt[:, 3] * mt[:, 4] * h, mt[:, 5]], axis=-1))
        # the material tables as rows of the most common zone columns (zone_kernels._material)
        self._mcols, self._zcol = material_columns(self._zidx, self._stab if self.small_strain else self._mtab)
        self._ih2 = 0.5 / h
        self._hh = 0.5 * h
        # the fused small-strain step stores no corner forces (Z[:, 4:10]): its node pass
        # computes them from the zone state into these two-column buffers (kernels.sweep_small),
        # one set per sweep of a step; _zf_stale marks Z[:, 4:10] as not up to date
        self._fbufs = [np.zeros((2, 6, nz), dtype=spec.dtype) for _ in range(3)]
        self._zf_stale = False
        self._i0, self._i1 = 1, 1 + self.n_nodes_owned
        # zone columns: all updated ones, and those that need no ghost node
        self._j0 = 1 if self.first else 0
        self._j1 = self.n_zones_owned + 1
        self._jin0 = 1
        self._jin1 = self.n_zones_owned + (1 if self.last else 0)
        # the part advanced with the common step: all of it unless :meth:`subcycle_edge`
        # hands the columns at a matching line to sub-steps
        self._fine = None
        self._ci0, self._ci1 = self._i0, self._i1      # node forces and velocities (columns)
        self._pi0, self._pi1 = self._i0, self._i1      # node positions
        self._zc0, self._zc1 = 0, nzc                  # zone stresses
        self._ck0, self._ck1 = 0, nz + 1               # the same for rows
        self._pk0, self._pk1 = 0, nz + 1
        self._zk0, self._zk1 = 0, nz

    # -- set-up ------------------------------------------------------------------------
    def _setup_sources(self):
        spec, nz = self.spec, self.nz
        lo, hi = self.owned_node_columns
        entries = []  # (source index, global col, row, fx weight, fz weight)
        self._force_nodes = []
        for s, f in enumerate(self.forces):
            cols, row, w = force_weights(spec, f)
            for c, wi in zip(cols, w):
                entries.append((s, int(c), row, wi * f.magnitude * f.direction[0], wi * f.magnitude * f.direction[1]))
        ns = len(self.forces)
        for p, pw in enumerate(self.plane_waves):
            cols, rows, length = plane_wave_nodes(spec, pw)
            axis, sign = pw.traction_axis()
            cx, traction = (1.0 if axis == "x" else 0.0), sign * pw.magnitude
            for c, r, L in zip(cols, rows, length):
                entries.append((ns + p, int(c), int(r), cx * traction * L, (1.0 - cx) * traction * L))
        # total load per source from all entries, in their fixed order: the same on any
        # number of ranks (a side load is spread over the strips)
        self._ext_total = np.zeros((ns + len(self.plane_waves), 2))
        for e in entries:
            self._ext_total[e[0]] += (e[3], e[4])
        rlo, rhi = self.owned_node_rows
        g0 = self._g0
        owned = [e for e in entries if lo <= e[1] < hi and rlo <= e[2] < rhi]
        for e in owned:
            if self.hole_nodes[e[1] - (lo - 1), e[2] - g0]:
                x, z = spec.x0 + e[1] * spec.dx, spec.z0 + e[2] * spec.dx
                raise ValueError(f"source {e[0]} acts on the grid node at (x, z) = ({x:g}, {z:g}) m, which lies "
                                 f"inside a void (an automata zone); move it into the zone or out of it")
        flat = sorted({(e[1] - (lo - 1)) * (nz + 1) + (e[2] - g0) for e in owned})
        pos = {f: n for n, f in enumerate(flat)}
        nsrc = ns + len(self.plane_waves)
        self._ext_idx = np.array(flat, dtype=np.int64)
        self._ext_w = np.zeros((nsrc, len(flat), 2))
        for s, c, r, wx, wz in owned:
            n = pos[(c - (lo - 1)) * (nz + 1) + (r - g0)]
            self._ext_w[s, n, 0] += wx
            self._ext_w[s, n, 1] += wz
        self._ext_f = np.zeros((len(flat), 2))
        self._amps = np.zeros(nsrc)
        self._stfs = [f.stf for f in self.forces] + [p.stf for p in self.plane_waves]

    def _source_forces(self, t):
        for s, stf in enumerate(self._stfs):
            self._amps[s] = stf(t)
        if len(self._ext_idx):
            K.sum_sources(self._amps, self._ext_w, self._ext_f)

    # -- indices -----------------------------------------------------------------------
    @property
    def owned_node_slice(self) -> slice:
        """Slice of the local node arrays' leading axis holding the owned node columns."""
        return slice(self._i0, self._i1)

    @property
    def owned_zone_slice(self) -> slice:
        """Slice of the local zone arrays' leading axis holding the owned zone columns."""
        return slice(1, 1 + self.n_zones_owned)

    @property
    def owned_node_row_slice(self) -> slice:
        """Slice of the local node rows (``node_position[:, here]``) holding the owned ones
        (all rows on a strip)."""
        return slice(self._r0, self._r0 + self.owned_node_rows[1] - self.owned_node_rows[0])

    @property
    def owned_zone_row_slice(self) -> slice:
        """Slice of the local zone rows (``zone_state[:, here]``) holding the owned ones."""
        return slice(self._r0, self.nz)

    @property
    def local_first_row(self) -> int:
        """Local index (the arrays' row axis) of the first owned node and zone row."""
        return self._r0

    def local_node_index(self, global_i: int) -> int:
        """Local leading-axis index of global node column ``global_i`` (ghosts allowed)."""
        li = int(global_i) - (self.strip.start - 1)
        if not 0 <= li < self.node_position.shape[0]:
            raise IndexError(f"node column {global_i} is not held by this rank "
                             f"(holds {self.strip.start - 1}..{self.strip.start - 2 + self.node_position.shape[0]})")
        return li

    def local_node_row_index(self, global_k: int) -> int:
        """Local index (``node_position[:, here]``) of global node row ``global_k`` (ghosts
        allowed; the row itself on a strip)."""
        lk = int(global_k) - self._g0
        if not 0 <= lk <= self.nz:
            raise IndexError(f"node row {global_k} is not held by this rank (holds {self._g0}..{self._g0 + self.nz})")
        return lk

    # -- time step ---------------------------------------------------------------------
    def stable_dt(self, courant: float = 0.5) -> float:
        """Courant time step ``dt = courant * min over zones of (l / c_p)`` (collective).

        ``l = sqrt(2) A / max(diagonal)`` is the zone size (``dx`` for a square zone)
        on the current geometry, ``c_p`` the zone's P speed; the minimum is taken over
        all ranks.  On square zones the lumped scheme's fastest mode is the 1D two-zone
        mode (``omega = 2 c_p / dx``), so it is stable up to ``courant = 1``; checked
        with a random field, absorbing/fixed/free sides and hourglass 0 to 0.5: stable
        at 0.98, unstable at 1.05.  The corrected mass raises that mode's frequency and
        lowers the limit to ``1 / sqrt(1 + 2 alpha / 3)``; the explicit hourglass
        viscosity needs ``4 hourglass courant (1 + 8 alpha / 9) < 2``
        (:attr:`GridSpec.courant_limit` is the smaller of the two).  0.5 (the
        default) leaves margin for distorted zones.

        Raises
        ------
        ValueError
            If ``courant`` exceeds :attr:`GridSpec.courant_limit`.
        """
        limit = self.spec.courant_limit
        if courant > limit * (1.0 + 1e-12):
            raise ValueError(f"courant = {courant:g} exceeds the stability limit {limit:.4g} of this grid "
                             f"(mass = {self.spec.mass!r}, blend {self.spec.blend:g}, hourglass {self.spec.hourglass:g})")
        t = K.min_transit_time(self._geo, self._zidx, self._mtab, 1, 1 + self.n_zones_owned, self.nz)
        return courant * self.comm.allreduce(t, op=MPI.MIN)

    def compute_forces(self, t: float) -> None:
        """Nodal forces at time ``t`` into :attr:`node_force` (owned nodes).

        Sum, per node in a fixed order, of the Wilkins contour-integral forces of the
        adjacent zones' total stress ``S - (P + q) I``, their hourglass forces and the
        sources ``magnitude * stf(t)``.  The Lysmer dashpots of absorbing edges are not
        in ``node_force``: they act in :meth:`advance_velocity`, centred in time
        (``-c (v^{n-1/2} + v^{n+1/2}) / 2``), which is both more accurate and
        unconditionally stable than ``-c v^{n-1/2}``.  Purely local: no communication.
        """
        self._source_forces(t)
        self._refresh_corner_forces()
        K.node_forces(self._Z, self.node_force, self._ci0, self._ci1, self.nz, self._ext_idx, self._ext_f, self._ecol)
        f = self._fine
        if f is not None:
            # the boundary takes the fine zones' force for the first sub-step only; the
            # later sub-steps' impulses follow in fine_advance_velocity
            fb = self._boundary_side_forces()
            if f["rects"]:
                SK.subtract_boundary(self.node_force, f["bi"], f["bk"], 1.0 - 1.0 / f["substeps"], fb)
            else:
                self.node_force[slice(*f["bcols"]), slice(*f["brows"])] -= (1.0 - 1.0 / f["substeps"]) * fb
            self._fine_k = 0

    def _refresh_corner_forces(self) -> None:
        """Recompute ``Z[:, 4:10]`` of the updated zone columns after fused small-strain
        steps, which do not store them (the same values: from the state and the
        velocities it was updated with)."""
        if self._zf_stale:
            K.small_corner_forces_columns(self._P, self._Z, self._zidx, self._stab, self._mcols, self._zcol, self._j0,
                                          self._j1, self.nz, self._ih2, self._hh)
            self._zf_stale = False

    def advance_velocity(self, dt: float) -> None:
        """Velocity update of the owned nodes with the absorbing dashpots, strips and walls.

        ``v_new = ((v (m - c dt/2) + dt F) / (m + c dt/2)) * g``: ``c`` the Lysmer
        dashpot of an absorbing edge node (0 elsewhere), centred in time so that it is
        unconditionally stable; ``g`` the Cerjan strip factor times the wall mask.
        With the corrected mass ``F`` becomes ``m a``, ``a = a0 + alpha M_L^-1 (M_L -
        M_C) a0`` with ``a0 = F / m`` (see :mod:`.kernels`); ``a0`` of the edge
        columns is exchanged with the neighbours first (collective over the strip).
        """
        if self.corrected_mass:  # never sub-stepped (subcycle_edge refuses it)
            K.accel_from_force(self.node_force, self._invm, self._i0, self._i1, self.nz, self._cmask,
                               self._rmask, self._acc)
            self._ahalo.exchange((self._acc,), 1)
            self._corrected_update(dt, self._i0, self._i1, False)
            return
        # the kernel writes the velocities only: the fine nodes' are kept
        v = self._P[:, 2:4]
        kept = self._keep_fine(v, "nodes") if self._fine is not None and self._fine["rects"] else None
        self._velocity_rows(dt, self._ci0, self._ci1, self._ck0, self._ck1, self._colfac, self._rowfac)
        if kept is not None:
            self._restore_fine(v, "nodes", kept)

    def _velocity_rows(self, dt, i0, i1, k0, k1, colfac, rowfac):
        """:func:`.kernels.advance_velocity` on node rows ``k0 <= k < k1``: a band of rows
        goes in as views that start at its first row (the full column keeps the
        contiguous arrays the loops vectorise on), with the bottom and top dashpots only
        where the band holds the edge row."""
        head, tail = self._velocity_args(i0, i1, k0, k1, colfac, rowfac)
        K.advance_velocity(*head, dt, *tail)

    def _velocity_args(self, i0, i1, k0, k1, colfac, rowfac):
        """The arguments of :meth:`_velocity_rows`' kernel before and after ``dt``."""
        nk = self.nz + 1
        if (k0, k1) == (0, nk):
            return ((self._P, self.node_force, self.node_mass, self._invm, i0, i1, self.nz),
                    (colfac, rowfac, self._colkind, self._dleft, self._dright, self._dzero, self._dbot, self._dtop,
                     self.small_strain))
        none = self._dzero_edge
        return ((self._P[:, :, k0:k1], self.node_force[:, k0:k1], self.node_mass[:, k0:k1], self._invm[:, k0:k1], i0,
                 i1, k1 - k0 - 1),
                (colfac, rowfac[:, k0:k1], self._colkind, self._dleft[:, k0:k1], self._dright[:, k0:k1],
                 self._dzero[:, k0:k1], self._dbot if k0 == 0 else none, self._dtop if k1 == nk else none,
                 self.small_strain))

    def _corrected_update(self, dt, i0, i1, move):
        if i1 > i0:
            K.corrected_update(self._P, self.node_mass, self._zmass, i0, i1, self.nz, dt, self._amass,
                               self._acc, self._colkind, self._dleft, self._dright, self._dzero, self._dbot,
                               self._dtop, self._colfac, self._rowfac, self.small_strain, move)

    def _accel_small(self, a, b):
        if b > a:
            K.accel_columns_small(self._P, self._Z, self._zidx, self._stab, self._mcols, self._zcol, self._ih2,
                                  self._hh, self._fbufs[0], self._invm, a, b, self.nz, self._ext_idx, self._ext_f,
                                  self._ecol, self._cmask, self._rmask, self._acc, self._j0, self._j1)

    def _accel(self, a, b):
        if b > a:
            K.accel_columns(self._Z, self._invm, a, b, self.nz, self._ext_idx, self._ext_f, self._ecol,
                            self._cmask, self._rmask, self._acc)

    def advance_position(self, dt: float) -> None:
        """``x += dt v`` on owned nodes (nothing on the small-strain path: the geometry
        stays the initial mesh, :attr:`node_position` the reference positions)."""
        f = self._fine
        if f is not None and f["rects"] and not self.small_strain:
            # the fine nodes and the boundary move at the sub-steps: keep their positions
            kept = self._keep_fine(self._P[:, 0:2], "nodes")
            SK.gather_boundary(self._P, f["bi"], f["bk"], 0, f["bkeep"])
            self._position_rows(dt, self._pi0, self._pi1, self._pk0, self._pk1)
            self._restore_fine(self._P[:, 0:2], "nodes", kept)
            SK.scatter_boundary(self._P, f["bi"], f["bk"], 0, f["bkeep"], 1)
            return
        self._position_rows(dt, self._pi0, self._pi1, self._pk0, self._pk1)

    def _position_rows(self, dt, i0, i1, k0, k1):
        if self.small_strain:
            return
        P = self._P if (k0, k1) == (0, self.nz + 1) else self._P[:, :, k0:k1]
        K.advance_position(P, i0, i1, k1 - k0 - 1, dt)

    def update_internal(self, dt: float) -> None:
        """Zone stress update from the new velocities, with the halo exchange.

        Posts the exchange of the owned edge node columns (positions and velocities),
        updates the zones that need no ghost node while they travel, then the two edge
        zone columns.  Afterwards everything :meth:`compute_forces` needs is in place.

        With sub-steps at a matching line the coarse zones see the boundary column
        (row) move by its mean sub-step velocity, ``(x^{n+1} - x^n) / dt``: the strain
        increment of its actual path.
        """
        f = self._fine
        kept = None
        if f is not None and f["rects"]:
            # rectangles inside the grid: the coarse pass runs over all zones, and the fine
            # ones, already at t_{n+1}, are put back
            last = f["bkeep"]
            SK.gather_boundary(self._P, f["bi"], f["bk"], 2, last)
            SK.scatter_boundary(self._P, f["bi"], f["bk"], 2, f["bvsum"], f["substeps"])
            kept = self._keep_fine(self._Z, "zones")
        elif f is not None:
            vb = self._boundary_velocity()
            last = vb.copy()
            vb[...] = f["bvsum"] / f["substeps"]
        if self.blocks:
            self._block_zones(dt)
        else:
            self._halo.start((self._P,), 1)
            self._zones(dt, self._jin0, self._jin1)
            self._halo.finish()
            self._edge_zones(dt)
        if kept is not None:
            self._restore_fine(self._Z, "zones", kept)
            SK.scatter_boundary(self._P, f["bi"], f["bk"], 2, last, 1)
            f["bvsum"][...] = 0.0
        elif f is not None:
            vb[...] = last
            f["bvsum"][...] = 0.0

    def _block_zones(self, dt):
        """:meth:`update_internal` on a block: the zones that need no ghost node while the
        rows travel, then the zone rows next to the blocks below and above and the edge
        zone columns (all rows, the corner zones included)."""
        nz = self.nz
        # the coarse zones only: with sub-steps at a matching line the fine zone columns
        # (rows) are left out, as :meth:`_zones` does on strips
        lo, hi = self._zk0, self._zk1
        k0 = max(0 if self.bottom else 1, lo)
        k1 = min(nz if self.top else nz - 1, hi)
        j0, j1 = max(self._jin0, self._zc0), min(self._jin1, self._zc1)
        self._halo.start((self._P,), 1)
        if j1 > j0 and k1 > k0:
            self._zone_rows(dt, j0, j1, k0, k1, self._zcolfac, self._zrowfac)
        self._halo.finish()
        if j1 > j0:
            if k0 > lo:
                self._zone_rows(dt, j0, j1, lo, k0, self._zcolfac, self._zrowfac)
            if k1 < hi:
                self._zone_rows(dt, j0, j1, k1, hi, self._zcolfac, self._zrowfac)
        self._edge_zones(dt)

    def _zones(self, dt, j0, j1, forces=True):
        j0, j1 = max(j0, self._zc0), min(j1, self._zc1)
        if j1 > j0:
            self._zone_rows(dt, j0, j1, self._zk0, self._zk1, self._zcolfac, self._zrowfac, forces)

    def _zone_rows(self, dt, j0, j1, k0, k1, zcolfac, zrowfac, forces=True):
        """:func:`.kernels.zone_pass` on zone rows ``k0 <= k < k1`` (views from the first);
        ``forces``: store the corner forces on the small-strain path (the phases need
        them, the fused step does not)."""
        head, tail = self._zone_args(j0, j1, k0, k1, zcolfac, zrowfac, forces)
        K.zone_pass(*head, dt, *tail)

    def _zone_args(self, j0, j1, k0, k1, zcolfac, zrowfac, forces=True):
        """The arguments of :meth:`_zone_rows`' kernel before and after ``dt``."""
        tail = (self._v0, self._c0sq, self._c1, self._kappa4, self._ih2, self._hh, self.small_strain, zcolfac)
        if (k0, k1) == (0, self.nz):
            return ((self._P, self._Z, self._zidx, self._mtab, self._stab, self._mcols, self._zcol, j0, j1, self.nz),
                    tail + (zrowfac, self._zplastic, forces))
        return ((self._P[:, :, k0:k1 + 1], self._Z[:, :, k0:k1], self._zidx[:, k0:k1], self._mtab, self._stab,
                 self._mcols[:, :, k0:k1], self._zcol, j0, j1, k1 - k0),
                tail + (zrowfac[k0:k1], self._zplastic, forces))

    def _edge_zones(self, dt, forces=True):
        """The zone columns next to a neighbour's strip (they need the ghost node columns)."""
        self._zones(dt, self._j0, min(self._jin0, self._j1), forces)
        self._zones(dt, max(self._jin1, self._j0), self._j1, forces)

    def _sweep(self, dt, a, b, zlo, zhi):
        if b > a:
            K.sweep(self._P, self._Z, self.node_mass, self._invm, self._zidx, self._mtab, self._stab, self._mcols,
                    self._zcol, a, b, zlo, zhi, self.nz, dt, self._colkind, self._dleft, self._dright, self._dzero,
                    self._dbot, self._dtop, self._ext_idx, self._ext_f, self._colfac, self._rowfac, self._ecol,
                    self._v0, self._c0sq, self._c1, self._kappa4, self._ih2, self._hh, self.small_strain, self._zcolfac,
                    self._zrowfac, self._zplastic)

    def step(self, dt: float, t: float) -> None:
        """One full step from ``t`` to ``t + dt`` (bit-for-bit the four phases in order).

        One fused sweep over the columns (node column ``i``: forces, velocity, position;
        then zone column ``i - 1``), so each column passes through the cache once;
        :attr:`node_force` is not updated.  The two owned edge node columns go first
        and travel to the neighbours while the sweep runs; the edge zone columns,
        which need the neighbours' columns, come last.
        """
        if self._fine is not None:
            raise RuntimeError("step() advances everything with one step; with sub-steps at a matching line "
                               "use the phase methods (parmca.stepper)")
        if self.blocks and self.corrected_mass:
            # the corrected sweep computes F/m of the ghost node rows itself, from one
            # side only; the phases (the same bits) take it from the neighbours
            self.compute_forces(t)
            self.advance_velocity(dt)
            self.advance_position(dt)
            self.update_internal(dt)
            return
        if self.blocks:
            self._step_block(dt, t)
            return
        if self.corrected_mass:
            self._step_corrected(dt, t)
            return
        if self.small_strain:
            self._step_small(dt, t)
            return
        self._source_forces(t)
        i0, i1 = self._i0, self._i1
        zlo, zhi = self._jin0, self._jin1
        none = (0, 0)
        # the owned edge node columns (no zone update yet: their zones' corner forces
        # are still needed by the columns next to them)
        self._sweep(dt, i0, i0 + 1, *none)
        if i1 - 1 > i0:
            self._sweep(dt, i1 - 1, i1, *none)
        self._halo.start((self._P,), 1)
        # interior node columns, each followed by the zone column behind it
        self._sweep(dt, i0 + 1, i1 - 1, zlo, zhi)
        # interior zone columns not yet done: those whose right node column is i1 - 1
        self._zones(dt, max(zlo, i1 - 2), zhi)
        self._halo.finish()
        self._edge_zones(dt)

    def _step_block(self, dt: float, t: float) -> None:
        """:meth:`step` on a block, lumped mass: one fused sweep over all owned node
        columns, then the exchange (rows, then columns), then the zone rows next to the
        ghost node rows and the edge zone columns.

        The sweep also updates those zone rows, from ghost node rows that have not
        arrived yet; their state at ``t`` (stress, corner forces, hourglass) is kept
        before the sweep and put back after it, and they are updated again from the
        received rows: the same bits as the phases, with one pass through memory.
        """
        self._source_forces(t)
        nz = self.nz
        low, high = not self.bottom, not self.top
        zlo, zhi = self._jin0, self._jin1
        kept_low = self._Z[zlo:zhi, :, 0].copy() if low else None
        kept_high = self._Z[zlo:zhi, :, nz - 1].copy() if high else None
        self._sweep(dt, self._i0, self._i1, zlo, zhi)
        self._halo.exchange((self._P,), 1)
        if zhi > zlo:
            if low:
                self._Z[zlo:zhi, :, 0] = kept_low
                self._zone_rows(dt, zlo, zhi, 0, 1, self._zcolfac, self._zrowfac)
            if high:
                self._Z[zlo:zhi, :, nz - 1] = kept_high
                self._zone_rows(dt, zlo, zhi, nz - 1, nz, self._zcolfac, self._zrowfac)
        self._edge_zones(dt)

    def _sweep_small(self, dt, a, b, zlo, zhi, bufs, w0=0, west=False, elast=None):
        if b > a:
            K.sweep_small(self._P, self._Z, self.node_mass, self._invm, self._zidx, self._stab, self._mcols, self._zcol,
                          a, b, zlo, zhi, self.nz, dt, self._colkind, self._dleft, self._dright, self._dzero,
                          self._dbot, self._dtop, self._ext_idx, self._ext_f, self._colfac, self._rowfac, self._ecol,
                          self._ih2, self._hh, self._zcolfac, self._zrowfac, bufs, w0, west,
                          bufs[0] if elast is None else elast, elast is not None, self._j0, self._j1)

    def _step_small(self, dt: float, t: float) -> None:
        """:meth:`step` on the small-strain path with the lumped mass (bit-for-bit the
        phases in order), without storing the corner forces.

        The node pass of a column needs the corner forces of its two zone columns at
        ``t_n``, computed from their state and the velocities of the columns around
        them at n-1/2 (:func:`.kernels.sweep_small`).  The edge node columns move
        first, so the forces of the zone columns between them and the interior are
        kept from their sweep: the east one of the first column for the first interior
        column, the west one of the last column for the last interior column.
        """
        self._source_forces(t)
        i0, i1 = self._i0, self._i1
        zlo, zhi = self._jin0, self._jin1
        first, last, _ = self._fbufs
        self._sweep_small(dt, i0, i0 + 1, 0, 0, first)
        if i1 - 1 > i0:
            self._sweep_small(dt, i1 - 1, i1, 0, 0, last)
        self._halo.start((self._P,), 1)
        if i1 - 1 > i0 + 1:
            # first[1]: zone column i0 (east of node column i0); last[0]: zone column
            # i1 - 2 (west of node column i1 - 1)
            self._sweep_small(dt, i0 + 1, i1 - 1, zlo, zhi, first, 1, True, last[0])
        self._zones(dt, max(zlo, i1 - 2), zhi, False)
        self._halo.finish()
        self._edge_zones(dt, False)
        self._zf_stale = True

    def _step_corrected(self, dt: float, t: float) -> None:
        """:meth:`step` with the corrected mass (bit-for-bit its phases in order).

        Node column ``i`` needs ``a0`` of columns ``i - 1 .. i + 1``, so ``a0`` of the
        two owned edge columns and of their inner neighbours is computed first (from
        zone stresses not yet updated) and the edge values are exchanged: one more
        small message each way per step, before the edge node columns move and travel
        as in the lumped step.  The interior sweep carries ``a0`` in a three-column
        ring buffer, so it still passes through memory once.
        """
        self._source_forces(t)
        i0, i1 = self._i0, self._i1
        zlo, zhi = self._jin0, self._jin1
        lo_end = min(i0 + 2, i1)
        cut = max(i1 - 2, lo_end)
        small = self.small_strain
        if small:
            self._accel_small(i0, lo_end)
            self._accel_small(cut, i1)
        else:
            self._accel(i0, lo_end)
            self._accel(cut, i1)
        self._ahalo.exchange((self._acc,), 1)
        move = not self.small_strain
        self._corrected_update(dt, i0, i0 + 1, move)
        if i1 - 1 > i0:
            self._corrected_update(dt, i1 - 1, i1, move)
        self._halo.start((self._P,), 1)
        if i1 - 1 > i0 + 1 and small:
            K.sweep_corrected_small(self._P, self._Z, self.node_mass, self._invm, self._zmass, self._zidx, self._stab,
                                    self._mcols, self._zcol, i0 + 1, i1 - 1, cut, zlo, zhi, self.nz, dt, self._amass,
                                    self._ring, self._acc, self._colkind, self._dleft, self._dright, self._dzero,
                                    self._dbot, self._dtop, self._ext_idx, self._ext_f, self._colfac, self._rowfac,
                                    self._cmask, self._rmask, self._ecol, self._ih2, self._hh, self._zcolfac,
                                    self._zrowfac, self._fbufs[2], self._j0, self._j1)
        elif i1 - 1 > i0 + 1:
            K.sweep_corrected(self._P, self._Z, self.node_mass, self._invm, self._zmass, self._zidx, self._mtab, self._stab,
                              self._mcols, self._zcol, i0 + 1, i1 - 1, cut, zlo, zhi, self.nz, dt, self._amass,
                              self._ring, self._acc, self._colkind, self._dleft, self._dright, self._dzero, self._dbot,
                              self._dtop, self._ext_idx, self._ext_f, self._colfac, self._rowfac, self._cmask,
                              self._rmask, self._ecol, self._v0, self._c0sq, self._c1, self._kappa4, self._ih2,
                              self._hh, self.small_strain, self._zcolfac, self._zrowfac, self._zplastic)
        self._zones(dt, max(zlo, i1 - 2), zhi, not small)
        self._halo.finish()
        self._edge_zones(dt, not small)
        self._zf_stale = small

    # -- sub-steps at a matching line ---------------------------------------------------
    def _check_substeps(self, substeps: int) -> None:
        if self.corrected_mass:
            # the corrected mass ties each node's acceleration to its neighbours', across
            # the coarse/fine boundary, which the nodal partition cannot split
            raise ValueError("sub-steps at a matching line need the lumped mass (GridSpec.mass = 'lumped')")
        if substeps < 2:
            raise ValueError(f"substeps must be >= 2, got {substeps}")
        if self._fine is not None:
            raise RuntimeError("sub-steps were already set up on this solver")

    def subcycle_edge(self, side: str, substeps: int) -> None:
        """Hand the grid's edge at a matching line to ``substeps`` sub-steps per step.

        The two node columns (``side`` left or right: a vertical line) or node rows (top
        or bottom: a horizontal line) next to the line carry the contacts with the
        automata, which are stiff and light; they are integrated with the automata's
        sub-step ``h = dt / substeps`` (Belytschko, Yen & Mullen 1979, mixed-time nodal
        partition), together with the two zone columns (rows) that touch them, so that
        every force on a fine node is current.  The rest of the grid keeps the step
        ``dt``.  The first coarse node column (row), the ``boundary``, is the only link,
        and it takes every zone's impulse when that zone acts, as in an asynchronous
        variational integrator (Lew, Marsden, Ortiz & West 2003): the coarse zones'
        ``dt F(t_n)`` and the fine zones' ``h F(t_n)`` at the whole step, then the fine
        zones' ``h F(t_n + k h)`` at each later sub-step ``k``.  It moves by ``h v`` in
        every sub-step, so the fine zones see its current geometry, and the coarse zones
        see it move by its mean velocity ``(x^{n+1} - x^n) / dt``.  Every zone's
        impulses on its corners cancel, so total momentum is conserved to round-off;
        a boundary velocity held constant over the sub-steps, with the fine zones'
        force read only at ``t_n`` (Belytschko, Yen & Mullen 1979), left an ``O(dt)``
        momentum error instead.

        After :meth:`compute_forces`, :meth:`advance_velocity` and
        :meth:`advance_position` (which now leave out the fine nodes and the boundary's
        position), call per sub-step :meth:`fine_compute_forces`,
        :meth:`fine_advance_velocity`, :meth:`fine_advance_position` and
        :meth:`fine_update_internal`, then :meth:`update_internal` for the coarse zones.
        A column strip lies on one rank (ranks whose strip does not reach ``side`` keep
        only the coarse part); a row band crosses every rank, which then trade their
        edge columns at every sub-step (collective over the strip).  On blocks the
        column band lies in the block column at the line, whose blocks also trade the
        band's ghost node rows at every sub-step, and the row band in the row of blocks
        at the line, which trade their edge columns; the other blocks keep only the
        coarse part.

        Parameters
        ----------
        side : {'left', 'right', 'top', 'bottom'}
            The grid's side on the matching line.
        substeps : int
            Sub-steps per step (>= 2; 1 needs no split).
        """
        if side not in ("left", "right", "top", "bottom"):
            raise ValueError(f"side must be 'left', 'right', 'top' or 'bottom', got {side!r}")
        self._check_substeps(substeps)
        nz = self.nz
        cols, rows = (self._i0, self._i1), (0, nz + 1)       # fine nodes
        zcols, zrows = (0, 0), (0, nz)                        # fine zones
        if side in ("left", "right"):
            if not (self.last if side == "right" else self.first):
                return
            if self.n_zones_owned < 4:
                raise ValueError(f"the strip at the matching line holds {self.n_zones_owned} zone columns; "
                                 f"sub-steps need at least 4")
            nzo = self.n_zones_owned
            if side == "right":
                cols, zcols, pcols = (self._i1 - 2, self._i1), (nzo - 1, nzo + 1), (self._i1 - 3, self._i1)
                self._ci1, self._pi1, self._zc1 = self._i1 - 2, self._i1 - 3, nzo - 1
            else:
                cols, zcols, pcols = (self._i0, self._i0 + 2), (1, 3), (self._i0, self._i0 + 3)
                self._ci0, self._pi0, self._zc0 = self._i0 + 2, self._i0 + 3, 3
            prows = rows
        else:
            if not (self.top if side == "top" else self.bottom):
                return  # a block away from the line: coarse only
            if nz < 4:
                raise ValueError(f"the grid has {nz} zone rows; sub-steps at a horizontal line need at least 4")
            zcols, pcols = (self._j0, self._j1), cols
            if side == "top":
                rows, zrows, prows = (nz - 1, nz + 1), (nz - 2, nz), (nz - 2, nz + 1)
                self._ck1, self._pk1, self._zk1 = nz - 1, nz - 2, nz - 2
            else:
                rows, zrows, prows = (0, 2), (0, 2), (0, 3)
                self._ck0, self._pk0, self._zk0 = 2, 3, 2
        # Cerjan factors act once per update: the m sub-steps together damp as one step
        root = 1.0 / substeps
        self._fine = dict(cols=cols, rows=rows, pcols=pcols, prows=prows, zcols=zcols, zrows=zrows,
                          band=side in ("top", "bottom"), substeps=substeps, rects=False, node_rects=[(cols, rows)],
                          colfac=np.ascontiguousarray(self._colfac ** root),
                          rowfac=np.ascontiguousarray(self._rowfac ** root),
                          zcolfac=np.ascontiguousarray(self._zcolfac ** root),
                          zrowfac=np.ascontiguousarray(self._zrowfac ** root))
        self._fine.update(self._boundary_tables(side))
        # on blocks: a column band (vertical line) crosses the blocks above and below,
        # which trade the ghost node rows of its node columns (boundary included) at every
        # sub-step; a row band (horizontal line) lies in one row of blocks, which trade
        # their edge columns with the left and right neighbours only
        self._fine["rowx"] = None
        if self.blocks and side in ("left", "right"):
            pc0, pc1 = pcols
            view = self._P[pc0 - 1:pc1 + 1]  # one column each side of the band: BlockExchange sends a[1:-1]
            rowx = BlockExchange(self.comm, MPI.PROC_NULL, MPI.PROC_NULL, self.strip.below, self.strip.above)
            rowx.register(view, send_down=1, recv_down=0, send_up=nz - 1, recv_up=nz)
            self._fine.update(rowx=rowx, rowview=view)
        self._fine["colx"] = StripExchange(self.comm, self.strip.left, self.strip.right) if self.blocks else self._halo
        self._fine_k = 0

    def subcycle_rectangles(self, rects, substeps: int, inner=None) -> None:
        """Hand rectangles of grid nodes to ``substeps`` sub-steps per step: what
        :meth:`subcycle_edge` does at a matching line, around the edges of automata zones
        (:mod:`parmca.coupling.zone`).

        The same mixed-time nodal partition as :meth:`subcycle_edge`, with the fine nodes
        a set of rectangles rather than a band along a side: the fine nodes are those of
        ``rects``, the fine zones every zone touching one, and the boundary every other node
        of a fine zone (a ring two nodes out); it takes each fine zone's impulse at that
        zone's sub-steps and each coarse zone's at the whole step, and the coarse zones see
        it move by its mean velocity, exactly as the band's boundary column does, so total
        momentum stays exact. Rectangles whose fine zones would touch or overlap are merged
        into their bounding box (a node sub-stepped that need not be costs time, nothing
        else).

        The coarse phases run over the whole grid, the fine nodes' and zones' state kept
        and put back around them (their share of the work is small: a zone's ring), and
        every grid rank trades its halo at every sub-step (collective over the grid's
        ranks, whether or not a rank holds a fine node), so that a rectangle may cross the
        strips and blocks of any layout; the fine work of a node or zone is the same on any
        number of ranks.  A hole's inner nodes (all their zones void) and the void zones
        between them are at rest whichever step moves them (every force on them is exactly
        zero), so the fine phases and the kept state leave them to the coarse phases: on a
        zone's rectangle the fine work is a ring two nodes (three zones) wide, as four
        rectangles whose kernel arguments are built here once; the boundary's bookkeeping
        is in :mod:`.subcycle_kernels`.

        Parameters
        ----------
        rects : sequence of (i0, i1, k0, k1)
            Global node columns ``i0 <= i < i1`` and rows ``k0 <= k < k1`` (from the
            bottom) to sub-step.
        substeps : int
            Sub-steps per step (>= 2).
        inner : sequence of (i0, i1, k0, k1) or None
            Node rectangles left out of the fine nodes (one per rectangle of ``rects``,
            inside it, or ``None`` for none): the rings around grid zones inside automata
            (:func:`parmca.coupling.zone.substep_rectangles`). The fine nodes are then
            ``rects`` less ``inner``, the fine zones every zone touching one and the
            boundary every other node of a fine zone (the ring inside too); no rectangles
            are merged (a node of fine zones that is no fine node is a boundary node,
            whatever rectangle it lies in).
        """
        self._check_substeps(substeps)
        if inner is not None:
            return self._subcycle_masked(rects, inner, substeps)
        nxg, nzg = self.spec.nx, self.spec.nz
        boxes = [list(b) for b in self._node_boxes(rects)]
        # merge the rectangles whose fine zones ([i0 - 1, i1) x [k0 - 1, k1)) meet: each
        # zone is then sub-stepped once, and no boundary node is another's fine node
        merged = True
        while merged:
            merged = False
            for a in range(len(boxes)):
                for b in range(a + 1, len(boxes)):
                    p, q = boxes[a], boxes[b]
                    if p[0] - 1 < q[1] and q[0] - 1 < p[1] and p[2] - 1 < q[3] and q[2] - 1 < p[3]:
                        boxes[a] = [min(p[0], q[0]), max(p[1], q[1]), min(p[2], q[2]), max(p[3], q[3])]
                        del boxes[b]
                        merged = True
                        break
                if merged:
                    break
        boxes.sort()
        fine_nodes = np.zeros((nxg + 1, nzg + 1), bool)
        fine_zones = np.zeros((nxg, nzg), bool)
        coff, roff = self.strip.start - 1, self._g0  # global = local + offset
        (lo, hi), (rlo, rhi) = self.owned_node_columns, self.owned_node_rows
        node_rects, zone_rects = [], []
        for i0, i1, k0, k1 in boxes:
            fine_nodes[i0:i1, k0:k1] = True
            zi0, zi1, zk0, zk1 = max(i0 - 1, 0), min(i1, nxg), max(k0 - 1, 0), min(k1, nzg)
            fine_zones[zi0:zi1, zk0:zk1] = True
            a, b, c, e = max(i0, lo), min(i1, hi), max(k0, rlo), min(k1, rhi)
            if b > a and e > c:  # this rank's owned nodes of it
                node_rects.append(((a - coff, b - coff), (c - roff, e - roff)))
            a, b = max(zi0, self._j0 + coff), min(zi1, self._j1 + coff)
            c, e = max(zk0, roff), min(zk1, roff + self.nz)
            if b > a and e > c:  # the zones this rank updates (its ghost zones included)
                zone_rects.append(((a - coff, b - coff), (c - roff, e - roff)))
        self._subcycle_setup(substeps, boxes, fine_nodes, fine_zones, node_rects, zone_rects)

    def _node_boxes(self, rects):
        """``rects`` (global node rectangles) clipped to the grid's nodes; an empty one is an error."""
        nxg, nzg = self.spec.nx, self.spec.nz
        boxes = []
        for i0, i1, k0, k1 in rects:
            i0, i1, k0, k1 = max(int(i0), 0), min(int(i1), nxg + 1), max(int(k0), 0), min(int(k1), nzg + 1)
            if i1 <= i0 or k1 <= k0:
                raise ValueError(f"empty node rectangle {(i0, i1, k0, k1)}")
            boxes.append((i0, i1, k0, k1))
        return boxes

    def _subcycle_masked(self, rects, inner, substeps: int) -> None:
        """:meth:`subcycle_rectangles` with ``inner`` given: the fine nodes as a mask
        (``rects`` less ``inner``), this rank's node and zone rectangles cut from it."""
        nxg, nzg = self.spec.nx, self.spec.nz
        if len(inner) != len(rects):
            raise ValueError(f"inner has {len(inner)} rectangles, rects {len(rects)}")
        fine_nodes = np.zeros((nxg + 1, nzg + 1), bool)
        boxes = self._node_boxes(rects)
        for i0, i1, k0, k1 in boxes:
            fine_nodes[i0:i1, k0:k1] = True
        for box in inner:
            if box is not None:
                a, b, c, e = (int(v) for v in box)
                fine_nodes[max(a, 0):max(b, 0), max(c, 0):max(e, 0)] = False
        # a zone is fine where one of its four nodes is
        fine_zones = fine_nodes[:-1, :-1] | fine_nodes[1:, :-1] | fine_nodes[:-1, 1:] | fine_nodes[1:, 1:]
        coff, roff = self.strip.start - 1, self._g0  # global = local + offset
        (lo, hi), (rlo, rhi) = self.owned_node_columns, self.owned_node_rows
        node_rects = _mask_rects(fine_nodes[lo:hi, rlo:rhi], lo - coff, rlo - roff) if hi > lo and rhi > rlo \
            else []
        a, b = max(0, self._j0 + coff), min(nxg, self._j1 + coff)
        c, e = max(0, roff), min(nzg, roff + self.nz)
        zone_rects = _mask_rects(fine_zones[a:b, c:e], a - coff, c - roff) if b > a and e > c else []
        self._subcycle_setup(substeps, sorted(boxes), fine_nodes, fine_zones, node_rects, zone_rects)

    def _subcycle_setup(self, substeps, boxes, fine_nodes, fine_zones, node_rects, zone_rects) -> None:
        """The rest of :meth:`subcycle_rectangles`: the boundary and the fine phases'
        tables, from the global fine node and zone masks and this rank's rectangles."""
        nxg, nzg = self.spec.nx, self.spec.nz
        coff, roff = self.strip.start - 1, self._g0  # global = local + offset
        (lo, hi), (rlo, rhi) = self.owned_node_columns, self.owned_node_rows
        touch = np.zeros_like(fine_nodes)
        for di in (0, 1):
            for dk in (0, 1):
                touch[di:nxg + di, dk:nzg + dk] |= fine_zones
        bound = touch & ~fine_nodes
        bound[:lo] = bound[hi:] = False
        bound[:, :rlo] = bound[:, rhi:] = False
        gi, gk = np.nonzero(bound)  # this rank's boundary nodes, column by column
        bi, bk = (gi - coff).astype(np.int64), (gk - roff).astype(np.int64)

        def fine_zone(i, k):
            ok = (i >= 0) & (i < nxg) & (k >= 0) & (k < nzg)
            return (ok & fine_zones[np.clip(i, 0, nxg - 1), np.clip(k, 0, nzg - 1)])[:, None]

        # which of each boundary node's zones (SW, SE, NW, NE) are fine, and their local indices
        bmask = np.ascontiguousarray(np.stack([fine_zone(gi - 1, gk - 1)[:, 0], fine_zone(gi, gk - 1)[:, 0],
                                               fine_zone(gi - 1, gk)[:, 0], fine_zone(gi, gk)[:, 0]]),
                                     dtype=np.uint8)
        nzc = self._Z.shape[0]
        bzones = tuple(np.ascontiguousarray(a, dtype=np.int64) for a in (
            np.clip(bi - 1, 0, nzc - 1), np.clip(bi, 0, nzc - 1), np.clip(bk - 1, 0, self.nz - 1),
            np.clip(bk, 0, self.nz - 1)))
        # the factors of the boundary's (coarse) velocity update, per node (nb, 2)
        kind = self._colkind[bi][:, None]
        dash = np.where(kind == 1, self._dleft[:, bk].T, np.where(kind == 2, self._dright[:, bk].T,
                                                                    self._dzero[:, bk].T))
        dash = dash + np.where((bk == 0)[:, None], self._dbot[bi], 0.0) \
            + np.where((bk == self.nz)[:, None], self._dtop[bi], 0.0)
        # the rectangles' part that can move: a hole's inner nodes (every zone of theirs
        # void) and its zones whose four nodes are such nodes stay at rest with zero
        # stress whichever step moves them (their forces are exactly zero), so the fine
        # phases, and the kept state around the coarse ones, leave them to the coarse
        # phases; on a zone's rectangle that is a ring of the edge nodes' width, a fifth
        # of the rectangle (BENCHMARKS.md, "Sub-steps at an automata zone")
        hole = self.hole_nodes.copy()  # owned nodes only: a ghost counts as one that moves
        r = self.owned_node_row_slice
        hole[:, :r.start] = hole[:, r.stop:] = False
        node_rects = [r for c, rr in node_rects for r in _mask_rects(~hole[slice(*c), slice(*rr)], c[0], rr[0])]
        still = hole[:-1, :-1] & hole[1:, :-1] & hole[:-1, 1:] & hole[1:, 1:]  # zone (j, k): nodes j, j+1, k, k+1
        zone_rects = [r for c, rr in zone_rects for r in _mask_rects(~still[slice(*c), slice(*rr)], c[0], rr[0])]
        root = 1.0 / substeps
        nb = len(bi)
        self._fine = dict(rects=True, band=False, rowx=None, substeps=substeps, node_rects=node_rects,
                          zone_rects=zone_rects, boxes=[tuple(b) for b in boxes], bi=bi, bk=bk, bzones=bzones,
                          bmask=bmask,
                          bdash=np.ascontiguousarray(dash),
                          bfac=np.ascontiguousarray(np.broadcast_to(self._colfac[bi] * self._rowfac[:, bk].T,
                                                                    (nb, 2))),
                          bmass=np.ascontiguousarray(self.node_mass[bi, bk][:, None]), bforce=np.zeros((nb, 2)),
                          bvsum=np.zeros((nb, 2)), bkeep=np.zeros((nb, 2), dtype=self._P.dtype),
                          colfac=np.ascontiguousarray(self._colfac ** root),
                          rowfac=np.ascontiguousarray(self._rowfac ** root),
                          zcolfac=np.ascontiguousarray(self._zcolfac ** root),
                          zrowfac=np.ascontiguousarray(self._zrowfac ** root))
        # the fine phases' kernel arguments per rectangle, built once (views of the state)
        self._fine.update(
            vargs=[self._velocity_args(*c, *r, self._fine["colfac"], self._fine["rowfac"]) for c, r in node_rects],
            zargs=[self._zone_args(*c, *r, self._fine["zcolfac"], self._fine["zrowfac"]) for c, r in zone_rects])
        self._fine_k = 0

    def _keep_fine(self, a, which):
        """Copies of ``a`` (node or zone arrays, (columns, fields, rows)) on this rank's fine
        node or zone rectangles."""
        return [a[slice(*c), :, slice(*r)].copy() for c, r in self._fine[f"{which[:-1]}_rects"]]

    def _restore_fine(self, a, which, kept) -> None:
        for (c, r), v in zip(self._fine[f"{which[:-1]}_rects"], kept):
            a[slice(*c), :, slice(*r)] = v

    def _boundary_tables(self, side):
        """The boundary column (row) of a sub-stepped edge: its node range, which side's
        zones are fine (:func:`.kernels.side_forces`), and per node (ni, 2, nk) the
        factors of its velocity update (strip and wall factor, dashpot coefficient)."""
        nz = self.nz
        if side == "right":
            ib = self._i1 - 3
            bcols, brows, zside = (ib, ib + 1), (0, nz + 1), 1
        elif side == "left":
            ib = self._i0 + 2
            bcols, brows, zside = (ib, ib + 1), (0, nz + 1), 0
        elif side == "top":
            bcols, brows, zside = (self._i0, self._i1), (nz - 2, nz - 1), 3
        else:
            bcols, brows, zside = (self._i0, self._i1), (2, 3), 2
        ii, kk = np.arange(*bcols), np.arange(*brows)
        kind = self._colkind[ii][:, None, None]
        c = np.where(kind == 1, self._dleft[None], np.where(kind == 2, self._dright[None], self._dzero[None]))
        c = np.array(c[:, :, kk])
        if kk[0] == 0:
            c[:, :, 0] += self._dbot[ii]
        if kk[-1] == nz:
            c[:, :, -1] += self._dtop[ii]
        fac = self._colfac[ii][:, :, None] * self._rowfac[:, kk][None]
        mass = self.node_mass[ii][:, None, kk]
        return dict(bcols=bcols, brows=brows, zside=zside, bdash=c, bfac=fac, bmass=mass,
                    bforce=np.zeros((ii.size, kk.size, 2)), bvsum=np.zeros((ii.size, 2, kk.size)))

    def _boundary_velocity(self):
        """View (ni, 2, nk) of the boundary column's (row's) velocities."""
        f = self._fine
        return self._P[slice(*f["bcols"]), 2:4, slice(*f["brows"])]

    def _boundary_side_forces(self):
        """The fine zones' forces on the boundary nodes, now, into ``bforce``."""
        f = self._fine
        self._refresh_corner_forces()
        if f["rects"]:
            # each boundary node's fine zones (SW, SE, NW, NE), each term as node_forces adds it
            SK.side_forces_rects(self._Z, *f["bzones"], f["bmask"], f["bforce"])
            return f["bforce"]
        K.side_forces(self._Z, *f["bcols"], *f["brows"], self.nz, f["zside"], f["bforce"])
        return f["bforce"]

    @property
    def substeps(self) -> int:
        """Sub-steps of the grid's edge at a matching line on this rank (1: none)."""
        return 1 if self._fine is None else self._fine["substeps"]

    def fine_compute_forces(self, t: float) -> None:
        """Forces at sub-step time ``t`` on the fine nodes (no-op without them)."""
        f = self._fine
        if f is None:
            return
        self._source_forces(t)
        for cols, rows in f["node_rects"]:
            K.node_forces_rows(self._Z, self.node_force, *cols, *rows, self.nz, self._ext_idx, self._ext_f,
                               self._ecol)
        if self._fine_k > 0:
            self._boundary_side_forces()

    def fine_advance_velocity(self, h: float) -> None:
        """Velocity sub-step of the fine nodes."""
        f = self._fine
        if f is None:
            return
        if f["rects"]:
            for head, tail in f["vargs"]:
                K.advance_velocity(*head, h, *tail)
        else:
            for cols, rows in f["node_rects"]:
                self._velocity_rows(h, *cols, *rows, f["colfac"], f["rowfac"])
        if self._fine_k > 0:
            # the fine zones' impulse on the boundary at this sub-step, with the factors
            # of its (coarse) velocity update
            dt = h * f["substeps"]
            if f["rects"]:
                SK.boundary_kick(self._P, f["bi"], f["bk"], h, 0.5 * dt, f["bforce"], f["bmass"], f["bdash"],
                                 f["bfac"])
                return
            vb = self._boundary_velocity()
            vb += (h * f["bforce"].transpose(0, 2, 1) / (f["bmass"] + 0.5 * dt * f["bdash"])) * f["bfac"]

    def fine_advance_position(self, h: float) -> None:
        """Position sub-step of the fine nodes and of the boundary column (row)."""
        f = self._fine
        if f is None:
            return
        if f["rowx"] is not None:
            # the band's ghost node rows: the neighbours' new velocities before they move
            # the nodes and enter the boundary's mean (the same bits as the owner's)
            f["rowx"].exchange((f["rowview"],), 1)
        if f["rects"]:
            for cols, rows in f["node_rects"]:
                self._position_rows(h, *cols, *rows)
            # h in the state's precision: numpy multiplied a float32 state by h in float32
            SK.boundary_drift(self._P, f["bi"], f["bk"], self._P.dtype.type(h), f["bvsum"], not self.small_strain)
            return
        f["bvsum"] += self._boundary_velocity()
        self._position_rows(h, *f["pcols"], *f["prows"])

    def fine_update_internal(self, h: float) -> None:
        """Stress sub-step of the zones touching the fine nodes; a row band first trades
        the edge node columns with the neighbours (their fine rows have moved)."""
        f = self._fine
        if f is None:
            return
        if f["rects"]:
            # the fine nodes of the neighbours have moved: every grid rank trades its edges
            self._halo.exchange((self._P,), 1)
            for head, tail in f["zargs"]:
                K.zone_pass(*head, h, *tail)
            self._fine_k += 1
            return
        if f["band"]:
            f["colx"].exchange((self._P,), 1)
        self._zone_rows(h, *f["zcols"], *f["zrows"], f["zcolfac"], f["zrowfac"])
        self._fine_k += 1

    def refresh_ghosts(self) -> None:
        """Fill all ghost columns from the neighbours (after editing owned state by hand)."""
        self._halo.exchange((self._P, self._Z), 1)

    # -- diagnostics -------------------------------------------------------------------
    def energies(self) -> dict:
        """Global energies (J/m) at the current half step: kinetic, strain, total (collective).

        ``kinetic``: lumped mass ``sum 1/2 m v^2`` over all nodes; corrected mass ``1/2 v .
        (M_L - alpha (M_L - M_C)) v``, the blended mass the scheme inverts to first order;
        it differs from the energy the leapfrog keeps exactly (with ``M_L (M_L + alpha
        (M_L - M_C))^-1 M_L``) only at ``alpha^2 (k h)^4``, where ``sum 1/2 m v^2`` would be
        off at ``alpha (k h)^2`` (tests/physics/test_grid_energy.py).  Uses the ghost node
        columns, which :meth:`step` leaves up to date.

        ``strain``: ``sum A (S:S/(4G) + P^2/(2K))`` over all zones, small-strain form.
        """
        o, r = self.owned_node_slice, self.owned_node_row_slice
        v = np.asarray(self.node_velocity[o, r], dtype=np.float64)
        ke = 0.5 * float(np.sum(self.node_mass[o, r] * (v[..., 0] ** 2 + v[..., 1] ** 2)))
        # owned zone rows only (views from the first one; all rows on a strip)
        r0 = self._r0
        P = self._P[:, :, r0:] if r0 else self._P
        geo = self._geo[:, :, r0:] if r0 else self._geo
        if self.corrected_mass:
            zm = self._zmass[:, r0:] if r0 else self._zmass
            ke -= 0.5 * self.spec.blend * K.mass_difference_energy(P, zm, 1, 1 + self.n_zones_owned, self.nz - r0)
        se = K.strain_energy(geo, self._Z[:, :, r0:] if r0 else self._Z, self._zidx[:, r0:] if r0 else self._zidx,
                             self._mtab, 1, 1 + self.n_zones_owned, self.nz - r0)
        ke, se = (float(x) for x in self.comm.allreduce(np.array([ke, se]), op=MPI.SUM))
        return {"kinetic": ke, "strain": se, "total": ke + se}

    def momentum(self) -> np.ndarray:
        """``sum m v`` (kg/s per m), shape (2,) (collective)."""
        o, r = self.owned_node_slice, self.owned_node_row_slice
        p = np.einsum("ik,ikc->c", self.node_mass[o, r], np.asarray(self.node_velocity[o, r], dtype=np.float64))
        return self.comm.allreduce(p, op=MPI.SUM)

    def applied_source_force(self, t: float) -> np.ndarray:
        """Total force (N/m) applied by each Force and PlaneWave at time ``t``, shape (nsrc, 2).

        From the whole load's weights, which every rank holds, so the value does not depend
        on how the grid is cut (no communication)."""
        amps = np.array([stf(t) for stf in self._stfs], dtype=float)
        return amps[:, None] * self._ext_total if len(self._stfs) else np.zeros((0, 2))

    # -- receivers and snapshots --------------------------------------------------------
    def sample_velocity(self, points):
        """Bilinear interpolation of node velocities at reference points (not collective).

        Parameters
        ----------
        points : array (n, 2)
            ``(x, z)`` in the reference (initial) configuration: receivers move with
            the material.

        Returns
        -------
        values : ndarray (n, 2)
            ``(vx, vz)`` at the current half step; NaN where not owned.
        owned : ndarray of bool (n,)
            True where the point lies in a zone column (and, on a block, zone row) of
            this rank.  A point on a strip boundary ``x = x0 + c dx`` belongs to zone
            column ``c`` (the right-hand one), except at the global right edge, which
            belongs to column ``nx - 1``; rows likewise (the top edge to row
            ``nz - 1``); so every point of the grid has exactly one owner.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        # the receivers ask for the same reference points every step: their zones and
        # weights are worked out once (the last set of points is kept)
        key = (p.shape, p.tobytes())
        cached = getattr(self, "_sample_stencil", None)
        if cached is None or cached[0] != key:
            owned, i, k, w00, w10, w11, w01 = self._sample_weights(p)
            # the four corners' (vx, vz) as flat indices into the node state, which
            # node_velocity views: v[i, k, c] = _P[i, 2 + c, k]; one gather per call
            _, nq, nk = self._P.shape
            corners = ((i, k), (i + 1, k), (i + 1, k + 1), (i, k + 1))
            flat = np.array([[(ci * nq + 2 + c) * nk + ck for c in (0, 1)] for ci, ck in corners],
                            dtype=np.int64).transpose(0, 2, 1)
            cached = self._sample_stencil = (key, owned, flat, np.stack([w00, w10, w11, w01]))
        _, owned, flat, w = cached
        out = np.full((len(p), 2), np.nan)
        if flat.shape[1]:
            # w00 v00, w10 v10, w11 v11, w01 v01, summed in the interpolation's order
            prod = w * np.take(self._P.reshape(-1), flat)
            out[owned] = ((prod[0] + prod[1]) + prod[2]) + prod[3]
        return out, owned

    def _sample_weights(self, p):
        """Owned mask, local node indices and bilinear weights of reference points ``p``
        (:meth:`sample_velocity`)."""
        spec = self.spec
        tol = 1e-9 * spec.dx
        if np.any((p[:, 0] < spec.x0 - tol) | (p[:, 0] > spec.x1 + tol) |
                  (p[:, 1] < spec.z0 - tol) | (p[:, 1] > spec.z1 + tol)):
            raise ValueError("sample_velocity: a point lies outside the grid")
        sx = (p[:, 0] - spec.x0) / spec.dx
        sz = (p[:, 1] - spec.z0) / spec.dx
        ci = np.clip(np.floor(sx).astype(np.int64), 0, spec.nx - 1)
        ck = np.clip(np.floor(sz).astype(np.int64), 0, spec.nz - 1)
        owned = (ci >= self.strip.start) & (ci < self.strip.stop)
        if self.blocks:
            owned &= (ck >= self.owned_zone_rows[0]) & (ck < self.owned_zone_rows[1])
        i = ci[owned] - (self.strip.start - 1)
        k = ck[owned] - self._g0
        xi = (sx[owned] - ci[owned])[:, None]
        eta = (sz[owned] - ck[owned])[:, None]
        # the products of the interpolation, in its order of operations
        return owned, i, k, (1 - xi) * (1 - eta), xi * (1 - eta), xi * eta, (1 - xi) * eta

    def snapshot(self) -> dict:
        """Owned fields: ``vx``, ``vz`` (owned node columns x owned node rows: nz+1 on a
        strip), ``pressure`` and ``von_mises`` (owned zone columns x rows; Pa, P
        without q), plus ``node_column_offset``, ``zone_column_offset``,
        ``node_row_offset`` and ``zone_row_offset`` (global index of the first column,
        row)."""
        o, r = self.owned_node_slice, self.owned_node_row_slice
        nzo = self.n_zones_owned
        pressure = np.empty((nzo, self.nz))
        vm = np.empty((nzo, self.nz))
        K.zone_fields(self._Z, 1, 1 + nzo, self.nz, pressure, vm)
        # a hole (GridSpec.void) is no part of the grid: NaN, so that no plot shows its zeros
        void = self._void[1:1 + nzo]
        pressure[void] = np.nan
        vm[void] = np.nan
        if self.blocks:
            zr = self.owned_zone_row_slice
            pressure, vm = pressure[:, zr].copy(), vm[:, zr].copy()
        vx = np.array(self.node_velocity[o, r, 0], dtype=np.float64)
        vz = np.array(self.node_velocity[o, r, 1], dtype=np.float64)
        hole = self.hole_nodes[o, r]
        vx[hole] = np.nan
        vz[hole] = np.nan
        return {"vx": vx, "vz": vz, "pressure": pressure, "von_mises": vm,
                "node_column_offset": self.owned_node_columns[0], "zone_column_offset": self.strip.start,
                "node_row_offset": self.owned_node_rows[0], "zone_row_offset": self.owned_zone_rows[0]}

    # -- restart -----------------------------------------------------------------------
    def get_state(self) -> dict:
        """Owned state as a dict of arrays (copies); :meth:`set_state` continues bit-for-bit.

        ``node_columns``, ``zone_columns``, ``node_rows`` and ``zone_rows`` give the
        global ``[start, stop)`` of the owned part (rows: all of them on a strip);
        ``zone_hourglass`` has its rows on the last axis, the others on axis 1."""
        o, z = self.owned_node_slice, self.owned_zone_slice
        self._refresh_corner_forces()
        r, zr = self.owned_node_row_slice, self.owned_zone_row_slice
        return {"node_position": self.node_position[o, r].copy(), "node_velocity": self.node_velocity[o, r].copy(),
                "zone_state": self.zone_state[z, zr].copy(), "zone_force_tensor": self.zone_force_tensor[z, zr].copy(),
                "zone_hourglass": self._Z[z, 10:12, zr].copy(),
                "node_columns": np.array(self.owned_node_columns), "zone_columns": np.array(self.owned_zone_columns),
                "node_rows": np.array(self.owned_node_rows), "zone_rows": np.array(self.owned_zone_rows)}

    def set_state(self, state: dict) -> None:
        """Restore what :meth:`get_state` returned on the same decomposition (collective: fills ghosts)."""
        if not self.holds(state):
            raise ValueError(f"state holds node columns {tuple(state['node_columns'])} and rows "
                             f"{tuple(state.get('node_rows', (0, self.spec.nz + 1)))}, this rank owns "
                             f"{self.owned_node_columns} and {self.owned_node_rows}")
        o, z = self.owned_node_slice, self.owned_zone_slice
        r, zr = self.owned_node_row_slice, self.owned_zone_row_slice
        self.node_position[o, r] = state["node_position"]
        self.node_velocity[o, r] = state["node_velocity"]
        self.zone_state[z, zr] = state["zone_state"]
        self.zone_force_tensor[z, zr] = state["zone_force_tensor"]
        self._Z[z, 10:12, zr] = state["zone_hourglass"]
        self.refresh_ghosts()
        self._zf_stale = False

    def holds(self, state: dict) -> bool:
        """Is ``state`` (of :meth:`get_state`) exactly this rank's part?  A state written
        before rows were stored holds all rows."""
        rows = tuple(int(x) for x in state.get("node_rows", (0, self.spec.nz + 1)))
        return tuple(int(x) for x in state["node_columns"]) == self.owned_node_columns and \
            rows == self.owned_node_rows
