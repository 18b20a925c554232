"""The thin pythonfmu adapter shared by the three FMUs.

A component declares its variables once (interface.py) and supplies four hooks:

    build(params)            -> model        (raise ValueError with a message naming the variable)
    initial_state(model, inputs) -> state    (a dict of NumPy arrays and floats)
    check_initial(model, inputs)             (optional: raise ValueError, naming the input, for
                                              initial inputs the model cannot start from)
    advance(model, state, inputs, t, h) -> state
    outputs(model, state, inputs, fresh_inputs) -> dict name -> value (vectors as name -> array);
                             fresh_inputs is False between a step and the next setting of an input
    write_outputs(model, state, inputs, fresh_inputs, out)   (optional, instead of outputs(): every
                             Real output written into the output array `out`, output_positions())
    write_step_outputs(model, state, out)   (optional, instead of step_outputs(): the step outputs
                             written into the output array `out`)

and, for the hot path, flags and one more hook:
    array_inputs             advance and write_outputs are given the input array itself (every
                             Real input in declaration order) instead of the table of vectors
    checks_finite            advance raises ArithmeticError, naming it, for a state or step
                             output that is not finite: the slave does not look at them again
    outputs_from_state       no direct feedthrough (write_outputs reads the state alone): a step
                             writes every output, and setting inputs recomputes none
    advance_with_outputs(model, state, inputs, t, h, out) -> state   (optional, with
                             outputs_from_state: the step and every output in one call)

FMI statuses (pythonfmu 0.7 can return only OK or Discard from Python; a Python exception
becomes Fatal and may take the importing process down, so nothing here lets one escape):
  * a parameter outside its range is logged at fmi2Error severity at exitInitializationMode,
    with the variable, its value and the allowed range; every later doStep returns Discard;
    so is a ValueError of build() (parameters that contradict each other) and of check_initial()
    (initial inputs refused; checked at exitInitializationMode only, when they are final);
  * a NaN or infinite input, or a step the physics cannot take (divergence), is logged and
    doStep returns Discard, leaving the state as it was before the step;
  * serialised FMU states are data only (datafile: a JSON header and raw arrays, tagged with
    the model and build); bytes that are not a state of this FMU deserialise to a refused state
    (OK status: an exception would be Fatal), and setFMUstate with it logs why at fmi2Error
    severity, after which every doStep is refused until a valid state is set.
Outputs with direct feedthrough are recomputed lazily whenever an input has changed, so an
importer that sets inputs and reads outputs without stepping (initialisation, libcosim) sees
consistent values.
"""
from __future__ import annotations

import copy
import math
import traceback
import weakref
from pathlib import Path

import numpy as np

from . import datafile
from .fmi import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Status, Fmi2Variability, Integer, Real, String
from .interface import DECLARATIONS, Var, flat_names
from .physics.jit import CACHE_WARNINGS

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAST = {"Real": float, "Integer": int, "Boolean": bool, "String": str}


def all_finite(values: list) -> bool:
    """Whether every float of the list is finite: one sum, and a look at each only where the sum
    is not (it overflows to inf for huge finite values too)."""
    return math.isfinite(sum(values)) or all(math.isfinite(x) for x in values)


def _first_non_finite(state: dict, published: dict) -> str | None:
    """Name of the first float of a state, or of the step outputs about to be published, that
    is a NaN or an infinity. (The kernels check their own internal arrays.)"""
    for key, value in state.items():
        if isinstance(value, float) and not math.isfinite(value):
            return key
    for key, value in published.items():
        if not all_finite(value.ravel().tolist() if isinstance(value, np.ndarray) else [value]):
            return key
    return None


def _finite_floats(state: dict) -> bool:
    """Whether every float of a state is finite (the cheap check of every step)."""
    for value in state.values():
        if isinstance(value, float) and not math.isfinite(value):
            return False
    return True


def _finite_values(published: dict) -> bool:
    """Whether every number of the outputs about to be published is finite (one sum)."""
    total = 0.0
    for value in published.values():
        total += sum(value.ravel().tolist()) if isinstance(value, np.ndarray) else value
    # a sum overflows to inf for huge finite values too: then look at each
    return math.isfinite(total) or _first_non_finite({}, published) is None


# -- serialised FMU states ------------------------------------------------------------------------
# warnings every instance logs when it is made: set by the FMU's bootstrap (fmu_src/umpcosim_boot.py)
STARTUP_WARNINGS: list[str] = []
STATE_MAGIC = b"UMPSTATE"
STATE_VERSION = 1
_STATE_KEYS = {"values", "state", "error", "initialising", "fresh_inputs"}
_TYPE_OK = {"Real": lambda x: isinstance(x, float), "Integer": lambda x: type(x) is int,
            "Boolean": lambda x: type(x) is bool, "String": lambda x: type(x) is str}


def _read_build_id() -> str | None:
    """The BUILD_ID an FMU packs with these kernels ("Cable_<digest>"); None in the source tree."""
    try:
        return (Path(__file__).resolve().parent / "BUILD_ID").read_text().strip()
    except OSError:
        return None


BUILD_ID = _read_build_id()


class _RefusedState:
    """What deserialising gives for bytes that are not a state of this FMU. pythonfmu 0.7 returns
    OK or, for a Python exception, Fatal, after which it has released the instance's Python
    objects; so deserialising succeeds and setFMUstate with this logs the reason (fmi2Error)."""
    __slots__ = ("reason",)

    def __init__(self, reason: str):
        self.reason = reason


class _RestoredState(dict):
    """A state read from bytes: checked against the model when it is set (_check_restored_state)."""


def _is_scalar(x) -> bool:
    return x is None or isinstance(x, (bool, int, float, str, np.generic))


def _mismatch(saved, template, where: str) -> str | None:
    """Why a restored model state does not fit the model's own state `template` (None if it
    does): its arrays with their shapes and dtypes, its tables and sequences with their entries;
    entries the template lacks may only be scalars (a state after a step can hold more)."""
    if isinstance(template, np.ndarray):
        if type(saved) is not np.ndarray or saved.shape != template.shape or saved.dtype != template.dtype:
            got = f"{saved.dtype} {saved.shape}" if isinstance(saved, np.ndarray) else type(saved).__name__
            return f"{where} is {got}, not {template.dtype} {template.shape}"
        return None
    if isinstance(template, dict):
        if not isinstance(saved, dict):
            return f"{where} is not a table"
        for key, value in template.items():
            if key not in saved:
                return f"{where} has no {key!r}"
            problem = _mismatch(saved[key], value, f"{where}[{key!r}]")
            if problem is not None:
                return problem
        extra = [k for k, x in saved.items() if k not in template and not _is_scalar(x)]
        return f"{where}[{extra[0]!r}] is not a number" if extra else None
    if isinstance(template, (list, tuple)):
        if type(saved) is not type(template) or len(saved) != len(template):
            return f"{where} is not a {type(template).__name__} of {len(template)}"
        for i, (a, b) in enumerate(zip(saved, template)):
            problem = _mismatch(a, b, f"{where}[{i}]")
            if problem is not None:
                return problem
        return None
    return None if _is_scalar(saved) else f"{where} is a {type(saved).__name__}, not a number"


class ComponentSlave(Fmi2Slave):
    """Base class of the FMU slaves; a subclass names its declaration (interface.DECLARATIONS),
    `class Cable(ComponentSlave, component="Cable")`, which gives it its variables, description,
    default experiment and step outputs, and supplies the hooks."""

    variables: list[Var] = []
    step_output_keys: tuple = ()   # vector outputs that step_outputs() gives from the state alone
    author = "umpcosim"
    license = "MIT"
    version = "0.1.0"

    def __init_subclass__(cls, component: str | None = None, **kwargs):
        super().__init_subclass__(**kwargs)
        if component is not None:
            decl = DECLARATIONS[component]
            cls.variables, cls.description = decl.variables, decl.description
            cls.default_experiment = DefaultExperiment(*decl.experiment)
            cls.step_output_keys = decl.step_outputs

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for warning in STARTUP_WARNINGS + CACHE_WARNINGS:     # what the FMU's bootstrap found missing
            self.log(warning, Fmi2Status.warning)              # (numba), a cache it cannot write
        self.values: dict = {v.name: _CAST[v.type](v.start) for v in self.variables}
        self._decl = {v.name: v for v in self.variables}
        self._inputs = [v.name for v in self.variables if v.causality == "input"]
        # every input is a Real component of a vector a.x, a.y, a.z, declared in that order
        self._input_vectors = [n.rpartition(".")[0] for n in self._inputs[::3]]
        assert all(n == f"{self._input_vectors[i // 3]}.{'xyz'[i % 3]}" and self._decl[n].type == "Real"
                   for i, n in enumerate(self._inputs))
        self._model = None
        self._model_params: dict | None = None
        self._state = None
        self._error: str | None = None
        self._initialising = True
        self._stale = True
        self._fresh_inputs = True
        self._inputs_cache = None
        self._inputs_finite = None    # whether every input is finite; None: not looked at since they changed
        for v in self.variables:
            self._register(v)
        # outputs that are functions of the state alone, written at the end of each step: reading
        # only those needs no recomputation of the others
        self._step_names = {v.name for v in self.variables
                            if v.causality == "output" and v.name.rpartition(".")[0] in self.step_output_keys}
        self._step_vrs = {vr for vr, var in self.vars.items() if var.name in self._step_names}
        # Real outputs live in one array (in declaration order), which getReal reads by index
        # and the outputs are written into by slices; the inputs in another (in declaration
        # order), which setReal replaces (never changes in place: a hook may keep what it was
        # given); everything else in `values`
        self._out_names = [v.name for v in self.variables if v.causality == "output" and v.type == "Real"]
        self._out_pos = {n: i for i, n in enumerate(self._out_names)}
        self._out = np.array([self.values.pop(n) for n in self._out_names], dtype=float)
        self._in_pos = {n: i for i, n in enumerate(self._inputs)}
        self._in = np.array([self.values.pop(n) for n in self._inputs], dtype=float)
        self._vr_out = {vr: self._out_pos[var.name] for vr, var in self.vars.items() if var.name in self._out_pos}
        self._vr_in = {vr: self._in_pos[var.name] for vr, var in self.vars.items() if var.name in self._in_pos}
        self._vr_real_other = {vr: var.name for vr, var in self.vars.items()
                               if isinstance(var, Real) and var.name not in self._out_pos and vr not in self._vr_in}
        self._get_plans: dict = {}   # tuple of value references -> (index array into _out or None, step outputs only)
        self._set_plans: dict = {}   # tuple of value references -> index array into _in, None (all, in order) or False
        self._writers: dict = {}     # tuple of output keys -> ((key, place, kind), ...) and their positions

    def _register(self, v: Var):
        causality = getattr(Fmi2Causality, v.causality)
        variability = (Fmi2Variability.fixed if v.causality == "parameter"
                       else Fmi2Variability.continuous if v.type == "Real" else Fmi2Variability.discrete)
        name = v.name
        me = weakref.ref(self)   # no reference cycle: a freed instance goes at once, not at the next gc
        self.register_variable(_TYPES[v.type](
            name, causality=causality, variability=variability, description=v.description,
            getter=lambda: me()._get(name), setter=lambda value: me()._set(name, value)), nested=False)

    # -- FMI plumbing -------------------------------------------------------------------------
    def _get(self, name):
        if self._stale and self._decl[name].causality == "output" and not (
                name in self._step_names and not self._initialising):
            self._refresh()
        pos = self._out_pos.get(name)
        if pos is not None:
            return float(self._out[pos])
        pos = self._in_pos.get(name)
        return float(self._in[pos]) if pos is not None else self.values[name]

    def _set(self, name, value):
        if name in self._out_pos:          # an output is not for the importer to set
            return
        pos = self._in_pos.get(name)
        if pos is not None:
            new = self._in.copy()
            new[pos] = float(value)
            self._take_inputs(new)
        else:
            self.values[name] = _CAST[self._decl[name].type](value)
            self._stale = True

    def _take_inputs(self, new: np.ndarray) -> None:
        """`new` (a new array: a hook may keep the one it was given) becomes the input array; the
        outputs are stale unless they are the state's alone (outputs_from_state, after
        initialisation)."""
        self._in = new
        self._fresh_inputs = True
        self._inputs_cache = self._inputs_finite = None
        if not (self.outputs_from_state and not self._initialising):
            self._stale = True

    def _get_plan(self, key: tuple):
        """(index array into _out (a whole slice for all of them in order), or None unless all
        are Real outputs; whether all are step outputs) for value references."""
        idx = None
        if all(vr in self._vr_out for vr in key):
            pos = [self._vr_out[vr] for vr in key]
            idx = slice(None) if pos == list(range(len(self._out))) else np.array(pos, dtype=np.intp)
        plan = self._get_plans[key] = (idx, idx is not None and self._step_vrs.issuperset(key))
        return plan

    def get_real(self, vrs):
        """Fast path of pythonfmu's get_real: outputs by one fancy index of the output array;
        never raises for a Real (NaN for a value reference that is not a Real)."""
        key = tuple(vrs)
        idx, step_only = self._get_plans.get(key) or self._get_plan(key)
        if self._stale and not (step_only and not self._initialising):
            self._refresh()
        if idx is not None:
            return self._out[idx].tolist()
        out, pos, inputs, names = self._out, self._vr_out, self._vr_in, self._vr_real_other
        return [float(out[pos[vr]]) if vr in pos else float(self._in[inputs[vr]]) if vr in inputs
                else float(self.values[names[vr]]) if vr in names else math.nan for vr in vrs]

    def _set_plan(self, key: tuple):
        """How setReal stores these value references: None, all inputs in declaration order (the
        given values are the new input array); an index array into the inputs; False, a mix
        with other variables (one by one)."""
        plan = False
        if all(vr in self._vr_in for vr in key):
            idx = [self._vr_in[vr] for vr in key]
            plan = None if idx == list(range(len(self._in))) else np.array(idx, dtype=np.intp)
        self._set_plans[key] = plan
        return plan

    def set_real(self, vrs, values):
        key = tuple(vrs)
        plan = self._set_plans.get(key, False)
        if plan is False and key not in self._set_plans:
            plan = self._set_plan(key)
        if plan is None:
            self._take_inputs(np.array(values, dtype=float))
        elif plan is not False:
            new = self._in.copy()
            new[plan] = values
            self._take_inputs(new)
        else:
            fresh = False
            new = self._in.copy()
            for vr, value in zip(vrs, values):
                pos = self._vr_in.get(vr)
                if pos is not None:
                    new[pos] = float(value)
                    fresh = True
                else:
                    name = self._vr_real_other.get(vr)
                    if name is not None:
                        self.values[name] = float(value)
            self._stale = True
            if fresh:
                self._take_inputs(new)

    def _params(self) -> dict:
        return {v.name: self.values[v.name] for v in self.variables if v.causality == "parameter"}

    def _vector_inputs(self) -> dict:
        """Inputs as arrays: `a.x, a.y, a.z` -> inputs['a'] (3,), rebuilt only after an input changed.
        The hooks must not modify them."""
        if self._inputs_cache is None:
            self._inputs_cache = dict(zip(self._input_vectors, self._in.reshape(-1, 3)))
        return self._inputs_cache

    def _finite_inputs(self) -> bool:
        """Whether every input is finite (looked at once after they changed)."""
        ok = self._inputs_finite
        if ok is None:
            ok = self._inputs_finite = all_finite(self._in.tolist())
        return ok

    def _check_parameters(self) -> str | None:
        for v in self.variables:
            if v.causality == "parameter":
                msg = v.check(self.values[v.name])
                if msg:
                    return msg
        return None

    def _fail(self, message: str, status=Fmi2Status.error):
        self._error = f"{self.instance_name}: {message}"
        self.log(self._error, status)

    def _build(self) -> bool:
        msg = self._check_parameters()
        if msg is None:
            try:
                self._model_params = self._params()
                self._model = self.build(self._model_params)
            except (ValueError, OSError) as e:   # OSError: e.g. a force_table name too long for the OS
                msg = str(e)
        if msg is not None:
            self._model = None
            self._fail(msg)
            return False
        return True

    def _initial_inputs_ok(self) -> bool:
        try:
            self.check_initial(self._model, self._vector_inputs())
        except ValueError as e:
            self._fail(str(e))
            return False
        return True

    def _refresh(self, final: bool = False):
        """Recompute the outputs from the state and the current inputs; never raises.
        final: the refresh of exitInitializationMode, which also runs check_initial."""
        self._stale = False
        try:
            if self._initialising:
                if not self._build() or (final and not self._initial_inputs_ok()):
                    return
                self._state = self.initial_state(self._model, self._vector_inputs())
            if self._model is None or self._state is None:
                return
            if self.write_outputs is not None:    # into a copy: outputs that fail to compute stay as they were
                out = self._out.copy()
                self.write_outputs(self._model, self._state, self._in if self.array_inputs else self._vector_inputs(),
                                   self._fresh_inputs, out)
                self._out = out
            else:
                self._write_outputs(self.outputs(self._model, self._state, self._vector_inputs(), self._fresh_inputs))
        except (ArithmeticError, RuntimeError, ValueError, np.linalg.LinAlgError) as e:  # extreme inputs, not a bug
            self.log(f"{self.instance_name}: outputs cannot be computed from the current inputs: {e}",
                     Fmi2Status.warning)
        except Exception as e:  # a bug: report it, never let it escape into the importer
            self._fail(f"internal error while computing outputs: {e!r}\n{traceback.format_exc()}")

    def _write_outputs(self, outputs: dict, out: np.ndarray | None = None) -> np.ndarray:
        """Scalars go to `key`, (3,) vectors to `key.x..z`, (k, 3) arrays to `key[i].x..z` of the
        output array (or of `out`), by a plan made once per set of keys; returns the positions
        written (an index array)."""
        out = self._out if out is None else out
        keys = tuple(outputs)
        writer = self._writers.get(keys) or self._writer(keys, outputs)
        for key, place, flat in writer[0]:
            out[place] = np.asarray(outputs[key]).reshape(-1) if flat else outputs[key]
        return writer[1]

    def _writer(self, keys: tuple, outputs: dict):
        """((key, place in the output array, whether to flatten), ...) and every position written."""
        items, positions = [], []
        for key in keys:
            arr = np.asarray(outputs[key], dtype=float)
            if arr.ndim == 0:
                pos = [self._out_pos[key]]
                items.append((key, pos[0], False))
            else:
                pos = [self._out_pos[n] for n in flat_names(key, arr)]
                contiguous = pos == list(range(pos[0], pos[0] + len(pos)))
                items.append((key, slice(pos[0], pos[0] + len(pos)) if contiguous else np.array(pos, dtype=np.intp),
                              arr.ndim > 1))
            positions += pos
        writer = self._writers[keys] = (tuple(items), np.array(positions, dtype=np.intp))
        return writer

    def enter_initialization_mode(self):
        self._initialising = True
        self._error = None
        self._stale = True

    def exit_initialization_mode(self):
        self._error = None
        self._initialising = True
        self._refresh(final=True)
        self._initialising = False

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._error is not None:
            self.log(f"{self._error} (step at t = {current_time:g} s refused)", Fmi2Status.error)
            return False
        if self._model is None or self._state is None:
            self._fail("doStep called before a successful initialisation")
            return False
        if not (math.isfinite(step_size) and step_size >= 0.0):
            self.log(f"{self.instance_name}: step size {step_size!r} at t = {current_time:g} s is not a finite "
                     f"number >= 0; step refused", Fmi2Status.discard)
            return False
        if step_size == 0.0:       # nothing to integrate; the state and the outputs stay as they are
            return True
        if not self._finite_inputs():
            bad = [(n, x) for n, x in zip(self._inputs, self._in.tolist()) if not math.isfinite(x)]
            self.log(f"{self.instance_name}: input {bad[0][0]} = {bad[0][1]!r} at t = {current_time:g} s "
                     f"is not finite; step refused", Fmi2Status.discard)
            return False
        inputs = self._in if self.array_inputs else self._vector_inputs()
        try:
            if self.outputs_from_state:           # every output, now (a step that fails leaves them as they were)
                out = self._out.copy()
                if self.advance_with_outputs is not None:
                    state = self.advance_with_outputs(self._model, self._state, inputs, current_time, step_size, out)
                else:
                    state = self.advance(self._model, self._state, inputs, current_time, step_size)
                    self.write_outputs(self._model, state, inputs, False, out)
                if not ((self.checks_finite or _finite_floats(state)) and _finite_values({"": out})):
                    raise ArithmeticError(f"{_first_non_finite(state, {'an output': out})} became non-finite")
                self._state, self._out = state, out
            elif self.write_step_outputs is not None:
                state = self.advance(self._model, self._state, inputs, current_time, step_size)
                out = self._out.copy()            # a step that fails leaves the outputs as they were
                self.write_step_outputs(self._model, state, out)
                if not self.checks_finite and not (_finite_floats(state) and _finite_values({"": out})):
                    raise ArithmeticError(f"{_first_non_finite(state, {'an output': out})} became non-finite")
                self._state, self._out = state, out
            else:
                state = self.advance(self._model, self._state, inputs, current_time, step_size)
                published = self.step_outputs(self._model, state) if self.step_output_keys else None
                if not self.checks_finite and (not _finite_floats(state) or (published and not _finite_values(published))):
                    raise ArithmeticError(f"{_first_non_finite(state, published or {})} became non-finite")
                self._state = state
                if published:
                    self._write_outputs(published)
        except (ArithmeticError, RuntimeError, ValueError, np.linalg.LinAlgError) as e:
            self.log(f"{self.instance_name}: step from t = {current_time:g} s by {step_size:g} s failed: {e}",
                     Fmi2Status.discard)
            return False
        except Exception as e:
            self._fail(f"internal error in doStep at t = {current_time:g} s: {e!r}\n{traceback.format_exc()}")
            return False
        self._stale = not self.outputs_from_state
        self._fresh_inputs = False
        return True

    # -- FMU state (complete: variables and internal arrays) -----------------------------------
    def _get_fmu_state(self):
        merged = {**self.values, **dict(zip(self._out_names, self._out.tolist())),
                  **dict(zip(self._inputs, self._in.tolist()))}
        values = {v.name: merged[v.name] for v in self.variables}   # in declaration order
        return {"values": values, "state": copy.deepcopy(self._state), "error": self._error,
                "initialising": self._initialising, "fresh_inputs": self._fresh_inputs}

    def _set_fmu_state(self, state):
        if isinstance(state, _RefusedState):
            self._fail(f"FMU state refused: {state.reason}")
            return
        values = dict(state["values"])
        self._out = np.array([values.pop(n) for n in self._out_names], dtype=float)
        self._in = np.array([values.pop(n) for n in self._inputs], dtype=float)
        self.values = values
        self._inputs_cache = self._inputs_finite = None
        self._state = copy.deepcopy(state["state"])
        self._error = state["error"]
        self._initialising = state["initialising"]
        self._fresh_inputs = state["fresh_inputs"]
        if not self._initialising and (self._model is None or self._model_params != self._params()):
            self._build()      # the saved parameters differ from those the model was built from
        self._stale = True
        if isinstance(state, _RestoredState):
            self._check_restored_state()

    def _check_restored_state(self):
        """A state read from bytes must hold the arrays of the model's own states, with their
        shapes and dtypes (the compiled kernels index them by the model's sizes, unchecked);
        otherwise it is dropped and the instance refuses to step."""
        if self._state is None:
            return
        if self._initialising and (self._model is None or self._model_params != self._params()):
            self._build()
        if self._model is None:
            return             # _build has logged why; every step is refused
        try:
            inputs = {k: np.where(np.isfinite(x), x, 0.0) for k, x in self._vector_inputs().items()}
            problem = _mismatch(self._state, self.initial_state(self._model, inputs), "the state")
        except Exception as e:
            problem = f"it cannot be checked against the model ({e!r})"
        if problem is not None:
            self._state = None
            self._fail(f"FMU state refused: {problem}")

    @classmethod
    def _fmu_state_to_bytes(cls, state) -> bytes:
        """The state as a datafile container (STATE_MAGIC, STATE_VERSION; meta: model and build)."""
        meta = {"model": cls.__name__, "build": BUILD_ID}
        if not isinstance(state, _RefusedState):
            try:
                return datafile.dumps(STATE_MAGIC, STATE_VERSION, meta, state)
            except Exception as e:   # a value the format cannot hold (a bug): refused when read back
                state = _RefusedState(f"the state could not be serialised ({e!r})")
        return datafile.dumps(STATE_MAGIC, STATE_VERSION, {**meta, "refused": state.reason}, None)

    @classmethod
    def _fmu_state_from_bytes(cls, data: bytes):
        """The state in `data`, or a _RefusedState saying why not; never raises, never runs code."""
        try:
            meta, state = datafile.loads(data, STATE_MAGIC, STATE_VERSION, "an umpcosim FMU state")
            problem = cls._foreign_state(meta, state)
        except datafile.FormatError as e:
            problem = str(e)
        except Exception as e:   # a bug: report it rather than let pythonfmu turn it into Fatal
            problem = f"unreadable ({e!r})"
        return _RefusedState(problem) if problem is not None else _RestoredState(state)

    @classmethod
    def _foreign_state(cls, meta: dict, state) -> str | None:
        """Why a decoded state is not one of this FMU (None if it is one)."""
        if meta.get("model") != cls.__name__:
            return f"it is a state of {str(meta.get('model'))[:40]!r}, this FMU is {cls.__name__!r}"
        if meta.get("build") != BUILD_ID:
            return f"it is a state of build {str(meta.get('build'))[:60]!r}, this FMU is build {BUILD_ID!r}"
        if "refused" in meta:
            return str(meta["refused"])[:500]
        if not (isinstance(state, dict) and set(state) == _STATE_KEYS):
            return "malformed: not the entries of an FMU state"
        values = state["values"]
        if not (isinstance(values, dict) and len(values) == len(cls.variables)):
            return "malformed: not the variables of this FMU"
        for v in cls.variables:
            if v.name not in values or not _TYPE_OK[v.type](values[v.name]):
                return f"malformed: variable {v.name!r} missing or not a {v.type}"
        if not (state["error"] is None or type(state["error"]) is str) or not all(
                type(state[k]) is bool for k in ("initialising", "fresh_inputs")):
            return "malformed: the status entries"
        inner = state["state"]
        if not (inner is None or isinstance(inner, dict) and all(type(k) is str for k in inner)):
            return "malformed: the model state is not a table"
        return None

    # -- hooks ---------------------------------------------------------------------------------
    def build(self, params: dict):
        raise NotImplementedError

    def initial_state(self, model, inputs: dict):
        raise NotImplementedError

    def check_initial(self, model, inputs: dict):
        """Raise ValueError (naming the input, its value and what is valid) if the model cannot
        start from these initial inputs; called at exitInitializationMode, before initial_state."""

    def advance(self, model, state, inputs: dict, t: float, h: float):
        raise NotImplementedError

    def step_outputs(self, model, state) -> dict:
        """The outputs named in step_output_keys, from the state alone (also returned by outputs())."""
        return {}

    def outputs(self, model, state, inputs: dict, fresh_inputs: bool) -> dict:
        raise NotImplementedError

    # Optional, faster than outputs(): write every Real output into `out` (the output array, in
    # declaration order: output_positions() says where each name goes) instead of returning a
    # table of them. None: outputs() is used.
    write_outputs = None
    # Optional, instead of step_outputs(): write_step_outputs(model, state, out) writes the step
    # outputs into `out` (a copy of the output array, kept when the step succeeds). None: step_outputs().
    write_step_outputs = None
    array_inputs = False      # advance() and write_outputs() take the input array (input_values), not the table
    # True for a component without direct feedthrough whose write_outputs() reads the state alone:
    # every output is written at the end of each step, and setting inputs recomputes nothing
    outputs_from_state = False
    # Optional, with outputs_from_state: advance_with_outputs(model, state, inputs, t, h, out) -> state,
    # the step and every output of its new state written into `out` in one (instead of advance()
    # and write_outputs()). None: advance() then write_outputs().
    advance_with_outputs = None
    checks_finite = False     # advance() refuses (ArithmeticError) a non-finite state or step output itself

    def output_positions(self, names) -> slice | np.ndarray:
        """Where the named Real outputs are in the output array that write_outputs is given: a
        slice where they are consecutive (the cheaper assignment), else an index array."""
        pos = [self._out_pos[n] for n in names]
        if pos == list(range(pos[0], pos[0] + len(pos))):
            return slice(pos[0], pos[0] + len(pos))
        return np.array(pos, dtype=np.intp)

    def output_indices(self, names) -> np.ndarray:
        """output_positions as an index array always (for a compiled kernel that writes there)."""
        return np.array([self._out_pos[n] for n in names], dtype=np.intp)

    @property
    def input_values(self) -> np.ndarray:
        """Every Real input, in declaration order (the array that the table of vector inputs
        given to the hooks is made of; not to be modified)."""
        return self._in
