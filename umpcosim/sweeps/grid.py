"""The grid of a sweep: `--grid INSTANCE.VARIABLE=V1,V2,...` items, their Cartesian product
and the folder name of each case, checked before anything runs (validate)."""
from __future__ import annotations

import hashlib
import itertools
import json
import re

from ..errors import SimulationError
from ..runner import DEFAULT_CASE, DEFAULT_ROTOR


# -- the grid ----------------------------------------------------------------------------------
def parse_grid(items: list[str]) -> list[tuple[str, list[str]]]:
    """["instance.variable=v1,v2,...", ...] -> [(name, [value texts])], in the order given.

    A bare name (current_speed=...) is kept bare: the run sets it on every FMU that has it."""
    grid, seen = [], set()
    for item in items or []:
        name, sep, values = item.partition("=")
        name = name.strip()
        texts = [v.strip() for v in values.split(",")]
        if not sep or not name or not values.strip() or any(not v for v in texts):
            raise SimulationError(f"--grid {item!r}: expected instance.variable=v1,v2,...")
        if name in seen:
            raise SimulationError(f"--grid {item!r}: {name} is already swept")
        if len(set(texts)) != len(texts):
            raise SimulationError(f"--grid {item!r}: a value is repeated")
        seen.add(name)
        grid.append((name, texts))
    if not grid:
        raise SimulationError("a sweep needs at least one --grid instance.variable=v1,v2,...")
    return grid


def expand(grid: list[tuple[str, list[str]]]) -> list[dict[str, str]]:
    """The Cartesian product, the last parameter varying fastest: [{name: value text}]."""
    names = [n for n, _ in grid]
    return [dict(zip(names, combo)) for combo in itertools.product(*[v for _, v in grid])]


def case_name(values: dict[str, str]) -> str:
    """Folder name of one case: `net_buoyancy-1200__current_speed-0.386` (a bare name, or the
    variable name when the sweep has no two parameters with the same one, else instance.variable).
    A short hash of the exact values is appended when characters had to be replaced."""
    short = {n: n.split(".", 1)[-1] for n in values}
    if len(set(short.values())) < len(short):
        short = {n: n for n in values}
    raw = "__".join(f"{short[n]}-{v}" for n, v in values.items())
    safe = re.sub(r"[^A-Za-z0-9._+-]", "_", raw)
    if safe != raw or len(safe) > 120:
        digest = hashlib.sha1(json.dumps(values, sort_keys=True).encode()).hexdigest()[:8]
        safe = f"{safe[:100]}_{digest}"
    return safe


def label(values: dict[str, str]) -> str:
    """Legend text: `net_buoyancy=1200, current_speed=0.386`."""
    return ", ".join(f"{n.split('.', 1)[-1]}={v}" for n, v in values.items())


def validate(grid, case: str = DEFAULT_CASE, sets: list[str] | None = None, stop_time: float | None = None,
             step: float | None = None, output_interval: float | None = None, rotor: str = DEFAULT_ROTOR,
             start: str = "paper", settle: float | None = None, mooring: str = "single") -> None:
    """Refuse, before anything runs, what `umpcosim run` would refuse in any case of the grid:
    the rotor and the mooring, the base case, the names and every value of --set and --grid (typed and
    range-checked by the declarations of the rotor's system) and the time options (runner.plan);
    for --start equilibrium, what runner.check_start refuses (an initial pose set or swept, a
    rotor without an equilibrium); a --settle outside the run. SimulationError with one line. Whether each case has an
    equilibrium is found when it runs (a case without one fails alone)."""
    from ..parameters import same_value, targets
    from ..runner import check_settle, check_start, plan, system_folder
    system, _params, time_grid = plan(case, sets, stop_time, step, output_interval,
                                      system_path=system_folder(rotor, mooring))
    check_settle(time_grid, start, settle)
    owner: dict[tuple[str, str], str] = {}          # (instance, variable) -> the --set or --grid that sets it
    for item in sets or []:
        name, _, value = item.partition("=")
        for key in targets(system, name.strip(), value.strip(), "--set"):
            owner.setdefault(key, f"--set {item.strip()}")
    for name, texts in grid:
        item = f"--grid {name}={','.join(texts)}"
        seen: list[tuple[str, dict]] = []
        for text in texts:
            typed = targets(system, name, text, "--grid")
            for earlier, values in seen:           # compare values, not their spelling
                if all(same_value(values[k], typed[k]) for k in typed):
                    raise SimulationError(f"{item}: {earlier} and {text} are the same value; give each value once")
            seen.append((text, typed))
        for key in typed:
            if key in owner:
                raise SimulationError(f"{owner[key]} and {item} both set {key[0]}.{key[1]}: "
                                      "set it in one of them only")
            owner[key] = item
    check_start(start, system, sets)
    check_start(start, system, [f"{name}={texts[0]}" for name, texts in grid], "--grid")
