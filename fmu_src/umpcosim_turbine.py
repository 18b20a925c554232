"""Turbine.fmu: the physical current turbine (kernel: umpcosim/packed/physics/turbine.py).

Rotor.fmu's inputs and load outputs (the shaft axis, the hub velocity and the platform's angular
velocity in; the force and moment on the platform at the hub, their step means, thrust, torque,
power and inflow speed out), so that it replaces the Rotor with one line of the SSD; also the
rotor speed, tip-speed ratio, generator torque, electrical power and energy. The state is the
rotor speed and the energy, and one array (turbine.X_LOADS, X_RATE, X_HUB): the step's load means,
and the platform's angular velocity and the hub velocity at the last step's start (their changes
predict the shaft's turning and the inflow's change over the coming step).
"""
if "packed" not in globals():  # in an FMU its bootstrap (umpcosim_boot.py) has given the packed package
    import umpcosim.packed as packed
import numpy as np

_turbine = packed.load("physics.turbine")
_interface = packed.load("interface")
_slave = packed.load("slave")


class Turbine(_slave.ComponentSlave, component="Turbine"):
    array_inputs = True      # advance takes the input array: shaft_axis, hub_velocity, angular_velocity
    checks_finite = True     # TurbineModel.advance refuses a rotor speed, energy or step mean that is not finite

    def build(self, params):
        return _turbine.TurbineModel.from_parameters(params, self.resources)

    def check_initial(self, model, inputs):
        model.unit_axis(inputs["shaft_axis"])

    def initial_state(self, model, inputs):
        return model.initial_state(inputs["shaft_axis"], inputs["hub_velocity"], inputs["angular_velocity"])

    def advance(self, model, state, u, t, h):
        return model.advance(state, u[0:3], u[3:6], u[6:9], h)

    def outputs(self, model, state, inputs, fresh_inputs=False):
        return model.outputs(state, inputs["shaft_axis"], inputs["hub_velocity"])

    def write_step_outputs(self, model, state, out):
        places = self.__dict__.get("_step_places")
        if places is None:
            names = [n for k in self.step_output_keys for n in _interface.flat_names(k, np.zeros(3))]
            places = self._step_places = self.output_positions(names)
        out[places] = state["x"][_turbine.X_LOADS]
