"""The comparison plots of a sweep: its cases overlaid (trajectories.png, cable_shapes.png) and
the final X offset and mean roll against each swept parameter (offset_roll_vs_<name>.png)."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .. import folders, ssp
from .grid import label
from .table import read_series


def _axis_values(values: list):
    """Numbers as they are; anything else (booleans, text) as positions with tick labels."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return [float(v) for v in values], None
    uniq = list(dict.fromkeys(values))
    return [float(uniq.index(v)) for v in values], [str(u) for u in uniq]


def plot_overlays(rows: list[dict], specs: list[dict], out: Path) -> list[Path]:
    """trajectories.png and cable_shapes.png: the finished cases overlaid."""
    from ..plots import plot_cable_shape, plot_trajectory
    ok = [(s, r) for s, r in zip(specs, rows) if r["status"] == "ok"]
    if not ok:
        return []
    runs, shapes = [], []
    for spec, _row in ok:
        t, data, columns, last = read_series(spec["out"])
        runs.append((label(spec["values"]), t, data, columns))
        shapes.append((label(spec["values"]), last))
    colour_by = _colour_by([r for _s, r in ok], list(ok[0][0]["values"]))
    with folders.replacing(out / "trajectories.png") as tmp:
        plot_trajectory(runs, tmp, colour_by)
    with folders.replacing(out / "cable_shapes.png") as tmp:
        plot_cable_shape(shapes, tmp, colour_by)
    return [out / "trajectories.png", out / "cable_shapes.png"]


def _colour_by(rows: list[dict], names: list[str]):
    """What overlaid cases are coloured by when there are too many for a legend (plots.MAX_LEGEND):
    (axis label, value per row) of the numeric swept parameter with the most distinct values,
    or None (the cases' order)."""
    best = None
    for name in names:
        values = [r[name] for r in rows]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            if best is None or len(set(values)) > len(set(best[1])):
                best = (name, values)
    if best is None:
        return None
    rest = " (other swept parameters not shown)" if len(names) > 1 else ""
    return _axis_label(best[0]) + rest, best[1]


def _axis_label(name: str) -> str:
    """`platform.net_buoyancy (N)`: a swept parameter with its declared unit; the name is a
    parameter's (`current_speed`, `inertia.xx`) or an instance's and its parameter (`cable2.nominal_diameter`,
    a layout's second line)."""
    from ..packed import interface
    unit = ""
    for short in (name, name.partition(".")[2]):
        units = {v.unit for vs in interface.COMPONENTS.values() for v in vs if v.name == short}
        if units:
            unit = units.pop() if len(units) == 1 else ""
            break
    return f"{name} ({unit})" if unit and unit != "1" else name


def _window_text(specs: list[dict]) -> str:
    """What the cases' means are over, named as a run's summary names it (summary.json's
    `summary_window`): `last 100 s` for runs of 100 s or more, `whole run` for shorter ones."""
    from ..runner import SSP_DIR
    stops = {s["stop_time"] for s in specs}
    if None in stops:
        stops = (stops - {None}) | {ssp.read_ssd(SSP_DIR).stop_time}
    return ("last 100 s" if min(stops) >= 100.0 - 1e-9 else "whole run" if max(stops) < 100.0 - 1e-9
            else "last 100 s or whole run")


def plot_parameters(rows: list[dict], grid, specs: list[dict], out: Path) -> list[Path]:
    """offset_roll_vs_<name>.png: final X offset and mean roll against each swept parameter."""
    from ..plots import one_line_warnings
    ok = [(s, r) for s, r in zip(specs, rows) if r["status"] == "ok"]
    written = []
    if not ok:
        return written
    for name in [n for n, _ in grid]:
        path = out / f"offset_roll_vs_{re.sub(r'[^A-Za-z0-9._+-]', '_', name)}.png"
        with one_line_warnings(path):
            _plot_parameter(name, grid, specs, ok, path)
        written.append(path)
    return written


def _plot_parameter(name: str, grid, specs: list[dict], ok: list, path: Path) -> None:
    """offset_roll_vs_<name>.png: one line per combination of the other swept parameters, at
    most MAX_LEGEND of them labelled (the legend says how many there are)."""
    from ..plots import MAX_LEGEND, plt        # pyplot with the non-interactive backend plots.py selects
    names = [n for n, _ in grid]
    others = [n for n in names if n != name]
    groups: dict[tuple, list] = {}
    for spec, row in ok:
        groups.setdefault(tuple(spec["values"][n] for n in others), []).append(row)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    ticks = None
    for key, group in groups.items():
        xs, ticks_g = _axis_values([r[name] for r in group])
        ticks = ticks or ticks_g
        order = np.argsort(xs)
        text = ", ".join(f"{n.split('.', 1)[-1]}={v}" for n, v in zip(others, key)) or None
        x = np.asarray(xs)[order]
        axes[0].plot(x, np.asarray([r["final.platform.x"] for r in group])[order], "-o", label=text)
        axes[1].plot(x, np.degrees([r["mean.platform.roll"] for r in group])[order], "-o", label=text)
    for ax, what in zip(axes, ("final X offset (m)", f"mean roll, {_window_text(specs)} (deg)")):
        ax.set_xlabel(_axis_label(name))
        ax.set_ylabel(what)
        ax.grid(alpha=0.3)
        if ticks is not None:
            ax.set_xticks(range(len(ticks)), ticks)
        if others:
            handles, texts = ax.get_legend_handles_labels()
            more = len(handles) > MAX_LEGEND
            ax.legend(handles[:MAX_LEGEND], texts[:MAX_LEGEND], fontsize=8,
                      title=f"{MAX_LEGEND} of {len(handles)} shown" if more else None, title_fontsize=8)
    fig.suptitle(f"Final offset and mean roll against {name}")
    fig.tight_layout()
    try:
        with folders.replacing(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
