"""Lamb's problem: a vertical line load with a Ricker pulse on the free surface.

Reference: the analytic plane-strain solution of Lamb (1904) in
:func:`parmca.reference.lamb_surface_velocity` (discrete-wavenumber evaluation checked
against Cagniard-de Hoop), with :func:`parmca.reference.normalised_l2_misfit`.

Set-up: Poisson solid (vp = sqrt(3) vs), Ricker of peak frequency f0, dominant
wavelength ``lambda = vs / f0``.  The symmetry plane x = 0 is a roller wall (exact for
a vertical load: vx is odd, vz even), loaded with half the force; right and bottom
are absorbing and far enough that no reflection of the direct P wave reaches the
receiver within the window.  Receiver at 5 lambda on the surface.

What it shows (measured, 2-core Xeon, default hourglass 0.1 and hourglass_stiffness 1,
courant 0.5):

Lumped mass (Wilkins): misfit of vz (vx) at 5 lambda is 0.327 (0.325) at 20 zones per
lambda and 0.083 (0.083) at 40, i.e. it falls by 3.9x for a halving of dx: the scheme's
second order.  The misfit is dispersion: it grows linearly with distance (0.07, 0.14,
0.33, 0.59 at 1, 2, 5, 10 lambda at 20 zones per lambda), the Ricker velocity spectrum
reaching 2 f0 (10 zones per wavelength).  Without the elastic hourglass stiffness
(viscous control only) the bilinear, bending-like part of the Rayleigh wave had no
stiffness and the misfits were 0.83 and 0.215.  A 5% misfit at 5 lambda needs about 50
zones per lambda with this second-order scheme.  Arrival times are much better than
the waveform: the P onset and the Rayleigh peak lie within 0.5% of the reference at 40
zones per lambda.

Corrected mass (``mass = "corrected"``, blend 0.275, the default): misfit vz (vx)

=============  ==============  ==============  ==============
zones/lambda   5 lambda        10 lambda       20 lambda
=============  ==============  ==============  ==============
20             0.032 (0.047)   0.066 (0.079)   0.124 (0.135)
40             0.007 (0.010)   0.015 (0.018)   0.031 (0.033)
=============  ==============  ==============  ==============

(20 lambda by hand; default hourglass 0.1), 4.0-4.7x per halving of dx.  The blend is the Rayleigh wave's:
the discrete half-space's Rayleigh mode has no (k h)^2 phase error at alpha = 0.25-0.275
(tests/physics/test_grid_dispersion.py), well below the (1 - C^2)/2 = 0.46 of S waves
along the axes, because its depth dependence is evanescent and the grid errs the other
way on it; the scan at 20 zones, 5 lambda gives vz 0.152, 0.040, 0.032, 0.047, 0.098
at alpha 0.4, 0.25, 0.275, 0.3, 0.35 (vx 0.152, 0.053, 0.047, 0.058, 0.101).  What is left at 20 zones is largely the viscous
hourglass damping of the Rayleigh wave's bilinear part: with hourglass 0 the misfits
are 0.010 (0.019), 0.024 (0.029), 0.046 (0.049) at 5, 10, 20 lambda (0.018 (0.033),
0.040 (0.052), 0.077 (0.088) with the case default hourglass 0.05); the lumped mass
hardly notices (0.337 (0.331) at hourglass 0). So the target run (test below, and the
built-in ``lamb-grid``) uses the corrected mass without hourglass viscosity: the
elastic hourglass stiffness alone holds the hourglass modes of an elastic run.
"""
import numpy as np
import pytest

from parmca.grid import Force, GridSolver, GridSpec, serial_strip
from parmca.reference import lamb_surface_velocity, normalised_l2_misfit, rayleigh_speed, ricker
from tests.sizes import ci_or_full

RHO, VS = 2000.0, 1000.0
VP = VS * np.sqrt(3.0)
F0 = 10.0
T0 = 1.5 / F0
LAM = VS / F0
R = 5 * LAM


def stf(t):
    return ricker(t, F0, T0)


def simulate(zones_per_wavelength, mass="lumped", blend=0.5, distances=(5,), courant=0.5, squeeze=True, **spec_kw):
    """Surface velocity traces at receivers ``distances`` (in lambda) and the references
    (for one receiver without its axis, unless not ``squeeze``)."""
    R = max(distances) * LAM
    dx = LAM / zones_per_wavelength
    cr = rayleigh_speed(VP, VS)
    t_end = R / cr + T0 + 1.5 / F0
    # direct P reflected from the right edge or the bottom arrives after t_end
    width = 1.02 * (VP * t_end + R) / 2
    depth = 1.02 * np.sqrt((VP * t_end) ** 2 - R ** 2) / 2
    nx, nz = int(np.ceil(width / dx)), int(np.ceil(depth / dx))
    spec = GridSpec(nx=nx, nz=nz, dx=dx, x0=0.0, z0=-nz * dx, rho=RHO, vp=VP, vs=VS, absorbing_width=20,
                    boundaries=dict(left="roller", right="absorbing", bottom="absorbing", top="free"),
                    mass=mass, mass_blend=blend, **spec_kw)
    s = GridSolver(spec, serial_strip(spec),
                   forces=[Force(x=0.0, z=0.0, width=0.0, direction=(0.0, -1.0), magnitude=0.5, stf=stf)])
    dt = s.stable_dt(courant)
    nt = int(np.ceil(t_end / dt))
    rec = np.array([[d * LAM, 0.0] for d in distances])
    trace = np.empty((nt, len(rec), 2))
    for n in range(nt):
        s.step(dt, n * dt)
        trace[n] = s.sample_velocity(rec)[0]
    # velocities are sampled at the half steps (n + 1/2) dt
    t_half = np.arange(2 * nt + 1) * (0.5 * dt)
    vx, vz = lamb_surface_velocity(rec[:, 0], t_half, rho=RHO, vp=VP, vs=VS, force=1.0, stf=stf)
    t = t_half[1::2][:nt]
    if len(distances) == 1 and squeeze:
        return t, trace[:, 0], vx[0, 1::2][:nt], vz[0, 1::2][:nt]
    return t, trace, vx[:, 1::2][:, :nt].T, vz[:, 1::2][:, :nt].T


@pytest.fixture(scope="module")
def runs():
    return {n: simulate(n) for n in (20, 40)}


@pytest.fixture(scope="module")
def corrected_runs():
    """Corrected mass without hourglass viscosity (as in the built-in ``lamb-grid``): 5, 10
    and 20 lambda at 20 zones per lambda; at 40 the refinement check at 5 lambda (5 and 10
    with ``PARMCA_TEST_FULL=1``, tests/sizes.py: the 10 lambda run at 40 zones costs as
    much as the 20 lambda one at 20)."""
    return {20: simulate(20, mass="corrected", blend=0.275, distances=(5, 10, 20), hourglass=0.0),
            40: simulate(40, mass="corrected", blend=0.275, distances=ci_or_full((5,), (5, 10)), hourglass=0.0,
                            squeeze=False)}


def misfits(run):
    t, tr, vx, vz = run
    return np.array([[normalised_l2_misfit(tr[:, r, c], (vx, vz)[c][:, r]) for c in (0, 1)]
                     for r in range(tr.shape[1])])


def test_lamb_misfit_falls_at_second_order(runs):
    mis = {}
    for n, (t, tr, vx, vz) in runs.items():
        mis[n] = (normalised_l2_misfit(tr[:, 0], vx), normalised_l2_misfit(tr[:, 1], vz))
        print(f"{n} zones/lambda at r = 5 lambda: misfit vx {mis[n][0]:.4f}, vz {mis[n][1]:.4f}")
    for c in (0, 1):
        assert mis[20][c] < 0.40
        assert mis[40][c] < 0.10
        assert mis[20][c] / mis[40][c] > 3.0  # 4 for a second-order scheme


def test_corrected_mass_lamb_misfit_below_5_percent_from_5_to_20_wavelengths(corrected_runs):
    """The issue's target: < 5% at 20 zones per lambda at receivers 5 to 20 lambda from
    the source, falling with refinement (measured vx, vz: 0.019, 0.010 at 5 lambda;
    0.029, 0.024 at 10; 0.049, 0.046 at 20; at 40 zones 0.0075, 0.0059 and 0.013,
    0.013)."""
    mis = {n: misfits(run) for n, run in corrected_runs.items()}
    for n, m in mis.items():
        for r, d in enumerate((5, 10, 20)[:len(m)]):
            print(f"corrected mass, {n} zones/lambda at r = {d} lambda: misfit vx {m[r, 0]:.4f}, vz {m[r, 1]:.4f}")
    assert np.all(mis[20] < 0.05)
    assert np.all(mis[40] < 0.02)
    assert np.all(mis[40] < mis[20][: len(mis[40])])


def test_lamb_arrivals_where_theory_puts_them(runs):
    t, tr, vx, vz = runs[40]
    dt = t[1] - t[0]
    # P wave: the largest motion between the P and the S fronts arrives near R/vp after
    # the source peak (within a quarter period: the 2D pulse is Hilbert-distorted)
    win = (t > R / VP) & (t < R / VS)
    p_sim = t[win][np.abs(tr[win, 1]).argmax()]
    p_ref = t[win][np.abs(vz[win]).argmax()]
    assert p_ref == pytest.approx(R / VP + T0, abs=0.25 / F0)
    assert p_sim == pytest.approx(p_ref, abs=0.005 * R / VP + dt)
    thr = 1e-3 * np.abs(vz).max()
    onset_ref = t[np.argmax(np.abs(vz) > thr)]
    onset_sim = t[np.argmax(np.abs(tr[:, 1]) > thr)]
    assert onset_sim == pytest.approx(onset_ref, abs=0.005 * R / VP + dt)
    # Rayleigh wave: the largest surface motion, at R / c_R after the source peak
    cr = rayleigh_speed(VP, VS)
    peak_sim = t[np.abs(tr[:, 1]).argmax()]
    peak_ref = t[np.abs(vz).argmax()]
    assert peak_ref == pytest.approx(R / cr + T0, abs=0.5 / F0)
    assert peak_sim == pytest.approx(peak_ref, rel=0.005)
    assert np.abs(tr[:, 1]).max() == pytest.approx(np.abs(vz).max(), rel=0.05)
    # nothing before the P wave (causality, no spurious precursor from the boundaries)
    assert np.abs(tr[t < onset_ref - 0.02, :]).max() < 1e-3 * np.abs(vz).max()
