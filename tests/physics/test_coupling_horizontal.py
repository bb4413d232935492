"""Plane waves crossing a horizontal matching line (``medium.stacking = "z"``).

Reference: the same case with the whole medium made of the region where the wave
starts, as for the vertical line (:mod:`tests.physics.test_coupling_plane`): the
reflected wave (hybrid minus reference at receivers on the source side, in a window
around the arrival time of a reflection from the line) stays below 1% of the incident
peak, and the transmitted pulse 25 and 50 m behind the line differs from the reference
by less than 2% (normalised L2 over the pulse window).

The built-in cases send the wave up from the bottom with square automata. The
hexagonal cases send it down from the top so that the reference has the hybrid's
lattice: hexagonal rows run parallel to the line, the row next to it half a row from
it. Above the line that fixes the layer height (d/2 + (n - 1/2) sqrt(3)/2 d, here
n = 138 rows: 597.89 m); below it the lattice is placed from the line
(:func:`parmca.geometry.mca_bounds`), so that the reference for automata below the line
is the grid above.

Measured (2-core Xeon VM, this version), reflected R / transmitted T: P, square, both
ways 0.24% / 0.14%; S, square, both ways 0.43% / 1.1%; P, hex,
grid to MCA 0.21% / 0.07%, MCA to grid 0.21% / 0.14%; S, hex, grid to MCA 0.43% /
0.62%, MCA to grid 0.44% / 0.15%; half the pitch, two sub-steps: P, square, 0.10% /
0.12%, P, hex, 0.10% / 0.10%; with the
grid's corrected mass (``grid.mass = "corrected"``), P grid to MCA 0.22% / 0.18%, S MCA
to grid 0.37% / 0.96%. (The hexagonal T were 0.9%, 1.8% and 1.4% while automata
receivers read a kernel average whose centroid lay off the receiver; they now read the
lattice interpolant, exact for linear fields.) Automata smaller than the pitch take
``dx / d`` sub-steps there too, with the grid's two node rows next to the line.
"""
import numpy as np
import pytest

from parmca.case import load_case
from tests.physics.coupling_helpers import hybrid_and_reference, momentum_change, window

#: hexagonal layer of n = 138 rows above the line: d/2 + 137.5 sqrt(3)/2 d with d = 5 m
HEX_LAYER = float(2.5 + 137.5 * np.sqrt(3.0) / 2.0 * 5.0)
FROM_TOP = ("sources.0.side=top", "boundaries.top=free", "boundaries.bottom=absorbing")


def crossing_metrics(name, overrides=(), reference_overrides=()):
    case = load_case(name, overrides)
    m = case.medium
    src = case.sources[0]
    from_top = src.side == "top"
    region = m.regions[0] if from_top else m.regions[-1]
    (case, t, vh, _), (_, tr, vr, _) = hybrid_and_reference(name, overrides, region, reference_overrides)
    comp = 1 if src.component == "normal" else 0
    mat = case.materials[m.material]
    v = mat.vp if comp == 1 else mat.vs
    z_m = m.matching_lines[0]
    delay = 1.2 / src.frequency
    names, pos = case.receiver_points()
    # distance from the loaded side, of the receivers and of the line
    dist = -pos[:, 1] if from_top else pos[:, 1] + m.depth
    d_line = -z_m if from_top else z_m + m.depth
    refl, trans = {}, {}
    for k, nm in enumerate(names):
        incident = np.abs(vr[k, :, comp]).max()
        if dist[k] < d_line:
            w = window(t, (2 * d_line - dist[k]) / v + delay, 1.0 / src.frequency)
            refl[nm] = np.abs(vh[k, w, comp] - vr[k, w, comp]).max() / incident
        elif dist[k] - d_line <= 50.0:
            w = window(t, dist[k] / v + delay, 1.0 / src.frequency)
            trans[nm] = np.linalg.norm(vh[k, w, comp] - vr[k, w, comp]) / np.linalg.norm(vr[k, w, comp])
    return refl, trans


CASES = {
    "p-grid-to-mca-square": ("plane-p-grid-to-mca-horizontal", (), ()),
    "p-mca-to-grid-square": ("plane-p-mca-to-grid-horizontal", (), ()),
    "s-grid-to-mca-square": ("plane-s-grid-to-mca-horizontal", (), ()),
    "s-mca-to-grid-square": ("plane-s-grid-to-mca-horizontal", ('medium.regions=["grid", "mca"]',), ()),
    # grid above, hexagonal automata below: the wave comes down from the top in the grid
    "p-grid-to-mca-hex": ("plane-p-mca-to-grid-horizontal", ("mca.packing=hex",) + FROM_TOP, ()),
    # hexagonal automata above (n = 138 rows), grid below: the wave comes down in the automata
    "p-mca-to-grid-hex": ("plane-p-grid-to-mca-horizontal",
                          ("mca.packing=hex", f"medium.matching_lines=[{-HEX_LAYER!r}]",
                           f"medium.depth={HEX_LAYER + 600.0!r}") + FROM_TOP, ("medium.depth=1200.0",)),
    "s-grid-to-mca-hex": ("plane-s-grid-to-mca-horizontal",
                          ("mca.packing=hex", 'medium.regions=["grid", "mca"]') + FROM_TOP, ()),
    # automata half the pitch: two sub-steps per grid step for them and the grid's two rows
    "p-grid-to-mca-square-half": ("plane-p-grid-to-mca-horizontal", ("mca.d=2.5",), ()),
    "p-grid-to-mca-hex-half": ("plane-p-mca-to-grid-horizontal", ("mca.packing=hex", "mca.d=2.5") + FROM_TOP, ()),
    "s-mca-to-grid-hex": ("plane-s-grid-to-mca-horizontal",
                          ("mca.packing=hex", f"medium.matching_lines=[{-HEX_LAYER!r}]",
                           f"medium.depth={HEX_LAYER + 600.0!r}") + FROM_TOP, ("medium.depth=1200.0",)),
    # the grid's dispersion-corrected mass: the line's reactions enter F before F/m
    "p-grid-to-mca-square-corrected": ("plane-p-grid-to-mca-horizontal", ("grid.mass=corrected",), ()),
    "s-mca-to-grid-square-corrected": ("plane-s-grid-to-mca-horizontal",
                                       ('medium.regions=["grid", "mca"]', "grid.mass=corrected"), ()),
}


@pytest.mark.parametrize("key", list(CASES))
def test_plane_wave_crosses_a_horizontal_line_unchanged(key):
    name, over, ref_over = CASES[key]
    refl, trans = crossing_metrics(name, over, ref_over)
    print(f"{key}: R {max(refl.values()):.4f}, T {max(trans.values()):.4f}")
    assert refl and trans
    assert max(refl.values()) < 0.01, f"reflected amplitude / incident: {refl}"
    assert max(trans.values()) < 0.02, f"transmitted pulse misfit: {trans}"


@pytest.mark.parametrize("packing, name", [("square", "plane-p-grid-to-mca-horizontal"),
                                           ("hex", "plane-p-mca-to-grid-horizontal")])
def test_momentum_is_conserved_to_round_off(packing, name):
    """Newton's third law across the horizontal line: with free sides and random
    velocities everywhere, nodes and automata together keep their momentum to round-off
    (automata above the line in square packing, below it in hexagonal packing)."""
    from mpi4py import MPI

    from parmca.model import Model

    case = load_case(name, ("medium.x_min=-100.0", "medium.x_max=100.0", "medium.depth=200.0",
                            "medium.matching_lines=[-100.0]", "boundaries.top=free", "boundaries.bottom=free",
                            "sources=[]", "receivers=[]", "time.duration=0.25", f"mca.packing={packing}"))
    model = Model(case, MPI.COMM_SELF)
    assert model.couplings[0].nc > 0
    dp, scale, steps = momentum_change(model)
    assert steps >= 250
    assert np.all(np.abs(dp) < 1e-12 * scale), f"momentum change {dp} of scale {scale:.3g}"
