"""Cases, parameter overrides and one complete run with its files (results, summary, plots).

Values given as text (`--set`, `--grid`) are parsed by the type the variable is declared with
and checked against its declared range before anything runs (`distribute`): a Boolean takes
true/false/1/0/yes/no/on/off in any case, an Integer a whole number, a Real a finite number.
An output folder holds the files of one run only (`prepare_out`).
"""
from __future__ import annotations

import difflib
import json
import math
import os
import re
import shutil
import stat
import time
import unicodedata
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np

from . import design, folders, moorings, paths, ssp
from .errors import Interrupted, SimulationError, StepFailure
from .master import Simulation, load_system, time_grid
from .ump import mooring_lines
from .physics import interface, line_types

SSP_DIR = paths.SSP_DIR
CASES_DIR = paths.CASES_DIR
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


def rotor_system(rotor: str) -> Path:
    """The system description folder of a `--rotor` choice with the single line."""
    return system_folder(rotor)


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


def typed_value(kind: str, value, what: str, unit: str = ""):
    """value (text from the command line, or a Python value) as the FMI type `kind`; a
    SimulationError naming `what` if it is not one. A text is read as the SSP reads its type
    (ssp.xs_double, ssp.xs_int; a Boolean also takes yes/no, on/off in any case); `unit`, the
    variable's, goes into the hint for a text that is not a number (number_hint)."""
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
    if text is not None:                 # text: exactly the SSP's text form of the type (xs:int, xs:double)
        try:
            number = ssp.xs_int(value) if kind == "Integer" else ssp.xs_double(value)
        except ValueError:
            if kind == "Integer" and _XS_INT_DIGITS.fullmatch(value.strip(" \t\r\n")):
                raise SimulationError(f"{what}: {value!r} is outside the range of an Integer "
                                      f"({ssp.XS_INT_RANGE[0]} to {ssp.XS_INT_RANGE[1]})") from None
            if kind == "Integer" and _is_double(value):
                raise SimulationError(f"{what}: {value!r} is not an Integer (a whole number: digits 0-9 with an "
                                      "optional sign, no point or exponent)") from None
            raise SimulationError(f"{what}: {value!r} is not a number" + (" (an Integer is expected)" if kind == "Integer"
                                  else "") + number_hint(value, unit)) from None
        if not math.isfinite(number):
            raise SimulationError(f"{what}: {value!r} is not a finite number")
        return number
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = None
    if isinstance(value, bool) or number is None:
        raise SimulationError(f"{what}: {value!r} is not a number (an {kind} is expected)"
                              if kind == "Integer" else f"{what}: {value!r} is not a number")
    if kind == "Integer":
        if not math.isfinite(number) or number != int(number):
            raise SimulationError(f"{what}: {value!r} is not a whole number (an Integer is expected)")
        return int(number)
    if not math.isfinite(number):
        raise SimulationError(f"{what}: {value!r} is not a finite number")
    return number


_XS_INT_DIGITS = re.compile(r"[+-]?[0-9]+")


def _is_double(text: str) -> bool:
    try:
        ssp.xs_double(text)
        return True
    except ValueError:
        return False


def number_hint(text: str, unit: str = "") -> str:
    """What to write instead of a text that is not a number, as ' (...)', or '' when nothing
    plausible was meant: a decimal comma, digit separators, other digits than 0-9, a unit
    written after the number."""
    t = text.strip()
    if not t:
        return ""
    unit_text = f"in {unit}" if unit not in ("", "1") else "without a unit"
    digits = "".join(str(unicodedata.digit(c)) if c.isdigit() and not c.isascii() else c for c in t)
    if digits != t and _is_double(digits):
        return f" (write the digits 0-9: {digits})"
    if "," in t and _is_double(t.replace(",", ".", 1)):
        return f" (the decimal separator is a point: {t.replace(',', '.', 1)})"
    if "_" in t and _is_double(t.replace("_", "")):
        return f" (write it without digit separators: {t.replace('_', '')})"
    m = re.fullmatch(r"([+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)\s*([^\s0-9].*)", t)
    if m and not re.match(r"0[xXbBoO][0-9a-fA-F]", t):
        return f" (write the number alone, {unit_text}: {m.group(1)}, not {m.group(2)!r})"
    return ""


def declarations(comp: ssp.Component) -> dict[str, interface.Var]:
    """The declared variables of a component whose FMU is one of ours (by its file name)."""
    return interface.by_name(interface.COMPONENTS.get(Path(comp.source).stem, []))


def check_value(system: ssp.System, inst: str, name: str, value, origin: str):
    """The value typed as the SSD declares the parameter, checked against the declared range."""
    comp = system.components[inst]
    kind = comp.connectors.get(name, ("", "Real"))[1] or "Real"
    what = f"{origin} {inst}.{name}"
    decl = declarations(comp).get(name)
    typed = typed_value(kind, value, what, comp.connectors.get(name, ("", "Real", ""))[2] if decl is None else decl.unit)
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
                raise SimulationError(f"{origin}: {head} has no parameter {rest!r}"
                                      + nearest_names(rest, valid, prefix=f"{head}.", listed=True))
            name = rest
        else:
            targets = [c for c, comp in system.components.items()
                       if comp.connectors.get(name, ("",))[0] == "parameter"]
        if not targets:
            valid = sorted({f"{c}.{n}" for c, comp in system.components.items()
                            for n, (kind, *_r) in comp.connectors.items() if kind == "parameter"})
            bare = sorted({n.split(".", 1)[1] for n in valid})
            raise SimulationError(f"{origin}: unknown parameter {name!r}"
                                  + nearest_names(name, valid if "." in name else bare))
        for c in targets:
            out.setdefault(c, {})[name] = check_value(system, c, name, value, origin)
    return out


def nearest_names(name: str, valid: list[str], prefix: str = "", listed: bool = False) -> str:
    """'; did you mean A or B?' with the valid names nearest to a misspelt one (difflib), else
    the valid ones (listed: one instance's parameters) or where they are listed; `prefix` goes
    before each suggestion."""
    near = difflib.get_close_matches(name, valid, n=3, cutoff=0.6)
    if near:
        return "; did you mean " + " or ".join(f"{prefix}{n}" for n in near) + "?"
    if listed:
        return f"; its parameters are: {', '.join(valid)}"
    return ("; no parameter has a name like it (each FMU's parameters are listed in docs/fmus/ and its "
            "modelDescription.xml, and a run's in its summary.json)")


MAX_CASE_BYTES = 1_000_000      # a case file given by path: ours are a few kB


def is_case_file(case: str) -> bool:
    """Whether `--case` names a parameter file of the user's (a path: it has a folder part or ends
    in .ssv) rather than one of the named cases in ssp/cases (case_names)."""
    return "/" in case or os.sep in case or case.endswith(".ssv")


def resolve_case(case: str) -> str:
    """A named case as it is; a case file (is_case_file) as its absolute path, checked: a regular
    .ssv file of at most MAX_CASE_BYTES (else a SimulationError). What the run, its run.json and
    a sweep's workers then read, whatever their current folder."""
    if not is_case_file(case):
        return case
    path = Path(case).expanduser()
    what = (f"--case {case}: a case is one of the named cases ({', '.join(case_names())}) or the path of an "
            ".ssv parameter file")
    if path.suffix != ".ssv":
        raise SimulationError(f"{what}, ending in .ssv")
    try:
        st = path.stat()
    except OSError as e:
        raise SimulationError(f"{what}; {e.strerror or e}") from None
    if not stat.S_ISREG(st.st_mode):
        raise SimulationError(f"{what}; this is not a regular file")
    if st.st_size > MAX_CASE_BYTES:
        raise SimulationError(f"--case {case}: {st.st_size} bytes, more than a parameter file's "
                              f"{MAX_CASE_BYTES} bytes")
    return str(path.resolve())


def case_label(case: str) -> str:
    """The name a case gives the default output folders (runs/NAME): a named case's name, a case
    file's stem (`--case studies/stiff.ssv` writes runs/stiff/)."""
    return Path(case).stem if is_case_file(case) else case


def case_parameters(case: str) -> dict[str, object]:
    """The parameters of a named case (ssp/cases/NAME.ssv) or of a case file (resolve_case)."""
    if is_case_file(case):
        return ssp.read_ssv(resolve_case(case))
    path = CASES_DIR / f"{case}.ssv"
    if not path.is_file():
        raise SimulationError(f"unknown case {case!r}; cases are: {', '.join(case_names())} (or the path of an "
                              ".ssv parameter file)")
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
SAID: list[str] = []                # warnings said on stderr already, which the FMUs' own need not repeat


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


def units_of(system: ssp.System) -> dict[str, str]:
    """instance.variable -> unit of every output of the system (from the SSD's connectors)."""
    return {f"{c}.{n}": unit for c, comp in system.components.items()
            for n, (kind, _t, unit) in comp.connectors.items() if kind == "output"}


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


def targets(system: ssp.System, name: str, value, origin: str) -> dict[tuple[str, str], object]:
    """{(instance, variable): typed value} of one setting `name=value` (a bare name reaches every
    FMU that has it; distribute's checks and messages)."""
    return {(inst, var): v for inst, values in distribute(system, {name: value}, origin).items()
            for var, v in values.items()}


def same_value(a, b) -> bool:
    """Two typed values (of one declared type) that are the same value: 0.5 and 0.50, 1000 and
    1e3, yes and true."""
    return type(a) is type(b) and a == b


def _consistent(system: ssp.System, settings: list[tuple[str, str, object]], origin: str,
                label: str = "", prefix: str = "") -> dict[str, dict]:
    """{instance: {variable: typed value}} of settings [(as written, name, value)], each checked
    (distribute, naming `origin`). Two that reach the same variable of the same FMU (the same
    name twice; a bare name and an instance's name) must give it the same value: else a
    SimulationError naming both (`label` before each, `prefix` before the message), so that no FMU runs at a value the user
    did not see win."""
    seen: list[tuple[str, dict]] = []
    out: dict[str, dict] = {}
    for written, name, value in settings:
        these = targets(system, name, value, origin)
        for earlier, those in seen:
            clash = sorted(f"{i}.{v}" for (i, v), x in these.items()
                           if (i, v) in those and not same_value(those[(i, v)], x))
            if clash:
                raise SimulationError(f"{prefix}{label}{earlier} and {label}{written} both set "
                                      f"{', '.join(clash)}, to different values: give it one value")
        seen.append((written, these))
        for (inst, var), typed in these.items():
            out.setdefault(inst, {})[var] = typed
    return out


def checked_sets(system: ssp.System, items: list[str] | None, option: str = "--set") -> dict[str, dict]:
    """{instance: {variable: typed value}} of `option` items, checked, contradictions refused
    (_consistent)."""
    parse_sets(items, option)                       # the syntax of every item first
    settings = []
    for item in items or []:
        name, _, value = item.partition("=")
        settings.append((item.strip(), name.strip(), value.strip()))
    return _consistent(system, settings, option, label=f"{option} ")


def overrides(system: ssp.System, case: str, sets: list[str] | None) -> dict[str, dict]:
    """{instance: {variable: typed value}} of a named case plus --set items (which win), names
    and values checked; settings of the case, or of the --set items, that contradict each other
    are refused (_consistent)."""
    values = case_parameters(case)
    params = _consistent(system, [(f"{n}={_text(v)}", n, v) for n, v in values.items()], f"case {case}",
                         prefix=f"case {case}: ")
    for inst, values in checked_sets(system, sets).items():
        params.setdefault(inst, {}).update(values)
    return linked(system, params)


# Parameters of several FMUs that are one quantity of the system: the seabed each line lies on is
# the one the hull must stay above (the Platform has its own copy, so that it refuses the seabed in
# any host; here each follows the one set, whichever the user set: the platform's or a line's).
LINKED = (("Platform", "seabed_depth"), ("Cable", "seabed_depth"))


def linked(system: ssp.System, params: dict[str, dict]) -> dict[str, dict]:
    """params with the LINKED parameters of every instance whose FMU has one given one value: the
    one set (by the case or --set) copied to the others; a SimulationError if two are set to
    different values."""
    places = [(inst, name) for model, name in LINKED for inst, comp in system.components.items()
              if Path(comp.source).stem == model]
    given = [(inst, name, params[inst][name]) for inst, name in places if name in params.get(inst, {})]
    for (ia, na, va), (ib, nb, vb) in zip(given, given[1:]):
        if not same_value(va, vb):
            raise SimulationError(f"{ia}.{na} = {va!r} and {ib}.{nb} = {vb!r}: they are one seabed; give "
                                  f"them one value (a bare {na}=VALUE sets all of them)")
    if given and len(places) > 1:
        for inst, name in places:
            params.setdefault(inst, {})[name] = given[0][2]
    return params


def _text(value) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else repr(value) if isinstance(value, float) \
        else str(value)


def parameter_values(system: ssp.System, given: dict[str, dict]) -> dict[str, dict]:
    """{instance: {variable: value}}: the SSD's parameter bindings with `given` (a case's and the
    --set values, `overrides`) over them. A parameter the master links from another unit's output
    (umpcosim.ump.wiring: the platform's top_node_mass of each line, the line's) is left out unless given,
    so that the single-process models (reference.CoupledSystem: the reference, modes, the
    equilibrium) link it as the master does, not take the SSD's binding of the default line."""
    from .ump import wiring
    values = {name: dict(comp.parameters) for name, comp in system.components.items()}
    for _source, (inst, name) in wiring(system).parameter_links:
        if name not in given.get(inst, {}):
            values.get(inst, {}).pop(name, None)
    for inst, these in given.items():
        values.setdefault(inst, {}).update(these)
    return values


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
    turns = round(deg / 360.0)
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


# What a run costs, to say before it starts (docs/outputs.md, "How large, how long"). Measured on
# full 600 s runs at 0.05 s (12001 rows) on a 2-core machine: results.csv's values (C's %.12g, a
# comma or newline each) take 15.25 bytes on average (the baseline, 133 columns: 24.35 MB;
# the turbine, 138: 15.6; 100 cable segments: 15.25; a row a second: 15.2); a step takes
# 0.17-0.19 ms of wall time (the baseline), 0.28 ms with the turbine, 0.40 ms with 100 segments.
BYTES_PER_VALUE = 15.3
STEP_SECONDS = (1.5e-4, 2.5e-6)      # wall seconds a step: fixed, and per cable segment (the paper's rotor)
TURBINE_STEP_FACTOR = 1.5
LARGE_BYTES, LARGE_SECONDS = 1e9, 600.0   # an estimate above either is said before the run


@dataclass(frozen=True)
class Estimate:
    """What a run will write and take, estimated before it starts (estimate())."""

    rows: int
    columns: int          # of results.csv, time included
    bytes: float          # results.csv
    seconds: float        # wall time of the steps

    @property
    def large(self) -> bool:
        return self.bytes >= LARGE_BYTES or self.seconds >= LARGE_SECONDS

    def text(self, out) -> str:
        return (f"this run writes about {_size_text(self.bytes)} to {Path(out) / 'results.csv'} ({self.rows:,} rows "
                f"of {self.columns} values) and takes about {_duration_text(self.seconds)} "
                "(--output-interval writes fewer rows)")


def _size_text(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} bytes"


def _duration_text(s: float) -> str:
    for unit, size in (("years", 365.25 * 86400), ("days", 86400), ("h", 3600), ("min", 60)):
        if s >= size:
            return f"{s / size:.3g} {unit}"
    return f"{s:.2g} s"


def estimate(system: ssp.System, params: dict[str, dict], grid) -> Estimate:
    """results.csv's size and the steps' wall time of a run of `system` with the overrides
    `params` on `grid`, from the measured BYTES_PER_VALUE and STEP_SECONDS."""
    columns = 1 + len(units_of(system))
    header = sum(len(c) + 1 for c in units_of(system)) + 5
    rows = grid.n_rows
    segments = sum(params.get(inst, {}).get("segments", system.components[inst].parameters.get("segments", 20))
                   for inst in cable_instances(system))
    per_step = STEP_SECONDS[0] * max(1, len(cable_instances(system))) + STEP_SECONDS[1] * float(segments)
    if "rotor" in system.components and Path(system.components["rotor"].source).stem == "Turbine":
        per_step *= TURBINE_STEP_FACTOR
    return Estimate(rows, columns, header + rows * columns * BYTES_PER_VALUE, grid.n_steps * per_step)


def check_space(out: str | Path, est: Estimate, overwrite: bool = False, option: str = "--out") -> None:
    """SimulationError when results.csv as estimated cannot fit the free space of the file
    system that will hold `out` (the folder or its nearest existing parent; with overwrite, the
    results.csv it replaces counts as free)."""
    out = Path(out)
    where = out
    try:
        while not where.exists() and where != where.parent:
            where = where.parent
        usage = shutil.disk_usage(where)
        if usage.total == 0:
            return                       # a pseudo file system (sysfs, procfs): prepare_out refuses it
        free = usage.free
        if overwrite and (out / "results.csv").is_file():
            free += (out / "results.csv").stat().st_size
    except OSError:
        return                           # prepare_out says what is wrong with the folder
    if est.bytes > free:
        raise SimulationError(f"{option} {out}: this run would write about {_size_text(est.bytes)} to results.csv "
                              f"({est.rows:,} rows of {est.columns} values), more than the {_size_text(free)} free "
                              "there; write fewer rows (--output-interval), shorten it (--stop-time), or pass "
                              "--no-space-check")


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


def rotor_of(system_path: str | Path | None) -> str:
    """The `--rotor` choice whose system is system_path (DEFAULT_ROTOR for None or another SSD)."""
    return variant_of(system_path)[1]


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
