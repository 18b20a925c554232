"""Figures like the paper's: the six pose components against time (Figs. 6, 8) and the
cable in the X-Y plane (Figs. 7, 9). Each function takes several labelled runs to overlay."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .physics.interface import N_SHAPE  # noqa: E402

PANELS = [("platform.x", "X (m)", 1.0), ("platform.y", "Y (m)", 1.0), ("platform.z", "Z (m)", 1.0),
          ("platform.roll", "roll (deg)", 180 / np.pi), ("platform.yaw", "yaw (deg)", 180 / np.pi),
          ("platform.pitch", "pitch (deg)", 180 / np.pi)]


MAX_POINTS = 4000   # per drawn line: a figure is about 1000 pixels wide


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


def plot_trajectory(runs, path: str | Path):
    """runs: [(label, time (k,), data (k, m), column names (m,))]; long runs are drawn through
    their envelope (`envelope`)."""
    fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex=True)
    for (name, label, scale), ax in zip(PANELS, axes.T.reshape(-1)):
        for run_label, t, data, columns in runs:
            tt, yy = envelope(t, data[:, columns.index(name)] * scale)
            ax.plot(tt, yy, lw=0.8, label=run_label)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    if len(runs) > 1:
        axes[0, 0].legend(fontsize=8)
    fig.suptitle("Platform trajectory (CB, inertial; X downstream, Y up)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def shape_of(last: dict) -> np.ndarray:
    """(21, 3) cable stations from a results row given as {column: value}."""
    return np.array([[last[f"cable.shape[{k}].{a}"] for a in "xyz"] for k in range(N_SHAPE)])


def plot_cable_shape(runs, path: str | Path):
    """runs: [(label, last row {column: value})]; the line at the final time in the X-Y plane."""
    fig, ax = plt.subplots(figsize=(5, 7))
    for label, last in runs:
        s = shape_of(last)
        ax.plot(s[:, 0], s[:, 1], "-o", ms=2.5, lw=1, label=label)
    ax.set_aspect("equal", adjustable="datalim")     # drawn to scale: a metre is a metre both ways
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_title("Cable shape at the final time")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
