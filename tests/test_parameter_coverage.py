"""Every declared parameter of every FMU is exercised: some test sets it away
from its default and checks an output it drives against an independent value. EXERCISED names
that test for each (FMU, parameter); EXEMPT gives the few that cannot be, and why. A parameter
added to umpcosim/packed/interface.py without either fails here, and so does a named test that
no longer exists.
"""
import subprocess
import sys
from pathlib import Path

import pytest

from umpcosim.packed import interface

ROOT = Path(__file__).resolve().parent.parent
EFFECTS = "tests/test_parameter_effects.py"
AT_REST = f"{EFFECTS}::test_platform_at_rest_in_a_current_accelerates_as_newton_euler_by_hand"
AXIAL = f"{EFFECTS}::test_axial_drag_and_spin_damping_by_hand"
POSE = f"{EFFECTS}::test_initial_pose_places_the_hub_and_fairlead_as_scipys_rotation_does"
LINE = f"{EFFECTS}::test_straight_line_force_with_every_line_parameter_moved"
DRAG = f"{EFFECTS}::test_drag_on_the_top_half_segment_by_hand"
NODES = f"{EFFECTS}::test_node_acceleration_under_its_wet_weight_by_hand"
SEABED = f"{EFFECTS}::test_seabed_depth_sets_where_the_contact_starts"
ROTOR = f"{EFFECTS}::test_rotor_loads_at_another_speed_with_a_phase"
STEADY = f"{EFFECTS}::test_turbine_steady_power_with_its_parameters_moved"
GENERATOR = f"{EFFECTS}::test_generator_torque_from_the_design_point_given"
GROUPS = "tests/test_platform_kernel.py::test_forces_on_several_groups_give_the_matrix_forms_derivative"

EXERCISED: dict[tuple[str, str], str] = {
    **{("Platform", n): AT_REST for n in (
        "water_density", "gravity", "current_speed", "length", "diameter", "displaced_volume", "net_buoyancy",
        "cg.x", "cg.y", "cg.z", "inertia.xx", "inertia.yy", "inertia.zz", "added_mass.l11", "added_mass.l22",
        "added_mass.l44", "added_mass.l55", "cd_normal", "rotor_location.x", "rotor_location.y",
        "rotor_location.z", "fairlead_location.x", "fairlead_location.y", "fairlead_location.z", "top_node_mass")},
    ("Platform", "cd_axial"): AXIAL, ("Platform", "spin_damping"): AXIAL,
    # mooring groups 2-4: their points and top-node masses against the oracle's sum over the groups
    **{("Platform", n): GROUPS for k in range(2, interface.ATTACHMENTS + 1)
       for n in (*(f"{interface.attachment_name('fairlead_location', k)}.{a}" for a in "xyz"),
                 interface.attachment_name("top_node_mass", k))},
    **{("Platform", f"initial.{k}"): POSE for k in ("x", "y", "z", "roll", "yaw", "pitch")},
    **{("Cable", n): LINE for n in (
        "water_density", "gravity", "length", "segments", "mass_per_length", "diameter", "youngs_modulus",
        "internal_damping", "anchor.x", "anchor.y", "anchor.z", "ca_normal")},
    ("Cable", "current_speed"): DRAG, ("Cable", "cd_normal"): DRAG, ("Cable", "cd_tangential"): DRAG,
    ("Cable", "ca_tangential"): NODES, ("Cable", "seabed_depth"): SEABED,
    # 24 mm polyester at rest: the wet weight and the static stretch against MoorPy's getLineProps
    **{("Cable", n): "tests/test_line_types_run.py::test_a_polyester_line_at_rest_has_moorpys_weight_and_stretch"
       for n in ("line_type", "nominal_diameter")},
    # against a converged reference run at tolerance 1e-7: the error stays within the tolerance
    ("Cable", "tolerance"): "tests/test_cable_kernel.py::test_adaptive_steps_honour_the_tolerance",
    # the initial shape against MoorPy's elastic catenary
    ("Cable", "static_start"): "tests/test_start_equilibrium.py::test_cable_fmu_static_start_is_the_catenary_at_t0",
    **{("Rotor", n): ROTOR for n in (
        "current_speed", "reference_speed", "mean_thrust", "mean_torque", "thrust_ripple", "torque_ripple",
        "ripple_frequency", "ripple_phase", "rotor_speed")},
    ("Rotor", "force_table"): "tests/test_fmu_rotor.py::test_csv_table_reproduced_exactly_at_its_sample_points",
    # the thrust's direction in the body frame of a tilted body by hand, under both laws
    ("Rotor", "thrust_along_current"):
        "tests/test_fmu_rotor.py::test_thrust_direction_for_a_tilted_body_under_both_laws",
    # the thrust and torque through the ramp against the quintic smoothstep written out
    ("Rotor", "ripple_ramp"): "tests/test_fmu_rotor.py::test_ripple_ramp_is_the_quintic_smoothstep",
    # the refused initial pose at a seabed moved (with the Cable's) against the hull's reach by hand
    ("Platform", "seabed_depth"): "tests/test_init_checks.py::test_run_refuses_at_t0_naming_the_unit_and_the_variables",
    ("Rotor", "relative_inflow"):
        "tests/test_fmu_rotor.py::test_relative_inflow_is_the_current_minus_the_hub_velocity_along_the_shaft",
    **{("Turbine", n): STEADY for n in (
        "water_density", "current_speed", "rotor_diameter", "generator_efficiency", "rated_power")},
    ("Turbine", "rotor_inertia"): f"{EFFECTS}::test_turbine_spin_up_scales_with_the_rotor_inertia",
    ("Turbine", "design_tip_speed_ratio"): GENERATOR, ("Turbine", "design_power_coefficient"): GENERATOR,
    # the spin-up from 1 % off the steady speed against the linearised time constant
    ("Turbine", "initial_rotor_speed"): "tests/test_fmu_turbine.py::test_spin_up_time_constant_is_the_linearised_one",
    ("Turbine", "coefficient_table"): "tests/test_fmu_turbine.py::test_a_table_of_ones_own_in_the_fmu",
    ("Turbine", "relative_inflow"):
        f"{EFFECTS}::test_turbine_inflow_without_the_hub_velocity",
}

EXEMPT: dict[tuple[str, str], str] = {
    ("Rotor", "water_density"): "the parametric rotor's loads are given in N and N.m at U0, not as coefficients: "
                                "no output depends on it (declared so that a --set without an instance reaches "
                                "every FMU alike)",
    ("Cable", "max_internal_step"): "a numerical control: its right effect on an output is none beyond the "
                                    "tolerance (tests/test_cable_kernel.py::test_time_step_convergence_with_moving_"
                                    "fairlead runs with it as the fine reference), so no independent value changes",
    ("Cable", "breaking_load"): "drives no output, only a logged warning: "
                                "tests/test_fmu_cable.py::test_breaking_load_warning_is_logged sets it to 500 N",
}


def _declared() -> set[tuple[str, str]]:
    return {(m, v.name) for m, vs in interface.COMPONENTS.items() for v in vs if v.causality == "parameter"}


def test_every_declared_parameter_is_exercised_or_exempt_with_a_reason():
    declared = _declared()
    missing = sorted(declared - set(EXERCISED) - set(EXEMPT))
    assert not missing, f"no test exercises these parameters (add one and name it in EXERCISED): {missing}"
    assert not set(EXERCISED) & set(EXEMPT)
    assert set(EXERCISED) | set(EXEMPT) <= declared, sorted((set(EXERCISED) | set(EXEMPT)) - declared)
    assert all(len(reason) > 40 for reason in EXEMPT.values())
    assert len(EXEMPT) <= 5


def test_every_named_test_exists():
    """Each test EXERCISED names is collected by pytest under that name (a renamed or deleted test
    leaves its parameters unexercised)."""
    ids = sorted(set(EXERCISED.values()))
    run = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *ids],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    collected = {line.split("[")[0] for line in run.stdout.splitlines() if "::" in line}
    assert set(ids) <= collected, sorted(set(ids) - collected)


@pytest.mark.parametrize("model, name", sorted(k for k, v in EXERCISED.items() if v.startswith(EFFECTS)))
def test_the_effects_tests_set_each_of_their_parameters(model, name):
    """A test of tests/test_parameter_effects.py named for a parameter sets that parameter: its
    name appears in the test's source, or in a module-level table the test uses, as a key
    ("name": ...) or a keyword (name=...): a weak check, but one that catches an entry made up."""
    import ast
    source = (ROOT / EFFECTS).read_text()
    tree = ast.parse(source)
    func = EXERCISED[(model, name)].split("::")[1]
    node = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == func)
    used = {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}
    texts = [ast.get_source_segment(source, node)] + [
        ast.get_source_segment(source, n) for n in tree.body
        if isinstance(n, ast.Assign) and any(isinstance(t, ast.Name) and t.id in used for t in n.targets)]
    assert any(f'"{name}":' in t or f"{name}=" in t for t in texts), (func, name)
