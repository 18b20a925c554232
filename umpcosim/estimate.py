"""What a run will write and take, estimated before it starts (docs/outputs.md, "How large, how
long"): results.csv's size and the steps' wall time from measured costs, and the check that
results.csv fits the free space of its folder."""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from . import ssp
from .errors import SimulationError
from .ssp import units_of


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
    from .ump import mooring_lines, wiring
    skip = set(wiring(system).unrecorded)
    names = [c for c in units_of(system) if c not in skip]
    columns = 1 + len(names)
    header = sum(len(c) + 1 for c in names) + 5
    rows = grid.n_rows
    lines = [inst for inst, _ in mooring_lines(system)]
    segments = sum(params.get(inst, {}).get("segments", system.components[inst].parameters.get("segments", 20))
                   for inst in lines)
    per_step = STEP_SECONDS[0] * max(1, len(lines)) + STEP_SECONDS[1] * float(segments)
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
            return                       # a pseudo file system (sysfs, procfs): claim_out refuses it
        free = usage.free
        if overwrite and (out / "results.csv").is_file():
            free += (out / "results.csv").stat().st_size
    except OSError:
        return                           # claim_out says what is wrong with the folder
    if est.bytes > free:
        raise SimulationError(f"{option} {out}: this run would write about {_size_text(est.bytes)} to results.csv "
                              f"({est.rows:,} rows of {est.columns} values), more than the {_size_text(free)} free "
                              "there; write fewer rows (--output-interval), shorten it (--stop-time), or pass "
                              "--no-space-check")
