"""Which rank holds what: regions over ranks, strip and block decompositions, matching-line partners.

A parmca medium is made of regions laid side by side along x (continuum grid and
movable cellular automata), separated by vertical matching lines, or stacked from the
top down, separated by horizontal matching lines. By default each region is cut into
vertical strips of columns (zone columns of the grid, automaton columns of the MCA
packing), whichever way the regions are arranged; a rank owns one contiguous strip of a
region and talks to the ranks that own the neighbouring strips through a 1D Cartesian
sub-communicator.

The grid may instead be cut into ``px x pz`` blocks (``layout.grid_blocks``,
:class:`BlockDecomposition`, docs/decomposition.md): a rank owns a range of zone columns
times a range of zone rows and talks to up to eight neighbours through a 2D Cartesian
sub-communicator. ``[px, 1]`` is the strip decomposition, bit for bit and by the same
code. At a matching line only the blocks along the line take part in the coupling
(:class:`MatchingLine`, :class:`HorizontalMatchingLine`). The automata may be cut into
blocks too (``layout.mca_blocks``), alone, meeting the grid at matching lines (only
the automata blocks along the line take part in its coupling) or as zones inside the
grid (only the ranks that hold a stretch of a zone edge take part in the zone
coupling; the pairs are :class:`parmca.coupling.zone.ZonePartners`, computed from
:meth:`Layout.shares`).

Three placements are offered:

``shared``
    every rank owns one strip of every region. Each region is split evenly, so the
    load is balanced whatever the cost ratio of zones and automata.
``split``
    the ranks are divided into disjoint groups, one per region, with group sizes
    proportional to the region's expected cost. Less communication, but balanced only
    when the costs divide well.
``auto`` (default)
    ``split`` when its worst rank carries at most 5% more than the mean load,
    otherwise ``shared``.

The layout is built from a communicator that is passed in (never read from a global),
so tests can build 1-rank layouts in-process.

Why one module
--------------
The groups of ranks, the strips and blocks of each region and the ranks that hold the
pieces of every matching line are one decision, computed from the same groups and
block shapes: the couplings (:mod:`parmca.coupling`) rely on the line partners being
exactly the owners the decompositions give. Kept together, the rules that must agree
are read and changed in one place (blocks are counted and chosen in
:mod:`parmca.blocks`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from mpi4py import MPI

from .blocks import BlockError, check_blocks, choose_blocks, halo_items, split_range

#: Measured cost of one item per step relative to a grid zone: ``parmca bench hybrid``
#: at 10^6 zones + 10^6 square automata gives 15 ms for the zones and 59 ms for the
#: automata per step on 2 ranks (BENCHMARKS.md).
COST_PER_ITEM = {"grid": 1.0, "mca": 4.0}

#: Fewest columns a rank may own in a region; below that the ghost strips of both
#: neighbours would overlap.
MIN_COLUMNS_PER_RANK = 4

PLACEMENTS = ("auto", "shared", "split")

#: Ranks of a blocked region listed one by one in :meth:`Layout.describe`.
MAX_LISTED = 32


class LayoutError(ValueError):
    """The requested rank count, placement or blocks cannot be realised for this medium."""

#: Case keys of the forced block shapes, per region.
BLOCK_KEYS = {"grid": "layout.grid_blocks", "mca": "layout.mca_blocks"}


@dataclass(frozen=True)
class RegionExtent:
    """What the layout needs to know of one region.

    Parameters
    ----------
    name : str
        ``"grid"`` or ``"mca"`` (also the key into :data:`COST_PER_ITEM`).
    columns : int
        Number of columns along x to split over ranks.
    items_per_column : float
        Zones or automata per column, for the expected cost.
    x_min, x_max : float
        Extent along x in metres, used to find matching lines.
    substeps : int
        Steps the region takes per step of the run (automata smaller than the grid
        pitch take several), a factor on its cost.
    z_min, z_max : float
        Extent along z in metres (regions stacked from the top down meet at
        horizontal matching lines).
    halo_depth : (float, float)
        Width in (columns, rows) of what a rank receives from its neighbours per
        exchange, for the halo volume :meth:`Layout.describe` reports: one item for the
        grid, the automata's ghost band (:func:`parmca.mca.migration.ghost_depth`).
    """

    name: str
    columns: int
    items_per_column: float
    x_min: float
    x_max: float
    substeps: int = 1
    z_min: float = 0.0
    z_max: float = 0.0
    halo_depth: tuple = (1.0, 1.0)

    @property
    def item_cost(self) -> float:
        """Expected cost of one item per step of the run, in grid-zone updates."""
        return COST_PER_ITEM[self.name] * self.substeps

    @property
    def cost(self) -> float:
        return self.item_cost * self.columns * self.items_per_column


@dataclass(frozen=True)
class StripDecomposition:
    """One rank's view of a region cut into strips of columns.

    Attributes
    ----------
    comm : MPI.Comm
        1D Cartesian communicator of the region's ranks (this rank included).
    columns : int
        Global number of columns.
    bounds : tuple of (int, int)
        ``[start, stop)`` of every strip, in strip (sub-communicator rank) order.
    world_ranks : tuple of int
        Rank in the layout's communicator of every strip's owner.
    index : int
        This rank's strip (its rank in ``comm``).
    """

    comm: MPI.Comm
    columns: int
    bounds: tuple
    world_ranks: tuple
    index: int

    @property
    def start(self) -> int:
        return self.bounds[self.index][0]

    @property
    def stop(self) -> int:
        return self.bounds[self.index][1]

    @property
    def size(self) -> int:
        return len(self.bounds)

    @property
    def left(self) -> int:
        """Left neighbour's rank in :attr:`comm`, or ``MPI.PROC_NULL``."""
        return self.index - 1 if self.index > 0 else MPI.PROC_NULL

    @property
    def right(self) -> int:
        return self.index + 1 if self.index < self.size - 1 else MPI.PROC_NULL

    @property
    def links(self) -> tuple:
        """The neighbours as ``(dx, dz, rank in comm)``: left, then right, those that exist."""
        return tuple((dx, 0, k) for dx, k in ((-1, self.left), (1, self.right)) if k != MPI.PROC_NULL)


@dataclass(frozen=True)
class BlockDecomposition:
    """One rank's view of a region cut into ``px x pz`` blocks (columns x rows).

    Block ``(ix, iz)`` owns columns ``xbounds[ix]`` and rows ``zbounds[iz]`` (``iz = 0``
    at the bottom, the smallest z); its rank in :attr:`comm` is ``ix * pz + iz``
    (``MPI_Cart_create`` order, not reordered).

    Attributes
    ----------
    comm : MPI.Comm
        2D Cartesian communicator ``[px, pz]`` of the region's ranks.
    columns, rows : int
        Global numbers of columns and rows.
    xbounds, zbounds : tuple of (int, int)
        ``[start, stop)`` of the px column ranges and the pz row ranges.
    world_ranks : tuple of int
        Rank in the layout's communicator of every block's owner, in :attr:`comm` order.
    index : int
        This rank's block (its rank in ``comm``).
    """

    comm: MPI.Comm
    columns: int
    rows: int
    xbounds: tuple
    zbounds: tuple
    world_ranks: tuple
    index: int

    @property
    def dims(self) -> tuple:
        return len(self.xbounds), len(self.zbounds)

    @property
    def coords(self) -> tuple:
        """``(ix, iz)`` of this block."""
        pz = len(self.zbounds)
        return self.index // pz, self.index % pz

    @property
    def start(self) -> int:
        return self.xbounds[self.coords[0]][0]

    @property
    def stop(self) -> int:
        return self.xbounds[self.coords[0]][1]

    @property
    def row_start(self) -> int:
        return self.zbounds[self.coords[1]][0]

    @property
    def row_stop(self) -> int:
        return self.zbounds[self.coords[1]][1]

    @property
    def size(self) -> int:
        return len(self.xbounds) * len(self.zbounds)

    def _neighbour(self, dx: int, dz: int) -> int:
        px, pz = self.dims
        ix, iz = self.coords
        jx, jz = ix + dx, iz + dz
        if 0 <= jx < px and 0 <= jz < pz:
            return jx * pz + jz
        return MPI.PROC_NULL

    @property
    def left(self) -> int:
        """Neighbour on the left (smaller x) in :attr:`comm`, or ``MPI.PROC_NULL``."""
        return self._neighbour(-1, 0)

    @property
    def right(self) -> int:
        return self._neighbour(1, 0)

    @property
    def below(self) -> int:
        """Neighbour below (smaller z) in :attr:`comm`, or ``MPI.PROC_NULL``."""
        return self._neighbour(0, -1)

    @property
    def above(self) -> int:
        return self._neighbour(0, 1)

    @property
    def links(self) -> tuple:
        """The up to eight neighbours (edges and corners) as ``(dx, dz, rank in comm)``,
        ``dx`` then ``dz`` increasing (from the lower left to the upper right), those that
        exist. A ``[px, 1]`` block lists left and right, as a strip."""
        out = []
        for dx in (-1, 0, 1):
            for dz in (-1, 0, 1):
                k = self._neighbour(dx, dz) if (dx, dz) != (0, 0) else MPI.PROC_NULL
                if k != MPI.PROC_NULL:
                    out.append((dx, dz, k))
        return tuple(out)


@dataclass(frozen=True)
class MatchingLine:
    """A vertical line x = ``x`` where a grid region meets an MCA region.

    ``grid_ranks`` are the ranks (in the layout's communicator) that own the two grid
    node columns next to the line, from the bottom up, and ``grid_rows`` the global node
    rows ``[c, d)`` each of them owns: one rank and all ``nz + 1`` rows on strips, the
    ``pz`` blocks of the block column at the line on ``px x pz`` blocks. ``mca_rank``
    owns the automaton column touching the line on strips; on ``px x pz`` blocks of the
    automata that column is split in z over the block column at the line:
    ``mca_ranks`` are its ranks from the bottom up and ``mca_rows`` the automaton rows
    ``[c, d)`` (counted from the bottom) of each (one rank and all rows on strips). Only
    these ranks take part in the coupling step (:mod:`parmca.coupling.line`);
    ``grid_rank`` and ``mca_rank`` are the first of ``grid_ranks`` and ``mca_ranks``.
    """

    x: float
    grid_side: str  # "left" or "right" of the line
    grid_rank: int
    mca_rank: int
    grid_ranks: tuple = ()
    grid_rows: tuple = ()
    mca_ranks: tuple = ()
    mca_rows: tuple = ()


@dataclass(frozen=True)
class HorizontalMatchingLine:
    """A horizontal line z = ``z`` where a grid region meets an MCA region, both spanning
    the same x range.

    ``grid_ranks`` are the ranks (in the layout's communicator, left to right) that own
    the two grid node rows next to the line, ``grid_columns`` the zone columns ``[a, b)``
    of each (every rank of the grid on strips, the ``px`` blocks of the block row at the
    line on ``px x pz`` blocks); ``mca_ranks`` are the ranks of the automata, left to
    right, and ``mca_columns`` the automaton columns ``[a, b)`` of each (every rank of the
    automata on strips, the ``px`` blocks of the automata's row of blocks at the line on
    blocks). Each pair that shares an x range exchanges the interface data of that range
    (:mod:`parmca.coupling.horizontal`).
    """

    z: float
    grid_side: str  # "above" or "below" the line
    grid_ranks: tuple
    mca_ranks: tuple
    grid_columns: tuple = ()
    mca_columns: tuple = ()


def split_columns(columns: int, parts: int) -> tuple:
    """Split ``columns`` into ``parts`` contiguous ranges whose sizes differ by at most 1."""
    return split_range(columns, parts)


@dataclass
class Layout:
    """Ranks <-> regions for one run.

    Parameters
    ----------
    comm : MPI.Comm or None
        The communicator of the whole run; ``None`` plans a layout for ``size`` ranks
        without making communicators (``parmca check --ranks N``).
    regions : sequence of RegionExtent
        The regions in the order of the case's ``medium.regions``: left to right for
        ``medium.stacking = "x"``, from the top down for ``"z"``.
    placement : {"auto", "shared", "split"}
        See the module docstring.
    size : int, optional
        Rank count when ``comm`` is None.
    blocks : dict, optional
        Per region name, the case's ``layout.grid_blocks`` / ``layout.mca_blocks``:
        ``()`` (the default) strips, ``(0, 0)`` the blocks :func:`parmca.blocks.choose_blocks`
        picks, ``(px, pz)`` forced. Resolved into :attr:`blocks`, ``(px, pz)`` per region
        (``(ranks, 1)`` for strips).
    nested : bool, optional
        The second region lies inside the first (``medium.stacking = "zones"``): no
        matching lines between consecutive regions; the zone's edges are coupled by
        :class:`parmca.coupling.ZoneCoupling`.
    """

    comm: MPI.Comm | None
    regions: tuple
    placement: str = "auto"
    size: int = 0
    block_settings: dict = field(default_factory=dict)
    nested: bool = False
    blocks: dict = field(init=False, default_factory=dict)
    decompositions: dict = field(init=False, default_factory=dict)
    groups: dict = field(init=False, default_factory=dict)
    matching_lines: list = field(init=False, default_factory=list)
    chosen: str = field(init=False, default="")

    def __post_init__(self):
        if self.placement not in PLACEMENTS:
            raise LayoutError(f"layout.placement = {self.placement!r}; allowed: {', '.join(PLACEMENTS)}")
        self.regions = tuple(self.regions)
        names = [r.name for r in self.regions]
        if len(set(names)) != len(names):
            raise LayoutError(f"each region kind may appear once, got {names}")
        if self.comm is not None:
            self.size = self.comm.Get_size()
        if self.size < 1:
            raise LayoutError("a layout needs a communicator or a rank count")
        self.groups = self._assign_groups(self.size)
        self.blocks = self._resolve_blocks()
        self._check_columns()
        self.decompositions = self._make_decompositions() if self.comm is not None else {}
        self.matching_lines = self._find_matching_lines()

    # -- placement ---------------------------------------------------------------
    def _split_group_sizes(self, size: int):
        costs = np.array([r.cost for r in self.regions])
        if size < len(self.regions):
            return None
        share = costs / costs.sum() * size
        counts = np.maximum(1, np.floor(share).astype(int))
        while counts.sum() < size:
            # give the next rank to the region with the largest load per rank
            counts[np.argmax(costs / counts)] += 1
        while counts.sum() > size:
            k = np.argmax(np.where(counts > 1, counts - share, -np.inf))
            counts[k] -= 1
        return counts

    def _assign_groups(self, size: int) -> dict:
        ranks = list(range(size))
        shared = {r.name: ranks for r in self.regions}
        if len(self.regions) == 1 or self.placement == "shared":
            self.chosen = "shared" if len(self.regions) > 1 else "single"
            return shared
        counts = self._split_group_sizes(size)
        if counts is None:
            if self.placement == "split":
                raise LayoutError(
                    f"layout.placement = 'split' needs at least {len(self.regions)} ranks (one per region), got {size}")
            self.chosen = "shared"
            return shared
        if self.placement == "auto":
            costs = np.array([r.cost for r in self.regions])
            per_rank = costs / counts
            if per_rank.max() > 1.05 * costs.sum() / size:
                self.chosen = "shared"
                return shared
        self.chosen = "split"
        groups, first = {}, 0
        for r, n in zip(self.regions, counts):
            groups[r.name] = ranks[first:first + n]
            first += n
        return groups

    def _check_columns(self):
        for r in self.regions:
            if self.blocks[r.name][1] > 1:
                continue  # blocks: checked per block by parmca.blocks.check_blocks / choose_blocks
            p = len(self.groups[r.name])
            if r.columns < p * MIN_COLUMNS_PER_RANK:
                raise LayoutError(
                    f"the {r.name} region has {r.columns} columns, too few for {p} ranks "
                    f"(at least {MIN_COLUMNS_PER_RANK} per rank): run on at most "
                    f"{max(1, r.columns // MIN_COLUMNS_PER_RANK)} ranks or refine the region")

    def _resolve_blocks(self) -> dict:
        """``(px, pz)`` per region from :attr:`block_settings` (see the class docstring)."""
        out = {}
        unknown = set(self.block_settings) - set(BLOCK_KEYS)
        if unknown:
            raise LayoutError(f"blocks for unknown region(s) {sorted(unknown)}; allowed: {', '.join(BLOCK_KEYS)}")
        for r in self.regions:
            p = len(self.groups[r.name])
            want = tuple(self.block_settings.get(r.name, ()))
            key = BLOCK_KEYS[r.name]
            nx, nz = r.columns, int(round(r.items_per_column))
            if not want:
                out[r.name] = (p, 1)
                continue
            if len(want) != 2:
                raise LayoutError(f"{key} = {list(want)}: give two integers [px, pz], [0, 0] to choose them "
                                  f"from the halo perimeter, or leave it out for strips")
            try:
                if want == (0, 0):
                    out[r.name] = choose_blocks(nx, nz, p, MIN_COLUMNS_PER_RANK)
                else:
                    out[r.name] = check_blocks(r.name, key, nx, nz, want, p, MIN_COLUMNS_PER_RANK)
            except BlockError as exc:
                raise LayoutError(str(exc)) from None
        return out

    def _make_decompositions(self) -> dict:
        rank = self.comm.Get_rank()
        out = {}
        for r in self.regions:
            members = self.groups[r.name]
            # Every rank takes part in the collective Create_group/Create_cart calls,
            # in region order, so they match across ranks.
            group = self.comm.Get_group().Incl(members)
            sub = self.comm.Create_group(group)
            group.Free()
            px, pz = self.blocks[r.name]
            if rank in members and pz > 1:
                cart = sub.Create_cart([px, pz], periods=[False, False], reorder=False)
                sub.Free()
                nz = int(round(r.items_per_column))
                out[r.name] = BlockDecomposition(cart, r.columns, nz, split_range(r.columns, px),
                                                 split_range(nz, pz), tuple(members), cart.Get_rank())
            elif rank in members:
                cart = sub.Create_cart([len(members)], periods=[False], reorder=False)
                sub.Free()
                out[r.name] = StripDecomposition(cart, r.columns, split_columns(r.columns, len(members)),
                                                 tuple(members), cart.Get_rank())
        return out

    def _find_matching_lines(self) -> list:
        lines = []
        if self.nested:
            return lines
        for a, b in zip(self.regions[:-1], self.regions[1:]):
            if {a.name, b.name} != {"grid", "mca"}:
                continue
            grid = a if a.name == "grid" else b
            tol = 1e-9 * max(1.0, abs(a.x_min), abs(a.x_max))
            if np.isclose(a.x_min, b.x_min, rtol=0, atol=tol) and np.isclose(a.x_max, b.x_max, rtol=0, atol=tol):
                tol = 1e-9 * max(1.0, abs(a.z_min))
                # stacked from the top down: a above b
                if not np.isclose(a.z_min, b.z_max, rtol=0, atol=tol):
                    raise LayoutError(f"regions {a.name} and {b.name} do not touch: z_min = {a.z_min} vs "
                                      f"z_max = {b.z_max}")
                above = a.name == "grid"
                ranks, columns = self._line_row_of_blocks(grid, top=not above)
                # the automata's row next to the line: their bottom one with the grid below
                mranks, mcolumns = self._line_row_of_blocks(b if above else a, top=above)
                lines.append(HorizontalMatchingLine(a.z_min, "above" if above else "below", ranks,
                                                    mranks, columns, mcolumns))
                continue
            if not np.isclose(a.x_max, b.x_min, rtol=0, atol=1e-9 * max(1.0, abs(a.x_max))):
                raise LayoutError(f"regions {a.name} and {b.name} do not touch: x_max = {a.x_max} vs x_min = {b.x_min}")
            left = a.name == "grid"
            ranks, rows = self._line_column_of_blocks(grid, right=left)
            mranks, mrows = self._line_column_of_blocks(b if left else a, right=not left)
            lines.append(MatchingLine(a.x_max, "left" if left else "right", ranks[0], mranks[0], ranks, rows,
                                      mranks, mrows))
        return lines

    def _line_column_of_blocks(self, region: RegionExtent, right: bool):
        """The ranks of region's block column at its left or right edge, from the bottom
        up, and the rows ``[c, d)`` (counted from the bottom) each owns: for the grid node
        rows (the top block the last one too), for the automata rows of automata."""
        members = self.groups[region.name]
        px, pz = self.blocks[region.name]
        nz = int(round(region.items_per_column))
        ix = px - 1 if right else 0
        extra = 1 if region.name == "grid" else 0
        rows = tuple((c, d + extra if d == nz else d) for c, d in split_range(nz, pz))
        return tuple(members[ix * pz + iz] for iz in range(pz)), rows

    def _line_row_of_blocks(self, region: RegionExtent, top: bool):
        """The ranks of region's row of blocks at its top or bottom edge, left to right,
        and the columns ``[a, b)`` (grid zone columns or automaton columns) of each."""
        members = self.groups[region.name]
        px, pz = self.blocks[region.name]
        iz = pz - 1 if top else 0
        return tuple(members[ix * pz + iz] for ix in range(px)), split_range(region.columns, px)

    # -- queries -----------------------------------------------------------------
    def has(self, name: str) -> bool:
        """Does this rank own a strip of region ``name``?"""
        return name in self.decompositions

    def strip(self, name: str):
        """This rank's decomposition of region ``name``: a :class:`StripDecomposition`,
        or a :class:`BlockDecomposition` where the region is cut into blocks."""
        return self.decompositions[name]

    def shares(self, name: str) -> list:
        """Per rank of region ``name`` (in group order): ``(rank, (a, b), (c, d) or None,
        halo items)``, columns ``[a, b)`` and, for blocks, rows ``[c, d)``."""
        r = next(x for x in self.regions if x.name == name)
        members = self.groups[name]
        px, pz = self.blocks[name]
        nz = int(round(r.items_per_column))
        halo = np.rint(halo_items(r.columns, nz, px, pz, r.halo_depth))
        xb, zb = split_range(r.columns, px), split_range(nz, pz)
        out = []
        for n, k in enumerate(members):
            ix, iz = n // pz, n % pz
            out.append((k, xb[ix], zb[iz] if pz > 1 else None, int(halo[ix, iz])))
        return out

    def expected_load(self) -> list:
        """Expected cost per rank (arbitrary units: grid-zone updates per step)."""
        load = [0.0] * self.size
        for r in self.regions:
            for k, (a, b), rows, _ in self.shares(r.name):
                per_column = r.items_per_column if rows is None else rows[1] - rows[0]
                load[k] += r.item_cost * (b - a) * per_column
        return load

    def describe(self, every_rank: bool = False) -> str:
        """Human-readable summary (printed by ``parmca check`` with ``every_rank``, stored
        in the output without: there a blocked region lists at most :data:`MAX_LISTED`
        ranks, since the text is an HDF5 attribute, which stays below 64 KiB)."""
        lines = [f"{self.size} rank(s), placement {self.chosen}"]
        for r in self.regions:
            px, pz = self.blocks[r.name]
            shares = self.shares(r.name)
            if pz == 1:
                parts = ", ".join(f"rank {k}: columns {a}-{b - 1}" for k, (a, b), _, _ in shares)
                lines.append(f"  {r.name}: {r.columns} columns x {r.items_per_column:g} items; {parts}")
            else:
                lines.append(f"  {r.name}: {r.columns} columns x {r.items_per_column:g} rows in {px} x {pz} "
                             f"blocks (columns x rows)")
                short = not every_rank and len(shares) > MAX_LISTED
                listed = shares[:MAX_LISTED // 2] + shares[-2:] if short else shares
                for n, (k, (a, b), (c, d), _) in enumerate(listed):
                    if len(listed) < len(shares) and n == MAX_LISTED // 2:
                        lines.append(f"    ... ({len(shares) - len(listed)} more ranks)")
                    lines.append(f"    rank {k}: columns {a}-{b - 1}, rows {c}-{d - 1} ({(b - a) * (d - c)} items)")
            halos = [h for *_, h in shares]
            if every_rank or len(shares) <= MAX_LISTED:
                per_rank = ", ".join(f"{k}: {h}" for (k, *_), h in zip(shares, halos)) + " items"
            else:
                per_rank = f"{min(halos)} to {max(halos)} items over {len(shares)} ranks"
            if tuple(r.halo_depth) == (1.0, 1.0):
                ring = "the ring of items"
            else:
                ring = f"the band of {r.halo_depth[0]:g} columns and {r.halo_depth[1]:g} rows"
            lines.append(f"  {r.name} halo per rank: {per_rank} ({ring} each rank receives per "
                         f"exchange; worst {max(halos)})")
        for m in self.matching_lines:
            if isinstance(m, HorizontalMatchingLine):
                lines.append(f"  matching line z = {m.z:g} m: grid {m.grid_side}, grid ranks "
                             f"{', '.join(map(str, m.grid_ranks))} <-> mca ranks {', '.join(map(str, m.mca_ranks))} "
                             f"(each pair sharing an x range)")
                continue
            if len(m.mca_ranks) > 1:
                mca = "mca ranks " + ", ".join(f"{k} (automaton rows {c}-{d - 1})"
                                               for k, (c, d) in zip(m.mca_ranks, m.mca_rows))
            else:
                mca = f"mca rank {m.mca_rank}"
            if len(m.grid_ranks) == 1:
                lines.append(f"  matching line x = {m.x:g} m: grid on the {m.grid_side}, "
                             f"grid rank {m.grid_rank} <-> {mca}")
                continue
            parts = ", ".join(f"{k} (node rows {c}-{d - 1})" for k, (c, d) in zip(m.grid_ranks, m.grid_rows))
            lines.append(f"  matching line x = {m.x:g} m: grid on the {m.grid_side}, grid ranks {parts} "
                         f"<-> {mca}")
        load = self.expected_load()
        mean = sum(load) / len(load)
        if every_rank or len(load) <= MAX_LISTED:
            lines.append("  expected load per rank: " + ", ".join(
                f"{k}: {v / mean:.2f}" for k, v in enumerate(load)) + " (1.00 = mean)")
        else:
            lines.append(f"  expected load per rank: {min(load) / mean:.2f} to {max(load) / mean:.2f} over "
                         f"{len(load)} ranks (1.00 = mean)")
        return "\n".join(lines)
