"""CPU time of the three slaves' Python side, without FMI: the master's Gauss-Seidel calls
(setReal of the inputs, doStep, getReal of the coupling outputs, and for every recorded row
setReal of the feedthrough units' inputs and getReal of every output) replayed on the slave
classes of fmu_src/ directly, as pythonfmu's bridge would make them. (The master skips the
setReal before a step of inputs unchanged since the row; this replay makes it, so that it is
the same sequence of calls for any version of the slaves.)

    python benchmarks/bench_slaves.py [--stop-time 600] [--repeat 3]

What a run costs in an FMU beyond this is the bridge (ctypes, pythonfmu's C++ wrapper, its
Python calls: python benchmarks/bench_floor.py measures that with slaves that do nothing).
Printed: CPU time per FMU and per step, best of the repeats.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
import tempfile
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from umpcosim import ssp  # noqa: E402
from umpcosim.runner import SSP_DIR, case_parameters, distribute  # noqa: E402
from umpcosim.ump import WIRING  # noqa: E402



def slave_class(model: str):
    from umpcosim.packed.interface import DECLARATIONS
    spec = importlib.util.spec_from_file_location(f"_bench_{model}", ROOT / "fmu_src" / DECLARATIONS[model].script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, model)


class Unit:
    """One slave and the value references the master uses with it."""

    def __init__(self, name: str, model: str, resources: str):
        self.name = name
        self.slave = slave_class(model)(instance_name=name, resources=resources)
        self.vr = {v.name: vr for vr, v in self.slave.vars.items()}
        self.outputs = [v.name for v in self.slave.variables if v.causality == "output" and v.type == "Real"]
        self.feedthrough = False
        self.cpu = 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stop-time", type=float, default=600.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    system = ssp.read_ssd(SSP_DIR)
    params = distribute(system, case_parameters("paper_n1000_u0514"), "paper_n1000_u0514")
    from umpcosim.packed import interface
    best = None
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            result = run(system, params, interface, tmp, args.stop_time)
            if best is None or sum(result.values()) < sum(best.values()):
                best = result
    n = round(args.stop_time / 0.05)
    print(f"{args.stop_time:g} s at 0.05 s, {n} steps: the slaves' Python side (CPU, best of {args.repeat})")
    for name, t in best.items():
        print(f"  {name:<10} {t:6.2f} s  ({1e6 * t / n:5.1f} us per step)")
    print(f"  total      {sum(best.values()):6.2f} s  ({1e6 * sum(best.values()) / n:5.1f} us per step)")


def run(system, params, interface, tmp, stop):
    models = {name: Path(c.source).stem for name, c in system.components.items()}
    units = {name: Unit(name, model, tmp) for name, model in models.items()}
    order = list(units.values())
    position = {u.name: i for i, u in enumerate(order)}
    for u in order:
        deps = interface.DEPENDENCIES[models[u.name]]
        u.feedthrough = any(deps.values())
    nxt, mean = WIRING.mean_for_next
    links = {u.name: [] for u in order}
    for c in system.connections:
        (src, var), (dst, dvar) = c.start, c.end
        base, _, axis = var.rpartition(".")
        if base.endswith(nxt) and position[src] < position[dst]:
            var = f"{base[:-len(nxt)]}{mean}.{axis}"
        links[dst].append((units[src], var, dvar))
    coupling = {u.name: set() for u in order}
    for dst in links.values():
        for s, v, _d in dst:
            coupling[s.name].add(s.vr[v])
    for u in order:
        u.in_vrs = [u.vr[d] for _s, _v, d in links[u.name]]
        # after a step the master reads the coupling outputs of a unit with feedthrough (its
        # row comes after the others have stepped) and every output of one without
        u.cpl_vrs = sorted(coupling[u.name]) if u.feedthrough else [u.vr[o] for o in u.outputs]
        u.src = [(s, s.vr[v]) for s, v, _d in links[u.name]]
        u.all_vrs = [u.vr[o] for o in u.outputs]
        for name, value in params.get(u.name, {}).items():
            _set(u, name, value)
        u.slave.enter_initialization_mode()

    def inputs(u):
        return [s.slave.get_real([vr])[0] for s, vr in u.src]

    for u in sorted(order, key=lambda u: u.feedthrough):
        u.slave.set_real(u.in_vrs, inputs(u))
    for u in order:
        u.slave.exit_initialization_mode()
    values = {}
    h = 0.05
    for k in range(round(stop / h)):
        t = k * h
        for u in order:
            vals = [values.get((s.name, vr), 0.0) for s, vr in u.src] if k else inputs(u)
            c = time.process_time()
            u.slave.set_real(u.in_vrs, vals)
            u.slave.do_step(t, h)
            out = u.slave.get_real(u.cpl_vrs)
            u.cpu += time.process_time() - c
            values.update(zip([(u.name, vr) for vr in u.cpl_vrs], out))
        for u in order:
            if u.feedthrough:
                vals = [values[(s.name, vr)] for s, vr in u.src]
                c = time.process_time()
                u.slave.set_real(u.in_vrs, vals)
                u.slave.get_real(u.all_vrs)
                u.cpu += time.process_time() - c
    return {u.name: u.cpu for u in order}


def _set(u: Unit, name: str, value):
    v = u.slave.vars[u.vr[name]]
    if isinstance(value, bool):
        u.slave.set_boolean([u.vr[name]], [value])
    elif isinstance(value, int) and type(v).__name__ == "Integer":
        u.slave.set_integer([u.vr[name]], [value])
    elif isinstance(value, str):
        u.slave.set_string([u.vr[name]], [value])
    else:
        u.slave.set_real([u.vr[name]], [float(value)])


if __name__ == "__main__":
    main()
