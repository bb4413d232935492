"""The automata's ghost band as `parmca check` reports it (:func:`parmca.mca.migration.ghost_depth`)
against the automata :func:`parmca.mca.migration.ghost_sends` actually sends.

Reference: the sends themselves, counted on an undisturbed lattice around a block in the
middle of it (skins chosen so that no centre lies exactly on the band's edge, where the
count is decided by rounding and by the smallest motion)."""
import numpy as np
import pytest

from parmca.mca.migration import ghost_depth, ghost_sends
from parmca.mca.packing import centres, geometry


@pytest.mark.parametrize("packing, skin", [("square", 0.2), ("square", 0.3), ("hex", 0.25), ("hex", 0.45)])
def test_ghost_depth_is_what_the_neighbours_send(packing, skin):
    d = 1.0
    s = geometry(packing, d).row_spacing
    nrows = 16
    z1 = 0.0
    z0 = z1 - d - (nrows - 1) * s
    _, x, z, col, row = centres(packing, d, 0.0, 16.0, z0, z1)
    band = d * (1.0 + skin) + skin * d  # the solver's band (MCASpec: r_cut + skin d)
    # a block of columns 6-9 and rows 6-9 (rows counted from the top); its z-edges half-way between rows
    zc = lambda k: z1 - 0.5 * d - k * s
    box = (6.0, 10.0, zc(9) - 0.5 * s, zc(6) + 0.5 * s)
    inside = lambda b: (x >= b[0]) & (x < b[1]) & (z >= b[2]) & (z < b[3])
    depth_x, depth_z = ghost_depth(packing, skin)
    rows_in_box, cols_in_box = 4, 4
    for dx, dz in ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, 1)):
        # the neighbour at (dx, dz) of the block sends to it the rows near the shared edge
        w, h = box[1] - box[0], box[3] - box[2]
        nb = (box[0] + dx * w, box[1] + dx * w, box[2] + dz * h, box[3] + dz * h)
        own = np.nonzero(inside(nb))[0]
        (sent,) = ghost_sends(x[own], z[own], nb, band, [(-dx, -dz, None)])
        expected = {(1, 0): depth_x * rows_in_box, (0, 1): depth_z * cols_in_box, (1, 1): None}[(abs(dx), abs(dz))]
        if expected is None:  # a corner: columns of the band in those rows of the band
            rows_sent = len(np.unique(row[own][sent]))
            assert rows_sent == depth_z, (dx, dz)
            assert len(sent) == pytest.approx(depth_x * depth_z, abs=0.5), (dx, dz)
        else:
            assert len(sent) == expected, (dx, dz, len(sent), expected)


def test_default_band_of_both_packings():
    assert ghost_depth("square", 0.25) == (2.0, 2.0)
    assert ghost_depth("hex", 0.25) == (1.5, 2.0)
