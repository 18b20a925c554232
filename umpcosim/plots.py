"""Figures like the paper's: the six pose components against time (Figs. 6, 8) and the
cable in the X-Y plane (Figs. 7, 9). Each function takes several labelled runs to overlay.

Up to MAX_LEGEND runs are told apart by a legend; more (a sweep of hundreds of cases) by colour,
with a colour bar of the value they are coloured by (`colour_by`) or of their order. A warning
matplotlib raises while drawing is one line on stderr (`one_line_warnings`), once per message.
"""
from __future__ import annotations

import contextlib
import sys
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .packed.interface import N_SHAPE  # noqa: E402

PANELS = [("platform.x", "X (m)", 1.0), ("platform.y", "Y (m)", 1.0), ("platform.z", "Z (m)", 1.0),
          ("platform.roll", "roll (deg)", 180 / np.pi), ("platform.yaw", "yaw (deg)", 180 / np.pi),
          ("platform.pitch", "pitch (deg)", 180 / np.pi)]


MAX_POINTS = 4000   # per drawn line: a figure is about 1000 pixels wide
MAX_LEGEND = 10     # labelled entries in a legend at most; more runs are coloured along a colour bar


@contextlib.contextmanager
def one_line_warnings(path):
    """Warnings raised in the block (matplotlib's, numpy's) said on stderr as one line each,
    `umpcosim: warning: drawing PATH: message`, a repeated message once."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        finally:
            said = set()
            if caught:
                from .sweeps.files import _user_path       # a sweep draws into a temporary name beside the file
                path = _user_path(path)
            for w in caught:
                text = " ".join(str(w.message).split())
                if text not in said:
                    said.add(text)
                    with contextlib.suppress(OSError, ValueError):
                        print(f"umpcosim: warning: drawing {path}: {text}", file=sys.stderr, flush=True)


def _colours(runs, colour_by):
    """(colour per run, colour bar (label, norm, cmap) or None): a legend's default cycle for up
    to MAX_LEGEND runs; beyond, viridis along colour_by = (label, value per run) or the runs' order."""
    if len(runs) <= MAX_LEGEND:
        return [None] * len(runs), None
    label, values = colour_by if colour_by is not None else ("case (in order)", range(1, len(runs) + 1))
    values = np.asarray(list(values), dtype=float)
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    norm = matplotlib.colors.Normalize(lo, hi if hi > lo else lo + 1.0)
    cmap = matplotlib.colormaps["viridis"]
    return [cmap(norm(v)) for v in values], (label, norm, cmap)


def _legend_or_colour_bar(fig, axes, bar, legend_ax):
    if bar is None:
        legend_ax.legend(fontsize=8)
        return
    label, norm, cmap = bar
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, label=label, fraction=0.05, pad=0.02)


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most about max_points of (t, y) that draw the same line: in each of max_points/2 equal
    buckets, the smallest and the largest value in their order (no peak is lost, no aliasing)."""
    n = len(t)
    if n <= max_points:
        return t, y
    size = -(-n // (max_points // 2))                 # points per bucket, rounded up
    m = n // size * size
    buckets = y[:m].reshape(-1, size)
    lo, hi = buckets.argmin(axis=1), buckets.argmax(axis=1)
    base = np.arange(buckets.shape[0]) * size
    idx = np.sort(np.concatenate((base + lo, base + hi, np.arange(m, n))))
    return t[idx], y[idx]


def plot_trajectory(runs, path: str | Path, colour_by=None):
    """runs: [(label, time (k,), data (k, m), column names (m,))]; long runs are drawn through
    their envelope (`envelope`). colour_by: (label, value per run) for more than MAX_LEGEND runs."""
    with one_line_warnings(path):
        colours, bar = _colours(runs, colour_by)
        fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex=True, layout="constrained" if bar else None)
        for (name, label, scale), ax in zip(PANELS, axes.T.reshape(-1)):
            for (run_label, t, data, columns), colour in zip(runs, colours):
                tt, yy = envelope(t, data[:, columns.index(name)] * scale)
                ax.plot(tt, yy, lw=0.8, label=run_label, color=colour)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("time (s)")
        if len(runs) > 1:
            _legend_or_colour_bar(fig, axes, bar, axes[0, 0])
        fig.suptitle("Platform trajectory (CB, inertial; X downstream, Y up)")
        _save(fig, path, tight=bar is None)


def _save(fig, path, tight: bool = True) -> None:
    """Lay the figure out (unless a colour bar's constrained layout does) and write it, closed either way."""
    if tight:
        fig.tight_layout()
    try:
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)


def shape_of(last: dict, line: str = "cable") -> np.ndarray:
    """(21, 3) stations of the line (its Cable instance) from a results row given as {column: value}."""
    return np.array([[last[f"{line}.shape[{k}].{a}"] for a in "xyz"] for k in range(N_SHAPE)])


def lines_in(last: dict) -> list[str]:
    """The lines (Cable instances) whose shape a results row holds, in its order."""
    return [c[:-len(".shape[0].x")] for c in last if c.endswith(".shape[0].x")]


def plot_cable_shape(runs, path: str | Path, colour_by=None):
    """runs: [(label, last row {column: value})]; the lines at the final time in the X-Y plane.
    colour_by: as for plot_trajectory."""
    with one_line_warnings(path):
        colours, bar = _colours(runs, colour_by)
        fig, ax = plt.subplots(figsize=(5, 7), layout="constrained" if bar else None)
        for (label, last), colour in zip(runs, colours):
            for k, line in enumerate(lines_in(last)):       # every line of the run in its colour
                s = shape_of(last, line)
                ax.plot(s[:, 0], s[:, 1], "-o", ms=2.5, lw=1, label=label if k == 0 else None, color=colour)
        ax.set_aspect("equal", adjustable="datalim")     # drawn to scale: a metre is a metre both ways
        ax.set_xlabel("X (m)")
        ax.set_ylabel("Y (m)")
        ax.set_title("Cable shape at the final time")
        ax.grid(alpha=0.3)
        _legend_or_colour_bar(fig, ax, bar, ax)
        _save(fig, path, tight=bar is None)
