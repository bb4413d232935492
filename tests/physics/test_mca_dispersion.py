"""Bloch-wave analysis of the MCA packings (parmca/mca/dispersion.py, docs/mca-dispersion.md).

Reference: the continuum speeds ``c_p``, ``c_s`` and the Rayleigh speed
:func:`parmca.reference.rayleigh_speed`. Method: the couplings are read off the solver's
own force evaluation (one degree of freedom moved on a patch), the plane-wave and
Rayleigh frequencies are the eigenvalues of their Bloch sums, leapfrog maps them to the
discrete ones. Checked against plane waves measured in the solver
(tests/physics/test_mca_waves.py): the predicted phase errors agree with the measured
ones to 1e-6 (a hundredth of the errors themselves), so the analysis is the scheme's.

What it establishes (numbers at 20 automata per wavelength, courant 0.8):

* lumped mass (the code today): the phase errors of P, S and Rayleigh waves are of
  second order in d on both packings (log2 of the ratio 10 -> 20 -> 40 automata per
  wavelength within 0.1 of 2);
* the mass Laplacian blend ``alpha`` of the linked pairs (the analysis' candidate
  correction) has one value per packing and Poisson ratio that removes the Rayleigh
  wave's (k d)^2 error: its phase error then falls at fourth order (ratio > 2^3.5);
* on the square packing at nu = 1/4, the normal-only blend alpha_n = 1 removes the
  (k d)^2 error of BOTH body waves in every direction (semi-discrete); at nu = 0.3 it
  does not for P (the many-body term's share), which no pair-normal blend can fix;
* the blend leaves the stable step unchanged as long as the rotational optical mode
  stays the fastest: the translational maximum grows by ``(1 + 4 alpha/3)`` on the
  square, less on the hexagonal packing.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from parmca.mca import dispersion as Dp

VS = 1000.0
NUS = {0.25: math.sqrt(3.0), 0.3: math.sqrt(3.5)}


@pytest.fixture(scope="module")
def blocks():
    cache = {}

    def get(packing, nu=0.25, courant=0.8):
        key = (packing, nu, courant)
        if key not in cache:
            cache[key] = Dp.coupling_blocks(packing, VS * NUS[nu], VS, courant=courant)
        return cache[key]
    return get


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_couplings_are_conservative_and_translation_free(blocks, packing):
    cb = blocks(packing)
    bb = {(round(dx, 6), round(dz, 6)): B for dx, dz, B in cb.bulk}
    scale = max(np.abs(B).max() for B in bb.values())
    # K symmetric and translation-invariant: the block of -r is the transpose of that of r
    for (dx, dz), B in bb.items():
        assert np.abs(bb[(round(-dx, 6), round(-dz, 6))] - B.T).max() < 1e-7 * scale
    # a rigid translation is force free, a rigid rotation (u = w x r, phi = w) too
    assert np.abs(sum(B[:, :2] for B in bb.values())).max() < 1e-7 * scale
    rot = sum(B @ np.array([-dz, dx, 1.0]) for (dx, dz), B in bb.items())
    reach = max(math.hypot(dx, dz) for dx, dz in bb)  # the terms are up to scale * reach
    assert np.abs(rot).max() < 1e-7 * scale * reach
    # the reach of the many-body term: the fourth row below the surface is bulk already
    s3 = {(round(dx, 6), round(dz, 6)): B for dx, dz, dr, B in cb.surface[3]}
    assert set(s3) == set(bb)
    assert max(np.abs(s3[k] - bb[k]).max() for k in bb) < 1e-7 * scale
    # and the top row is not (missing slots, surface correction)
    assert len(cb.surface[0]) < len(cb.bulk)


@pytest.mark.parametrize("packing,mode,angle", [("square", "P", 0), ("square", "S", 45), ("hex", "S", 30)])
def test_analysis_predicts_the_measured_plane_wave(blocks, packing, mode, angle):
    from tests.physics.test_mca_waves import PPW, VP as VPW, VS as VSW, measured_speed
    assert VSW == VS and VPW == pytest.approx(VS * NUS[0.25], rel=1e-15)
    c, resid = measured_speed(packing, mode, angle)
    assert resid < 0.02
    err = Dp.body_phase_errors(blocks(packing, 0.25, 0.9), PPW, angle)
    pred = err[1] if mode == "P" else err[0]
    meas = c / (VPW if mode == "P" else VSW) - 1.0
    print(f"{packing} {mode} {angle} deg: measured {100 * meas:+.5f}%, predicted {100 * pred:+.5f}%")
    # the errors are 0.1-0.7%: agreement to 2e-5 is a thirtieth of the smallest
    assert abs(meas - pred) < 2e-5


def _order(e):
    return np.log2(np.abs(np.asarray(e[:-1]) / np.asarray(e[1:])))


@pytest.mark.parametrize("packing", ["square", "hex"])
@pytest.mark.parametrize("nu", [0.25, 0.3])
def test_lumped_mass_is_second_order(blocks, packing, nu):
    cb = blocks(packing, nu)
    ppws = (10, 20, 40)
    ray = [Dp.rayleigh_phase_error(cb, n) for n in ppws]
    print(f"{packing} nu {nu}: Rayleigh {[f'{100 * e:+.4f}%' for e in ray]}")
    assert all(e < 0 for e in ray)  # late: the lag
    assert np.all(np.abs(_order(ray) - 2.0) < 0.1)
    for angle in (0, 30, 45):
        s, p = zip(*[Dp.body_phase_errors(cb, n, angle) for n in ppws])
        print(f"   {angle} deg: S {[f'{100 * e:+.4f}%' for e in s]}, P {[f'{100 * e:+.4f}%' for e in p]}")
        assert all(e < 0 for e in p)
        assert np.all(np.abs(_order(p) - 2.0) < 0.1)
        assert np.all(np.abs(_order(s) - 2.0) < 0.1)


@pytest.mark.parametrize("packing,nu,lo,hi", [("square", 0.25, 0.35, 0.40), ("square", 0.3, 0.33, 0.38),
                                              ("hex", 0.25, 0.53, 0.58), ("hex", 0.3, 0.50, 0.55)])
def test_rayleigh_blend_gives_fourth_order(blocks, packing, nu, lo, hi):
    cb = blocks(packing, nu)
    alpha = brentq(lambda a: Dp.rayleigh_phase_error(cb, 40, a), 0.0, 1.5, xtol=1e-5)
    print(f"{packing} nu {nu}: Rayleigh blend {alpha:.4f}")
    assert lo < alpha < hi
    e = [Dp.rayleigh_phase_error(cb, n, alpha) for n in (10, 20)]
    e0 = [Dp.rayleigh_phase_error(cb, n) for n in (10, 20)]
    print(f"   phase error 10, 20 per wavelength: lumped {e0}, blend {e}")
    assert np.log2(e[0] / e[1]) > 3.5
    assert abs(e[1]) < 0.05 * abs(e0[1])


@pytest.mark.parametrize("packing,nu", [("square", 0.15), ("hex", 0.35)])
def test_rayleigh_blend_table_is_the_analysis(packing, nu):
    """:data:`parmca.stability.RAYLEIGH_BLEND` (the solvers' default blend) holds the zero
    of the Rayleigh phase error at 40 per wavelength (courant 0.8), as the test above
    finds it, at two nodes of the table off the nu 0.25-0.3 of the others; and between
    nodes the interpolation is within 0.003 of it (nu 0.325)."""
    from parmca.stability import rayleigh_blend
    for n in (nu, 0.325):
        vp = VS * math.sqrt((2 - 2 * n) / (1 - 2 * n))
        cb = Dp.coupling_blocks(packing, vp, VS, courant=0.8)
        alpha = brentq(lambda a: Dp.rayleigh_phase_error(cb, 40, a), 0.0, 1.5, xtol=1e-5)
        print(f"{packing} nu {n}: Rayleigh blend {alpha:.4f}, table {float(rayleigh_blend(packing, n)):.4f}")
        assert abs(float(rayleigh_blend(packing, n)) - alpha) < (1e-4 if n == nu else 3e-3)


def test_square_normal_blend_removes_both_body_wave_errors_at_quarter_poisson(blocks):
    cb = blocks("square", 0.25)
    for angle in (0, 30, 45):
        s, p = zip(*[Dp.body_phase_errors(cb, n, angle, (1.0, 0.0), time=False) for n in (10, 20, 40)])
        print(f"{angle} deg, alpha_n 1: S {s}, P {p}")
        assert np.all(_order(p) > 3.5)
        if angle:  # along the axes the S wave has no (k d)^2 error to start with
            assert np.all(_order(s) > 3.5)
    # at nu = 0.3 the many-body term adds a P error the pair-normal blend does not see
    p = [Dp.body_phase_errors(blocks("square", 0.3), n, 0, (1.0, 0.0), time=False)[1] for n in (10, 20, 40)]
    assert abs(_order(p)[-1] - 2.0) < 0.2  # 20 -> 40 per wavelength (10 -> 20: 2.3, the k^4 term)


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_blend_and_the_stable_step(blocks, packing):
    cb = blocks(packing)
    th = np.linspace(-math.pi, math.pi, 25)

    def maxima(alpha):
        w = np.array([Dp.bulk_omegas(cb, a, b, alpha, time=False) for a in th for b in th])
        return w[:, 1].max(), w[:, 2].max()
    t0, r0 = maxima(0.0)
    # the rotational optical mode (all automata spinning alike) sets the step today
    rot = {"square": 24.0, "hex": 28.8}[packing]
    assert (r0 / VS) ** 2 == pytest.approx(rot, rel=1e-6)
    for alpha in (0.375, 1.0):
        t1, r1 = maxima(alpha)
        ratio = (t1 / t0) ** 2
        if packing == "square":  # both maxima at the zone corner, where B = 4/3
            assert ratio == pytest.approx(1.0 + 4.0 * alpha / 3.0, rel=1e-6)
        else:
            assert 1.0 < ratio < 1.0 + 4.0 * alpha / 3.0
        # the bound omega^2 <= max(rotational, (1 + 4 alpha/3) translational)
        assert r1 ** 2 <= max(r0 ** 2, (1.0 + 4.0 * alpha / 3.0) * t0 ** 2) * (1 + 1e-9)
    # at the Rayleigh blends (square 0.35-0.375, hex 0.52-0.55) the step is unchanged
    assert maxima(0.375 if packing == "square" else 0.55)[1] == pytest.approx(r0, rel=1e-9)


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_rayleigh_mode_and_its_excitation_converge_at_second_order(blocks, packing):
    """The Rayleigh wave's amplitude, not its phase: the top row's mode shape (``|U_x /
    U_z|``) and its response to a vertical load on it (modal superposition,
    :func:`parmca.mca.dispersion.rayleigh_excitation`) against the continuum's
    (:func:`parmca.reference.rayleigh_eigenfunction`) at the top row's depth below the
    lattice's material surface, half a row spacing (d/2 square, sqrt(3)/4 d hex),
    at the default blend. Second order: the errors fall about 4x from 23 to 46 automata
    per Rayleigh wavelength (bound 3). Measured at 23 (nu = 1/4): square hv +1.5 %, zz
    +1.2 %, xz +2.7 %; hex +1.5, +1.0, +2.6 %; at 11.5 four times that (+4.6-11 %): the
    second-order amplitude error that dominates the pure-automata Lamb misfit
    (docs/mca-dispersion.md, section 6).

    Two first-order terms, asserted as such (ratio between 1.5 and 3): the load on the top
    automaton acts at its centre, half a row spacing deep, not on the surface
    (``zz_surface_load``: +3.8 % square, +3.3 % hex at 23); and the hexagonal mode
    compared at d/2 instead of sqrt(3)/4 d below the surface (its material ends 0.067 d
    below the region's top)."""
    from parmca.reference import rayleigh_eigenfunction
    from parmca.stability import DEFAULT_MASS_BLEND
    cb = blocks(packing)
    blend = DEFAULT_MASS_BLEND[packing]
    e = {n: Dp.rayleigh_excitation(cb, n, blend) for n in (23.0, 46.0)}
    for key in ("hv", "zz", "xz"):
        r = (e[23.0][key] - 1.0) / (e[46.0][key] - 1.0)
        print(f"{packing} {key}: {e[23.0][key] - 1:+.4f} -> {e[46.0][key] - 1:+.4f} (ratio {r:.2f})")
        assert e[46.0][key] > 1.0 and r > 3.0
    r = (e[23.0]["zz_surface_load"] - 1.0) / (e[46.0]["zz_surface_load"] - 1.0)
    print(f"{packing} zz, load on the surface: ratio {r:.2f}")
    assert 1.5 < r < 3.0
    if packing == "hex":
        hv = []
        for n in (23.0, 46.0):
            k = 2.0 * math.pi / n
            _, U = Dp.rayleigh_mode(cb, k, blend)
            ux, uz = rayleigh_eigenfunction(cb.vp, cb.vs, Dp.RHO, k, -0.5)
            hv.append(abs(U[0, 0] / U[0, 1]) / abs(ux / uz) - 1.0)
        print(f"hex hv at d/2: {hv[0]:+.4f} -> {hv[1]:+.4f}")
        assert 1.5 < hv[0] / hv[1] < 3.0


@pytest.mark.parametrize("packing", ["square", "hex"])
def test_surface_row_parameters_cannot_fix_the_top_rows_amplitude(blocks, packing):
    """Issue 16's Lamb residual is the top row's amplitude (docs/mca-dispersion.md,
    section 6). What the candidate surface-row parameters of
    :func:`parmca.mca.dispersion.surface_response` can do about it, at the default blend
    and nu = 1/4, from the modal analysis (no time stepping):

    * the ratio ``hv = (1 + xz) / (1 + zz)`` of the top row's horizontal and vertical
      response is the lattice's own mode shape ``|U_x / U_z|`` against the continuum's:
      no load representation changes it (a share of the load moved to the second row
      scales both responses alike, to round-off). It is +1.5 % at 23 automata per
      Rayleigh wavelength and +6.4-6.7 % at 11.5 (second order), so vx and vz cannot both
      come within 1 % up to 11.5 by the load alone;
    * a top-row mass factor hardly moves ``hv`` (< 0.3 % at 11.5) and costs the Rayleigh phase
      at first order (-0.29 % square, -0.25 % hex at 23 for 5 % more mass);
    * stiffer in-row springs of the top row lower ``hv``, but at first order (-1.7, -3.0,
      -5.3 % at 46, 23, 11.5 for 0.1 of the pair spring, square), not at the second order
      of the error: the factor that brings ``hv`` to +1 % at 11.5 leaves it below -1 % at
      46 (and costs the phase +0.1-0.2 % at first order).
    """
    from parmca.stability import DEFAULT_MASS_BLEND
    cb = blocks(packing)
    blend = DEFAULT_MASS_BLEND[packing]

    def resp(ppw, **kw):
        r = Dp.surface_response(cb, ppw, blend, **kw)
        r["hv"] = (1.0 + r["xz"]) / (1.0 + r["zz"]) - 1.0
        return r

    base = {n: resp(n) for n in (11.5, 23.0, 46.0)}
    ex = Dp.rayleigh_excitation(cb, 23.0, blend)
    assert base[23.0]["zz"] == pytest.approx(ex["zz_surface_load"] - 1.0, rel=1e-9, abs=1e-12)
    assert base[23.0]["xz"] == pytest.approx(ex["xz_surface_load"] - 1.0, rel=1e-9, abs=1e-12)
    assert base[23.0]["hv"] == pytest.approx(ex["hv"] - 1.0, rel=1e-9, abs=1e-12)
    assert base[23.0]["hv"] > 0.01 and base[11.5]["hv"] > 0.05
    # the load: both responses alike
    for n in (11.5, 23.0):
        moved = resp(n, load_row1=-0.5)
        assert abs(moved["zz"] - base[n]["zz"]) > 5e-3
        assert moved["hv"] == pytest.approx(base[n]["hv"], abs=1e-12)
    # a top-row mass: phase at first order, hv untouched
    dph = {}
    for n in (11.5, 23.0):
        r = resp(n, top_mass=1.05)
        dph[n] = r["phase"] - base[n]["phase"]
        assert abs(r["hv"] - base[n]["hv"]) < 3e-3
    assert dph[23.0] < -1e-3 and 1.5 < dph[11.5] / dph[23.0] < 3.0
    # stiffer in-row springs: hv and phase at first order
    c = 0.1
    dhv = resp(11.5, top_spring=c)["hv"] - base[11.5]["hv"]
    c1 = c * (base[11.5]["hv"] - 0.01) / -dhv  # the spring that brings hv(11.5) to ~ +1 %
    at = {n: resp(n, top_spring=c1) for n in (11.5, 46.0)}
    print(f"{packing}: hv base {base[46.0]['hv']:+.4f} / {base[23.0]['hv']:+.4f} / {base[11.5]['hv']:+.4f}; "
          f"top_spring {c1:.3f}: hv {at[46.0]['hv']:+.4f} (46) {at[11.5]['hv']:+.4f} (11.5), "
          f"phase {at[46.0]['phase']:+.5f} (46)")
    assert at[11.5]["hv"] < 0.02
    assert at[46.0]["hv"] < -0.01
    assert at[46.0]["phase"] - base[46.0]["phase"] > 5e-4



@pytest.mark.parametrize("packing,spread", [("square", 0.2), ("hex", 0.3)])
def test_extrapolated_load_fixes_the_vertical_response(blocks, packing, spread):
    """The load's side of the residual (docs/mca-dispersion.md, section 6): a vertical
    line load put on the three top rows with the weights of the quadratic extrapolation
    to the material surface (15/8, -5/4, 3/8; the surface lies half a row spacing above
    the top centres) and spread along each row as (1 - 2a, a, a) on the automata at 0,
    -d, +d (a = 0.2 square, 0.3 hex: a factor 1 - a (k d)^2 that takes out the top row's
    own second-order vz error) brings the vertical response within 1 % of the
    continuum's up to 11.5 automata per Rayleigh wavelength (nu = 1/4, default blend;
    today +1.7 / +3.8 / +8.9 % square at 46 / 23 / 11.5). The horizontal one keeps the
    lattice's mode-shape error ``hv`` (+1.5 / +6.4 %), which no load representation
    changes: above 5 % at 11.5."""
    from parmca.stability import DEFAULT_MASS_BLEND
    cb = blocks(packing)
    blend = DEFAULT_MASS_BLEND[packing]
    for n in (11.5, 23.0, 46.0):
        r = Dp.surface_response(cb, n, blend, load_rows=(15 / 8, -5 / 4, 3 / 8), load_spread=spread)
        print(f"{packing} {n}: zz {r['zz']:+.4f} xz {r['xz']:+.4f}")
        assert abs(r["zz"]) < 0.01
        if n == 11.5:
            assert r["xz"] > 0.05
