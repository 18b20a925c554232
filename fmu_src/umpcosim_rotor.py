"""Rotor.fmu: periodic rotor thrust and torque (kernel: umpcosim/packed/physics/rotor.py).

Inputs are the shaft axis, the hub velocity and the platform's angular velocity (inertial; the
last turns the shaft axis over the coming step for the predicted moment); outputs the force and
moment on the platform at the hub (inertial), thrust, torque, power and inflow speed. The state is the
distance the water has travelled past the rotor, which sets the ripple phase, and the
platform's angular velocity and the hub velocity at the last step's start (their changes predict
the shaft's turning and, with relative_inflow, the inflow's change over the coming step).
"""
if "packed" not in globals():  # in an FMU its bootstrap (umpcosim_boot.py) has given the packed package
    import umpcosim.packed as packed
import numpy as np

_rotor = packed.load("physics.rotor")
_interface = packed.load("interface")
_slave = packed.load("slave")

# The state is one array, rotor.advance_kernel's: [travel, force_mean (3), moment_mean (3),
# force_next (3), moment_next (3), |axis|, angular_velocity (3), hub_velocity (3)]
_TRAVEL, _LOADS, _NORM, _RATE, _HUB, _SIZE = 0, slice(1, 13), 13, slice(14, 17), slice(17, 20), 20
_STEP = {"force_mean": slice(1, 4), "moment_mean": slice(4, 7), "force_next": slice(7, 10),
         "moment_next": slice(10, 13)}


class Rotor(_slave.ComponentSlave, component="Rotor"):
    array_inputs = True      # advance and write_outputs take the input array: shaft_axis, hub_velocity, angular_velocity
    checks_finite = True     # advance_kernel says whether its results are finite

    def build(self, params):
        return _rotor.RotorModel.from_parameters(params, self.resources)

    def check_initial(self, model, inputs):
        model.unit_axis(inputs["shaft_axis"])

    def initial_state(self, model, inputs):
        try:
            now = model.outputs(0.0, inputs["shaft_axis"], inputs["hub_velocity"])
        except _rotor.RotorError:
            # an axis that is no direction: check_initial refuses it at exitInitializationMode;
            # until then (and for the template a restored state is checked against) the moment is
            # undefined, not an exception
            now = model.outputs(0.0, np.array([1.0, 0.0, 0.0]), inputs["hub_velocity"])
            now["moment"] = np.full(3, np.nan)
        x = np.empty(_SIZE)
        x[_TRAVEL], x[_NORM], x[_RATE], x[_HUB] = 0.0, 1.0, inputs["angular_velocity"], inputs["hub_velocity"]
        x[_LOADS] = np.concatenate((now["force"], now["moment"], now["force"], now["moment"]))
        return {"x": x}

    def advance(self, model, state, u, t, h):
        x = np.empty(_SIZE)
        model.advance_into(state["x"][_TRAVEL], u, state["x"][_RATE], state["x"][_HUB], h, x)
        return {"x": x}

    def outputs(self, model, state, inputs, fresh_inputs=False):
        out = model.outputs(state["x"][_TRAVEL], inputs["shaft_axis"], inputs["hub_velocity"])
        out.update(self.step_outputs(model, state))
        return out

    def step_outputs(self, model, state):
        return {k: state["x"][_STEP[k]] for k in self.step_output_keys}

    def _places(self):
        places = self.__dict__.get("_output_places")
        if places is None:
            now = [n for k in _rotor.RotorModel.OUTPUTS for n in _interface.flat_names(k, np.zeros(3 if k in ("force", "moment") else ()))]
            step = [n for k in self.step_output_keys for n in _interface.flat_names(k, np.zeros(3))]
            places = self._output_places = (self.output_indices(now), self.output_indices(step))
        return places

    def write_step_outputs(self, model, state, out):
        out[self._places()[1]] = state["x"][_LOADS]

    def write_outputs(self, model, state, u, fresh_inputs, out):
        """outputs() written straight into the output array (one compiled call)."""
        now, step = self._places()
        model.write_outputs_at(state["x"], u, now, step, out)
