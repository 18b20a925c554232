"""The co-simulation master: reads the SSD, runs the FMUs with fmpy, streams the results.

It knows nothing of the moored platform: what this package's system asks beyond its SSD (a
parameter copied from another unit's output, which connections take a step mean instead of a
prediction, the columns kept in memory) comes in a `Wiring` (umpcosim.ump.WIRING by default);
the time grid and the recording are umpcosim.recording's.

Coupling (fixed macro step h on the integer grid t_k = t0 + k*h):

* Gauss-Seidel (default): the components step in the SSD's element order (cable, rotor,
  platform). The cable and the rotor step from the platform's kinematics at t_k; the platform
  then steps with the forces they give at t_k+1. The platform is the only component with
  inertia in the loop and no direct feedthrough, so this order lets it see the newest loads.
* Jacobi: every component steps from the values of t_k; then all outputs are read and all
  inputs set (the fixed-step algorithm of libcosim).

At t0, and in Gauss-Seidel before every recorded row, the values are settled in dependency
order: outputs of components without direct feedthrough (the platform) go to the others first,
whose outputs are read again and passed on. So the initial inputs are consistent (the cable sees
the platform's initial fairlead before its first step) and every recorded row is a consistent
snapshot. Jacobi needs no settling between steps: its exchange has already given every unit the
outputs of t_k+1, and units with feedthrough recompute theirs from those inputs when read;
settling would hand the platform re-evaluated loads, which is not libcosim's algorithm and would
make the trajectory depend on the output interval.
"""
from __future__ import annotations

import os
import sys
import time
import zipfile
from time import perf_counter
from pathlib import Path

import numpy as np

from . import interrupt, ssp
from .errors import Interrupted, OutputError, SimulationError, StepFailure
from .fmu import FMICallException, FmuInstance, do_step
from .packed import datafile
from .recording import MAX_KEPT, WINDOW, Recorder, TimeGrid
from .wiring import Wiring

ALGORITHMS = ("gauss-seidel", "jacobi")


__all__ = ["ALGORITHMS", "Wiring", "Simulation", "SimulationError", "StepFailure", "OutputError", "Interrupted", "MAX_KEPT",
           "WINDOW", "load_system", "save_checkpoint", "load_checkpoint"]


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


def time_grid(system: ssp.System, stop_time: float | None = None, step_size: float | None = None,
              output_interval: float | None = None,
              names: tuple[str, str, str] = ("stop time", "step", "output interval")) -> TimeGrid:
    """The grid of a run of `system` from the options, the SSD's DefaultExperiment filling what
    is not given (GridError, naming the option by `names`, if wrong)."""
    return TimeGrid.make(system.start_time, system.stop_time if stop_time is None else stop_time,
                         step_size if step_size is not None else system.step_size or ssp.STEP_SIZE,
                         output_interval, names)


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

    def __init__(self, system: ssp.System, parameters: dict[str, dict] | None = None, wiring: Wiring | None = None):
        if wiring is None:           # this package's system; Wiring() for another SSD
            from .ump import wiring as ump_wiring
            wiring = ump_wiring(system)
        self.wiring = wiring
        self.system = system
        self.units: dict[str, FmuInstance] = {}
        self.timings: dict[str, float] = {}  # wall time (s) spent inside each FMU's calls during the last run
        self.loop_time = 0.0                 # wall time (s) of the last run's step loop
        self.loop_cpu = 0.0                  # CPU time (s) of this process in the last run's step loop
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

    def fmu_warnings(self) -> list[dict]:
        """What the FMUs logged at warning status in the last run, one entry per instance and
        kind of warning (umpcosim.fmu.warning_kind: its text with the numbers left out):
        {"instance", "message" (the first of its kind, without the instance's name), "count",
        "first_time_s" (the end of the macro step it was logged in; the start time for warnings
        of instantiation and initialisation)}, in the order of first_time_s, then instance."""
        found = [{"instance": u.name, **w} for u in self.units.values() for w in u.warnings.values()]
        return sorted(found, key=lambda w: (w["first_time_s"] is None, w["first_time_s"] or 0.0))

    def _check_parameter(self, inst, var):
        v = self.units[inst].variables.get(var)
        if v is None or v.causality != "parameter":
            valid = sorted(n for n, x in self.units[inst].variables.items() if x.causality == "parameter")
            raise SimulationError(f"{inst} has no parameter {var!r}; its parameters are: {', '.join(valid)}")

    def _free(self):
        for unit in self.units.values():
            unit.free()

    def _fail(self, unit: FmuInstance, t: float, e: Exception, during_step: bool = True):
        detail = unit.problem_text() or str(e)
        raise (StepFailure if during_step else SimulationError)(f"{unit.name} at t = {t:g} s: {detail}") from None

    # -- the run -------------------------------------------------------------------------------
    def time_grid(self, stop_time: float | None = None, step_size: float | None = None,
                  output_interval: float | None = None) -> TimeGrid:
        """The run's grid from the options and the SSD's DefaultExperiment (GridError if wrong)."""
        return time_grid(self.system, stop_time, step_size, output_interval)

    def run(self, stop_time: float | None = None, step_size: float | None = None,
            algorithm: str = "gauss-seidel", results_csv: str | Path | None = None,
            output_interval: float | None = None, progress: bool | None = None,
            keep: list[str] | None = None, checkpoint: str | Path | None = None,
            checkpoint_every: float | None = None, resume: str | Path | None = None) -> dict:
        """Run and return the recorder's result (umpcosim.recording.Recorder.result): 'time',
        'columns' and 'data' of the kept columns, 'window_time' and 'window_data' (the last
        WINDOW s at full resolution), 'last' (the last row, every column).

        Rows are recorded every output_interval (a whole number of steps; default every step)
        and always at the stop time. Every output of every FMU goes to results_csv as it is
        computed (whole rows, at least once a second, so a crash keeps what was done). `keep`
        names the columns held in memory (default: the platform pose and the top tension).

        With checkpoint and checkpoint_every (s of simulated time, a whole number of output
        intervals), the serialised state of every FMU, the master's coupling values, its
        position and the length of results_csv are saved (atomically) at that interval; `resume`
        (a checkpoint file of the same run) continues from it, and the run ends exactly as an
        uninterrupted one would.

        A run that cannot finish raises StepFailure (an FMU refused a step), OutputError
        (results_csv could not be written) or Interrupted (SIGINT, SIGTERM, SIGHUP: between two steps), each
        carrying what was recorded until then in `.result`; a run refused before its first step
        raises SimulationError. What the FMUs warned about is counted meanwhile (fmu_warnings).
        """
        if algorithm not in ALGORITHMS:
            raise SimulationError(f"algorithm {algorithm!r} is not one of {', '.join(ALGORITHMS)}")
        grid = self.time_grid(stop_time, step_size, output_interval)
        columns = [f"{u.name}.{o}" for u in self.units.values() for o in self._recorded(u)]
        rec = Recorder(grid, columns, keep or list(self.wiring.keep) or columns, results_csv, self.wiring.monitor)
        settings = {"t0": grid.t0, "stop": grid.stop, "h": grid.h, "every": grid.every, "algorithm": algorithm,
                    "columns": columns, "keep": rec.keep, "parameters": self.parameters}
        saver = Checkpointer(grid, checkpoint, checkpoint_every, settings)
        self.algorithm = algorithm
        self.clock = [grid.t0]      # the time the FMUs' warnings are counted at (FmuInstance.warnings)
        for u in self.units.values():
            u.clock = self.clock
            u.warnings.clear()
        row = np.empty(len(columns))
        bar = None
        with interrupt.deferred():
            try:
                with rec.session(grid.t0):
                    self._connect()
                    self._initialise(grid.t0, grid.stop)
                    k_start = 0
                    if resume is not None:
                        saved = saver.load(resume)
                        self._restore(saved, resume)
                        try:
                            rec.restore(saved)
                        except ValueError as e:
                            raise SimulationError(f"{resume}: malformed checkpoint: {e}") from None
                        k_start = saved["k"]
                        saver.saved_at = self.clock[0] = grid.time(k_start)
                    rec.open(saved["csv_bytes"] if resume is not None else None)
                    if resume is None:
                        rec.add(grid.t0, self._read_all(row))
                    loop_start, cpu_start = time.perf_counter(), time.process_time()
                    bar = _progress(grid.n_steps - k_start, progress)
                    self._loop(grid, k_start, rec, saver, row, bar)
                    self.loop_time = time.perf_counter() - loop_start
                    self.loop_cpu = time.process_time() - cpu_start
                return rec.result()
            finally:
                if bar is not None:
                    bar.close()
                self._free()

    def _loop(self, grid: TimeGrid, k_start: int, rec: Recorder, saver: "Checkpointer", row: np.ndarray, bar):
        """Steps k_start .. n_steps - 1 of the grid: a checkpoint where one is due, the step, and
        on the rows of the grid the recorded row."""
        gauss_seidel = self.algorithm == "gauss-seidel"
        step = self._step_gauss_seidel if gauss_seidel else self._step_jacobi
        clock = self.clock
        for k in range(k_start, grid.n_steps):
            if interrupt.requested():
                raise interrupt.stopped(grid.time(k))
            if saver.due(k) and k > k_start:
                rec.flush()
                saver.save(k, {**rec.state(), **self._snapshot()}, grid.time(k))
            clock[0] = grid.time(k + 1)       # a warning logged in this step is of its end
            is_row = grid.is_row(k + 1)
            step(grid.time(k), grid.h, is_row)
            if is_row:
                if gauss_seidel:
                    self._refresh_feedthrough()
                rec.add(grid.time(k + 1), self._read_all(row))
            if bar is not None:
                bar.update(1)

    # -- checkpoints ---------------------------------------------------------------------------
    def _snapshot(self) -> dict:
        """Serialised FMU states and the coupling values, enough to continue the run exactly."""
        states = {}
        for u in self.order:
            state = u.fmu.getFMUstate()
            states[u.name] = bytes(u.fmu.serializeFMUstate(state))
            u.fmu.freeFMUstate(state)
        return {"fmu_states": states, "values": dict(self.values)}

    def _restore(self, saved: dict, source):
        """Give every FMU its saved state; an FMU that refuses it (another build, a foreign or
        altered state: it logs why at error severity) stops the run with its words."""
        for u in self.order:
            if u.name not in saved["fmu_states"]:
                raise SimulationError(f"{source}: the checkpoint holds no state of {u.name}")
            seen = len(u.messages)
            try:
                state = u.fmu.deSerializeFMUstate(saved["fmu_states"][u.name])
                try:
                    u.fmu.setFMUstate(state)
                finally:
                    u.fmu.freeFMUstate(state)
            except FMICallException as e:
                raise SimulationError(f"{source}: {u.name}: {u.problem_text() or e}") from None
            if any(m.startswith(("[error]", "[fatal]")) for m in u.messages[min(seen, len(u.messages)):]):
                raise SimulationError(f"{source}: {u.name}: {u.problem_text()}")
        self._vec[:] = 0.0
        for key, value in saved["values"].items():
            if key not in self._key_index:
                raise SimulationError(f"{source}: the checkpoint holds a coupling value {key[0]}.{key[1]}, "
                                      "which this system does not have")
            self._vec[self._key_index[key]] = value
        self._forget_sent()

    # -- pieces of a run -----------------------------------------------------------------------
    def _connect(self):
        """Instantiate every FMU and prepare the value routing of the SSD's connections."""
        self.order = list(self.units.values())
        conns = self.system.connections
        self.timings = {u.name: 0.0 for u in self.order}
        self._src, self._in_io, self._cpl_io, self._rec_io, self._steppers = {}, {}, {}, {}, {}
        position = {u.name: i for i, u in enumerate(self.order)}
        for u in self.order:
            try:
                u.instantiate()
            except OSError as e:      # unpacking the FMU (a full or read-only temporary folder)
                raise OutputError(f"cannot unpack {u.path.name} into the temporary folder "
                                  f"({e.strerror or e}); set TMPDIR to a folder with space") from None
            incoming = [self._route(c, position) for c in conns if c.end[0] == u.name]
            self._src[u.name] = [(c.start, c.factor, c.offset) for c in incoming]
            self._in_io[u.name] = u.real_io([c.end[1] for c in incoming])
            coupling = sorted({self._route(c, position).start[1] for c in conns if c.start[0] == u.name},
                              key=u.outputs.index)
            self._cpl_io[u.name] = u.real_io(coupling)
            self._rec_io[u.name] = u.real_io(self._recorded(u))
            self._steppers[u.name] = do_step(u)
        # the coupling values as one vector: each unit's coupling outputs a slice of it, each
        # unit's inputs gathered from it (with the connections' factors and offsets) by index
        self._keys = [(u.name, n) for u in self.order for n in self._cpl_io[u.name].names]
        self._key_index = {k: i for i, k in enumerate(self._keys)}
        self._vec = np.zeros(len(self._keys))
        self._cpl_slice, self._src_idx, self._cpl_in_all = {}, {}, {}
        start = 0
        for u in self.order:
            n = self._cpl_io[u.name].n
            self._cpl_slice[u.name] = slice(start, start + n)
            start += n
            src = self._src[u.name]
            factor, offset = np.array([f for _k, f, _o in src]), np.array([o for _k, _f, o in src])
            self._src_idx[u.name] = (np.array([self._key_index[k] for k, _f, _o in src], dtype=np.intp),
                                     factor, offset, bool(np.all(factor == 1.0) and np.all(offset == 0.0)))
            # a unit without direct feedthrough has its coupling outputs among all its outputs,
            # which do not change until it steps again: where a row is recorded after its step,
            # one getReal of all of them serves both (_read_coupling with whole=True)
            recorded = self._rec_io[u.name].names
            self._cpl_in_all[u.name] = np.array([recorded.index(n) for n in self._cpl_io[u.name].names],
                                                dtype=np.intp)
        # which units' coupling values each unit's inputs come from, and when they last changed
        # and were last sent (a counter of coupling reads): inputs unchanged since they were
        # set are not set again (an FMU keeps its inputs until they are set)
        self._sources = {u.name: sorted({k[0] for k, _f, _o in self._src[u.name]}) for u in self.order}
        self._tick = 0
        self._changed = {u.name: 0 for u in self.order}
        self._forget_sent()

    def _recorded(self, u: FmuInstance) -> list[str]:
        """u's outputs that go into the rows (all but Wiring.unrecorded's)."""
        skip = self.wiring.unrecorded
        return [o for o in u.outputs if f"{u.name}.{o}" not in skip] if skip else list(u.outputs)

    def _forget_sent(self):
        """Every unit's inputs to be set again before it steps, and its outputs read again."""
        self._sent = {u.name: -1 for u in self.order}
        self._whole = {u.name: False for u in self.order}   # all outputs read since its last step

    def _route(self, c: ssp.Connection, position: dict) -> ssp.Connection:
        """The connection as this run's algorithm uses it (Wiring.mean_for_next)."""
        (src, name), (dst, _) = c.start, c.end
        if self.wiring.mean_for_next is None:
            return c
        nxt, mean = self.wiring.mean_for_next
        base, _, axis = name.rpartition(".")
        if (self.algorithm == "gauss-seidel" and base.endswith(nxt) and position[src] < position[dst]):
            alt = f"{base[:-len(nxt)]}{mean}.{axis}"
            if alt in self.units[src].variables:
                return ssp.Connection((src, alt), c.end, c.factor, c.offset)
        return c

    @property
    def values(self) -> dict[tuple[str, str], float]:
        """The coupling values {(instance, output): value} as the master holds them now."""
        return dict(zip(self._keys, self._vec.tolist()))

    def _read_coupling(self, u: FmuInstance, whole: bool = False):
        """u's coupling outputs into the coupling vector; with whole (a unit without direct
        feedthrough, after its step) from one read of all its outputs, kept for the row."""
        c = perf_counter()
        name = u.name
        if whole:
            self._vec[self._cpl_slice[name]] = self._rec_io[name].get()[self._cpl_in_all[name]]
        else:
            self._vec[self._cpl_slice[name]] = self._cpl_io[name].get()
        self._whole[name] = whole
        self._tick += 1
        self._changed[name] = self._tick
        self.timings[name] += perf_counter() - c

    def _set_inputs(self, u: FmuInstance):
        name = u.name
        sent, changed = self._sent[name], self._changed
        for source in self._sources[name]:
            if changed[source] > sent:
                break
        else:
            return                    # the FMU holds these values already
        idx, factor, offset, identity = self._src_idx[name]
        if len(idx):
            c = perf_counter()
            io = self._in_io[name]
            if identity:
                np.take(self._vec, idx, out=io.np)
                io.send()
            else:
                io.set(self._vec[idx] * factor + offset)
            self.timings[name] += perf_counter() - c
        self._sent[name] = self._tick

    def _do_step(self, u: FmuInstance, t: float, h: float):
        c = perf_counter()
        try:
            self._steppers[u.name](t, h)
        except FMICallException as e:
            self._fail(u, t, e)
        self._whole[u.name] = False
        self.timings[u.name] += perf_counter() - c

    def _read_all(self, row: np.ndarray) -> np.ndarray:
        i = 0
        for u in self.order:
            io = self._rec_io[u.name]
            if self._whole[u.name]:
                vals = io.np              # read after its step, unchanged since
            else:
                c = perf_counter()
                vals = io.get()
                self.timings[u.name] += perf_counter() - c
            row[i:i + io.n] = vals
            i += io.n
        return row

    def _settle_feedthrough(self):
        """Make every input and output consistent at the current communication point: outputs
        of units without direct feedthrough go to the units with it, whose outputs are re-read
        and passed on. Does not change what the coupling gave the units for the past step."""
        for u in self.order:
            if not u.feedthrough:
                self._read_coupling(u)
        for u in self.order:
            if u.feedthrough:
                self._set_inputs(u)
                self._read_coupling(u)
        for u in self.order:
            if not u.feedthrough:
                self._set_inputs(u)

    def _refresh_feedthrough(self):
        """After a Gauss-Seidel step the platform (stepped last) has published its new state:
        hand it to the units with feedthrough so that the recorded row is consistent. Their
        re-read outputs are not passed on: in Gauss-Seidel every unit takes its inputs afresh
        just before it steps."""
        for u in self.order:
            if u.feedthrough:
                self._set_inputs(u)

    def _initialise(self, t0: float, stop: float):
        """Parameters, consistent initial inputs (the cable sees the platform's fairlead), exit."""
        for u in self.order:
            u.fmu.setupExperiment(startTime=t0, stopTime=stop)
            for var, value in self.parameters[u.name].items():
                u.set(var, value)
        for u in self.order:
            u.fmu.enterInitializationMode()
        for (si, sv), (di, dv) in self.wiring.parameter_links:
            if si in self.units and di in self.units and (di, dv) not in self.user_set:
                value = self.units[si].get(sv)
                self.units[di].set(dv, value)
                self.parameters[di][dv] = value
        self._settle_feedthrough()
        for u in self.order:
            try:
                u.fmu.exitInitializationMode()
            except FMICallException as e:
                self._fail(u, t0, e, during_step=False)
        # an FMU that refused its parameters or initial inputs logs it at initialisation; units
        # without direct feedthrough first: the others' initial inputs came from them
        for u in sorted(self.order, key=lambda u: u.feedthrough):
            if any(m.startswith(("[error]", "[fatal]")) for m in u.messages):
                raise SimulationError(f"{u.name} at t = {t0:g} s: {u.problem_text()}")
        self._settle_feedthrough()

    def _step_gauss_seidel(self, t: float, h: float, row: bool = False):
        """Each unit in SSD order takes its inputs from the newest outputs, steps, publishes;
        row: a row is recorded after this step."""
        for u in self.order:
            self._set_inputs(u)
            self._do_step(u, t, h)
            self._read_coupling(u, row and not u.feedthrough)

    def _step_jacobi(self, t: float, h: float, row: bool = False):
        """Every unit steps from the inputs of t; then all outputs are read and all inputs set
        (the fixed-step algorithm of libcosim)."""
        for u in self.order:
            self._do_step(u, t, h)
        for u in self.order:
            self._read_coupling(u, row and not u.feedthrough)
        for u in self.order:
            self._set_inputs(u)


class Checkpointer:
    """The checkpoints of a run: where (`path`), how often (`every`, s of simulated time, a whole
    number of output intervals; none without both) and of which run (`settings`, which a
    checkpoint to resume from must match)."""

    def __init__(self, grid: TimeGrid, path: str | Path | None, every: float | None, settings: dict):
        self.path, self.settings = path, settings
        self.saved_at: float | None = None        # the time of the last checkpoint this run saved
        self.every = grid.interval_steps("checkpoint interval", every) if path is not None and every is not None else 0

    def due(self, k: int) -> bool:
        """Whether a checkpoint is saved before step k."""
        return bool(self.every) and k % self.every == 0

    def save(self, k: int, state: dict, t: float):
        """Save the checkpoint of step k (time t); a file that cannot be written (a full disk)
        is an OutputError naming it, the cause and how far results.csv and the last checkpoint
        go (that one is kept whole: the new one was written beside it)."""
        try:
            save_checkpoint(self.path, {"settings": self.settings, "k": k, **state})
        except OSError as e:
            last = f"the last checkpoint is of t = {self.saved_at:g} s" if self.saved_at is not None else \
                "no checkpoint was written"
            error = OutputError(f"cannot write {self.path}: {e.strerror or e} (results.csv holds the rows up to "
                                f"t = {t:g} s; {last})")
            error.errno, error.filename = e.errno, str(self.path)
            raise error from None
        self.saved_at = t

    def load(self, path: str | Path) -> dict:
        """The checkpoint in `path`, which must be one of this run (SimulationError otherwise)."""
        saved = load_checkpoint(path)
        if saved["settings"] != self.settings:
            raise SimulationError(f"{path}: the checkpoint is of a different run (settings differ)")
        return saved


CHECKPOINT_MAGIC = b"UMPCKPT\0"
CHECKPOINT_VERSION = 2        # 2: the recorder's monitor totals ("monitor")
_CHECKPOINT_TYPES = {"settings": dict, "k": int, "rows": int, "kept": np.ndarray, "kept_t": np.ndarray,
                     "window": tuple, "row": np.ndarray, "last_time": float, "csv_bytes": int, "fmu_states": dict,
                     "values": dict, "monitor": np.ndarray}


def save_checkpoint(path: str | Path, data: dict):
    """Write a checkpoint atomically (a killed run leaves the previous one intact).

    The file is data only, never a pickle: an umpcosim.packed.datafile container (magic
    CHECKPOINT_MAGIC, format CHECKPOINT_VERSION, a JSON header with the structure and the
    settings, raw little-endian arrays, the FMU states as bytes, a SHA-256 checksum) of the
    checkpoint dict of Simulation.run; the coupling values {(instance, variable): value} are
    stored as {"keys": [[instance, variable], ...], "floats": float64 array}."""
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    values = data["values"]
    data = {**data, "values": {"keys": [list(k) for k in values],
                               "floats": np.array(list(values.values()), dtype=np.float64)}}
    blob = datafile.dumps(CHECKPOINT_MAGIC, CHECKPOINT_VERSION, {"written_by": "umpcosim"}, data)
    try:
        with open(tmp, "wb") as fh:
            fh.write(blob)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError:
        try:
            os.unlink(tmp)                  # a full disk leaves no half-written checkpoint.ump.tmp
        except OSError:
            pass
        raise


def load_checkpoint(path: str | Path) -> dict:
    """The checkpoint dict saved by save_checkpoint. Reading runs no code; a file that is not a
    checkpoint of this format (foreign, truncated, altered, another version) raises
    SimulationError with one line naming the file and what is wrong."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as e:
        raise SimulationError(f"{path}: cannot read checkpoint: {e.strerror or e}") from None
    try:
        _, saved = datafile.loads(data, CHECKPOINT_MAGIC, CHECKPOINT_VERSION, "an umpcosim checkpoint")
    except datafile.FormatError as e:
        raise SimulationError(f"{path}: {e}") from None
    problem = _checkpoint_problem(saved)
    if problem:
        raise SimulationError(f"{path}: malformed checkpoint: {problem}")
    values = saved["values"]
    saved["values"] = dict(zip((tuple(k) for k in values["keys"]), values["floats"]))
    return saved


def _checkpoint_problem(saved) -> str | None:
    """What is wrong with the content of a decoded checkpoint (None if nothing)."""
    if not isinstance(saved, dict) or set(saved) != set(_CHECKPOINT_TYPES):
        return "not the entries of a checkpoint"
    for key, kind in _CHECKPOINT_TYPES.items():
        if type(saved[key]) is not kind:
            return f"{key} is a {type(saved[key]).__name__}, not a {kind.__name__}"
    if min(saved["k"], saved["rows"], saved["csv_bytes"]) < 0:
        return "a negative position"
    window = saved["window"]
    if not (len(window) == 2 and all(type(a) is np.ndarray for a in window)):
        return "window is not two arrays"
    if not all(type(k) is str and type(b) is bytes for k, b in saved["fmu_states"].items()):
        return "fmu_states is not a table of bytes by instance"
    values = saved["values"]
    if not (set(values) == {"keys", "floats"} and type(values["keys"]) is list
            and all(type(k) is list and len(k) == 2 and all(type(x) is str for x in k) for k in values["keys"])
            and type(values["floats"]) is np.ndarray and values["floats"].dtype == np.float64
            and values["floats"].shape == (len(values["keys"]),)):
        return "values is not [instance, variable] keys and as many float64 values"
    return None


def _progress(total: int, enabled: bool | None):
    """A tqdm bar on a terminal, shown only for runs that take more than a second."""
    if enabled is False or (enabled is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="step", delay=1.0, leave=False)
