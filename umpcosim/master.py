"""The co-simulation master: reads the SSD, runs the FMUs with fmpy, streams the results.

Coupling (fixed macro step h on the integer grid t_k = t0 + k*h):

* Gauss-Seidel (default): the components step in the SSD's element order (cable, rotor,
  platform). The cable and the rotor step from the platform's kinematics at t_k; the platform
  then steps with the forces they give at t_k+1. The platform is the only component with
  inertia in the loop and no direct feedthrough, so this order lets it see the newest loads.
* Jacobi: every component steps from the values exchanged at t_k (what libcosim does).

After every step the values are exchanged in dependency order: the outputs of components
without direct feedthrough (the platform) go to the inputs of the others first, their
outputs are read again, and those go on to the rest. So at each communication point every
input and output is consistent, including at t0 (the cable sees the platform's initial
fairlead before its first step).
"""
from __future__ import annotations

import math
import shutil
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

from . import ssp
from .fmu import FMICallException, FmuInstance

ALGORITHMS = ("gauss-seidel", "jacobi")
# parameters of one component that must equal an output of another before initialisation ends
PARAMETER_LINKS = [(("cable", "top_node_mass"), ("platform", "top_node_mass"))]


class SimulationError(RuntimeError):
    """A run that cannot go on; the message names the instance, the time and the FMU's words."""


def load_system(path: str | Path, fmu_dir: str | Path | None = None, workdir: str | None = None) -> ssp.System:
    """Read an .ssd, a folder holding one, or an .ssp archive (extracted into workdir)."""
    path = Path(path)
    if path.suffix == ".ssp":
        if workdir is None:
            raise ValueError("an .ssp archive needs a working folder to extract into")
        with zipfile.ZipFile(path) as z:
            z.extractall(workdir)
        path = Path(workdir)
    system = ssp.read_ssd(path)
    system.fmu_dir = Path(fmu_dir) if fmu_dir else None
    return system


def _fmu_path(system: ssp.System, comp: ssp.Component) -> Path:
    p = system.path.parent / comp.source
    if p.exists():
        return p
    if getattr(system, "fmu_dir", None) is not None:
        alt = system.fmu_dir / Path(comp.source).name
        if alt.exists():
            return alt
    raise SimulationError(f"{system.path}: component {comp.name!r}: FMU {comp.source!r} not found")


class Simulation:
    """One run of a system: `Simulation(system, parameters).run(...)`.

    parameters: {instance: {variable: value}} applied over the SSD's bindings; names are
    checked against the FMUs' model descriptions.
    """

    def __init__(self, system: ssp.System, parameters: dict[str, dict] | None = None):
        self.system = system
        self.units: dict[str, FmuInstance] = {}
        self.timings: dict[str, float] = {}  # wall time (s) spent inside each FMU's calls during the last run
        self.loop_time = 0.0                 # wall time (s) of the last run's step loop
        for name, comp in system.components.items():
            self.units[name] = FmuInstance(_fmu_path(system, comp), name)
        self.parameters = {name: dict(comp.parameters) for name, comp in system.components.items()}
        self.user_set: set[tuple[str, str]] = set()
        for inst, values in (parameters or {}).items():
            if inst not in self.units:
                raise SimulationError(f"unknown instance {inst!r}; instances are {', '.join(self.units)}")
            for var, value in values.items():
                self._check_parameter(inst, var)
                self.parameters[inst][var] = value
                self.user_set.add((inst, var))
        for inst, values in self.parameters.items():
            for var in values:
                self._check_parameter(inst, var)
        for c in system.connections:
            for inst, var in (c.start, c.end):
                if var not in self.units[inst].variables:
                    raise SimulationError(f"{system.path}: connection names {inst}.{var}, which {inst}'s FMU does not have")

    def _check_parameter(self, inst, var):
        v = self.units[inst].variables.get(var)
        if v is None or v.causality != "parameter":
            valid = sorted(n for n, x in self.units[inst].variables.items() if x.causality == "parameter")
            raise SimulationError(f"{inst} has no parameter {var!r}; its parameters are: {', '.join(valid)}")

    def _free(self):
        for unit in self.units.values():
            unit.free()

    def _fail(self, unit: FmuInstance, t: float, e: Exception):
        detail = unit.problem_text() or str(e)
        raise SimulationError(f"{unit.name} at t = {t:g} s: {detail}") from None

    # -- the run -------------------------------------------------------------------------------
    def run(self, stop_time: float | None = None, step_size: float | None = None,
            algorithm: str = "gauss-seidel", results_csv: str | Path | None = None,
            output_interval: float | None = None, progress: bool | None = None,
            keep: list[str] | None = None) -> dict:
        """Run and return {'time': array, 'columns': names, 'data': kept columns, 'last': last row}.

        Every output of every FMU goes to results_csv as it is computed (flushed at least once
        a second, so a crash keeps what was done). `keep` names the columns held in memory for
        the whole run (default: the platform pose and the top tension); the last row is kept whole.
        """
        if algorithm not in ALGORITHMS:
            raise SimulationError(f"algorithm {algorithm!r} is not one of {', '.join(ALGORITHMS)}")
        t0 = self.system.start_time
        stop = self.system.stop_time if stop_time is None else float(stop_time)
        h = step_size or self.system.step_size or ssp.STEP_SIZE
        if not (h > 0 and math.isfinite(h)):
            raise SimulationError(f"step size {h!r} must be positive")
        n_steps = int(round((stop - t0) / h))
        if n_steps < 1 or not math.isclose(t0 + n_steps * h, stop, rel_tol=0, abs_tol=1e-9 * max(1.0, abs(stop))):
            raise SimulationError(f"stop time {stop:g} s is not a whole number of steps of {h:g} s after {t0:g} s")
        every = 1 if output_interval is None else max(1, int(round(output_interval / h)))
        columns = [f"{u.name}.{o}" for u in self.units.values() for o in u.outputs]
        keep = keep or [c for c in columns if c.split(".", 1)[0] == "platform"
                        and c.split(".", 1)[1] in ("x", "y", "z", "roll", "yaw", "pitch")] + \
            [c for c in columns if c == "cable.top_tension"]
        keep_idx = [columns.index(c) for c in keep]
        n_rows = n_steps // every + 1
        kept = np.full((n_rows, len(keep)), np.nan)
        times = t0 + np.arange(n_rows) * every * h

        tmp = Path(tempfile.mkdtemp(prefix="umpcosim_"))
        out = None
        row_count = 0
        t = t0
        try:
            for u in self.units.values():
                u.instantiate(tmp)
            order = list(self.units.values())
            # inputs and coupling outputs per unit
            incoming = {u.name: [c for c in self.system.connections if c.end[0] == u.name] for u in order}
            coupling_out = {u.name: sorted({c.start[1] for c in self.system.connections if c.start[0] == u.name},
                                           key=u.outputs.index) for u in order}
            in_io = {u.name: u.real_io([c.end[1] for c in incoming[u.name]]) for u in order}
            cpl_io = {u.name: u.real_io(coupling_out[u.name]) for u in order}
            rec_io = {u.name: u.real_io(u.outputs) for u in order}
            values: dict[tuple[str, str], float] = {}
            src = {u.name: [(c.start, c.factor, c.offset) for c in incoming[u.name]] for u in order}

            clock = time.perf_counter
            spent = self.timings = {u.name: 0.0 for u in order}

            def read_coupling(u):
                c = clock()
                for name, x in zip(cpl_io[u.name].names, cpl_io[u.name].get()):
                    values[(u.name, name)] = x
                spent[u.name] += clock() - c

            def set_inputs(u):
                if src[u.name]:
                    c = clock()
                    in_io[u.name].set([values[s] * f + o for s, f, o in src[u.name]])
                    spent[u.name] += clock() - c

            exchange_order = [u for u in order if not u.feedthrough] + [u for u in order if u.feedthrough]

            def exchange():
                # state-only outputs first, then feedthrough units (inputs set, outputs re-read), then the rest
                for u in exchange_order:
                    if u.feedthrough:
                        set_inputs(u)
                        read_coupling(u)
                for u in order:
                    if not u.feedthrough:
                        set_inputs(u)

            for u in order:
                u.fmu.setupExperiment(startTime=t0, stopTime=stop)
                for var, value in self.parameters[u.name].items():
                    u.set(var, value)
            for u in order:
                u.fmu.enterInitializationMode()
            for (si, sv), (di, dv) in PARAMETER_LINKS:
                if si in self.units and di in self.units and (di, dv) not in self.user_set:
                    value = self.units[si].get(sv)
                    self.units[di].set(dv, value)
                    self.parameters[di][dv] = value
            for u in exchange_order:
                if not u.feedthrough:
                    read_coupling(u)
            exchange()
            for u in order:
                try:
                    u.fmu.exitInitializationMode()
                except FMICallException as e:
                    self._fail(u, t0, e)
            for u in order:  # an FMU that refused its parameters logs it at initialisation
                if any(m.startswith(("[error]", "[fatal]")) for m in u.messages):
                    raise SimulationError(f"{u.name} at t = {t0:g} s: {u.problem_text()}")
            for u in exchange_order:
                if not u.feedthrough:
                    read_coupling(u)
            exchange()

            if results_csv is not None:
                out = open(results_csv, "w", buffering=1 << 20)
                out.write(",".join(["time"] + columns) + "\n")
            fmt = ",".join(["%.12g"] * (len(columns) + 1)) + "\n"
            row = np.empty(len(columns))

            def record(k_row, t_row):
                nonlocal row_count
                i = 0
                for u in order:
                    c = clock()
                    vals = rec_io[u.name].get()
                    spent[u.name] += clock() - c
                    row[i:i + len(vals)] = vals
                    i += len(vals)
                kept[k_row] = row[keep_idx]
                if out is not None:
                    out.write(fmt % (t_row, *row))
                row_count = k_row + 1

            record(0, t0)
            loop_start = last_flush = time.perf_counter()
            bar = _progress(n_steps, progress)
            gauss_seidel = algorithm == "gauss-seidel"
            for k in range(n_steps):
                t = t0 + k * h
                for u in order:
                    if gauss_seidel:
                        set_inputs(u)
                    c = clock()
                    try:
                        u.fmu.doStep(t, h)
                    except FMICallException as e:
                        self._fail(u, t, e)
                    spent[u.name] += clock() - c
                    if gauss_seidel:
                        read_coupling(u)
                if not gauss_seidel:
                    for u in order:
                        read_coupling(u)
                exchange()
                if (k + 1) % every == 0:
                    record((k + 1) // every, t0 + (k + 1) * h)
                    now = time.perf_counter()
                    if out is not None and now - last_flush > 1.0:
                        out.flush()
                        last_flush = now
                if bar is not None:
                    bar.update(1)
            t = stop
            self.loop_time = time.perf_counter() - loop_start
            if bar is not None:
                bar.close()
            return {"time": times[:row_count], "columns": keep, "data": kept[:row_count],
                    "last": dict(zip(columns, row.tolist())), "all_columns": columns}
        finally:
            if out is not None:
                out.close()
            self._free()
            shutil.rmtree(tmp, ignore_errors=True)


def _progress(total: int, enabled: bool | None):
    """A tqdm bar on a terminal, shown only for runs that take more than a second."""
    if enabled is False or (enabled is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="step", delay=1.0, leave=False)
