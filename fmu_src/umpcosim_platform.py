"""Platform.fmu: the 6-DOF moored platform body (kernel: umpcosim/physics/platform.py).

Inputs are the cable force at the fairlead and the rotor force and moment at the hub, all
inertial, held over each step; outputs are the pose of the CB and the kinematics the cable and
the rotor need, including the fairlead acceleration under the loads of the last step. No direct
feedthrough: every output is a function of the state (and the loads it last stepped with).
"""
import importlib.util
import sys
from pathlib import Path


def _physics():
    """The kernels packed in this FMU, under a module name no other FMU shares.

    Each slave script carries this loader (the three copies are the same on purpose): FMUs in one
    interpreter share sys.modules, so a loader in a shared module would be one copy for all."""
    packed = Path(__file__).resolve().parent / "umpcosim_physics"
    if not packed.is_dir():  # running from the source tree
        import umpcosim.physics as physics
        return physics
    name = "_umpcosim_physics_" + (packed / "BUILD_ID").read_text().strip()
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, packed / "__init__.py",
                                                      submodule_search_locations=[str(packed)])
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


physics = _physics()
import numpy as np  # noqa: E402
from pythonfmu import DefaultExperiment  # noqa: E402

_platform = physics.load("platform")
_interface = physics.load("interface")
_slave = physics.load("slave")


class Platform(_slave.ComponentSlave):
    description = _interface.DESCRIPTIONS["Platform"]
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=20.0, step_size=0.05)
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
