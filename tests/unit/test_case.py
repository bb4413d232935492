"""Case files: every error path gives one clear message naming the setting; show round-trips."""
import tomllib

import numpy as np
import pytest

from parmca.case import CaseError, builtin_names, case_toml, load_case
from parmca.case.schema import Case
from parmca.case.settings import build
from parmca.check import check_report, layout_for
from parmca.layout import LayoutError
from parmca.timestep import time_step


def error_of(overrides, case="lamb-grid"):
    with pytest.raises(CaseError) as exc:
        load_case(case, overrides)
    return str(exc.value)


def test_every_builtin_case_is_valid_and_round_trips():
    for name in builtin_names():
        c = load_case(name)
        again = build(Case, tomllib.loads(case_toml(c)))
        assert again == c, name
        assert c.case.name == name
        assert c.case.description


def test_unknown_key_suggests_the_closest_name():
    msg = error_of(["grid.dxx=5"])
    assert "grid.dxx" in msg and "did you mean 'dx'" in msg


def test_unknown_section():
    assert "did you mean 'medium'" in error_of(["mediun.depth=5"])


def test_wrong_type():
    msg = error_of(['grid.dx="fine"'])
    assert "grid.dx" in msg and "expected a number" in msg
    assert "expected an integer" in error_of(["receiver_lines.0.count=2.5"])


def test_negative_density():
    msg = error_of(["materials.rock.rho=-2500"])
    assert "materials.rock.rho" in msg and "> 0" in msg


def test_poisson_ratio_out_of_range():
    msg = error_of(["materials.rock.vs=2800"])
    assert "materials.rock" in msg and "Poisson" in msg


def test_mca_needs_non_negative_poisson_ratio():
    msg = error_of(["materials.rock.vs=2300"], case="lamb-mca-square")
    assert "0 <= nu" in msg


def test_choice():
    msg = error_of(["mca.packing=triangular"])
    assert "mca.packing" in msg and "'square', 'hex'" in msg


def test_receiver_outside_the_domain():
    msg = error_of(["receiver_lines.0.z_end=10"])
    assert "receiver_lines[0]" in msg and "outside the medium" in msg


def test_pitch_must_divide_the_medium():
    assert "whole cells" in error_of(["grid.dx=7"])


def test_unstable_time_step():
    c = load_case("lamb-grid", ["time.dt=0.01"])
    with pytest.raises(CaseError, match="time.dt = 0.01 s is unstable"):
        time_step(c)


def test_stable_user_time_step_is_kept():
    c = load_case("lamb-grid", ["time.dt=1e-4", "time.duration=0.01"])
    dt, n = time_step(c)
    assert n == 100 and abs(dt - 1e-4) < 1e-15


def test_more_ranks_than_columns():
    c = load_case("lamb-grid", ["grid.dx=100"])
    with pytest.raises(LayoutError, match="too few for"):
        layout_for(c, 64)


def test_override_syntax():
    assert "section.key=value" in error_of(["grid.dx"])
    assert "index" in error_of(["sources.9.x=1"])


def test_not_toml(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[grid\ndx = 1")
    with pytest.raises(CaseError, match="not valid TOML"):
        load_case(str(p))


def test_unknown_builtin_case():
    with pytest.raises(CaseError, match="did you mean 'lamb-grid'"):
        load_case("lamb-gird")


def test_hybrid_pitch_must_be_a_multiple_of_the_automaton_size():
    msg = error_of(['medium.regions=["grid", "mca"]', "medium.matching_lines=[0.0]", "mca.d=10"])
    assert "grid.dx / mca.d = 0.5" in msg


def test_matching_lines_must_fit_the_regions():
    assert "needs 1 value" in error_of(['medium.regions=["grid", "mca"]'])
    assert "strictly between" in error_of(['medium.regions=["grid", "mca"]', "medium.matching_lines=[5000.0]"])


def test_check_report_numbers():
    c = load_case("lamb-grid")
    text = check_report(c, None, ranks=2)
    dt, n = time_step(c)
    assert f"{dt:.6g}" in text and f"{n} steps" in text
    assert "cells per S wavelength" in text and "placement" in text and "MiB" in text


def test_corrected_mass_courant_above_its_limit_names_the_keys():
    msg = error_of(["grid.mass=corrected", "grid.mass_blend=0.5", "grid.courant=0.9"])
    assert "grid.courant = 0.9" in msg and "grid.mass_blend = 0.5" in msg and "0.866" in msg
    load_case("lamb-grid", ["grid.mass=lumped", "grid.courant=0.9"])  # the lumped mass is stable there
    with pytest.raises(CaseError, match="grid.mass"):
        load_case("lamb-grid", ["grid.mass=consistent"])


@pytest.mark.parametrize("mass, blend, hourglass", [("lumped", 0.5, 0.05), ("corrected", 0.275, 0.05),
                                                     ("corrected", 1.0, 0.6), ("corrected", 0.0, 0.0)])
def test_case_and_grid_agree_on_the_courant_limit(mass, blend, hourglass):
    from parmca.grid.spec import GridSpec
    c = load_case("lamb-grid", [f"grid.mass={mass}", f"grid.mass_blend={blend}", f"grid.hourglass={hourglass}",
                                "grid.courant=0.1"])
    spec = GridSpec(nx=4, nz=4, dx=1.0, absorbing_width=0, mass=mass, mass_blend=blend, hourglass=hourglass)
    assert c.grid.courant_limit == spec.courant_limit


def test_check_report_states_the_grid_stability_limit():
    text = check_report(load_case("lamb-grid"), None, ranks=1)
    assert "courant 0.5, stable up to 0.9193 (corrected (blend 0.275) mass" in text

HORIZONTAL = ['medium.stacking="z"', 'medium.regions=["mca", "grid"]', "medium.matching_lines=[-500.0]",
              "grid.dx=10", "mca.d=10"]


def test_horizontal_matching_lines_must_decrease_inside_the_medium():
    assert "between z = 0 and z = -depth" in error_of(HORIZONTAL[:2] + ["medium.matching_lines=[100.0]"])


def test_hex_layer_above_a_horizontal_line_needs_whole_rows():
    msg = error_of(HORIZONTAL + ["mca.packing=hex"])
    assert "d/2 + (n - 1/2) sqrt(3)/2 d" in msg and "nearest" in msg
    # the suggested height is accepted (with a grid height that dx divides)
    fit = float(5.0 + (round((500.0 - 5.0) / (np.sqrt(3) / 2 * 10) + 0.5) - 0.5) * np.sqrt(3) / 2 * 10)
    load_case("lamb-grid", HORIZONTAL[:3] + ["mca.d=10", "grid.dx=10", "mca.packing=hex",
                                           f"medium.matching_lines=[{-fit!r}]", f"medium.depth={fit + 500.0!r}"])


def test_substeps_on_a_horizontal_line_follow_the_size_ratio():
    from parmca.timestep import substeps
    c = load_case("lamb-grid", HORIZONTAL + ["mca.d=5", "grid.mass=lumped"])
    assert substeps(c) == 2


def test_corrected_mass_refuses_sub_steps_at_a_matching_line():
    msg = error_of(["grid.mass=corrected", "mca.d=2.5"], case="plane-p-grid-to-mca")
    assert "grid.mass = 'corrected'" in msg and "mca.substeps = 0" in msg and "2 sub-steps" in msg
    load_case("plane-p-grid-to-mca", ["grid.mass=corrected", "mca.d=2.5", "mca.substeps=1"])


def test_corrected_mass_refuses_sub_steps_on_a_horizontal_line_too():
    msg = error_of(HORIZONTAL + ["mca.d=5", "grid.mass=corrected"])
    assert "grid.mass = 'corrected'" in msg and "2 sub-steps" in msg


def test_small_strain_grid_is_refused_where_it_does_not_hold():
    """``grid.kinematics = 'small'`` is elastic and assumes a small motion of the matching
    line: a finite yield stress, or breakable automata next to the grid, are refused with
    the keys named; a bad value lists the allowed ones."""
    load_case("lamb-grid", ["grid.kinematics=small"])
    msg = error_of(["grid.kinematics=small", "materials.rock.yield_stress=1e6"])
    assert "grid.kinematics = 'small'" in msg and "materials.rock.yield_stress" in msg
    msg = error_of(["grid.kinematics=small", "materials.rock.sigma_c=1e8", "materials.rock.sigma_t=1e7"],
                   case="lamb-hybrid")
    assert "grid.kinematics = 'large'" in msg and "breakable" in msg
    assert "'large', 'small'" in error_of(["grid.kinematics=tiny"])


def test_hexagonal_rows_above_a_horizontal_line_must_end_half_a_row_above_it():
    """600 m of hexagonal automata of 5 m is 138.5 rows: the error gives the nearest height
    that fits, and that height is accepted (the medium deepened to keep the grid's)."""
    with pytest.raises(CaseError, match=r"n = 138.5 \(nearest: 597.892 m, i.e. matching_lines = \[-597.892\]\)"):
        load_case("plane-p-grid-to-mca-horizontal", ("mca.packing=hex",))
    fit = 2.5 + 137.5 * 3 ** 0.5 / 2 * 5.0
    depth = load_case("plane-p-grid-to-mca-horizontal").medium.depth
    load_case("plane-p-grid-to-mca-horizontal", ("mca.packing=hex", f"medium.matching_lines=[{-fit!r}]",
                                                 f"medium.depth={depth - 600.0 + fit!r}"))
