"""The parameter values of a run: the named cases and case files, `--set` items, and the SSD's
bindings with both over them.

Values given as text (`--set`, `--grid`) are parsed by the type the variable is declared with
and checked against its declared range before anything runs (`distribute`): a Boolean takes
true/false/1/0/yes/no/on/off in any case, an Integer a whole number, a Real a finite number.
"""
from __future__ import annotations

import difflib
import math
import os
import re
import stat
import unicodedata
from pathlib import Path

import numpy as np

from . import paths, ssp
from .errors import SimulationError
from .packed import interface


CASES_DIR = paths.CASES_DIR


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
        if (path.parent / "SystemStructure.ssd").is_file():      # import-moordyn's folder, not its old case file
            raise SimulationError(f"{what}; {e.strerror or e}: {path.parent} holds a system (umpcosim import-moordyn "
                                  f"writes a layout folder): run it with --mooring {path.parent}") from None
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
            every = "both" if len(places) == 2 else "all of them"
            raise SimulationError(f"{ia}.{na} = {va!r} and {ib}.{nb} = {vb!r}: they are one seabed; give "
                                  f"them one value (a bare {na}=VALUE sets {every})")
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
