"""The floor of the co-simulation's step loop, and how far above it the real case runs.

    python benchmarks/bench_floor.py [--stop-time 600] [--repeat 2]

The floor: three pythonfmu FMUs built from our own declarations (umpcosim/packed/interface.py:
the same variables, names, causalities and model structure as Platform, Cable and Rotor), whose
slaves do nothing (doStep returns at once, getReal and setReal read and write a list), run by
the same master (umpcosim.master.Simulation, the same SSD and connections, Gauss-Seidel at
0.05 s) and the same recording (every output of every FMU to results.csv at every step). What
is left is the price of the exchange itself: fmpy and ctypes, pythonfmu's C++/Python bridge,
the master's routing and the CSV. Both run in this one process, alternately, `--repeat` times
each; the step loops (set-up excluded) and their ratio are printed, best of the repeats (the
machine is shared: the best is the least disturbed), in wall time and in this process's CPU
time (less disturbed by other work on the machine).
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import textwrap
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from umpcosim import build, master  # noqa: E402
from umpcosim.packed import interface  # noqa: E402
from umpcosim.runner import SSP_DIR, ensure_built  # noqa: E402

NOOP = '''
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String

VARIABLES = {variables!r}
_TYPES = {{"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}}
_CAST = {{"Real": float, "Integer": int, "Boolean": bool, "String": str}}


class {model}(Fmi2Slave):
    """No physics: the variables of {model}.fmu, stored in a list by value reference."""
    author = "umpcosim benchmark"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.store = []
        for i, (name, causality, kind, start) in enumerate(VARIABLES):
            self.store.append(_CAST[kind](start))
            variability = (Fmi2Variability.fixed if causality == "parameter"
                           else Fmi2Variability.continuous if kind == "Real" else Fmi2Variability.discrete)
            self.register_variable(_TYPES[kind](
                name, causality=getattr(Fmi2Causality, causality), variability=variability,
                getter=lambda i=i: self.store[i], setter=lambda v, i=i: self.store.__setitem__(i, v)), nested=False)

    def get_real(self, vrs):
        store = self.store
        return [store[vr] for vr in vrs]

    def set_real(self, vrs, values):
        store = self.store
        for vr, value in zip(vrs, values):
            store[vr] = value

    def do_step(self, current_time, step_size):
        return True
'''


def build_noop(model: str, dest: Path) -> Path:
    """A no-op FMU named like ours (model.fmu, same model identifier), with our model description."""
    from pythonfmu import FmuBuilder
    variables = [(v.name, v.causality, v.type, v.start) for v in interface.COMPONENTS[model]]
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / f"{model}.py"
        script.write_text(textwrap.dedent(NOOP.format(variables=variables, model=model)))
        fmu = Path(FmuBuilder.build_FMU(script, dest=tmp))
        sys.modules.pop(model, None)
        target = dest / f"{model}.fmu"
        with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = build.complete_model_description(data, model)
                zout.writestr(item, data)
    return target


def step_loop(system, stop: float, csv: Path) -> tuple[float, float]:
    """(wall time, CPU time) of the step loop of one run."""
    sim = master.Simulation(system, {})
    sim.run(stop_time=stop, results_csv=csv, progress=False)
    return sim.loop_time, sim.loop_cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stop-time", type=float, default=600.0)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    real = master.load_system(SSP_DIR, fmu_dir=ensure_built())
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        floor_dir = tmp / "floor"
        floor_dir.mkdir()
        for model in interface.COMPONENTS:
            build_noop(model, floor_dir)
        floor = master.load_system(SSP_DIR, fmu_dir=floor_dir)
        step_loop(real, 1.0, tmp / "warm.csv")          # numba's cache and the imports, once
        step_loop(floor, 1.0, tmp / "warm.csv")
        loops = {"real": [], "floor": []}
        for _ in range(args.repeat):
            loops["real"].append(step_loop(real, args.stop_time, tmp / "real.csv"))
            loops["floor"].append(step_loop(floor, args.stop_time, tmp / "floor.csv"))
        shutil.rmtree(floor_dir, ignore_errors=True)
    n = round(args.stop_time / (real.step_size or 0.05))
    print(f"{args.stop_time:g} s at 0.05 s, {n} steps, Gauss-Seidel, every output recorded at every step")
    for i, what in enumerate(("wall", "CPU")):
        r, f = min(x[i] for x in loops["real"]), min(x[i] for x in loops["floor"])
        print(f"  {what} time of the step loop")
        print(f"    real case   {r:6.2f} s  ({1e6 * r / n:5.1f} us per step; runs {', '.join(f'{x[i]:.2f}' for x in loops['real'])})")
        print(f"    floor       {f:6.2f} s  ({1e6 * f / n:5.1f} us per step; runs {', '.join(f'{x[i]:.2f}' for x in loops['floor'])})")
        print(f"    ratio       {r / f:6.2f}")


if __name__ == "__main__":
    main()
