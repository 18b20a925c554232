"""Platform.fmu: the 6-DOF moored platform body (kernel: umpcosim/packed/physics/platform.py).

Inputs are the cable force at each mooring group's attachment point (cable_force, cable_force2,
...) and the rotor force and moment at the hub, all inertial, held over each step; outputs are the
pose of the CB and the kinematics the cables and the rotor need, including each attachment
point's acceleration under the loads of the last step. No direct feedthrough: every output is a
function of the state (and the loads it last stepped with).
"""
if "packed" not in globals():  # in an FMU its bootstrap (umpcosim_boot.py) has given the packed package
    import umpcosim.packed as packed
import numpy as np

_platform = packed.load("physics.platform")
_slave = packed.load("slave")
_interface = packed.load("interface")
_ATTACHMENTS = _interface.ATTACHMENTS
# the load vectors, in the order of the kernel's loads (and of the inputs' declaration)
_LOADS = ("cable_force", "rotor_force", "rotor_moment",
          *(_interface.attachment_name("cable_force", g) for g in range(2, _ATTACHMENTS + 1)))


class Platform(_slave.ComponentSlave, component="Platform"):
    array_inputs = True         # the input array is the loads [cable_force, rotor_force, rotor_moment,
                                # cable_force2, ...] (platform.N_LOADS,), inertial, in declaration order
    checks_finite = True        # advance refuses a non-finite state
    outputs_from_state = True   # no direct feedthrough: every output written at the end of each step

    def build(self, params):
        return _platform.PlatformModel.from_parameters(params)

    @staticmethod
    def _loads(inputs):
        """The loads (platform.N_LOADS,), inertial, from the table of vector inputs."""
        return np.concatenate([inputs[name] for name in _LOADS])

    def initial_state(self, model, inputs):
        x = model.initial.copy()
        loads = self._loads(inputs)
        return {"x": x, "acc": model.fairlead_accelerations(x, model.derivative(x, loads))}

    def advance(self, model, state, loads, t, h):
        # the attachment points' accelerations under the loads held over this step: outputs without feedthrough
        x, acc = model.step(state["x"], loads, h)
        if not _slave.all_finite(x.tolist() + acc.ravel().tolist()):
            raise ArithmeticError("non-finite platform state")
        self._refuse_below_seabed(model, x)
        return {"x": x, "acc": acc}

    @staticmethod
    def _refuse_below_seabed(model, x):
        """ValueError (the step refused) when the hull ends the step below the seabed."""
        problem = model.below_seabed(x)
        if problem is not None:
            raise ValueError(problem)

    def advance_with_outputs(self, model, state, loads, t, h, out):
        """advance() and write_outputs() in one compiled call (every part of the state is among
        the outputs, which the slave checks)."""
        x, acc = np.empty(12), np.empty((_ATTACHMENTS, 3))
        places = self._places()
        if type(places) is slice and places == slice(0, len(out)):
            model.step_into(state["x"], loads, h, x, acc, out)
        else:
            values = np.empty(len(_platform.OUTPUTS))
            model.step_into(state["x"], loads, h, x, acc, values)
            out[places] = values
        self._refuse_below_seabed(model, x)
        return {"x": x, "acc": acc}

    def outputs(self, model, state, inputs, fresh_inputs=False):
        out = model.outputs(state["x"])
        for g, acc in enumerate(state["acc"], start=1):
            out[_interface.attachment_name("fairlead_acceleration", g)] = acc
        return out

    def _places(self):
        places = self.__dict__.get("_output_places")
        if places is None:
            places = self._output_places = self.output_positions(_platform.OUTPUTS)
        return places

    def write_outputs(self, model, state, loads, fresh_inputs, out):
        """outputs() written straight into the output array (output_kernel)."""
        out[self._places()] = model.output_vector(state["x"], state["acc"])
