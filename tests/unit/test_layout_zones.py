"""The zone exchange's pairs of ranks, planned from a layout built in-process
(:class:`parmca.coupling.zone.ZonePartners`): each stretch of a zone edge is traded by
its two owners only, and a rank that holds nothing of an edge exchanges nothing."""
import numpy as np
import pytest

from parmca.case import load_case
from parmca.check import check_report, layout_for
from parmca.coupling.zone import ZonePartners, zone_contacts
from parmca.layout import LayoutError

#: inclusion-plane-p at 10 m: grid 80 x 100 zones over x [-400, 400] m, z [-1000, 0] m;
#: the zone x [-100, 100] m, z [-600, -400] m (20 x 20 automata, 80 contacts)
CASE = ("grid.dx=10", "mca.d=10")


def plan(ranks, *extra):
    case = load_case("inclusion-plane-p", list(CASE + extra))
    lay = layout_for(case, ranks)
    ext = {r.name: r for r in lay.regions}
    zc = zone_contacts(case, ext["grid"], ext["mca"])
    return zc, ZonePartners(zc, lay), lay


def brute_force(zc, p):
    """The pairs from their definition, contact by contact and node by node."""
    forces, velocities = {}, {}
    for c in range(len(zc.gid)):
        r = int(p.contact_owner[c])
        for node in zc.nodes[c]:
            g = int(p.node_owner[node])
            forces.setdefault((r, g), set()).add(c)
            velocities.setdefault((g, r), set()).add(int(node))
    return forces, velocities


@pytest.mark.parametrize("ranks, extra", [
    (2, ("layout.placement='shared'",)),
    (4, ("layout.placement='shared'", "layout.grid_blocks=[2,2]", "layout.mca_blocks=[2,2]")),
    (4, ("layout.placement='split'", "layout.grid_blocks=[1,3]")),
    (6, ("layout.placement='shared'", "layout.grid_blocks=[3,2]", "layout.mca_blocks=[3,2]"))])
def test_each_stretch_is_exchanged_by_its_two_owners_only(ranks, extra):
    zc, p, _ = plan(ranks, *extra)
    assert len(zc.gid) == 80
    forces, velocities = brute_force(zc, p)
    assert {k: list(v) for k, v in p.forces.items()} == {k: sorted(v) for k, v in forces.items()}
    assert {k: list(v) for k, v in p.velocities.items()} == {k: sorted(v) for k, v in velocities.items()}
    # every contact is held once, every node owned once, and the messages carry nothing else
    assert sorted(np.concatenate([p.contacts_of(k) for k in range(ranks)])) == list(range(80))
    assert sorted(np.concatenate([p.nodes_of(k) for k in range(ranks)])) == list(range(len(zc.node_keys)))
    sent = sum(p.traffic(k)[1] for k in range(ranks))
    across = sum(16 * len(v) for (a, b), v in list(p.forces.items()) + list(p.velocities.items()) if a != b)
    assert sent == across


def test_a_rank_with_nothing_of_a_zone_edge_exchanges_nothing():
    """4 ranks split: the grid on 1 x 3 blocks (node rows 0-32, 33-65, 66-100) and the
    automata on one rank. The zone's edge nodes (rows 39-61) lie on the middle block
    only: the bottom and top grid blocks have no partner and send nothing, the middle one
    trades with the automata's rank alone."""
    zc, p, lay = plan(4, "layout.placement='split'", "layout.grid_blocks=[1,3]")
    assert lay.chosen == "split" and lay.groups == {"grid": [0, 1, 2], "mca": [3]}
    assert zc.node_row.min() == 39 and zc.node_row.max() == 61
    assert p.partners(0) == p.partners(2) == []
    assert p.traffic(0) == p.traffic(2) == (0, 0)
    assert p.partners(1) == [3] and p.partners(3) == [1]
    assert set(p.forces) == {(3, 1)} and set(p.velocities) == {(1, 3)}
    assert p.traffic(3) == (1, 80 * 16) and p.traffic(1) == (1, len(zc.node_keys) * 16)
    text = "\n".join(p.describe())
    assert "1: 0/164 -> 3 (1, 2624 B); 3: 80/0 -> 1 (1, 1280 B)" in text
    assert "2 other rank(s) hold nothing of an edge and exchange nothing" in text


def test_blocks_of_zone_automata_are_allowed_and_checked():
    """The automata of a zone on 2 x 2 blocks: the layout accepts them, and ``parmca
    check`` prints each rank's contacts, edge nodes and partners; a shape the zone's
    packing cannot hold is refused naming the key."""
    case = load_case("inclusion-plane-p", list(CASE + ("layout.grid_blocks=[2,2]", "layout.mca_blocks=[2,2]")))
    text = check_report(case, None, ranks=4)
    lines = text.splitlines()
    k = next(i for i, t in enumerate(lines) if t.startswith("edge partners"))
    assert "80 zone contacts held by 4 rank(s), their 164 grid nodes by 4" in lines[k]
    assert lines[k + 1].split()[:4] == ["0:", "20/39", "->", "1,2"]
    with pytest.raises(LayoutError, match=r"layout.mca_blocks"):
        layout_for(load_case("inclusion-plane-p", list(CASE + ("layout.mca_blocks=[1,8]",))), 8)
