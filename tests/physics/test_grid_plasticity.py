"""Uniaxial-strain loading and unloading of an elastic-perfectly-plastic (von Mises) zone.

Reference: the analytic uniaxial-strain stress path (e.g. Wilkins 1964; Meyers,
*Dynamic Behavior of Materials*, 1994, sec. 7.2).  With the (logarithmic) strain
``e = ln(V/V0)`` along z (lateral strain 0) and stresses positive in tension:

* elastic: ``sigma_zz = (K + 4G/3) e``, ``sigma_xx = (K - 2G/3) e``; the deviator
  ``S_zz - S_xx = 2 G e`` reaches the yield stress ``Y`` (von Mises, ``sqrt(3 J2) =
  |S_zz - S_xx|`` here) at ``e_Y = Y / (2G)``: the Hugoniot elastic limit
  ``sigma_HEL = (K + 4G/3) Y / (2G) = Y (1 - nu) / (1 - 2 nu)``;
* plastic: the deviator stays on the yield surface, ``sigma_zz = -P - 2Y/3`` with
  ``P = -K e``: slope ``K``;
* unloading: elastic again with slope ``K + 4G/3`` until reverse yield after a strain
  change of ``2 e_Y``.
"""
import numpy as np
import pytest

from parmca.grid import GridSolver, GridSpec, serial_strip

RHO, VP, VS = 2700.0, 6400.0, 3100.0
Y = 3e8


def analytic_sigma_zz(e_path, kb, g):
    """Piecewise-exact sigma_zz for a strain history (rate-independent plasticity)."""
    s = 0.0  # S_zz - S_xx
    out = np.empty(len(e_path))
    prev = 0.0
    for n, e in enumerate(e_path):
        s = np.clip(s + 2 * g * (e - prev), -Y, Y)
        prev = e
        out[n] = -(-kb * e) + (2.0 / 3.0) * s  # S_zz = 2/3 (S_zz - S_xx) in uniaxial strain
    return out


def test_uniaxial_strain_stress_path():
    spec = GridSpec(nx=4, nz=2, dx=1.0, rho=RHO, vp=VP, vs=VS, yield_stress=Y, absorbing_width=0,
                    boundaries={s: "free" for s in ("left", "right", "bottom", "top")})
    s = GridSolver(spec, serial_strip(spec))
    g = spec.shear_modulus[0, 0]
    kb = spec.bulk_modulus[0, 0]
    nu = spec.poisson_ratio[0, 0]
    e_y = Y / (2 * g)
    rate = 100.0  # 1/s, compression
    n_half = 600
    dt = 3 * e_y / rate / n_half
    e = 0.0
    e_path, szz, sxx = [], [], []
    for n in range(2 * n_half):
        r = -rate if n < n_half else rate  # load, then unload
        # v_z = r (z_half - z0) exactly on the half-step geometry -> D_zz = r
        z = s.node_position[..., 1] - spec.z0
        s.node_velocity[..., 0] = 0.0
        s.node_velocity[..., 1] = r * z / (1.0 - 0.5 * dt * r)
        s.advance_position(dt)
        s.update_internal(dt)
        e += r * dt
        st = s.zone_state[s.owned_zone_slice][0, 0]
        e_path.append(e)
        szz.append(st[1] - st[3])
        sxx.append(st[0] - st[3])
    e_path, szz, sxx = map(np.array, (e_path, szz, sxx))
    ref = analytic_sigma_zz(e_path, kb, g)
    hel = (kb + 4 * g / 3) * e_y
    assert hel == pytest.approx(Y * (1 - nu) / (1 - 2 * nu), rel=1e-12)
    err = np.abs(szz - ref).max() / hel
    print(f"HEL {hel / 1e9:.4f} GPa; max |sigma_zz - analytic| / HEL = {err:.2e}")
    assert err < 1e-6
    # the elastic limit is where theory puts it
    elastic = np.abs(e_path[:n_half]) < e_y
    assert np.abs(szz[:n_half][elastic]).max() < hel * (1 + 1e-9) and np.abs(szz[:n_half][~elastic]).min() > hel * 0.999
    # slopes: K + 4G/3 (elastic), K (plastic), K + 4G/3 (unloading)
    de = rate * dt
    slope_el = -(szz[10] - szz[9]) / de
    slope_pl = -(szz[n_half - 2] - szz[n_half - 3]) / de
    slope_un = (szz[n_half + 10] - szz[n_half + 9]) / de
    assert slope_el == pytest.approx(kb + 4 * g / 3, rel=1e-6)
    assert slope_pl == pytest.approx(kb, rel=1e-6)
    assert slope_un == pytest.approx(kb + 4 * g / 3, rel=1e-6)
    # on the yield surface the von Mises stress equals Y; lateral stress follows
    assert s.snapshot()["von_mises"].max() <= Y * (1 + 1e-12)
    assert np.abs((szz - sxx)[n_half - 1]) == pytest.approx(Y, rel=1e-9)
