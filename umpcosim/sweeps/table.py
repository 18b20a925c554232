"""The table of a sweep (sweep.csv): its columns, written and read back, and the series a
case's results.csv holds for the comparison plots."""
from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np

from .. import folders
from ..design import TABLE_KEYS as DESIGN_KEYS, WHOLE_RUN_TABLE_KEYS
from ..parameters import parse_value
from ..ump import SUMMARY_COLUMNS


STATS = (("final", "final"), ("mean", "mean_last_100s"), ("amplitude", "amplitude_last_100s"))
# summary.json's "design" block (the steady window) and some of "design_whole_run" (design.TABLE_KEYS)
DESIGN_COLUMNS = ([f"design.{key}" for key in DESIGN_KEYS]
                  + [f"design_whole_run.{key}" for key in WHOLE_RUN_TABLE_KEYS])
METRIC_COLUMNS = [f"{stat}.{col}" for stat, _ in STATS for col in SUMMARY_COLUMNS] + DESIGN_COLUMNS
FIXED_COLUMNS = ["wall_time_s", "run_wall_time_s", "reused", "error", "folder"]
UNFINISHED = "unfinished"


# -- the table and the plots -------------------------------------------------------------------
def write_table(rows: list[dict], grid, path: Path) -> None:
    """sweep.csv, replaced whole (written beside it, then moved onto it)."""
    names = [n for n, _ in grid]
    columns = ["case", "status"] + names + METRIC_COLUMNS + FIXED_COLUMNS
    with folders.replacing(Path(path)) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) and math.isfinite(v) else
                            "" if isinstance(v, float) else v) for k, v in row.items()})


def read_table(path: str | Path) -> list[dict]:
    """sweep.csv back to rows, numbers as floats (empty cells as NaN)."""
    rows = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            out = {}
            for k, v in row.items():
                if k in ("case", "status", "error", "folder"):
                    out[k] = v
                elif k == "reused":
                    out[k] = v == "True"
                else:
                    out[k] = parse_value(v) if v != "" else math.nan
            rows.append(out)
    return rows


def read_series(folder: str | Path):
    """(time, data (k, 7), columns, last row {column: value}) from a case's results.csv."""
    path = Path(folder) / "results.csv"
    with open(path) as f:
        header = f.readline().strip().split(",")
    columns = [c for c in SUMMARY_COLUMNS if c in header]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=[0] + [header.index(c) for c in columns], ndmin=2)
    with open(path, "rb") as f:
        f.seek(0, os.SEEK_END)
        f.seek(max(0, f.tell() - 64 * 1024))
        last_line = f.read().decode().strip().splitlines()[-1]
    last = dict(zip(header, map(float, last_line.split(","))))
    return data[:, 0], data[:, 1:], columns, last
