"""Layout: splitting regions over ranks by expected cost, matching-line partners."""
import pytest
from mpi4py import MPI

from parmca.layout import COST_PER_ITEM, Layout, LayoutError, RegionExtent, split_columns


def test_split_columns_covers_everything_evenly():
    for n, p in [(10, 3), (7, 7), (1000, 4)]:
        parts = split_columns(n, p)
        assert parts[0][0] == 0 and parts[-1][1] == n
        assert all(a[1] == b[0] for a, b in zip(parts[:-1], parts[1:]))
        sizes = [b - a for a, b in parts]
        assert max(sizes) - min(sizes) <= 1


def test_one_rank_in_process_layout():
    lay = Layout(MPI.COMM_SELF, [RegionExtent("grid", 40, 20, 0.0, 400.0)])
    s = lay.strip("grid")
    assert (s.start, s.stop, s.left, s.right) == (0, 40, MPI.PROC_NULL, MPI.PROC_NULL)
    assert lay.expected_load() == [40 * 20 * COST_PER_ITEM["grid"]]


def hybrid(grid_cols, mca_cols, rows=100):
    return [RegionExtent("grid", grid_cols, rows, -1.0, 0.0), RegionExtent("mca", mca_cols, rows, 0.0, 1.0)]


def test_shared_placement_balances_any_cost_ratio():
    lay = Layout(None, hybrid(100, 100), "shared", size=2)
    load = lay.expected_load()
    assert load[0] == load[1]
    (line,) = lay.matching_lines
    assert line.grid_side == "left" and line.grid_rank == 1 and line.mca_rank == 0


def test_split_placement_sizes_groups_by_cost():
    # mca costs COST_PER_ITEM["mca"] per item: this many grid columns vs 100 mca columns is a 1:1 split
    grid_cols = int(100 * COST_PER_ITEM["mca"] / COST_PER_ITEM["grid"])
    lay = Layout(None, hybrid(grid_cols, 100), "auto", size=2)
    assert lay.chosen == "split"
    assert lay.groups == {"grid": [0], "mca": [1]}
    load = lay.expected_load()
    assert abs(load[0] - load[1]) / load[0] < 0.05


def test_auto_falls_back_to_shared_when_split_is_unbalanced():
    lay = Layout(None, hybrid(100, 100), "auto", size=2)
    assert lay.chosen == "shared"


def test_too_many_ranks_is_a_clear_error():
    with pytest.raises(LayoutError, match="too few for 8 ranks"):
        Layout(None, [RegionExtent("grid", 20, 10, 0.0, 1.0)], size=8)


def test_regions_must_touch():
    with pytest.raises(LayoutError, match="do not touch"):
        Layout(None, [RegionExtent("grid", 20, 10, 0.0, 1.0), RegionExtent("mca", 20, 10, 1.5, 2.0)], size=1)


def test_bad_placement_name():
    with pytest.raises(LayoutError, match="allowed: auto, shared, split"):
        Layout(None, hybrid(10, 10), "round-robin", size=2)


def test_stacked_regions_meet_at_a_horizontal_line():
    from parmca.layout import HorizontalMatchingLine
    regions = [RegionExtent("mca", 80, 50, -400.0, 400.0, z_min=-500.0, z_max=0.0),
               RegionExtent("grid", 80, 50, -400.0, 400.0, z_min=-1000.0, z_max=-500.0)]
    lay = Layout(None, regions, "split", size=4)
    (line,) = lay.matching_lines
    assert isinstance(line, HorizontalMatchingLine)
    assert line.z == -500.0 and line.grid_side == "below"
    assert set(line.grid_ranks) | set(line.mca_ranks) == {0, 1, 2, 3}
    assert "matching line z = -500 m: grid below" in lay.describe()
