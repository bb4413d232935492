"""Which rank holds what: regions over ranks, strip decompositions, matching-line partners.

A parmca medium is made of regions laid side by side along x (continuum grid and
movable cellular automata), separated by vertical matching lines, or stacked from the
top down, separated by horizontal matching lines. Each region is cut into vertical
strips of columns (zone columns of the grid, automaton columns of the MCA packing),
whichever way the regions are arranged; a rank owns one contiguous strip of a region and
talks to the ranks that own the neighbouring strips through a 1D Cartesian
sub-communicator.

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
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from mpi4py import MPI

#: Measured cost of one item per step relative to a grid zone: ``parmca bench hybrid``
#: at 10^6 zones + 10^6 square automata gives 15 ms for the zones and 59 ms for the
#: automata per step on 2 ranks (BENCHMARKS.md).
COST_PER_ITEM = {"grid": 1.0, "mca": 4.0}

#: Fewest columns a rank may own in a region; below that the ghost strips of both
#: neighbours would overlap.
MIN_COLUMNS_PER_RANK = 4

PLACEMENTS = ("auto", "shared", "split")


class LayoutError(ValueError):
    """The requested rank count or placement cannot be realised for this medium."""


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
    """

    name: str
    columns: int
    items_per_column: float
    x_min: float
    x_max: float
    substeps: int = 1
    z_min: float = 0.0
    z_max: float = 0.0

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


@dataclass(frozen=True)
class MatchingLine:
    """A vertical line x = ``x`` where a grid region meets an MCA region.

    ``grid_rank`` and ``mca_rank`` are the ranks (in the layout's communicator) that
    own the grid column and the automaton column touching the line; they carry out
    the coupling step between them.
    """

    x: float
    grid_side: str  # "left" or "right" of the line
    grid_rank: int
    mca_rank: int


@dataclass(frozen=True)
class HorizontalMatchingLine:
    """A horizontal line z = ``z`` where a grid region meets an MCA region, both spanning
    the same x range.

    Every rank of each region owns a piece of the line: ``grid_ranks`` and ``mca_ranks``
    (ranks in the layout's communicator, left to right) exchange the interface data of
    the x ranges they share (:mod:`parmca.coupling.horizontal`).
    """

    z: float
    grid_side: str  # "above" or "below" the line
    grid_ranks: tuple
    mca_ranks: tuple


def split_columns(columns: int, parts: int) -> tuple:
    """Split ``columns`` into ``parts`` contiguous ranges whose sizes differ by at most 1."""
    edges = [(columns * k) // parts for k in range(parts + 1)]
    return tuple((edges[k], edges[k + 1]) for k in range(parts))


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
    """

    comm: MPI.Comm | None
    regions: tuple
    placement: str = "auto"
    size: int = 0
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
            p = len(self.groups[r.name])
            if r.columns < p * MIN_COLUMNS_PER_RANK:
                raise LayoutError(
                    f"the {r.name} region has {r.columns} columns, too few for {p} ranks "
                    f"(at least {MIN_COLUMNS_PER_RANK} per rank): run on at most "
                    f"{max(1, r.columns // MIN_COLUMNS_PER_RANK)} ranks or refine the region")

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
            if rank in members:
                cart = sub.Create_cart([len(members)], periods=[False], reorder=False)
                sub.Free()
                out[r.name] = StripDecomposition(cart, r.columns, split_columns(r.columns, len(members)),
                                                 tuple(members), cart.Get_rank())
        return out

    def _find_matching_lines(self) -> list:
        lines = []
        for a, b in zip(self.regions[:-1], self.regions[1:]):
            if {a.name, b.name} != {"grid", "mca"}:
                continue
            tol = 1e-9 * max(1.0, abs(a.x_min), abs(a.x_max))
            if np.isclose(a.x_min, b.x_min, rtol=0, atol=tol) and np.isclose(a.x_max, b.x_max, rtol=0, atol=tol):
                tol = 1e-9 * max(1.0, abs(a.z_min))
                # stacked from the top down: a above b
                if not np.isclose(a.z_min, b.z_max, rtol=0, atol=tol):
                    raise LayoutError(f"regions {a.name} and {b.name} do not touch: z_min = {a.z_min} vs "
                                      f"z_max = {b.z_max}")
                lines.append(HorizontalMatchingLine(a.z_min, "above" if a.name == "grid" else "below",
                                                    tuple(self.groups["grid"]), tuple(self.groups["mca"])))
                continue
            if not np.isclose(a.x_max, b.x_min, rtol=0, atol=1e-9 * max(1.0, abs(a.x_max))):
                raise LayoutError(f"regions {a.name} and {b.name} do not touch: x_max = {a.x_max} vs x_min = {b.x_min}")
            grid_ranks, mca_ranks = self.groups["grid"], self.groups["mca"]
            if a.name == "grid":
                lines.append(MatchingLine(a.x_max, "left", grid_ranks[-1], mca_ranks[0]))
            else:
                lines.append(MatchingLine(a.x_max, "right", grid_ranks[0], mca_ranks[-1]))
        return lines

    # -- queries -----------------------------------------------------------------
    def has(self, name: str) -> bool:
        """Does this rank own a strip of region ``name``?"""
        return name in self.decompositions

    def strip(self, name: str) -> StripDecomposition:
        """This rank's strip of region ``name``."""
        return self.decompositions[name]

    def expected_load(self) -> list:
        """Expected cost per rank (arbitrary units: grid-zone updates per step)."""
        load = [0.0] * self.size
        for r in self.regions:
            members = self.groups[r.name]
            for k, (a, b) in zip(members, split_columns(r.columns, len(members))):
                load[k] += r.item_cost * (b - a) * r.items_per_column
        return load

    def describe(self) -> str:
        """Human-readable summary (printed by ``parmca check``, stored in the output)."""
        lines = [f"{self.size} rank(s), placement {self.chosen}"]
        for r in self.regions:
            members = self.groups[r.name]
            parts = ", ".join(f"rank {k}: columns {a}-{b - 1}"
                              for k, (a, b) in zip(members, split_columns(r.columns, len(members))))
            lines.append(f"  {r.name}: {r.columns} columns x {r.items_per_column:g} items; {parts}")
        for m in self.matching_lines:
            if isinstance(m, HorizontalMatchingLine):
                lines.append(f"  matching line z = {m.z:g} m: grid {m.grid_side}, grid ranks "
                             f"{', '.join(map(str, m.grid_ranks))} <-> mca ranks {', '.join(map(str, m.mca_ranks))} "
                             f"(each pair sharing an x range)")
                continue
            lines.append(f"  matching line x = {m.x:g} m: grid on the {m.grid_side}, "
                         f"grid rank {m.grid_rank} <-> mca rank {m.mca_rank}")
        load = self.expected_load()
        mean = sum(load) / len(load)
        lines.append("  expected load per rank: " + ", ".join(
            f"{k}: {v / mean:.2f}" for k, v in enumerate(load)) + " (1.00 = mean)")
        return "\n".join(lines)
