"""Platform.fmu: the 6-DOF moored platform body (kernel: umpcosim/physics/platform.py).

Inputs are the cable force at the fairlead and the rotor force and moment at the hub, all
inertial, held over each step; outputs are the pose of the CB and the kinematics the cable and
the rotor need, including the fairlead acceleration under the loads of the last step. No direct
feedthrough: every output is a function of the state (and the loads it last stepped with).
"""
if "physics" not in globals():  # in an FMU its bootstrap (umpcosim_boot.py) has given the packed kernels
    import umpcosim.physics as physics
import numpy as np

_platform = physics.load("platform")
_fmi = physics.load("fmi")
_interface = physics.load("interface")
_slave = physics.load("slave")


class Platform(_slave.ComponentSlave):
    description = _interface.DESCRIPTIONS["Platform"]
    default_experiment = _fmi.DefaultExperiment(*_interface.EXPERIMENTS["Platform"])
    step_output_keys = _interface.STEP_OUTPUTS["Platform"]
    variables = _interface.PLATFORM

    def build(self, params):
        return _platform.PlatformModel.from_parameters(params)

    @staticmethod
    def _loads(inputs):
        """[cable_force, rotor_force, rotor_moment] (9,), inertial."""
        return np.concatenate((inputs["cable_force"], inputs["rotor_force"], inputs["rotor_moment"]))

    def initial_state(self, model, inputs):
        x = model.initial.copy()
        return {"x": x, "acc": model.fairlead_acceleration(x, model.derivative(x, self._loads(inputs)))}

    def advance(self, model, state, inputs, t, h):
        # the fairlead acceleration under the loads held over this step: an output without feedthrough
        x, acc = model.step(state["x"], self._loads(inputs), h)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(acc))):
            raise ArithmeticError("non-finite platform state")
        return {"x": x, "acc": acc}

    def outputs(self, model, state, inputs, fresh_inputs=False):
        out = model.outputs(state["x"])
        out["fairlead_acceleration"] = state["acc"]
        return out
