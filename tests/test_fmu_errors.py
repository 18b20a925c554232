"""Bad input reaches the importer as an FMI status with a message naming the variable; the
Python process never crashes. (pythonfmu lets Python return only OK or Discard: a parameter
error is logged at fmi2Error severity at initialisation and every step is then refused.)"""
import math

import numpy as np
import pytest

from umpcosim.packed import interface

from umpcosim.fmu import FMICallException, FmuInstance

pytestmark = pytest.mark.fmu

CASES = [
    ("Platform", {"length": -7.0}, {}, "length"),
    ("Platform", {"displaced_volume": 0.0}, {}, "displaced_volume"),
    ("Platform", {"net_buoyancy": 20000.0}, {}, "net_buoyancy"),           # mass <= 0
    ("Platform", {}, {"cable_force.y": math.nan}, "cable_force.y"),
    ("Cable", {"length": -20.0}, {}, "length"),
    ("Cable", {"mass_per_length": 0.0}, {}, "mass_per_length"),
    ("Cable", {"mass_per_length": -1.2}, {}, "mass_per_length"),
    ("Cable", {"segments": 0}, {}, "segments"),
    ("Cable", {}, {"fairlead.x": math.nan}, "fairlead.x"),
    ("Rotor", {"reference_speed": -0.5}, {}, "reference_speed"),
    ("Rotor", {"force_table": "/no/such/table.csv"}, {}, "force_table"),
    ("Rotor", {}, {"hub_velocity.x": math.inf}, "hub_velocity.x"),
    ("Turbine", {"rotor_diameter": 0.0}, {}, "rotor_diameter"),
    ("Turbine", {"generator_efficiency": 1.5}, {}, "generator_efficiency"),
    ("Turbine", {"coefficient_table": "/no/such/table.csv"}, {}, "coefficient_table"),
    ("Turbine", {}, {"shaft_axis.y": math.nan}, "shaft_axis.y"),
]


@pytest.mark.parametrize("model, params, inputs, name", CASES, ids=[f"{c[0]}-{c[3]}" for c in CASES])
def test_bad_input_gives_fmi_status_naming_the_variable(built, model, params, inputs, name):
    with FmuInstance(built[model], model.lower()) as f:
        f.initialise(params)
        for k, v in inputs.items():
            f.set(k, v)
        with pytest.raises(FMICallException) as err:
            f.fmu.doStep(0.0, 0.05)
        assert err.value.status in (2, 3)           # discard or error, never fatal
        problem = f.problem()
        assert problem is not None and name in problem, f.messages
        if params:
            assert problem.startswith("[error]")
            assert "allowed range" in problem or "mass" in problem or "not found" in problem
        # the instance still answers (no crash, no corruption): a parameter error refuses every
        # later step too; a bad input leaves the state intact, and the declared inputs step again
        assert len(f.real_io(f.outputs).get()) == len(f.outputs)
        if params:
            with pytest.raises(FMICallException) as again:
                f.fmu.doStep(0.0, 0.05)
            assert again.value.status in (2, 3)
        else:
            start = {v.name: v.start for v in interface.COMPONENTS[model]}
            for k in inputs:
                f.set(k, start[k])
            f.fmu.doStep(0.0, 0.05)
            assert np.isfinite(f.real_io(f.outputs).get()).all()


def test_a_refused_step_leaves_the_state_as_it_was(built):
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise({}, inputs={"fairlead.y": -13.0})
        f.fmu.doStep(0.0, 0.05)
        before = f.get_vector("shape[10]")
        f.set("fairlead_velocity.z", math.nan)
        with pytest.raises(FMICallException):
            f.fmu.doStep(0.05, 0.05)
        f.set("fairlead_velocity.z", 0.0)
        assert (f.get_vector("shape[10]") == before).all()
        f.fmu.doStep(0.05, 0.05)                   # and it goes on once the input is good again


# -- files named by parameters: regular files under a limit, errors that name the line, not its text --
def _hostile_tables(tmp_path):
    """(file, what the refusal says) for files no table reader may read whole or quote."""
    import os
    from umpcosim.packed.physics.rotor import MAX_TABLE_BYTES
    secret = tmp_path / "secret.csv"
    secret.write_text("time,thrust,torque\n0,1,2\nroot:x:0:0:SECRET-LINE:/root:/bin/bash\n")
    big = tmp_path / "big.csv"
    with open(big, "wb") as fh:                  # sparse: no disk used, but more than the limit
        fh.truncate(MAX_TABLE_BYTES + 1)
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)                              # opening it for reading would wait for a writer
    return [(str(secret), "row 3 is not three numbers"), (str(big), f"{MAX_TABLE_BYTES + 1} bytes, more than"),
            (str(fifo), "not a regular file"), ("/dev/zero", "not a regular file"), (str(tmp_path), "a folder")]


@pytest.mark.parametrize("reader, name", [("force", "force_table"), ("coefficient", "coefficient_table")])
def test_table_files_must_be_regular_and_small_and_are_never_quoted(tmp_path, reader, name):
    from umpcosim.packed.physics.rotor import RotorError, read_force_table
    from umpcosim.packed.physics.turbine import read_coefficient_table
    read = read_force_table if reader == "force" else read_coefficient_table
    for path, problem in _hostile_tables(tmp_path):
        with pytest.raises(RotorError) as err:
            read(path)
        text = str(err.value)
        assert text.startswith(f"{name} {path}: ") and problem in text and "SECRET" not in text, text


@pytest.mark.parametrize("model, name", [("Rotor", "force_table"), ("Turbine", "coefficient_table")])
def test_an_fmu_given_a_hostile_table_refuses_it_at_initialisation(built, tmp_path, model, name):
    """What a host that sets the parameter sees: an error naming the file and the row, at once
    (not a read of /dev/zero until the memory runs out), and every step refused."""
    for path, problem in _hostile_tables(tmp_path):
        with FmuInstance(built[model], model.lower()) as f:
            f.initialise({name: path})
            with pytest.raises(FMICallException):
                f.fmu.doStep(0.0, 0.05)
            text = f.problem()
            assert text.startswith("[error]") and path in text and problem in text and "SECRET" not in text, f.messages
