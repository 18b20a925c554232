"""The one declaration of every FMU variable: name, causality, type, unit, default, range.

The FMU classes register their variables from these lists, `build_fmu.py` writes units,
descriptions and the model structure from them, the SSD connectors and the documentation
tables are generated from them, and parameter checks use their ranges. The names are the FMU
contract that the tests, the SSD and other tools rely on (each FMU's page in docs/fmus/ lists
them); a dot is part of the FMI name (``cable_force.x``). The inputs' start values are not typed in
here: each is the value the input has at t0 in the default system (input_starts.py, derived by
umpcosim/start_values.py from these defaults and the FMUs' code), what the FMU holds for an input
that nobody has set.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .input_starts import INPUT_STARTS

INF = math.inf


@dataclass(frozen=True)
class Var:
    """One FMI scalar variable.

    causality is "parameter", "input" or "output"; type is "Real", "Integer", "Boolean" or
    "String". A parameter value v is valid when minimum <= v <= maximum and, if
    ``positive`` is set, v > minimum (an open lower bound).
    """

    name: str
    causality: str
    unit: str
    description: str
    start: float | int | bool | str = 0.0
    type: str = "Real"
    minimum: float = -INF
    maximum: float = INF
    positive: bool = False

    def range_text(self) -> str:
        lo = "(" if self.positive else "["
        return f"{lo}{self.minimum:g}, {self.maximum:g}]"

    def check(self, value) -> str | None:
        """Return a message naming the variable, its value and the allowed range, or None if valid."""
        if self.type == "String" or self.type == "Boolean":
            return None
        v = float(value)
        ok = math.isfinite(v) and self.minimum <= v <= self.maximum
        if ok and self.positive:
            ok = v > self.minimum
        if ok:
            return None
        unit = "" if self.unit in ("", "1") else f" {self.unit}"
        return f"parameter {self.name} = {value!r} is outside the allowed range {self.range_text()}{unit}"


AXES = ("x", "y", "z")

# The platform's mooring attachment groups: each has its point in the body frame, the top-node mass
# it carries, its cable force input and its kinematic outputs; one Cable.fmu connects to one group.
# Group 1 keeps the single line's names (fairlead_location, cable_force, fairlead, ...); an
# unconnected group carries no force and no mass.
ATTACHMENTS = 4


def attachment_name(base: str, k: int) -> str:
    """The name of group k's (1-based) variable of base name `base`: `base` for group 1, `base` + k after
    (the Platform has groups 1 .. ATTACHMENTS)."""
    if k < 1:
        raise ValueError(f"attachment group {k!r}: the groups are numbered from 1")
    return base if k == 1 else f"{base}{k}"


def vec3(name, causality, unit, description, start=(0.0, 0.0, 0.0), **kw) -> list[Var]:
    """Three variables name.x, name.y, name.z for a vector quantity."""
    return [Var(f"{name}.{a}", causality, unit, f"{description} ({a} component)", s, **kw)
            for a, s in zip(AXES, start)]


def P(name, unit, description, start, **kw) -> Var:
    return Var(name, "parameter", unit, description, start, **kw)


# ----------------------------------------------------------------------------------------------
# Shared environment parameters (the same name on every FMU that has it; a --set without an
# instance reaches all of them).
WATER_DENSITY = P("water_density", "kg/m3", "Sea-water density", 1025.0, minimum=0.0, maximum=2000.0, positive=True)
GRAVITY = P("gravity", "m/s2", "Gravitational acceleration", 9.81, minimum=0.0, maximum=100.0, positive=True)
CURRENT_SPEED = P("current_speed", "m/s", "Uniform current speed along inertial +X", 0.514, minimum=0.0, maximum=10.0)

PLATFORM = [
    WATER_DENSITY, GRAVITY, CURRENT_SPEED,
    P("length", "m", "Hull length along body y", 7.0, minimum=0.0, maximum=1000.0, positive=True),
    P("diameter", "m", "Hull diameter (strip width for cross-flow drag)", 0.5, minimum=0.0, maximum=100.0, positive=True),
    P("displaced_volume", "m3", "Displaced volume; buoyancy = water_density*gravity*volume", 1.318, minimum=0.0, maximum=1e6, positive=True),
    P("net_buoyancy", "N", "Buoyancy minus weight; mass = water_density*volume - net_buoyancy/gravity", 1000.0, minimum=-1e7, maximum=1e7),
    *vec3("cg", "parameter", "m", "Centre of gravity in the body frame, from the CB", (0.0, -1.5, 0.0), minimum=-1000.0, maximum=1000.0),
    P("inertia.xx", "kg.m2", "Moment of inertia about body x through the CG", 5119.6, minimum=0.0, maximum=1e9, positive=True),
    P("inertia.yy", "kg.m2", "Moment of inertia about body y (long axis) through the CG", 39.0, minimum=0.0, maximum=1e9, positive=True),
    P("inertia.zz", "kg.m2", "Moment of inertia about body z through the CG", 5119.6, minimum=0.0, maximum=1e9, positive=True),
    P("added_mass.l11", "kg", "Added mass along body x and z (l11 = l33)", 1318.9, minimum=0.0, maximum=1e9),
    P("added_mass.l22", "kg", "Added mass along body y (long axis)", 16.4, minimum=0.0, maximum=1e9),
    P("added_mass.l44", "kg.m2", "Added inertia about body x and z (l44 = l66)", 3093.6, minimum=0.0, maximum=1e9),
    P("added_mass.l55", "kg.m2", "Added inertia about body y (long axis)", 0.0, minimum=0.0, maximum=1e9),
    P("cd_normal", "1", "Cross-flow drag coefficient of the hull strips (0.0168 = paper-faithful)", 0.0168, minimum=0.0, maximum=10.0),
    P("cd_axial", "1", "Axial drag coefficient on the maximum cross-section", 0.30, minimum=0.0, maximum=10.0),
    P("spin_damping", "N.m.s/rad", "Linear damping of spin about the long axis", 5.0, minimum=0.0, maximum=1e9),
    *vec3("rotor_location", "parameter", "m", "Rotor hub in the body frame", (0.6, 0.0, 0.0), minimum=-1000.0, maximum=1000.0),
    *vec3("fairlead_location", "parameter", "m", "Cable attachment point in the body frame (on the axis at the CB; Table 1's (0.25, 0, 0) is the literal_* cases)", (0.0, 0.0, 0.0), minimum=-1000.0, maximum=1000.0),
    P("top_node_mass", "kg", "Mass plus added mass of the cable's top node, carried by the platform (eq. 14); the default cable's value", 0.6257610597594363, minimum=0.0, maximum=1e6),
    *(v for k in range(2, ATTACHMENTS + 1) for v in (
        *vec3(attachment_name("fairlead_location", k), "parameter", "m",
              f"Attachment point of mooring group {k} in the body frame (its cable_force{k} acts there)",
              (0.0, 0.0, 0.0), minimum=-1000.0, maximum=1000.0),
        P(attachment_name("top_node_mass", k), "kg", f"Mass plus added mass of the top node of mooring group {k}'s "
          f"cable, carried by the platform at fairlead_location{k} (eq. 14); 0 without a line there", 0.0,
          minimum=0.0, maximum=1e6))),
    P("seabed_depth", "m", "Depth of the seabed below the surface (Y = -depth), the Cable's parameter of the same "
      "name: a hull that starts or steps below it is refused (no hull-seabed contact is modelled)", 33.5,
      minimum=0.0, maximum=1e5),
    P("initial.x", "m", "Initial X of the CB", 0.0, minimum=-1e6, maximum=1e6),
    P("initial.y", "m", "Initial Y of the CB", -13.5, minimum=-1e6, maximum=1e6),
    P("initial.z", "m", "Initial Z of the CB", 0.0, minimum=-1e6, maximum=1e6),
    P("initial.roll", "rad", "Initial roll", 0.0, minimum=-1.5, maximum=1.5),
    P("initial.yaw", "rad", "Initial yaw", 0.0, minimum=-10.0, maximum=10.0),
    P("initial.pitch", "rad", "Initial pitch", 0.0, minimum=-1.5, maximum=1.5),
    *vec3("cable_force", "input", "N", "Cable force on the platform at the fairlead, inertial",
          INPUT_STARTS["Platform"]["cable_force"]),
    *vec3("rotor_force", "input", "N", "Rotor force on the platform at the hub, inertial",
          INPUT_STARTS["Platform"]["rotor_force"]),
    *vec3("rotor_moment", "input", "N.m", "Rotor moment on the platform about the hub, inertial",
          INPUT_STARTS["Platform"]["rotor_moment"]),
    *(v for k in range(2, ATTACHMENTS + 1) for v in vec3(
        attachment_name("cable_force", k), "input", "N",
        f"Cable force on the platform at fairlead_location{k} (mooring group {k}), inertial; 0 without a line there",
        INPUT_STARTS["Platform"][attachment_name("cable_force", k)])),
    Var("x", "output", "m", "X of the CB, inertial"),
    Var("y", "output", "m", "Y of the CB, inertial"),
    Var("z", "output", "m", "Z of the CB, inertial"),
    Var("roll", "output", "rad", "Roll angle (about body x)"),
    Var("yaw", "output", "rad", "Yaw angle (about body y, the long axis)"),
    Var("pitch", "output", "rad", "Pitch angle (about body z)"),
    *vec3("velocity", "output", "m/s", "Velocity of the CB, inertial"),
    *vec3("angular_velocity", "output", "rad/s", "Angular velocity, body frame"),
    *vec3("fairlead", "output", "m", "Fairlead position, inertial"),
    *vec3("fairlead_velocity", "output", "m/s", "Fairlead velocity, inertial"),
    *vec3("hub", "output", "m", "Rotor hub position, inertial"),
    *vec3("hub_velocity", "output", "m/s", "Rotor hub velocity, inertial"),
    *vec3("shaft_axis", "output", "1", "Rotor shaft direction (body x), unit vector, inertial"),
    *vec3("fairlead_acceleration", "output", "m/s2",
          "Fairlead acceleration, inertial, at the end of the last step under the loads held during it"),
    *vec3("angular_velocity_inertial", "output", "rad/s", "Angular velocity, inertial"),
    *(v for k in range(2, ATTACHMENTS + 1) for v in (
        *vec3(attachment_name("fairlead", k), "output", "m", f"Position of attachment point {k} (fairlead_location{k}), "
              "inertial"),
        *vec3(attachment_name("fairlead_velocity", k), "output", "m/s", f"Velocity of attachment point {k}, inertial"),
        *vec3(attachment_name("fairlead_acceleration", k), "output", "m/s2",
              f"Acceleration of attachment point {k}, inertial, at the end of the last step under the loads held "
              "during it"))),
]

N_SHAPE = 21  # stations of the published cable shape, fairlead (0) to anchor (20)

CABLE = [
    WATER_DENSITY, GRAVITY, CURRENT_SPEED,
    P("length", "m", "Unstretched cable length", 20.0, minimum=0.0, maximum=1e5, positive=True),
    Var("segments", "parameter", "1", "Number of lumped-mass segments", 20, type="Integer", minimum=2, maximum=1000),
    Var("line_type", "parameter", "", "The line: 'paper' (the default, Table 1's line: mass_per_length, diameter, "
        "youngs_modulus and breaking_load as given) or a material of MoorPy's line property database, 'chain', "
        "'chain_studlink', 'wire', 'polyester', 'nylon' or 'hmpe', which sets mass_per_length, diameter (the "
        "volume-equivalent one), youngs_modulus (from the quasi-static EA), breaking_load (the MBL) and the drag and "
        "added-mass coefficients the database gives from nominal_diameter; those must then stay at their defaults "
        "(umpcosim/packed/physics/line_types.py)", "paper", type="String"),
    P("nominal_diameter", "m", "Nominal diameter of a catalogue line_type (of a chain, its bar); read only with one "
      "(with 'paper' it must stay at its default, Table 1's 8 mm)", 0.008, minimum=0.004, maximum=0.36),
    P("mass_per_length", "kg/m", "Cable mass per unit length (in air); set by a catalogue line_type", 1.2, minimum=0.0, maximum=1e4, positive=True),
    P("diameter", "m", "Cable diameter (drag, buoyancy and added mass); a catalogue line_type sets its volume-equivalent one", 0.008, minimum=0.0, maximum=10.0, positive=True),
    P("youngs_modulus", "Pa", "Extensional modulus E; EA = E*pi*d^2/4 (Table 1's 390 MPa read as E); set by a catalogue line_type, from its EA", 3.9e8, minimum=0.0, maximum=1e12, positive=True),
    # N.s or a fraction by its sign, so no unit is declared (MoorDyn's BA/-zeta column, read the same way)
    P("internal_damping", "", "Axial internal damping, read by its sign as MoorDyn reads BA: a value >= 0 is BA "
      "in N.s (the tension's damping part is BA times the strain rate); a negative value -z is z of critical "
      "damping per segment, BA = z*l0*sqrt(EA*mass_per_length) with l0 = length/segments (the default -0.8: "
      "0.8 of critical, 122.7 N.s for the default line)", -0.8, minimum=-100.0, maximum=1e7),
    P("cd_normal", "1", "Normal drag coefficient on the diameter; set by a catalogue line_type that gives it", 1.2, minimum=0.0, maximum=10.0),
    P("cd_tangential", "1", "Tangential drag coefficient on the circumference; set by a catalogue line_type that gives it", 0.01, minimum=0.0, maximum=10.0),
    P("ca_normal", "1", "Normal added-mass coefficient; set by a catalogue line_type that gives it", 1.0, minimum=0.0, maximum=10.0),
    P("ca_tangential", "1", "Tangential added-mass coefficient; set by a catalogue line_type that gives it", 0.0, minimum=0.0, maximum=10.0),
    *vec3("anchor", "parameter", "m", "Anchor position, inertial (straight below the initial fairlead)", (0.0, -33.5, 0.0), minimum=-1e6, maximum=1e6),
    P("seabed_depth", "m", "Depth of the seabed below the surface (Y = -depth); nodes below it meet MoorDyn's contact spring-damper", 33.5, minimum=0.0, maximum=1e5),
    P("breaking_load", "N", "Minimum breaking load (MBL): a warning is logged when the top tension exceeds it. The "
      "default is EA/5 of the paper's line (EA = 19.6 kN), the strength of a line of that stiffness that stretches as "
      "MoorPy's nylon does (EA = 5 MBL: breaking at 20 % strain; docs/physics.md section 12.3)",
      3920.7, minimum=0.0, maximum=1e12, positive=True),
    P("max_internal_step", "s", "Largest internal integration step (linearly implicit Rosenbrock ROS2)", 0.05, minimum=0.0, maximum=10.0, positive=True),
    P("tolerance", "N", "Local error allowed per internal step, as a force on the line (node position error x EA/L + velocity error x BA/L); sets the internal step", 0.01, minimum=0.0, maximum=1e9, positive=True),
    Var("static_start", "parameter", "", "Start the line at rest in its static shape for the initial fairlead (gravity, buoyancy, "
        "current drag, seabed contact) instead of the straight line fairlead-anchor", False, type="Boolean"),
    *vec3("fairlead", "input", "m", "Fairlead (top node) position, inertial", INPUT_STARTS["Cable"]["fairlead"]),
    *vec3("fairlead_velocity", "input", "m/s", "Fairlead velocity, inertial", INPUT_STARTS["Cable"]["fairlead_velocity"]),
    *vec3("fairlead_acceleration", "input", "m/s2", "Fairlead acceleration, inertial; within a step the fairlead follows position + velocity*tau + acceleration*tau^2/2",
          INPUT_STARTS["Cable"]["fairlead_acceleration"]),
    *vec3("fairlead_force", "output", "N", "Cable force on the platform at the fairlead, inertial (top-node inertia excluded)"),
    *vec3("fairlead_force_mean", "output", "N", "Mean of fairlead_force over the last step (impulse / step); at t0 the initial force"),
    *vec3("fairlead_force_next", "output", "N", "Mean of fairlead_force expected over the next step of the same size, extrapolated (2 end - mean); at t0 the initial force"),
    Var("top_tension", "output", "N", "Tension at the fairlead: magnitude of the line's force on the platform"),
    *vec3("anchor_force", "output", "N", "Cable force on the anchor, inertial"),
    Var("top_node_mass", "output", "kg", "Top-node mass plus normal added mass (to be carried by the platform)"),
    *[v for k in range(N_SHAPE) for v in vec3(f"shape[{k}]", "output", "m",
                                              f"Cable position at unstretched station {k}/{N_SHAPE - 1} from the fairlead, inertial")],
]

ROTOR = [
    WATER_DENSITY, CURRENT_SPEED,
    P("reference_speed", "m/s", "Current speed U0 at which the loads are given", 0.514, minimum=0.0, maximum=10.0, positive=True),
    P("mean_thrust", "N", "Mean thrust at the reference speed", 181.0, minimum=-1e8, maximum=1e8),
    P("mean_torque", "N.m", "Mean shaft torque at the reference speed", 148.0, minimum=-1e8, maximum=1e8),
    P("thrust_ripple", "1", "Relative thrust ripple amplitude", 0.2, minimum=0.0, maximum=10.0),
    P("torque_ripple", "1", "Relative torque ripple amplitude", 0.2, minimum=0.0, maximum=10.0),
    P("ripple_frequency", "Hz", "Ripple frequency at the reference speed (scales with U)", 0.262, minimum=0.0, maximum=1000.0),
    P("ripple_phase", "rad", "Phase of the torque ripple relative to the thrust ripple", 0.0, minimum=-100.0, maximum=100.0),
    P("rotor_speed", "rad/s", "Rotor speed at the reference speed (scales with U)", 0.823, minimum=0.0, maximum=1e4),
    Var("force_table", "parameter", "", "CSV file of time, thrust, torque at the reference speed, played periodically; empty = parametric", "", type="String"),
    Var("relative_inflow", "parameter", "", "Use the current minus the hub velocity as inflow (the paper ignores the hub velocity)", False, type="Boolean"),
    Var("thrust_along_current", "parameter", "", "The paper's eq. 9 as printed: the thrust along the current, inertial +X, at any "
        "attitude, and the loads scaled by the inflow along +X, instead of along the shaft; the torque stays about "
        "the shaft", False, type="Boolean"),
    P("ripple_ramp", "s", "Time (of water travel at the reference speed) over which the thrust and torque ripple "
      "grows from 0 to its full amplitude (quintic smoothstep); 0 = full from the start. --start equilibrium "
      "sets it; must be 0 with a force_table", 0.0, minimum=0.0, maximum=1e6),
    *vec3("shaft_axis", "input", "1", "Rotor shaft direction, unit vector, inertial", INPUT_STARTS["Rotor"]["shaft_axis"]),
    *vec3("hub_velocity", "input", "m/s", "Hub velocity, inertial", INPUT_STARTS["Rotor"]["hub_velocity"]),
    *vec3("angular_velocity", "input", "rad/s", "Platform angular velocity, inertial: turns the shaft axis "
          "over the coming step for the predicted moment (moment_next)", INPUT_STARTS["Rotor"]["angular_velocity"]),
    *vec3("force", "output", "N", "Rotor force on the platform, thrust along the shaft axis (or the current: "
          "thrust_along_current), inertial"),
    *vec3("moment", "output", "N.m", "Rotor moment on the platform about the hub, torque about the shaft axis, inertial"),
    *vec3("force_mean", "output", "N", "Mean of force over the last step (trapezoidal); at t0 the initial force"),
    *vec3("moment_mean", "output", "N.m", "Mean of moment over the last step (trapezoidal); at t0 the initial moment"),
    *vec3("force_next", "output", "N", "Mean of force over the next step of the same size (trapezoidal); at t0 the initial force"),
    *vec3("moment_next", "output", "N.m", "Mean of moment over the next step of the same size (trapezoidal); at t0 the initial moment"),
    Var("thrust", "output", "N", "Thrust"),
    Var("torque", "output", "N.m", "Shaft torque"),
    Var("power", "output", "W", "Shaft power, torque times rotor speed"),
    Var("inflow_speed", "output", "m/s", "Inflow along the shaft used for the loads (current, or current minus hub velocity, projected on the shaft axis; on +X with thrust_along_current)"),
]


# The physical turbine: Rotor.fmu's inputs and load outputs (the same names, units and meaning, so
# that it replaces the Rotor with one line of the SSD), its own parameters and a few more outputs.
_TURBINE_TEXT = {   # where a connector of the Rotor's means more for the turbine
    "angular_velocity": "Platform angular velocity, inertial: turns the shaft axis over the coming step and the "
                        "next (the inflow the rotor speed is integrated at; the axis of force_next, moment_next)",
    "force": "Rotor force on the platform at the hub, inertial: the thrust along the shaft axis",
    "moment": "Rotor moment on the platform about the hub, inertial: the generator's reaction, "
              "generator_torque about the shaft axis",
    "force_mean": "Mean of force over the last step (integrated with the rotor speed); at t0 the initial force",
    "moment_mean": "Mean of moment over the last step (integrated with the rotor speed); at t0 the initial moment",
    "force_next": "Mean of force over the next step of the same size, integrated ahead (the shaft turning, the hub "
                  "velocity changing as over the last step); at t0 the initial force",
    "moment_next": "Mean of moment over the next step of the same size, integrated ahead (the shaft turning, the hub "
                   "velocity changing as over the last step); at t0 the initial moment",
    "thrust": "Thrust along the shaft axis (negative for a flow from behind)",
    "torque": "Hydrodynamic torque of the water on the rotor, about the shaft",
    "power": "Hydrodynamic power taken from the flow, torque times rotor speed",
    "inflow_speed": "Inflow along the shaft axis used for the loads (u_a)",
}


def _retold(v: Var) -> Var:
    base, dot, axis = v.name.rpartition(".")
    text = _TURBINE_TEXT.get(base if dot and axis in AXES else v.name)
    if text is None:
        return v
    return replace(v, description=f"{text} ({axis} component)" if dot and axis in AXES else text)


TURBINE = [
    WATER_DENSITY, CURRENT_SPEED,
    P("rotor_diameter", "m", "Rotor diameter D; swept area A = pi D^2/4", 1.46, minimum=0.0, maximum=100.0,
      positive=True),
    P("rotor_inertia", "kg.m2", "Inertia J about the shaft of the rotor, the generator (referred to the rotor's "
      "speed) and the water the blades carry", 1.0, minimum=0.0, maximum=1e6, positive=True),
    P("rated_power", "W", "Rated electrical power: above it the generator holds it (constant power, the rotor "
      "overspeeds)", 80.0, minimum=0.0, maximum=1e9, positive=True),
    P("generator_efficiency", "1", "Electrical power over generator shaft power", 0.9, minimum=0.0, maximum=1.0,
      positive=True),
    P("design_tip_speed_ratio", "1", "Tip-speed ratio the generator tracks below rated power; 0 = the table's row of "
      "largest power coefficient", 0.0, minimum=0.0, maximum=100.0),
    P("design_power_coefficient", "1", "Power coefficient the generator gain is set with; 0 = the table's at the "
      "design tip-speed ratio", 0.0, minimum=0.0, maximum=1.0),
    P("initial_rotor_speed", "rad/s", "Rotor speed at the start", 0.0, minimum=0.0, maximum=1e4),
    Var("coefficient_table", "parameter", "", "CSV file of tip_speed_ratio, power_coefficient, thrust_coefficient "
        "rows from tip-speed ratio 0; empty = the default (Bahaj et al. 2007)", "", type="String"),
    Var("relative_inflow", "parameter", "", "Use the current minus the hub velocity as inflow (false: the current "
        "alone)", True, type="Boolean"),
    *[_retold(v) for v in ROTOR if v.causality != "parameter"],
    Var("rotor_speed", "output", "rad/s", "Rotor speed relative to the platform, positive about the shaft axis"),
    Var("tip_speed_ratio", "output", "1", "Tip-speed ratio: rotor speed times radius over the magnitude of "
        "inflow_speed (0 without inflow)"),
    Var("generator_torque", "output", "N.m", "Generator torque on the rotor, opposing its rotation"),
    Var("electrical_power", "output", "W", "Electrical power, generator_efficiency times generator torque times "
        "rotor speed"),
    Var("energy", "output", "J", "Electrical energy since the start"),
]

# ----------------------------------------------------------------------------------------------
# Direct feedthrough: per output, the inputs it reacts to between steps (setting one of them
# changes the output at once, without a doStep). An output not listed is a function of the state
# alone (and of the inputs of the last step). This is the ModelStructure's Outputs dependencies
# (build.py writes them from here; tests/test_model_structure.py perturbs every input between
# steps and checks that exactly these outputs move). Dependencies are structural, so each entry
# holds for every allowed parameter value.


def _vec(base: str) -> tuple[str, ...]:
    return tuple(f"{base}.{a}" for a in AXES)


# Cable: the force at the fairlead is the top segment's tension, damping and drag, evaluated with
# the fairlead's position and velocity; the shape's stations up to the first free node interpolate
# the fairlead, component by component: station k does when k * segments < N_SHAPE - 1, so with
# the fewest segments allowed, stations 0 .. (N_SHAPE - 2) // segments.minimum.
_TOP = _vec("fairlead") + _vec("fairlead_velocity")
_MIN_SEGMENTS = int(next(v for v in CABLE if v.name == "segments").minimum)
CABLE_DEPENDENCIES: dict[str, tuple[str, ...]] = {
    **{name: _TOP for name in _vec("fairlead_force")},
    "top_tension": _TOP,
    **{f"shape[{k}].{a}": (f"fairlead.{a}",)
       for k in range(N_SHAPE) if k * _MIN_SEGMENTS < N_SHAPE - 1 for a in AXES},
}

# Rotor: the loads at the current travel scale with the inflow along the shaft, the current (or,
# with relative_inflow, the current minus hub_velocity) projected on the normalised shaft axis;
# force and moment act along that axis. The means over the last and the next step are state
# (angular_velocity only turns the axis of the *_next loads, written by doStep).
_INFLOW = _vec("shaft_axis") + _vec("hub_velocity")
ROTOR_DEPENDENCIES: dict[str, tuple[str, ...]] = {
    name: _INFLOW for name in (*_vec("force"), *_vec("moment"), "thrust", "torque", "power", "inflow_speed")
}

# Turbine: the hydrodynamic loads follow the inflow along the normalised shaft axis, u_a =
# (current - hub_velocity, with relative_inflow) . axis, at the rotor speed of the state; the
# moment is the generator's torque (a function of the rotor speed alone) about that axis. The
# rotor speed, the generator's torque and power and the energy are state.
_AXIAL = _vec("shaft_axis") + _vec("hub_velocity")
TURBINE_DEPENDENCIES: dict[str, tuple[str, ...]] = {
    **{name: _AXIAL for name in _vec("force")}, **{name: _vec("shaft_axis") for name in _vec("moment")},
    **dict.fromkeys(("thrust", "torque", "power", "inflow_speed", "tip_speed_ratio"), _AXIAL),
}

@dataclass(frozen=True)
class Component:
    """Everything an FMU is declared by, in one place: its variables, the outputs that depend
    on inputs (direct feedthrough, for the ModelStructure), the outputs a step publishes from the
    state alone, its default experiment and description, the slave script in fmu_src/ and its
    kernel module in umpcosim/packed/physics/."""

    variables: list[Var]
    description: str
    dependencies: dict[str, tuple[str, ...]]   # output -> the inputs it depends on (none listed: state only)
    step_outputs: tuple[str, ...]              # vector outputs a step publishes from the state alone: reading
                                               # only those after a step needs no recomputation
    experiment: tuple[float, float, float]     # default experiment: start, stop, step (s)
    script: str                                # the slave class's file in fmu_src/
    kernel: str                                # its physics module (umpcosim/packed/physics/KERNEL.py)


_MEANS = ("force_mean", "moment_mean", "force_next", "moment_next")
DECLARATIONS: dict[str, Component] = {
    # Platform: no direct feedthrough (its outputs are its state and the loads it last stepped with)
    "Platform": Component(
        PLATFORM, "6-DOF Newton-Euler underwater moored platform (Tian, Mao & Song 2018), added mass, strip "
        "hydrodynamics, gravity and buoyancy", {}, (), (0.0, 20.0, 0.05), "umpcosim_platform.py", "platform"),
    "Cable": Component(
        CABLE, "Lumped-mass mooring cable with fixed anchor and prescribed fairlead; linearly implicit internal "
        "integration", CABLE_DEPENDENCIES, ("fairlead_force_mean", "fairlead_force_next"), (0.0, 100.0, 0.05),
        "umpcosim_cable.py", "cable"),
    "Rotor": Component(
        ROTOR, "Periodic rotor thrust and torque of a horizontal-axis current turbine along its shaft, scaled "
        "with the square of the inflow along the shaft", ROTOR_DEPENDENCIES, _MEANS, (0.0, 20.0, 0.05),
        "umpcosim_rotor.py", "rotor"),
    "Turbine": Component(
        TURBINE, "Horizontal-axis current turbine with its rotor speed as a state: thrust and power coefficients "
        "against tip-speed ratio, a generator holding the optimal tip-speed ratio below rated power and "
        "rated power above", TURBINE_DEPENDENCIES, _MEANS, (0.0, 20.0, 0.05), "umpcosim_turbine.py", "turbine"),
}

# The declarations by aspect, for the code that reads one of them
COMPONENTS = {m: c.variables for m, c in DECLARATIONS.items()}
DESCRIPTIONS = {m: c.description for m, c in DECLARATIONS.items()}
DEPENDENCIES = {m: c.dependencies for m, c in DECLARATIONS.items()}
EXPERIMENTS = {m: c.experiment for m, c in DECLARATIONS.items()}
STEP_OUTPUTS = {m: c.step_outputs for m, c in DECLARATIONS.items()}


def flat_names(key: str, value) -> list[str]:
    """FMI names of an output value: a scalar is `key`, a (3,) vector `key.x, key.y, key.z`,
    a (k, 3) array `key[0].x ... key[k-1].z` (row by row)."""
    ndim = len(getattr(value, "shape", ()))
    if ndim == 0:
        return [key]
    if ndim == 1:
        return [f"{key}.{a}" for a in AXES]
    return [f"{key}[{k}].{a}" for k in range(value.shape[0]) for a in AXES]


def by_name(variables: list[Var]) -> dict[str, Var]:
    return {v.name: v for v in variables}


def parameters(variables: list[Var]) -> dict[str, float | int | bool | str]:
    """Default parameter values of a component, by name."""
    return {v.name: v.start for v in variables if v.causality == "parameter"}


# SI base-unit exponents of every unit used above (FMI UnitDefinitions and SSP Units).
UNITS: dict[str, dict[str, int]] = {
    "1": {}, "rad": {"rad": 1}, "m": {"m": 1}, "m2": {"m": 2}, "m3": {"m": 3}, "s": {"s": 1},
    "Hz": {"s": -1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "rad/s": {"rad": 1, "s": -1},
    "kg": {"kg": 1}, "kg/m": {"kg": 1, "m": -1}, "kg/m3": {"kg": 1, "m": -3}, "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1}, "Pa": {"kg": 1, "m": -1, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3}, "J": {"kg": 1, "m": 2, "s": -2},
}

# What a tool shows the values of a unit in (FMI DisplayUnit: shown = factor * value): degrees
# for every angle, degrees per second for every angular rate (the rotor's phase and speeds too).
# One rule per unit, not per variable, so that no angle is left showing radians; the values stay SI.
DISPLAY_UNITS: dict[str, tuple[str, float]] = {"rad": ("deg", 180.0 / math.pi), "rad/s": ("deg/s", 180.0 / math.pi)}
