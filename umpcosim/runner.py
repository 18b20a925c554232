"""One complete run with its files (results, summary, plots), the checks before it, and its
output folder: `umpcosim run` (run_case, resume), `umpcosim reference` (run_reference, the
system as one ODE: umpcosim.reference) and `umpcosim modes` (run_modes: umpcosim.modes). The
cases and the parameter values they run are umpcosim.parameters', what a run will cost
umpcosim.estimate's.

An output folder holds the files of one run only (`claim_out`).
"""
from __future__ import annotations

import json
import math
import os
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np

from . import design, folders, moorings, paths, ssp
from .errors import Interrupted, SimulationError, StepFailure
from .estimate import check_space, estimate
from .master import Simulation, load_system, time_grid
from .parameters import _text, case_label, overrides, parameter_values, parse_sets, resolve_case
from .ump import mooring_lines
from .packed import interface
from .packed.physics import line_types
from .ssp import units_of
# imported from here by the tests, the benchmarks and the validation scripts
from .parameters import case_names, case_parameters, checked_sets, distribute, linked, typed_value  # noqa: F401

SSP_DIR = paths.SSP_DIR
DEFAULT_CASE = "paper_n1000_u0514"
# `--rotor`: the paper's rotor (Rotor.fmu) or the physical turbine (Turbine.fmu); `--mooring`: a
# layout of umpcosim.moorings (single, bridle, spread) or a folder holding a SystemStructure.ssd
# (umpcosim import-moordyn makes one). The default system is ssp/, every other choice of the two
# the SSD variant ssp/variants/NAME/ (ssp.variant_name: turbine, bridle, spread-turbine, ...).
ROTORS = tuple(ssp.ROTOR_MODELS)
DEFAULT_ROTOR = ssp.DEFAULT_ROTOR
MOORINGS = tuple(moorings.LAYOUTS)
DEFAULT_MOORING = moorings.DEFAULT_LAYOUT


def system_folder(rotor: str = DEFAULT_ROTOR, mooring: str = DEFAULT_MOORING) -> Path:
    """The system description folder of a `--rotor` and a `--mooring` choice."""
    if rotor not in ROTORS:
        raise SimulationError(f"--rotor {rotor!r}: not one of {', '.join(ROTORS)}")
    if mooring in MOORINGS:
        name = ssp.variant_name(mooring, rotor)
        return SSP_DIR if name is None else SSP_DIR / "variants" / name
    folder = Path(mooring)
    if not (folder / "SystemStructure.ssd").is_file():
        raise SimulationError(f"--mooring {mooring!r}: not one of {', '.join(MOORINGS)}, nor a folder holding a "
                              f"SystemStructure.ssd (umpcosim import-moordyn writes one)")
    if rotor != DEFAULT_ROTOR:
        raise SimulationError(f"--rotor {rotor} with --mooring {mooring}: the folder's system has its own rotor; "
                              f"a layout folder runs with the paper's rotor")
    return folder


CHECKPOINT_FILE = "checkpoint.ump"
# the files a run writes into its folder: a folder that holds any of them holds a run
RUN_FILES = ("results.csv", "summary.json", "trajectory.png", "cable_shape.png", "run.json", CHECKPOINT_FILE,
             CHECKPOINT_FILE + ".tmp", "modes.json")
STARTS = ("paper", "equilibrium")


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
SAID: list[str] = []                # warnings said on stderr already, which the FMUs' own need not repeat


def warn_about_the_cache() -> None:
    """A read-only cache (a pre-built, shared one): the FMUs find their compiled code there but
    numba, unable to write it, compiles again into each run's temporary folder, 13-14 s instead
    of 0.5 s. One line on stderr says so and how to point the cache elsewhere."""
    if _CACHE_CHECKED:
        return
    _CACHE_CHECKED.append(True)
    from .packed.physics.jit import cache_problem, cache_warning
    folder = paths.cache_dir() / "numba"
    problem = cache_problem(folder)
    if problem:
        import sys
        SAID.append(cache_warning(folder, problem))
        try:
            print(f"umpcosim: warning: {SAID[-1]}", file=sys.stderr, flush=True)
        except (OSError, ValueError):
            pass


SWEEP_FILES = ("sweep.json", "sweep.csv")     # a folder that holds either holds a sweep (umpcosim.sweep)


NAME_MAX = 255       # bytes in one name of a path (Linux, macOS, Windows file systems alike)


def check_names(out: str | Path, option: str = "--out") -> None:
    """SimulationError for a path with a name longer than a file system takes (NAME_MAX bytes)."""
    long = [part for part in Path(out).parts if len(os.fsencode(part)) > NAME_MAX]
    if long:
        raise SimulationError(f"{option}: a folder name of {len(os.fsencode(long[0]))} bytes ({long[0][:20]}...); "
                              f"a file system takes at most {NAME_MAX} per name")


@contextmanager
def claim_out(out: str | Path, overwrite: bool = False, what: str = "run", option: str = "--out"):
    """The output folder, made and checked writable, locked (umpcosim.folders.lock) before its
    files are looked at and until the block ends: a second command into it is refused in one
    line, whenever it starts. Refused: a file; a folder that holds another run's files
    (RUN_FILES), unless overwrite, which removes those files first; a folder that holds a sweep
    (SWEEP_FILES), --overwrite or not."""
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
    check_names(out, option)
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


def summarise(result, window: float = 100.0) -> dict:
    """Final value, mean and half peak-to-peak over the last `window` s of the kept columns
    (the whole run when it is shorter): the rows at or after t_end - window. `summary_window_s`
    is the time from the first of them to the last (less than `window` when the rows' interval
    does not divide it), `summary_window` says which it is: "last 100 s" for a run of `window`
    s or longer, "whole run" for a shorter one."""
    t = result.get("window_time", result["time"])
    start = result["time"][0]                      # the run's first row (the kept rows begin with it)
    data = result.get("window_data", result["data"])
    mask = t >= t[-1] - window - 1e-9
    final, mean, amp = {}, {}, {}
    for j, name in enumerate(result["columns"]):
        col = data[:, j]
        final[name] = float(col[-1])
        mean[name] = float(np.mean(col[mask]))
        amp[name] = float(0.5 * (np.max(col[mask]) - np.min(col[mask])))
    return {"final": final, "mean_last_100s": mean, "amplitude_last_100s": amp,
            "summary_window_s": float(t[-1] - t[mask][0]),
            "summary_window": f"last {window:g} s" if t[-1] - start >= window - 1e-9 else "whole run"}


def cable_instances(system: ssp.System) -> list[str]:
    """The instances of the system whose FMU is Cable.fmu."""
    return [name for name, comp in system.components.items() if Path(comp.source).stem == "Cable"]


def resolved_cable(parameters: dict[str, dict], instance: str = "cable") -> dict | None:
    """The resolved parameters of a run's cable `instance` (line_types.resolve: the line's mass,
    diameter, EA, breaking load and coefficients from its line_type, with `material`,
    `axial_stiffness` and `wet_weight`), from the run's {instance: {name: value}} (the SSD's
    values with the case's and the --set ones over them: parameter_values, Simulation.parameters)
    over the declared defaults; None if the run has no such instance. SimulationError, in one
    line naming the parameter, for a line the catalogue refuses."""
    if instance not in parameters:
        return None
    try:
        return line_types.resolve(dict(interface.parameters(interface.CABLE), **parameters[instance]))
    except ValueError as e:
        raise SimulationError(f"{instance}.{e}") from None


# summary.json's `line`: the resolved cable line's properties, the key names carrying the unit
LINE_KEYS = {"mass_per_length": "mass_per_length_kg_m", "diameter": "diameter_m", "axial_stiffness": "axial_stiffness_N",
             "wet_weight": "wet_weight_N_m", "breaking_load": "breaking_load_N", "cd_normal": "cd_normal",
             "cd_tangential": "cd_tangential", "ca_normal": "ca_normal", "ca_tangential": "ca_tangential"}


def line_summary(line: dict) -> dict:
    """summary.json's `line` of a resolved cable (resolved_cable): line_type, material, the nominal
    diameter (null for the paper's line, which has none) and the properties the run used."""
    catalogue = line["line_type"] != line_types.DEFAULT_LINE_TYPE
    return {"line_type": line["line_type"], "material": line["material"],
            "nominal_diameter_m": float(line["nominal_diameter"]) if catalogue else None,
            **{key: float(line[name]) for name, key in LINE_KEYS.items()}}


def check_lines(system: ssp.System, params: dict[str, dict]) -> None:
    """Refuse (SimulationError, one line) a cable whose line_type the catalogue does not know, a
    nominal diameter out of its range, or a parameter the line type sets given as well (params:
    the case's and the --set values, `overrides`: given at all, even at its default value)."""
    values = parameter_values(system, params)
    for inst in cable_instances(system):
        line = resolved_cable(values, inst)
        if line is None or line["line_type"] == line_types.DEFAULT_LINE_TYPE:
            continue
        given = [n for n in line_types.set_by(line["line_type"]) if n in params.get(inst, {})]
        if given:
            name = given[0]
            unit = interface.by_name(interface.CABLE)[name].unit
            unit = "" if unit in ("", "1") else f" {unit}"
            raise SimulationError(f"{inst}.{name} is given ({_text(params[inst][name])}{unit}) with {inst}.line_type = "
                                  f"{line['line_type']!r}, which sets it from MoorPy's line property database "
                                  f"({line[name]:.6g}{unit} at nominal_diameter = {line['nominal_diameter']:g} m): "
                                  f"give one of them")


OPTION_NAMES = ("--stop-time", "--step", "--output-interval")


def plan(case: str = DEFAULT_CASE, sets: list[str] | None = None, stop_time: float | None = None,
         step: float | None = None, output_interval: float | None = None, checkpoint_every: float | None = None,
         system_path: str | Path | None = None):
    """The checks every command makes before anything runs: the system description, the case,
    the names and values of the overrides, and the time grid. Returns (system, overrides, grid);
    raises SimulationError with one line naming what is wrong."""
    system = ssp.read_ssd(system_path or SSP_DIR)
    params = overrides(system, case, sets)
    check_lines(system, params)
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
        if item.partition("=")[0].rpartition(".")[2] == "static_start":
            raise SimulationError(f"{option} {item}: --start equilibrium sets every line's static_start=true itself")
    from .equilibrium import check_rotor
    check_rotor(Path(system.components["rotor"].source).stem, "--start equilibrium")


def start_sets(start: str, case: str, sets: list[str] | None, stop_time=None, step=None, system_path=None) -> list[str]:
    """The --set items of a run that starts as `start` asks: "paper" (the initial pose, the
    straight line) adds none; "equilibrium" the platform's equilibrium pose (platform.initial.*),
    static_start=true of every line (cable.static_start=true for the single one) and, unless one is
    given, rotor.ripple_ramp=EQUILIBRIUM_RIPPLE_RAMP (umpcosim.equilibrium; EquilibriumError if there
    is none)."""
    sets = list(sets or ())
    if start == "paper":
        return sets
    system, params, _grid = plan(case, sets, stop_time, step, system_path=system_path)
    check_start(start, system, sets)
    from .equilibrium import find
    _system, eq = find(parameter_values(system, params), "--start equilibrium", Path(system.components["rotor"].source).stem,
                       lines=mooring_lines(system))
    ramp = [] if "ripple_ramp" in params.get("rotor", {}) else [f"rotor.ripple_ramp={EQUILIBRIUM_RIPPLE_RAMP:g}"]
    return sets + eq.initial_sets() + [f"{inst}.static_start=true" for inst, _ in mooring_lines(system)] + ramp


# The ripple's ramp (s) of a run started at the equilibrium (rotor.ripple_ramp, unless the case or
# a --set gives one): its first 10 s then stay within 1 mm in X and 0.01 deg in roll of the start
# (docs/physics.md section 9.5; tests/test_start_equilibrium.py)
EQUILIBRIUM_RIPPLE_RAMP = 60.0


def _angle_text(rad: float) -> str:
    """An angle in degrees within (-180, 180], with the whole turns said apart."""
    deg = math.degrees(rad)
    turns = math.ceil((deg - 180.0) / 360.0)       # the whole turns that leave rest in (-180, 180]
    rest = deg - 360.0 * turns
    return f"{rest:.3f} deg" + (f" (+{turns} turns)" if turns > 0 else f" ({turns} turns)" if turns else "")


def _design_of(totals: dict | None, parameters: dict[str, dict]) -> dict:
    """summary.json's `design`, `design_whole_run` and `line` of a run's monitor totals (the one
    line `cable`), or, with several lines (design.LinesAccumulator), also `design_lines` (each line's
    two blocks) and `lines` (each line's properties), `design` and `design_whole_run` then being
    the blocks of the most loaded line (design.most_loaded), which their `line` names."""
    per_line = totals["lines"] if totals is not None and "lines" in totals else {design.LINE: totals}
    resolved = {}
    for inst in per_line:
        try:
            resolved[inst] = resolved_cable(parameters, inst)
        except SimulationError:  # a line the Cable FMU refused, which the run's error says: none to report
            resolved[inst] = None
    blocks = {inst: design.design_blocks(t, parameters.get(inst, {}) if resolved[inst] is None else resolved[inst], inst)
              for inst, t in per_line.items() if t is not None and t["whole"]["rows"] > 0}
    out = {}
    if blocks:
        window = design.most_loaded({inst: b[0] for inst, b in blocks.items()})
        whole = design.most_loaded({inst: b[1] for inst, b in blocks.items()})
        out["design"], out["design_whole_run"] = blocks[window][0], blocks[whole][1]
    if len(per_line) > 1:
        out["design_lines"] = {inst: {"design": d, "design_whole_run": w} for inst, (d, w) in blocks.items()}
        out["lines"] = {inst: line_summary(line) for inst, line in resolved.items() if line is not None}
    line = resolved[out["design"]["line"] if blocks else next(iter(per_line))]
    if line is not None:
        out["line"] = line_summary(line)
    return out


def write_run(out: Path, case: str, result, parameters: dict[str, dict], wall: float, step: float,
              algorithm: str, plots: bool = True, units: dict[str, str] | None = None, status: str = "ok",
              error: str | None = None, stop_time: float | None = None, stopped_at: float | None = None,
              warnings: list[dict] | None = None) -> dict:
    """summary.json (and the plots) of a run; returns the summary. A run that did not finish
    (status "failed" or "interrupted") says so, with the error and the time it stopped at; its
    statistics, design blocks (umpcosim.design: the steady window, the whole run) and plots cover what it
    computed. warnings: what the FMUs warned about (Simulation.fmu_warnings), the summary's
    `warnings` (none for a run without FMUs)."""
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
    if warnings is not None:
        summary["warnings"] = warnings
    if result is not None and len(result["time"]):
        summary.update(summarise(result))
        summary["units"] = {c: (units or {}).get(c, "") for c in result["columns"]}
    summary.update(_design_of(result.get("monitor") if result is not None else None, parameters))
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
    settle: float | None = None   # the design window's start after t0 (s); None: design.settle_time's rule

    def to_json(self) -> dict:
        return {**asdict(self), "sets": list(self.sets)}

    @classmethod
    def from_json(cls, data) -> "RunSettings":
        """From run.json; TypeError/ValueError for entries that are not those of a run."""
        if not isinstance(data, dict) or set(data) - {f.name for f in fields(cls)}:
            raise ValueError("not the settings of a run")
        return cls(**{**data, "sets": tuple(data.get("sets") or ())})


STEP_CHECKED_ABOVE = 0.2   # s: shorter macro steps are not checked (the check linearises the system, about 0.5 s)
STEP_FRACTION = 10         # a macro step above 1/STEP_FRACTION of the shortest platform natural period is warned of


def step_warning(system: ssp.System, params: dict[str, dict], h: float) -> str | None:
    """A warning when the macro step h is above a tenth of the shortest natural period of the
    platform's modes about the equilibrium (umpcosim.modes.analyse, as `umpcosim modes`), else
    None. The platform steps with the line's and the rotor's loads held over the macro step (an
    explicit coupling); the line's own axial mode is integrated inside the Cable FMU and is not
    the limit, the fastest coupled platform mode is (docs/physics.md, the macro step). Steps up
    to STEP_CHECKED_ABOVE are not checked, nor a case without an equilibrium."""
    if not h > STEP_CHECKED_ABOVE:
        return None
    from .modes import analyse
    try:
        result = analyse(parameter_values(system, params), lines=mooring_lines(system))
    except (SimulationError, ValueError, ArithmeticError, np.linalg.LinAlgError):
        return None
    modes = [m for m in result["platform_modes"] if m["natural_period_s"]]
    if not modes:
        return None
    fastest = min(modes, key=lambda m: m["natural_period_s"])
    period = fastest["natural_period_s"]
    if h <= period / STEP_FRACTION:
        return None
    return (f"warning: --step {h:g} s is more than a {'tenth' if STEP_FRACTION == 10 else f'1/{STEP_FRACTION}'} of "
            f"the shortest natural period of the platform's modes, {period:.4g} s ({fastest['label']}, as umpcosim "
            f"modes gives it): the loads held over a step follow that mode poorly or not at all; use --step "
            f"{period / STEP_FRACTION:.2g} or less")


def run_case(case: str = DEFAULT_CASE, sets: list[str] | None = None, stop_time: float | None = None,
             step: float | None = None, algorithm: str = "gauss-seidel", out: str | Path | None = None,
             output_interval: float | None = None, plots: bool = True, progress: bool | None = None,
             system_path: str | Path | None = None, checkpoint_every: float | None = None,
             overwrite: bool = False, start: str = "paper", space_check: bool = True, notify=None,
             settle: float | None = None) -> dict:
    """Run a named case with overrides; write results.csv, summary.json and the plots into out
    (default runs/CASE under the current folder).

    Everything is checked before the FMUs are built or run (`plan`); out must be empty of
    another run's files unless overwrite. out/run.json records the run's settings and status,
    and with checkpoint_every (s) out/checkpoint.ump is kept up to date, so that resume(out)
    can continue a killed run. A run that fails or is interrupted still writes summary.json
    (status, error, the time it stopped at) before its error is raised again.
    start="equilibrium": the run starts at the quasi-static equilibrium (start_sets).
    settle: the design block's window starts settle s after t0 (design.settle_time; 0 <= settle <
    the run's length). A run whose results.csv would not fit the free space of its folder is refused unless not
    space_check (check_space); notify(text), if given, is told the estimate of a large run
    (Estimate.large) and a macro step too long for the platform's modes (step_warning, the
    paper's rotor only) before it starts."""
    case = resolve_case(case)
    system, params, grid = plan(case, sets, stop_time, step, output_interval, checkpoint_every, system_path)
    check_settle(grid, start, settle)
    mooring, rotor = variant_of(system_path)
    out = out if out is not None else default_out(case_label(case), rotor, start, mooring=mooring)
    est = estimate(system, params, grid)
    if space_check:
        check_space(out, est, overwrite)
    if notify is not None and rotor == DEFAULT_ROTOR:   # the paper's rotor, whose equilibrium modes computes
        warning = step_warning(system, params, grid.h)
        if warning:
            notify(warning)
    sets = start_sets(start, case, sets, stop_time, step, system_path)
    with claim_out(out, overwrite, "run") as out:
        if notify is not None and est.large:
            notify(est.text(out))
        settings = RunSettings(case, tuple(sets or ()), stop_time, step, algorithm, output_interval,
                               str(Path(system_path).resolve()) if system_path else None, checkpoint_every, start,
                               settle)
        return _run(out, settings, ensure_built(), plots, progress, resume=None)


def check_settle(grid, start: str, settle: float | None) -> None:
    """SimulationError (one line) for a --settle outside [0, the run's length)."""
    try:
        design.settle_time(grid.t0, grid.stop, start, settle)
    except ValueError as e:
        raise SimulationError(str(e)) from None


def variant_of(system_path: str | Path | None) -> tuple[str, str]:
    """The (`--mooring`, `--rotor`) choices whose system is system_path: the defaults for None, a
    folder's own path as its mooring for an SSD that is none of ours (a layout folder)."""
    if system_path is None:
        return DEFAULT_MOORING, DEFAULT_ROTOR
    here = Path(system_path).resolve()
    if here == SSP_DIR.resolve():
        return DEFAULT_MOORING, DEFAULT_ROTOR
    for name, (mooring, rotor) in ssp.VARIANTS.items():
        if (SSP_DIR / "variants" / name).resolve() == here:
            return mooring, rotor
    return str(system_path), DEFAULT_ROTOR


def default_out(case: str, rotor: str = DEFAULT_ROTOR, start: str = "paper", suffix: str = "",
                mooring: str = DEFAULT_MOORING) -> Path:
    """The default folder of a command: runs/CASE (run), runs/CASE_reference (suffix
    "_reference"), with the variant between them when it is not the default one: runs/CASE-bridle,
    runs/CASE-turbine, runs/CASE-equilibrium, runs/CASE-spread-turbine-equilibrium (so that `run` and
    `run --rotor turbine` do not meet in one folder); a layout folder's name stands for its mooring."""
    mooring = mooring if mooring in MOORINGS else Path(mooring).name
    variant = "".join(f"-{v}" for v, default in ((mooring, DEFAULT_MOORING), (rotor, DEFAULT_ROTOR), (start, "paper"))
                      if v != default)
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
               record=None, warnings=None) -> dict:
    """Call run() (a Result) and write the run's summary.json and plots into out; returns the
    summary. A run that fails or is interrupted (a SimulationError carrying what it recorded)
    gets its summary too, status "failed" or "interrupted", and the error is raised again with
    `.out` set; a summary that cannot be written is an OutputError. record(status, **details),
    if given, is told the outcome (run.json). parameters: the run's {instance: {name: value}},
    read when the summary is written. warnings(), if given, is what the FMUs warned about
    (Simulation.fmu_warnings): the summary's `warnings`, and `.warnings` of an error raised
    after the run started."""
    from .errors import OutputError
    wall = time.perf_counter()
    try:
        result = run()
    except SimulationError as e:
        if warnings is not None:
            e.warnings = warnings()
        if e.result is None and type(e) is SimulationError:
            raise                                   # refused before the first row: nothing to summarise
        status = "interrupted" if isinstance(e, Interrupted) else "failed"
        e.out = out
        try:
            if record is not None:
                record(status, error=str(e), stopped_at=e.time)
            write_run(out, case, e.result, parameters, time.perf_counter() - wall, grid.h, algorithm,
                      plots and not isinstance(e, OutputError), units, status, str(e), grid.stop, e.time,
                      e.warnings)
        except OSError:
            pass                                    # a full disk: the error raised says what matters
        raise
    wall = time.perf_counter() - wall
    try:
        summary = write_run(out, case, result, parameters, wall, grid.h, algorithm, plots, units,
                            warnings=warnings() if warnings is not None else None)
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


def coupling_hint(parameters: dict[str, dict], rotor: str, h: float) -> str | None:
    """Why a run whose step failed probably failed, when its rotor's loads follow the hub's motion
    (relative_inflow) too steeply for the platform's mass at the macro step h, and what works
    (else None). The thrust T = T_max (u/U)^2 at most changes by c = 2 T_max / U per m/s of the
    hub's surge; the loads are held over a step (an explicit coupling), which the platform's surge
    mass m follows only for steps below about 2 m / c. (Seen with `--rotor turbine --set
    rotor.rotor_diameter=30`: at 0.05 s the hub reaches 2 m/s in one step and the cable fails in
    the next; at 0.01 s the run goes through, as at 0.002 s.)"""
    try:
        from .reference import CoupledSystem
        system = CoupledSystem(parameters, rotor)
        p = system.p["rotor"]
        if not p.get("relative_inflow"):
            return None
        model = system.rotor
        if rotor == "Turbine":
            speed = model.current
            thrust = 0.5 * model.rho * model.area * float(np.max(model.table[:, 2])) * speed ** 2
            what = f"rotor_diameter {p['rotor_diameter']:g} m"
        else:
            speed = model.current
            thrust = model.thrust0 * (1.0 + abs(model.thrust_ripple)) * (speed / model.u_ref) ** 2
            what = f"mean_thrust {model.thrust0:g} N"
        mass = float(system.platform.m_body[0, 0] + system.platform.m_added[0, 0])
        stiffness = 2.0 * thrust / abs(speed)
        limit = 2.0 * mass / stiffness
    except (ValueError, ArithmeticError, KeyError, TypeError, ZeroDivisionError):
        return None
    if not (math.isfinite(limit) and h > limit):
        return None
    smaller = h / math.ceil(h / limit)
    return (f"the likely cause: the rotor's thrust, up to about {_force_text(thrust)} ({what}), changes by about "
            f"{_force_text(stiffness)} per m/s of the hub's motion (relative_inflow), too steeply for the platform's "
            f"{mass:.4g} kg at --step {h:g} s (loads held over a step follow it below about {limit:.2g} s): "
            f"try --step {smaller:.3g} or less, or a smaller rotor")


def _force_text(n: float) -> str:
    return f"{n / 1e3:.3g} kN" if abs(n) >= 1e3 else f"{n:.3g} N"


def _run(out: Path, st: RunSettings, fmu_dir: Path, plots: bool, progress, resume) -> dict:
    system = load_system(st.system_path or SSP_DIR, fmu_dir=fmu_dir)
    sim = Simulation(system, overrides(system, st.case, st.sets))
    grid = sim.time_grid(st.stop_time, st.step, st.output_interval)
    sim.wiring = replace(sim.wiring, monitor=design.monitor(sim.parameters, Path(system.components["rotor"].source).stem,
                                                            grid.t0, grid.stop, st.start, st.settle,
                                                            tuple(inst for inst, _ in mooring_lines(system))))
    _write_record(out, st, "running")

    def run():
        try:
            return sim.run(stop_time=st.stop_time, step_size=st.step, algorithm=st.algorithm,
                           results_csv=out / "results.csv", output_interval=st.output_interval, progress=progress,
                           checkpoint=out / CHECKPOINT_FILE if st.checkpoint_every else None,
                           checkpoint_every=st.checkpoint_every, resume=resume)
        except StepFailure as e:          # in the user's terms, when the coupling is the likely cause
            hint = coupling_hint(sim.parameters, Path(system.components["rotor"].source).stem,
                                 sim.time_grid(st.stop_time, st.step, st.output_interval).h)
            if hint:
                e.args = (f"{e.args[0] if e.args else e}; {hint}",)
            raise
    try:
        return finish_run(out, st.case, run, sim.parameters, sim.time_grid(st.stop_time, st.step, st.output_interval),
                          st.algorithm, plots, units_of(system),
                          record=lambda status, **details: _write_record(out, st, status, **details),
                          warnings=sim.fmu_warnings)
    except SimulationError as e:
        if e.result is None and type(e) is SimulationError and resume is None:
            for name in ("run.json", "results.csv"):   # refused before the first row: leave no trace
                (out / name).unlink(missing_ok=True)
        raise


def run_reference(case: str, sets: list[str] | None = None, stop_time: float | None = None,
                  step: float | None = None, out: str | Path | None = None, plots: bool = True,
                  rtol: float = 1e-8, atol: float = 1e-9, overwrite: bool = False, progress: bool | None = None,
                  start: str = "paper", rotor: str = "paper", space_check: bool = True, notify=None,
                  mooring: str = DEFAULT_MOORING) -> dict:
    """`umpcosim reference`: the case as one ODE; writes results.csv, summary.json and plots
    (default folder runs/CASE_reference under the current folder, runs/CASE-turbine_reference and
    so on for the variants: default_out). The same checks as `umpcosim run` come first (plan),
    and the same refusals of a folder of another run; start="equilibrium" as in run_case; rotor:
    "paper" or "turbine" (ROTORS); mooring: a layout or a layout folder (system_folder);
    space_check and notify as in run_case (reference.reference_estimate)."""
    from .reference import CoupledSystem, integrate, model_name, reference_estimate
    if not (isinstance(rtol, (int, float)) and math.isfinite(rtol) and 0 < rtol < 1):
        raise SimulationError(f"--rtol {rtol!r} must be a number between 0 and 1 (exclusive)")
    case = resolve_case(case)
    folder = system_folder(rotor, mooring)
    sets = start_sets(start, case, sets, stop_time, step, system_path=folder)
    system_desc, overrides, grid = plan(case, sets, stop_time, step, system_path=folder)
    params = parameter_values(system_desc, overrides)
    lines = mooring_lines(system_desc)
    rotor_model = model_name(system_desc.components["rotor"])
    try:
        coupled = CoupledSystem(params, rotor_model, lines)
        coupled.initial_state()
    except ValueError as e:           # a kernel refused its parameters (the FMUs' initialisation check)
        raise SimulationError(str(e)) from None
    window = design.monitor(coupled.p, rotor_model, grid.t0, grid.stop, start, lines=tuple(i for i, _ in lines))
    out = out if out is not None else default_out(case_label(case), rotor, start, "_reference", mooring)
    est = reference_estimate(coupled, grid)
    if space_check:
        check_space(out, est, overwrite)
    algorithm = f"reference (Radau, rtol {rtol:g})"
    with claim_out(out, overwrite, "reference") as out:
        if notify is not None and est.large:
            notify(est.text(out))
        return finish_run(out, case, lambda: integrate(coupled, grid, rtol=rtol, atol=atol,
                                                       results_csv=out / "results.csv", progress=progress,
                                                       monitor=window),
                          coupled.p, grid, algorithm, plots, units_of(system_desc))


def run_modes(case: str, sets: list[str] | None = None, out: str | Path | None = None,
              overwrite: bool = False, mooring: str = DEFAULT_MOORING) -> tuple[dict, list[str]]:
    """`umpcosim modes`: the analysis of a case with overrides and a mooring (a layout or a layout
    folder: system_folder), written to out/modes.json (default runs/CASE_modes,
    runs/CASE-bridle_modes, ...; the folder rules of `umpcosim run`). Returns (result, lines)."""
    from .errors import OutputError
    from .folders import write_whole
    from .modes import analyse, table
    case = resolve_case(case)
    system_desc, overrides, _grid = plan(case, sets, system_path=system_folder(mooring=mooring))
    result = analyse(parameter_values(system_desc, overrides), mooring_lines(system_desc))
    record = {"case": case, "sets": list(sets or ()), "mooring": mooring,
              **{k: v for k, v in result.items() if k not in ("system", "eq")},
              "parameters": {f"{i}.{k}": v for i, vals in result["system"].p.items() for k, v in sorted(vals.items())}}
    out = out if out is not None else default_out(case_label(case), suffix="_modes", mooring=mooring)
    with claim_out(out, overwrite, "modes") as out:
        try:
            write_whole(out / "modes.json", json.dumps(record, indent=2) + "\n")
        except OSError as e:
            raise OutputError(f"cannot write {out / 'modes.json'}: {e.strerror or e}") from None
    return result, table(result) + [f"written to {out}/modes.json"]
