"""Cases, parameter overrides and one complete run with its files (results, summary, plots).

Values given as text (`--set`, `--grid`) are parsed by the type the variable is declared with
and checked against its declared range before anything runs (`distribute`): a Boolean takes
true/false/1/0/yes/no/on/off in any case, an Integer a whole number, a Real a finite number.
An output folder holds the files of one run only (`prepare_out`).
"""
from __future__ import annotations

import json
import math
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from . import design, folders, paths, ssp
from .errors import Interrupted, SimulationError
from .master import Simulation, load_system, time_grid
from .physics import interface

SSP_DIR = paths.SSP_DIR
CASES_DIR = paths.CASES_DIR
DEFAULT_CASE = "paper_n1000_u0514"
# `--rotor`: the system whose rotor is the paper's (Rotor.fmu, ssp/) or the physical turbine
# (Turbine.fmu, the SSD variant ssp/variants/turbine/)
ROTORS = {"paper": SSP_DIR, **{name: SSP_DIR / "variants" / name for name in ssp.VARIANTS}}
DEFAULT_ROTOR = "paper"


def rotor_system(rotor: str) -> Path:
    """The system description folder of a `--rotor` choice (ROTORS)."""
    if rotor not in ROTORS:
        raise SimulationError(f"--rotor {rotor!r}: not one of {', '.join(ROTORS)}")
    return ROTORS[rotor]
CHECKPOINT_FILE = "checkpoint.ump"
# the files a run writes into its folder: a folder that holds any of them holds a run
RUN_FILES = ("results.csv", "summary.json", "trajectory.png", "cable_shape.png", "run.json", CHECKPOINT_FILE,
             CHECKPOINT_FILE + ".tmp", "modes.json")
STARTS = ("paper", "equilibrium")


def case_names() -> list[str]:
    return sorted(p.stem for p in CASES_DIR.glob("*.ssv"))


_BOOLEAN = {"true": True, "1": True, "yes": True, "on": True, "false": False, "0": False, "no": False, "off": False}


def parse_value(text: str):
    """A value whose type is not known (a table cell): bool, int, float or the text itself."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def typed_value(kind: str, value, what: str):
    """value (text from the command line, or a Python value) as the FMI type `kind`; a
    SimulationError naming `what` if it is not one."""
    if kind == "String":
        return value if isinstance(value, str) else str(value)
    text = value.strip() if isinstance(value, str) else None
    if kind == "Boolean":
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        if text is not None and text.lower() in _BOOLEAN:
            return _BOOLEAN[text.lower()]
        if isinstance(value, (int, np.integer)) and value in (0, 1):
            return bool(value)
        raise SimulationError(f"{what}: {value!r} is not a Boolean (true/false, yes/no, on/off or 1/0)")
    try:
        number = float(text if text is not None else value)
    except (TypeError, ValueError):
        number = None
    if isinstance(value, bool) or number is None or (text is not None and text == ""):
        raise SimulationError(f"{what}: {value!r} is not a number (an {kind} is expected)"
                              if kind == "Integer" else f"{what}: {value!r} is not a number")
    if kind == "Integer":
        if not math.isfinite(number) or number != int(number):
            raise SimulationError(f"{what}: {value!r} is not a whole number (an Integer is expected)")
        return int(number)
    if not math.isfinite(number):
        raise SimulationError(f"{what}: {value!r} is not a finite number")
    return number


def declarations(comp: ssp.Component) -> dict[str, interface.Var]:
    """The declared variables of a component whose FMU is one of ours (by its file name)."""
    return interface.by_name(interface.COMPONENTS.get(Path(comp.source).stem, []))


def check_value(system: ssp.System, inst: str, name: str, value, origin: str):
    """The value typed as the SSD declares the parameter, checked against the declared range."""
    comp = system.components[inst]
    kind = comp.connectors.get(name, ("", "Real"))[1] or "Real"
    what = f"{origin} {inst}.{name}"
    typed = typed_value(kind, value, what)
    decl = declarations(comp).get(name)
    problem = decl.check(typed) if decl is not None else None
    if problem:
        raise SimulationError(f"{origin} {inst}.{name}: {problem.removeprefix('parameter ')}")
    return typed


def parse_sets(items: list[str], option: str = "--set") -> dict[str, str]:
    """`instance.variable=value` strings to {name: value text}; a name without an instance applies to all."""
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise SimulationError(f"{option} {item!r}: expected instance.variable=value")
        out[name.strip()] = value.strip()
    return out


def distribute(system: ssp.System, flat: dict[str, object], origin: str) -> dict[str, dict]:
    """{name: value} -> {instance: {variable: typed value}}; unknown names are errors listing the
    valid ones, values are typed and range-checked by the declarations (check_value)."""
    out: dict[str, dict] = {}
    for name, value in flat.items():
        head, _, rest = name.partition(".")
        if head in system.components and rest:
            targets = [head]
            if system.components[head].connectors.get(rest, ("",))[0] != "parameter":
                valid = sorted(n for n, (kind, *_r) in system.components[head].connectors.items()
                               if kind == "parameter")
                raise SimulationError(f"{origin}: {head} has no parameter {rest!r}; its parameters are: "
                                      f"{', '.join(valid)}")
            name = rest
        else:
            targets = [c for c, comp in system.components.items()
                       if comp.connectors.get(name, ("",))[0] == "parameter"]
        if not targets:
            valid = sorted({f"{c}.{n}" for c, comp in system.components.items()
                            for n, (kind, *_r) in comp.connectors.items() if kind == "parameter"})
            raise SimulationError(f"{origin}: unknown parameter {name!r}; valid names are "
                                  f"{', '.join(valid)} (or a bare name shared by several FMUs)")
        for c in targets:
            out.setdefault(c, {})[name] = check_value(system, c, name, value, origin)
    return out


def case_parameters(case: str) -> dict[str, object]:
    path = CASES_DIR / f"{case}.ssv"
    if not path.is_file():
        raise SimulationError(f"unknown case {case!r}; cases are: {', '.join(case_names())}")
    return ssp.read_ssv(path)


def ensure_built(quiet: bool = True) -> Path:
    """Build the FMUs into the user cache if they are missing or older than their sources;
    return the FMU folder (umpcosim.build.ensure_built). Says once per process, in one line on
    stderr, if the FMUs' cache of compiled code cannot be written (warn_about_the_cache)."""
    from .build import BuildError, ensure_built as build_if_stale
    try:
        built = build_if_stale(quiet=quiet)
    except BuildError as e:
        raise SimulationError(str(e)) from None
    warn_about_the_cache()
    return built


_CACHE_CHECKED: list[bool] = []     # once per process (a sweep's own workers are told it is done)


def warn_about_the_cache() -> None:
    """A read-only cache (a pre-built, shared one): the FMUs find their compiled code there but
    numba, unable to write it, compiles again into each run's temporary folder, 13-14 s instead
    of 0.5 s. One line on stderr says so and how to point the cache elsewhere."""
    if _CACHE_CHECKED:
        return
    _CACHE_CHECKED.append(True)
    from .physics.jit import cache_problem, cache_warning
    folder = paths.cache_dir() / "numba"
    problem = cache_problem(folder)
    if problem:
        import sys
        try:
            print(f"umpcosim: warning: {cache_warning(folder, problem)}", file=sys.stderr, flush=True)
        except (OSError, ValueError):
            pass


SWEEP_FILES = ("sweep.json", "sweep.csv")     # a folder that holds either holds a sweep (umpcosim.sweep)


def prepare_out(out: str | Path, overwrite: bool = False, option: str = "--out") -> Path:
    """The output folder, made and checked writable; refused if it is a file or holds another
    run's files (RUN_FILES), unless overwrite, which removes those files first. (Not locked:
    a command that writes the folder uses claim_out.)"""
    out = _make_folder(out, option)
    _check_and_clear(out, overwrite, option)
    return out


@contextmanager
def claim_out(out: str | Path, overwrite: bool = False, what: str = "run", option: str = "--out"):
    """prepare_out, with the folder locked (umpcosim.folders.lock) before its files are looked
    at and until the block ends: a second command into it is refused in one line, whenever it
    starts. Also refused: a folder that holds a sweep (SWEEP_FILES), --overwrite or not."""
    out = _make_folder(out, option)
    held = folders.lock(out, what, option)
    try:
        sweep = [f for f in SWEEP_FILES if (out / f).exists()]
        if sweep:
            raise SimulationError(f"{option} {out} holds a sweep ({', '.join(sweep)}), not a run; "
                                  "choose another folder")
        _check_and_clear(out, overwrite, option)
        yield out
    finally:
        held.release()


def _make_folder(out: str | Path, option: str) -> Path:
    if not str(out).strip():
        raise SimulationError(f"{option} {str(out)!r}: an empty folder name")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SimulationError(f"{option} {out}: is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SimulationError(f"{option} {out}: cannot create the folder ({e.strerror or e})") from None
    return out


def _check_and_clear(out: Path, overwrite: bool, option: str) -> None:
    ours = [f for f in RUN_FILES if (out / f).exists()]
    if ours and not overwrite:
        raise SimulationError(f"{option} {out} holds the files of another run ({', '.join(ours)}); "
                              "pass --overwrite to replace them, or choose another folder")
    try:
        for f in ours:
            (out / f).unlink()
        probe = out / ".umpcosim_write_test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise SimulationError(f"{option} {out}: cannot write there ({e.strerror or e})") from None


def units_of(system: ssp.System) -> dict[str, str]:
    """instance.variable -> unit of every output of the system (from the SSD's connectors)."""
    return {f"{c}.{n}": unit for c, comp in system.components.items()
            for n, (kind, _t, unit) in comp.connectors.items() if kind == "output"}


def summarise(result, window: float = 100.0) -> dict:
    """Final value, mean and half peak-to-peak over the last `window` s of the kept columns
    (the whole run when it is shorter; `summary_window_s` says which)."""
    t = result.get("window_time", result["time"])
    data = result.get("window_data", result["data"])
    mask = t >= t[-1] - window - 1e-9
    final, mean, amp = {}, {}, {}
    for j, name in enumerate(result["columns"]):
        col = data[:, j]
        final[name] = float(col[-1])
        mean[name] = float(np.mean(col[mask]))
        amp[name] = float(0.5 * (np.max(col[mask]) - np.min(col[mask])))
    return {"final": final, "mean_last_100s": mean, "amplitude_last_100s": amp,
            "summary_window_s": float(t[-1] - t[mask][0])}


def overrides(system: ssp.System, case: str, sets: list[str] | None) -> dict[str, dict]:
    """{instance: {variable: typed value}} of a named case plus --set items (which win), names
    and values checked."""
    params = distribute(system, case_parameters(case), f"case {case}")
    for inst, values in distribute(system, parse_sets(sets), "--set").items():
        params.setdefault(inst, {}).update(values)
    return params


def parameter_values(system: ssp.System, given: dict[str, dict]) -> dict[str, dict]:
    """{instance: {variable: value}}: the SSD's parameter bindings with `given` (a case's and the
    --set values, `overrides`) over them."""
    values = {name: dict(comp.parameters) for name, comp in system.components.items()}
    for inst, these in given.items():
        values.setdefault(inst, {}).update(these)
    return values


OPTION_NAMES = ("--stop-time", "--step", "--output-interval")


def plan(case: str = DEFAULT_CASE, sets: list[str] | None = None, stop_time: float | None = None,
         step: float | None = None, output_interval: float | None = None, checkpoint_every: float | None = None,
         system_path: str | Path | None = None):
    """The checks every command makes before anything runs: the system description, the case,
    the names and values of the overrides, and the time grid. Returns (system, overrides, grid);
    raises SimulationError with one line naming what is wrong."""
    system = ssp.read_ssd(system_path or SSP_DIR)
    params = overrides(system, case, sets)
    grid = time_grid(system, stop_time, step, output_interval, OPTION_NAMES)
    if checkpoint_every is not None:
        grid.interval_steps("--checkpoint-every", checkpoint_every)
    return system, params, grid


def check_start(start: str, system: ssp.System, sets: list[str] | None, option: str = "--set") -> None:
    """What start_sets refuses before it looks for an equilibrium: an unknown start and, for
    "equilibrium", an initial pose among the `option` items or a rotor without an equilibrium."""
    if start == "paper":
        return
    if start != "equilibrium":
        raise SimulationError(f"--start {start!r} is not one of {', '.join(STARTS)}")
    for item in parse_sets(sets, option):
        if item.startswith(("initial.", "platform.initial.")):
            raise SimulationError(f"{option} {item}: --start equilibrium sets the platform's initial pose itself")
    from .equilibrium import check_rotor
    check_rotor(Path(system.components["rotor"].source).stem, "--start equilibrium")


def start_sets(start: str, case: str, sets: list[str] | None, stop_time=None, step=None, system_path=None) -> list[str]:
    """The --set items of a run that starts as `start` asks: "paper" (the initial pose, the
    straight line) adds none; "equilibrium" the platform's equilibrium pose (platform.initial.*)
    and cable.static_start=true (umpcosim.equilibrium; EquilibriumError if there is none)."""
    sets = list(sets or ())
    if start == "paper":
        return sets
    system, params, _grid = plan(case, sets, stop_time, step, system_path=system_path)
    check_start(start, system, sets)
    from .equilibrium import find
    _system, eq = find(parameter_values(system, params), "--start equilibrium", Path(system.components["rotor"].source).stem)
    return sets + eq.initial_sets() + ["cable.static_start=true"]


def _angle_text(rad: float) -> str:
    """An angle in degrees within (-180, 180], with the whole turns said apart."""
    deg = math.degrees(rad)
    turns = round(deg / 360.0)
    rest = deg - 360.0 * turns
    return f"{rest:.3f} deg" + (f" (+{turns} turns)" if turns > 0 else f" ({turns} turns)" if turns else "")


def write_run(out: Path, case: str, result, parameters: dict[str, dict], wall: float, step: float,
              algorithm: str, plots: bool = True, units: dict[str, str] | None = None, status: str = "ok",
              error: str | None = None, stop_time: float | None = None, stopped_at: float | None = None) -> dict:
    """summary.json (and the plots) of a run; returns the summary. A run that did not finish
    (status "failed" or "interrupted") says so, with the error and the time it stopped at; its
    statistics, design block (umpcosim.design, over every recorded row) and plots cover what it
    computed."""
    summary = {"case": case, "status": status}
    if error:
        summary["error"] = error
    if stopped_at is not None:
        summary["stopped_at"] = float(stopped_at)
    summary.update({
        "stop_time": float(stop_time if stop_time is not None else result["time"][-1]),
        "step_size": float(step),
        "algorithm": algorithm,
        "wall_time_s": wall,
    })
    if result is not None and len(result["time"]):
        summary.update(summarise(result))
        summary["units"] = {c: (units or {}).get(c, "") for c in result["columns"]}
    totals = result.get("monitor") if result is not None else None
    if totals is not None and totals["rows"] > 0:
        summary["design"] = design.design_summary(totals, parameters.get("cable", {}).get("breaking_load"))
    summary["parameters"] = {f"{i}.{k}": v for i, values in parameters.items() for k, v in sorted(values.items())}
    folders.write_whole(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    if plots and result is not None and len(result["time"]) > 1:
        from .plots import plot_cable_shape, plot_trajectory
        with folders.replacing(out / "trajectory.png") as tmp:
            plot_trajectory([(case, result["time"], result["data"], result["columns"])], tmp)
        with folders.replacing(out / "cable_shape.png") as tmp:
            plot_cable_shape([(case, result["last"])], tmp)
    summary["out"] = str(out)
    return summary


@dataclass(frozen=True)
class RunSettings:
    """What a run was asked for (run.json's "settings"), enough to run it again or resume it."""

    case: str = DEFAULT_CASE
    sets: tuple = ()
    stop_time: float | None = None
    step: float | None = None
    algorithm: str = "gauss-seidel"
    output_interval: float | None = None
    system_path: str | None = None
    checkpoint_every: float | None = None
    start: str = "paper"          # "equilibrium": `sets` holds the pose and static_start it gave

    def to_json(self) -> dict:
        return {**asdict(self), "sets": list(self.sets)}

    @classmethod
    def from_json(cls, data) -> "RunSettings":
        """From run.json; TypeError/ValueError for entries that are not those of a run."""
        if not isinstance(data, dict) or set(data) - {f.name for f in fields(cls)}:
            raise ValueError("not the settings of a run")
        return cls(**{**data, "sets": tuple(data.get("sets") or ())})


def run_case(case: str = DEFAULT_CASE, sets: list[str] | None = None, stop_time: float | None = None,
             step: float | None = None, algorithm: str = "gauss-seidel", out: str | Path | None = None,
             output_interval: float | None = None, plots: bool = True, progress: bool | None = None,
             system_path: str | Path | None = None, checkpoint_every: float | None = None,
             overwrite: bool = False, start: str = "paper") -> dict:
    """Run a named case with overrides; write results.csv, summary.json and the plots into out
    (default runs/CASE under the current folder).

    Everything is checked before the FMUs are built or run (`plan`); out must be empty of
    another run's files unless overwrite. out/run.json records the run's settings and status,
    and with checkpoint_every (s) out/checkpoint.ump is kept up to date, so that resume(out)
    can continue a killed run. A run that fails or is interrupted still writes summary.json
    (status, error, the time it stopped at) before its error is raised again.
    start="equilibrium": the run starts at the quasi-static equilibrium (start_sets)."""
    plan(case, sets, stop_time, step, output_interval, checkpoint_every, system_path)
    sets = start_sets(start, case, sets, stop_time, step, system_path)
    default = default_out(case, rotor_of(system_path), start)
    with claim_out(out if out is not None else default, overwrite, "run") as out:
        settings = RunSettings(case, tuple(sets or ()), stop_time, step, algorithm, output_interval,
                               str(Path(system_path).resolve()) if system_path else None, checkpoint_every, start)
        return _run(out, settings, ensure_built(), plots, progress, resume=None)


def rotor_of(system_path: str | Path | None) -> str:
    """The `--rotor` choice whose system is system_path (DEFAULT_ROTOR for None or another SSD)."""
    if system_path is None:
        return DEFAULT_ROTOR
    here = Path(system_path).resolve()
    return next((name for name, p in ROTORS.items() if p.resolve() == here), DEFAULT_ROTOR)


def default_out(case: str, rotor: str = DEFAULT_ROTOR, start: str = "paper", suffix: str = "") -> Path:
    """The default folder of a command: runs/CASE (run), runs/CASE_reference (suffix
    "_reference"), with the variant between them when it is not the default one: runs/CASE-turbine,
    runs/CASE-equilibrium (so that `run` and `run --rotor turbine` do not meet in one folder)."""
    variant = "".join(f"-{v}" for v, default in ((rotor, DEFAULT_ROTOR), (start, "paper")) if v != default)
    return Path("runs") / f"{case}{variant}{suffix}"


def resume(out: str | Path, plots: bool = True, progress: bool | None = None) -> dict:
    """Continue a run killed after its last checkpoint (`umpcosim run --resume DIR`)."""
    out = Path(out)
    if not out.is_dir():
        raise SimulationError(f"--resume {out}: not a checkpointed run folder (no such folder)")
    with folders.lock(out, "run --resume", "--resume"):
        try:
            record = json.loads((out / "run.json").read_text())
            settings = RunSettings.from_json(record["settings"])
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise SimulationError(f"--resume {out}: not a checkpointed run folder (run.json: {e})") from None
        if record.get("status") not in ("running", "interrupted", "failed"):
            raise SimulationError(f"--resume {out}: that run has finished (status {record.get('status')!r}); "
                                  "nothing to resume")
        if not (out / CHECKPOINT_FILE).exists():
            raise SimulationError(f"--resume {out}: no {CHECKPOINT_FILE} to resume from (the run was started "
                                  "without --checkpoint-every, or ended before its first checkpoint)")
        from .master import load_checkpoint
        from .recording import results_problem
        problem = results_problem(out / "results.csv", load_checkpoint(out / CHECKPOINT_FILE))
        if problem:
            raise SimulationError(f"--resume {out}: {problem}; resume continues the file as the run left it "
                                  "(restore it, or start the run again with --overwrite)")
        return _run(out, settings, ensure_built(), plots, progress, resume=out / CHECKPOINT_FILE)


def _write_record(out: Path, settings: RunSettings, status: str, **extra):
    folders.write_whole(out / "run.json", json.dumps({"status": status, "settings": settings.to_json(), **extra},
                                                     indent=2) + "\n")


def finish_run(out: Path, case: str, run, parameters: dict, grid, algorithm: str, plots: bool, units: dict,
               record=None) -> dict:
    """Call run() (a Result) and write the run's summary.json and plots into out; returns the
    summary. A run that fails or is interrupted (a SimulationError carrying what it recorded)
    gets its summary too, status "failed" or "interrupted", and the error is raised again with
    `.out` set; a summary that cannot be written is an OutputError. record(status, **details),
    if given, is told the outcome (run.json). parameters: the run's {instance: {name: value}},
    read when the summary is written."""
    from .errors import OutputError
    wall = time.perf_counter()
    try:
        result = run()
    except SimulationError as e:
        if e.result is None and type(e) is SimulationError:
            raise                                   # refused before the first row: nothing to summarise
        status = "interrupted" if isinstance(e, Interrupted) else "failed"
        e.out = out
        try:
            if record is not None:
                record(status, error=str(e), stopped_at=e.time)
            write_run(out, case, e.result, parameters, time.perf_counter() - wall, grid.h, algorithm,
                      plots and not isinstance(e, OutputError), units, status, str(e), grid.stop, e.time)
        except OSError:
            pass                                    # a full disk: the error raised says what matters
        raise
    wall = time.perf_counter() - wall
    try:
        summary = write_run(out, case, result, parameters, wall, grid.h, algorithm, plots, units)
        if record is not None:
            record("ok")
    except OSError as e:
        what = Path(e.filename).name if e.filename else "the summary or the plots"
        error = OutputError(f"cannot write {out / what if e.filename else what + ' into ' + str(out)}: "
                            f"{e.strerror or e} (results.csv is complete)")
        error.errno, error.filename, error.out = e.errno, e.filename, out
        if record is not None:
            try:
                record("failed", error=str(error), stopped_at=grid.stop)
            except OSError:
                pass
        raise error from None
    return summary


def _run(out: Path, st: RunSettings, fmu_dir: Path, plots: bool, progress, resume) -> dict:
    system = load_system(st.system_path or SSP_DIR, fmu_dir=fmu_dir)
    sim = Simulation(system, overrides(system, st.case, st.sets))
    _write_record(out, st, "running")

    def run():
        return sim.run(stop_time=st.stop_time, step_size=st.step, algorithm=st.algorithm,
                       results_csv=out / "results.csv", output_interval=st.output_interval, progress=progress,
                       checkpoint=out / CHECKPOINT_FILE if st.checkpoint_every else None,
                       checkpoint_every=st.checkpoint_every, resume=resume)
    try:
        return finish_run(out, st.case, run, sim.parameters, sim.time_grid(st.stop_time, st.step, st.output_interval),
                          st.algorithm, plots, units_of(system),
                          record=lambda status, **details: _write_record(out, st, status, **details))
    except SimulationError as e:
        if e.result is None and type(e) is SimulationError and resume is None:
            for name in ("run.json", "results.csv"):   # refused before the first row: leave no trace
                (out / name).unlink(missing_ok=True)
        raise
