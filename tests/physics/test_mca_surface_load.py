"""The extrapolated surface load of the automata (``MCASpec.surface_load``,
parmca/mca/loads.py, docs/mca-dispersion.md section 6).

A line load on the top row acts on the top automata's centres, half a row spacing below
the material surface; with ``surface_load = "extrapolated"`` it is put on the three top
rows with the weights of the quadratic extrapolation of their centres to the surface
(15/8, -5/4, 3/8) and spread along each row as (1 - 2a, a, a). The modal analysis
(tests/physics/test_mca_dispersion.py, ``test_extrapolated_load_fixes_the_vertical_response``)
shows the Rayleigh wave's vertical response within 1 % of the continuum's up to 11.5
automata per Rayleigh wavelength with it. Here: the weights the solver uses are those of
the analysis, they carry the whole load (the momentum put in is the load's), the default
is today's load, and bad values are refused. The Lamb misfit (pure automata, 23 automata
per S wavelength, hexagonal, nu 0.3: 0.043 against 0.082 with the centre load) is a
full-size run (``PARMCA_TEST_FULL=1``, 40 CPU s).
"""
import numpy as np
import pytest

from parmca.loads import Force
from parmca.mca import MCASpec
from parmca.mca.loads import SURFACE_LOAD_ROWS, SURFACE_LOAD_SPREAD, source_weights
from parmca.mca.packing import geometry
from tests.sizes import full_only


def spec_for(packing, surface_load, top="free"):
    x0 = -10.0 - (0.5 if packing == "square" else 0.25)
    return MCASpec(packing=packing, d=1.0, x0=x0, x1=x0 + 20.0, z0=-10.0, z1=0.0, rho=2000.0, vp=1732.05,
                   vs=1000.0, boundaries={"top": top}, surface_correction=True, surface_load=surface_load)


def weights(spec, x=0.0, z=0.0):
    g = geometry(spec.packing, spec.d)
    return source_weights(spec, g, spec.ncols, spec.nrows,
                          Force(x=x, z=z, direction=(0.0, -1.0), magnitude=1.0, stf=lambda t: 1.0))


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_extrapolated_weights_are_the_analysis(packing):
    spec = spec_for(packing, "extrapolated")
    gids, w = weights(spec)
    assert w.sum() == pytest.approx(1.0, abs=1e-14)  # the whole load: momentum in = impulse of the load
    nrows = spec.nrows
    rows, cols = gids % nrows, gids // nrows
    a = SURFACE_LOAD_SPREAD[packing]
    c0 = cols[(rows == 0) & (w == w[rows == 0].max())][0]
    for r, wr in enumerate(SURFACE_LOAD_ROWS):
        on = rows == r
        assert w[on].sum() == pytest.approx(wr, abs=1e-14)
        # the spread (1 - 2a, a, a) at 0, -d, +d: row 0 and 2 on the centres below the
        # load; hexagonal row 1 (offset by d/2) the hats' halves on either side
        got = dict(zip((cols[on] - c0).tolist(), w[on].tolist()))
        if packing == "square" or r != 1:
            want = {0: wr * (1 - 2 * a), -1: wr * a, 1: wr * a}
        else:
            # row 1's automata at x = -1.5, -0.5, 0.5, 1.5 (hex odd rows are shifted by +d/2)
            want = {-2: wr * a / 2, -1: wr * (1 - a) / 2, 0: wr * (1 - a) / 2, 1: wr * a / 2}
        assert got.keys() == want.keys()
        for k in want:
            assert got[k] == pytest.approx(want[k], abs=1e-14)


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_centre_load_and_other_rows_unchanged(packing):
    centre = spec_for(packing, "centre")
    g, w = weights(centre)
    assert np.all(g % centre.nrows == 0) and np.all(w > 0) and w.sum() == pytest.approx(1.0)
    ext = spec_for(packing, "extrapolated")
    # a load below the top row, and one on a top that is no free surface, keep the centre load
    zdeep = -0.5 - 3 * geometry(packing, 1.0).row_spacing
    for a_, b_ in ((weights(centre, z=zdeep), weights(ext, z=zdeep)),
                   (weights(spec_for(packing, "centre", top="fixed")), weights(spec_for(packing, "extrapolated",
                                                                                         top="fixed")))):
        assert np.array_equal(a_[0], b_[0]) and np.array_equal(a_[1], b_[1])


def test_bad_surface_load_is_refused():
    with pytest.raises(ValueError, match="surface_load.*'centre', 'extrapolated'"):
        spec_for("square", "surface")


@full_only
def test_extrapolated_load_lamb_misfit_hex():
    """Pure-automata Lamb at 23 automata per S wavelength (docs/mca-dispersion.md section 6
    set-up: d = 1, corrected mass, receivers 3, 5, 7, 10 S wavelengths out on the top
    row against ``lamb_velocity(x, -d/2)``), hexagonal, nu = 0.3: misfit 0.043 with the
    extrapolated load and the blend of nu 0.3 (0.041 with the former blend 0.535; 0.082
    with the centre load); bound 0.05, issue 16's target."""
    from parmca.mca.examples import lamb_half_space_misfit
    misfit, each = lamb_half_space_misfit("hex", 0.3)
    print(f"hex nu 0.3 extrapolated load: misfit {misfit:.4f}, per receiver {np.round(each, 4)}")
    assert misfit < 0.05
