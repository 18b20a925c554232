"""The start values of the FMUs' inputs: what each input is given at t0 in the default system.

FMI 2.0 gives an input nobody has set its start value. So a host that sets no input before an
FMU's initialisation ends (fmu-manipulation-toolbox's container 1.9.2.2, for one) starts every
FMU from its inputs' start values, and reads from it the outputs that it then passes on. For the
paper's case to start there as in our master, every connected input's start value is the value
that its connected output has at t0 in the default system (the platform's initial fairlead, its
velocity, the shaft axis, the hub velocity and the angular velocity for the cable and the rotor;
the cable's and the rotor's initial loads for the platform), with one exception:

* the fairlead acceleration starts at 0, the fairlead at rest (as its velocity is). It is the
  second derivative of the fairlead input, along which the cable moves its top node within a
  step, and a fairlead held at its start position with a held acceleration would jump back at
  every step. At t0 the connected output, the platform's fairlead acceleration under the initial
  loads, is not 0: a host that does not give the cable that output before the cable's first step
  starts it with the fairlead at rest instead (docs/hosts.md).

An input that no output is connected to in the default system (the platform's cable_force2 to
cable_force4: the single line uses mooring group 1 alone) starts at 0: nothing ever sets it, and
0 is a group without a line, no force.

The values are derived here, never typed in: the default parameters (interface.py), the
connections (ssp.CONNECTIONS) and the FMUs' own code (the slave classes of fmu_src/, in this
process), settled at t0: the outputs passed to the inputs connected to them until nothing
changes, before and after initialisation ends, which gives the values our master settles at t0
(tests/test_hosts.py compares them). Each value is rounded
to the 16 significant digits that a model description holds (pythonfmu writes a start value
with "%.16g"), so that the FMU's own initial input and its model description's start value are
the same number. `python build_fmu.py --ssp-only` writes them to umpcosim/packed/input_starts.py,
from which interface.py declares the inputs (tests/test_ssp.py checks that it is up to date).
"""
from __future__ import annotations

import importlib
import importlib.util
import tempfile
from pathlib import Path

from . import paths, ssp
from .packed import interface

# inputs that start at rest instead of at their connected output's value (see above)
AT_REST = {("Cable", "fairlead_acceleration")}
# an input connected to no output in the default system (the platform's mooring groups 2 and up,
# which the single line leaves free): nothing sets it, so its start value is what it holds, no load
UNCONNECTED = 0.0
MAX_ROUNDS = 10     # exchanges until the settled values repeat (three suffice: platform, loads, platform)


def _slave_class(model: str):
    """The FMU's slave class, from its script in fmu_src/ (run with the kernels of this package)."""
    script = paths.FMU_SRC_DIR / interface.DECLARATIONS[model].script
    spec = importlib.util.spec_from_file_location(f"_umpcosim_start_{model.lower()}", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, model)


def _rounded(value: float) -> float:
    """value as a model description holds it (16 significant digits), without a negative zero."""
    return float(f"{value:.16g}") + 0.0


def settled_outputs() -> dict[tuple[str, str], float]:
    """{(instance, output): value at t0} of every connected output of the default system (default
    parameters), from the slave classes settled at t0."""
    with tempfile.TemporaryDirectory() as resources:
        slaves = {name: _slave_class(model)(instance_name=name, resources=resources)
                  for name, model in ssp.INSTANCES.items()}
        refs = {name: {v.name: vr for vr, v in s.vars.items()} for name, s in slaves.items()}
        wires = ssp.CONNECTIONS

        def read() -> dict[tuple[str, str], float]:
            return {(a, ac): slaves[a].get_real([refs[a][ac]])[0] for a, ac, _b, _bc in wires}

        def settle() -> dict[tuple[str, str], float]:
            values = None
            for _ in range(MAX_ROUNDS):
                now = read()
                if now == values:
                    return now
                values = now
                for a, ac, b, bc in wires:
                    slaves[b].set_real([refs[b][bc]], [values[(a, ac)]])
            raise RuntimeError(f"the system's values at t0 did not settle in {MAX_ROUNDS} exchanges")

        for s in slaves.values():
            s.enter_initialization_mode()
        settle()
        for name, s in slaves.items():
            s.exit_initialization_mode()
            if s._error is not None:
                raise RuntimeError(f"{name} refused its default initialisation: {s._error}")
        return settle()


def input_starts() -> dict[str, dict[str, tuple[float, float, float]]]:
    """{model: {input vector: (x, y, z)}}: the start value of every input of the default system's
    FMUs (each input is a component of a vector; one connected to no output starts at UNCONNECTED)."""
    values = settled_outputs()
    given = {}
    for a, ac, b, bc in ssp.CONNECTIONS:
        model = ssp.INSTANCES[b]
        at_rest = (model, bc.rpartition(".")[0]) in AT_REST
        given[(model, bc)] = 0.0 if at_rest else _rounded(values[(a, ac)])
    starts = {}
    for model in ssp.INSTANCES.values():
        names = [v.name for v in interface.COMPONENTS[model] if v.causality == "input"]
        starts[model] = {base: tuple(given.get((model, f"{base}.{a}"), UNCONNECTED) for a in "xyz")
                         for base in (n.rpartition(".")[0] for n in names[::3])}
    return starts


MODULE = Path("packed") / "input_starts.py"   # in the package


def module_text(starts: dict | None = None) -> str:
    """The source of umpcosim/packed/input_starts.py."""
    starts = input_starts() if starts is None else starts
    lines = ['"""The start values of the FMUs\' inputs, by model and input vector: the value each input has at t0',
             "in the default system (umpcosim/start_values.py says how and why). interface.py declares the",
             "inputs with them.",
             "",
             "Generated by `python build_fmu.py --ssp-only` from the declarations and the FMUs' code; do not edit.",
             '"""',
             "INPUT_STARTS = {"]
    for model, vectors in starts.items():
        lines.append(f"    {model!r}: {{")
        lines += [f"        {base!r}: ({', '.join(repr(c) for c in xyz)})," for base, xyz in vectors.items()]
        lines.append("    },")
    lines += ["}", ""]
    return "\n".join(lines)


def write_module(package: Path) -> Path:
    """Write PACKAGE/physics/input_starts.py; if it changed, the declarations of this process are
    read again with it (interface.COMPONENTS then holds the new start values)."""
    path = Path(package) / MODULE
    text = module_text()
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)
        from .packed import input_starts
        importlib.reload(input_starts)
        importlib.reload(interface)
    return path
