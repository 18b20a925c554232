"""Cable.fmu: the lumped-mass mooring line (kernel: umpcosim/packed/physics/cable.py).

Inputs are the fairlead position, velocity and acceleration (inertial); within a step the
fairlead moves as position + velocity*tau + acceleration*tau^2/2. Outputs are the force of the
line on the platform at the fairlead (direct feedthrough of the fairlead position) and its mean
over the last step, the top tension, the anchor force, the top-node mass the platform must
carry (eq. 14) and the line shape at 21 stations. The line starts at rest, straight from the
fairlead to the anchor, or with static_start in its static shape for the initial fairlead
(umpcosim/packed/physics/statics.py; a fairlead without one is refused at initialisation).
The line's properties come from its line_type (umpcosim/packed/physics/line_types.py): the paper's
line as declared, or a material of MoorPy's database at nominal_diameter, logged at
initialisation; a parameter that contradicts the line type is refused there.
"""
if "packed" not in globals():  # in an FMU its bootstrap (umpcosim_boot.py) has given the packed package
    import umpcosim.packed as packed
import math

import numpy as np

_cable = packed.load("physics.cable")
_fmi = packed.load("fmi")
_interface = packed.load("interface")
_line_types = packed.load("physics.line_types")
_slave = packed.load("slave")


class Cable(_slave.ComponentSlave, component="Cable"):
    array_inputs = True   # advance and write_outputs take the input array: fairlead, its velocity, its acceleration
    checks_finite = True  # the compiled step refuses a non-finite line; advance checks the forces it publishes

    def build(self, params):
        line = _line_types.resolve(params)       # ValueError (refused at initialisation) for a bad line_type
        if line["line_type"] != _line_types.DEFAULT_LINE_TYPE:
            self.log(f"{self.instance_name}: line_type = {line['line_type']!r} at nominal_diameter = "
                     f"{line['nominal_diameter']:g} m, from MoorPy's line property database: mass_per_length "
                     f"{line['mass_per_length']:.6g} kg/m, diameter {line['diameter']:.6g} m, EA "
                     f"{line['axial_stiffness']:.6g} N (youngs_modulus {line['youngs_modulus']:.6g} Pa), breaking_load "
                     f"{line['breaking_load']:.6g} N, cd_normal {line['cd_normal']:g}, cd_tangential "
                     f"{line['cd_tangential']:g}, ca_normal {line['ca_normal']:g}, ca_tangential {line['ca_tangential']:g}",
                     _fmi.Fmi2Status.ok)
        return _cable.CableModel.from_parameters(line)

    def check_initial(self, model, inputs):
        model.check_initial(inputs["fairlead"])
        if self.values["static_start"]:
            self._static_shape(model, inputs["fairlead"])     # StaticsError (a ValueError) refuses it

    def _static_shape(self, model, top):
        """The static line for this fairlead, solved once per model and fairlead."""
        key = (tuple(sorted(self._model_params.items())), tuple(top.tolist()))
        cached = getattr(self, "_static_cache", None)
        if cached is None or cached[0] != key:
            statics = packed.load("physics.statics")           # imported only when asked for (scipy's solvers)
            cached = self._static_cache = (key, statics.static_shape(model, top)[0])
        return cached[1].copy()

    def initial_state(self, model, inputs):
        top, top_v = inputs["fairlead"].copy(), inputs["fairlead_velocity"].copy()
        r = self._static_shape(model, top) if self.values["static_start"] else model.straight_line(top)
        v = np.zeros_like(r)
        force = model.fairlead_force(top, top_v, r, v)[0]
        return {"r": r, "v": v, "top": top, "top_v": top_v, "dt": None, "force_mean": force,
                "force_next": force, "over_breaking_load": False}

    def advance(self, model, state, u, t, h):
        step = model.advance(u[0:3], u[3:6], state["r"], state["v"], h, u[6:9], state["dt"])
        mean = step.force_mean
        m0, m1, m2 = mean.tolist()
        if not _slave.all_finite([m0, m1, m2, *step.force_next.tolist()]):
            raise ArithmeticError("the fairlead force became non-finite")
        tension = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
        over = tension > model.breaking_load
        if over and not state.get("over_breaking_load", False):
            self.log(f"{self.instance_name}: top tension {tension:.6g} N exceeds breaking_load = "
                     f"{model.breaking_load:g} N at t = {t + h:g} s", _fmi.Fmi2Status.warning)
        return {"r": step.r, "v": step.v, "top": step.top, "top_v": step.top_v, "dt": step.dt,
                "force_mean": mean, "force_next": step.force_next, "over_breaking_load": over}

    def outputs(self, model, state, inputs, fresh_inputs=False):
        # after a step and before new inputs, the top node is where the step left it
        if fresh_inputs:
            top, top_v = inputs["fairlead"], inputs["fairlead_velocity"]
        else:
            top, top_v = state["top"], state["top_v"]
        out = model.outputs(top, top_v, state["r"], state["v"], _interface.N_SHAPE)
        out.update(self.step_outputs(model, state))
        return out

    def _places(self):
        """Where write_end_loads's values and the step outputs go in the output array."""
        places = self.__dict__.get("_output_places")
        if places is None:
            zero = np.zeros(3)
            names = [*_interface.flat_names("fairlead_force", zero), "top_tension",
                     *_interface.flat_names("anchor_force", zero),
                     *_interface.flat_names("shape", np.zeros((_interface.N_SHAPE, 3)))]
            places = self._output_places = (
                self.output_indices(names),
                self.output_positions(_interface.flat_names("fairlead_force_mean", zero)),
                self.output_positions(_interface.flat_names("fairlead_force_next", zero)),
                self.output_positions(["top_node_mass"]).start)
        return places

    def write_step_outputs(self, model, state, out):
        _loads, mean, nxt, _mass = self._places()
        out[mean] = state["force_mean"]
        out[nxt] = state["force_next"]

    def write_outputs(self, model, state, u, fresh_inputs, out):
        """outputs() written straight into the output array."""
        loads, _mean, _nxt, mass = self._places()
        if fresh_inputs:
            top, top_v = u[0:3], u[3:6]
        else:
            top, top_v = state["top"], state["top_v"]
        model.write_end_loads(top, top_v, state["r"], state["v"], _interface.N_SHAPE, loads, out)
        self.write_step_outputs(model, state, out)
        out[mass] = model.top_node_mass

    def step_outputs(self, model, state):
        return {"fairlead_force_mean": state["force_mean"], "fairlead_force_next": state["force_next"]}
