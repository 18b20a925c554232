"""The design summary of a run: what a designer of the mooring and the turbine asks of it.

Every recorded row of the run (every row of results.csv: every step, or every output interval
with --output-interval) feeds a `DesignAccumulator`, an online accumulator whose memory does not
grow with the run (a 24-h run costs what a 1-min run does); `design_summary` turns its totals
into the `"design"` block of summary.json:

| key | unit | how |
|---|---|---|
| top_tension_max_N, _min_N | N | the largest and smallest `cable.top_tension` of any row |
| top_tension_mean_N, _std_N | N | mean and population standard deviation over the rows (Welford) |
| snap_events | 1 | slack-to-taut transitions of the top segment: rows whose top tension is above the slack threshold while the row before was at or below it (the straight, unstretched line at t0 is slack, so the start-up snap counts) |
| snap_load_max_N | N | the largest top tension within a taut episode that a snap event began (from the event to the next slack row or the end); null without snap events |
| safety_factor | 1 | cable breaking_load over top_tension_max_N; null when the line never carried load |
| roll_max_deg, pitch_max_deg, yaw_max_deg | deg | the largest absolute `platform.roll`, `.pitch`, `.yaw` (the state's angles, not wrapped: a yaw past a full turn reads above 360) |
| misalignment_max_deg | deg | the largest angle between the shaft axis (`platform.shaft_axis`, inertial) and the current (+X), in [0, 180] |
| power_mean_W, energy_J | W, J | time mean and trapezoidal integral of `rotor.electrical_power`, the physical turbine's (Turbine.fmu, `--rotor turbine`); null for the paper's rotor, which has no generator (its `power` is a prescribed torque times a prescribed speed) |
| snap_threshold_N | N | the slack threshold: SLACK_N (1 N) + G x `cable.top_node_mass` (G = 9.81 m/s2) |

`top_tension` is the line's force on the platform, which for a slack top segment is not zero but
the top node's wet weight and drag (5.67 N at t0 in the baseline, the straight line at rest);
the top node's mass with its added mass, times G, bounds its wet weight (6.14 N in the baseline),
so a top tension at or below the threshold (7.14 N) is a slack top segment, and above it (by 1 N
of drag and more) a taut one.

A run that failed or was interrupted has the design of the rows it computed. A column the
system does not have (another SSD) gives null for what needs it.
"""
from __future__ import annotations

import math

import numpy as np

SLACK_N = 1.0         # margin of the slack threshold over the top node's weight (N)
G = 9.81              # m/s2, for the top node's weight
TOP_NODE_MASS = "cable.top_node_mass"

TENSION = "cable.top_tension"
ANGLES = ("platform.roll", "platform.pitch", "platform.yaw")
AXIS = ("platform.shaft_axis.x", "platform.shaft_axis.y", "platform.shaft_axis.z")
POWER = "rotor.electrical_power"      # the turbine's generator output; the paper's Rotor has none

KEYS = ("top_tension_max_N", "top_tension_min_N", "top_tension_mean_N", "top_tension_std_N", "snap_events",
        "snap_load_max_N", "safety_factor", "roll_max_deg", "pitch_max_deg", "yaw_max_deg",
        "misalignment_max_deg", "power_mean_W", "energy_J", "snap_threshold_N")

# the accumulator's totals, in the order of its state vector
FIELDS = ("rows", "t_first", "t_last", "n", "mean", "m2", "t_max", "t_min", "slack", "taut_episode", "snaps",
          "snap_max", "roll_max", "pitch_max", "yaw_max", "mis_max", "p_prev", "energy", "slack_n")
_F = {name: i for i, name in enumerate(FIELDS)}


class DesignAccumulator:
    """Running totals of the design quantities over the rows of a run (columns: the names of a
    row's entries, in order). state()/restore() give and take a float64 vector (checkpoints)."""

    def __init__(self, columns: list[str]):
        columns = list(columns)
        pick = lambda name: columns.index(name) if name in columns else -1     # noqa: E731
        self.idx = [pick(TENSION), *(pick(a) for a in ANGLES), *(pick(a) for a in AXIS), pick(POWER),
                    pick(TOP_NODE_MASS)]
        self.present = {"tension": self.idx[0] >= 0, "angles": [i >= 0 for i in self.idx[1:4]],
                        "axis": all(i >= 0 for i in self.idx[4:7]), "power": self.idx[7] >= 0}
        self._take = np.array([max(i, 0) for i in self.idx], dtype=np.intp)
        self.v = [0.0, math.nan, math.nan, 0.0, 0.0, 0.0, -math.inf, math.inf, 0.0, 0.0, 0.0, -math.inf,
                  -math.inf, -math.inf, -math.inf, -math.inf, math.nan, 0.0, math.nan]

    def add(self, t: float, row) -> None:
        """One row (all columns, in order) at time t."""
        tension, roll, pitch, yaw, ex, ey, ez, power, top_mass = np.asarray(row)[self._take].tolist()
        v = self.v
        first = v[0] == 0.0
        if first:
            v[18] = SLACK_N + (G * top_mass if self.idx[8] >= 0 and math.isfinite(top_mass) else 0.0)
        v[0] += 1.0
        if first:
            v[1] = t
        dt = t - v[2] if not first else 0.0
        v[2] = t
        if self.present["tension"] and tension == tension:
            v[3] += 1.0                                   # Welford
            d = tension - v[4]
            v[4] += d / v[3]
            v[5] += d * (tension - v[4])
            v[6], v[7] = max(v[6], tension), min(v[7], tension)
            if tension <= v[18]:
                v[8], v[9] = 1.0, 0.0                     # slack: any taut episode ends
            else:
                if v[8] == 1.0:
                    v[10] += 1.0                          # slack before, taut now: a snap
                    v[9] = 1.0
                v[8] = 0.0
                if v[9] == 1.0:
                    v[11] = max(v[11], tension)
        for k, (ok, a) in enumerate(zip(self.present["angles"], (roll, pitch, yaw))):
            if ok and a == a:
                v[12 + k] = max(v[12 + k], abs(a))
        if self.present["axis"]:
            angle = math.atan2(math.hypot(ey, ez), ex)
            if angle == angle:
                v[15] = max(v[15], angle)
        if self.present["power"] and power == power:
            if v[16] == v[16] and not first:
                v[17] += 0.5 * (v[16] + power) * dt
            v[16] = power

    def state(self) -> np.ndarray:
        return np.array(self.v, dtype=np.float64)

    def restore(self, saved: np.ndarray) -> None:
        if np.shape(saved) != (len(FIELDS),):
            raise ValueError(f"design totals have shape {np.shape(saved)}, not ({len(FIELDS)},)")
        self.v = [float(x) for x in saved]

    def totals(self) -> dict:
        """The running totals by name (FIELDS), with which quantities the columns had."""
        out = dict(zip(FIELDS, self.v))
        out["has"] = {"tension": self.present["tension"], "roll": self.present["angles"][0],
                      "pitch": self.present["angles"][1], "yaw": self.present["angles"][2],
                      "axis": self.present["axis"], "power": self.present["power"]}
        return out


def accumulate(time, columns: dict[str, np.ndarray]) -> dict:
    """The totals of whole series ({column name: (n,) array}, time (n,)), row by row."""
    names = list(columns)
    acc = DesignAccumulator(names)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    for t, row in zip(np.asarray(time, dtype=float).tolist(), data):
        acc.add(t, row)
    return acc.totals()


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def design_summary(totals: dict, breaking_load: float | None) -> dict:
    """The design block (KEYS, units in the names) from an accumulator's totals and the cable's
    breaking load (N). What the run did not record is null: power_mean_W and energy_J without a
    POWER column (the paper's rotor)."""
    has = totals["has"]
    n = totals["n"]
    taut = has["tension"] and n > 0
    t_max = totals["t_max"] if taut else math.nan
    out = {
        "top_tension_max_N": _num(t_max),
        "top_tension_min_N": _num(totals["t_min"]) if taut else None,
        "top_tension_mean_N": _num(totals["mean"]) if taut else None,
        "top_tension_std_N": _num(math.sqrt(max(totals["m2"], 0.0) / n)) if taut else None,
        "snap_events": int(totals["snaps"]) if has["tension"] else None,
        "snap_load_max_N": _num(totals["snap_max"]) if taut and totals["snaps"] > 0 else None,
        "safety_factor": (_num(breaking_load / t_max) if breaking_load is not None and taut and t_max > 0
                          else None),
    }
    for name in ("roll", "pitch", "yaw"):
        out[f"{name}_max_deg"] = _num(math.degrees(totals[f"{name}_max"])) if has[name] else None
    out["snap_threshold_N"] = _num(totals["slack_n"]) if has["tension"] else None
    out["misalignment_max_deg"] = _num(math.degrees(totals["mis_max"])) if has["axis"] else None
    duration = totals["t_last"] - totals["t_first"]
    if has["power"] and totals["rows"] > 0:
        out["energy_J"] = _num(totals["energy"])
        out["power_mean_W"] = _num(totals["energy"] / duration) if duration > 0 else _num(totals["p_prev"])
    else:
        out["power_mean_W"] = out["energy_J"] = None
    return {k: out[k] for k in KEYS}


def format_design(design: dict, breaking_load: float | None = None) -> list[str]:
    """Two lines of the CLI summary, and a third, a warning, when the top tension went above the
    cable's breaking load (a safety factor below 1): the Cable FMU's own warning goes to its host's
    logger, which `umpcosim run` does not print."""
    def f(key, fmt, unit=""):
        x = design.get(key)
        return "-" if x is None else (fmt % x) + unit
    lines = [f"design: top tension {f('top_tension_min_N', '%.0f')} .. {f('top_tension_max_N', '%.0f')} N "
             f"(mean {f('top_tension_mean_N', '%.1f')}, std {f('top_tension_std_N', '%.1f')}), "
             f"snap events {f('snap_events', '%d')} (max {f('snap_load_max_N', '%.0f', ' N')}), "
             f"safety factor {f('safety_factor', '%.2f')}",
             f"        max |roll| {f('roll_max_deg', '%.2f')}, |pitch| {f('pitch_max_deg', '%.2f')}, "
             f"|yaw| {f('yaw_max_deg', '%.1f')}, misalignment {f('misalignment_max_deg', '%.1f')} deg; "
             f"mean power {f('power_mean_W', '%.1f', ' W')}, energy {f('energy_J', '%.0f', ' J')}"]
    factor = design.get("safety_factor")
    if factor is not None and factor < 1.0:
        load = f" = {breaking_load:g} N" if breaking_load is not None else ""
        lines.append(f"warning: the top tension reached {f('top_tension_max_N', '%.0f')} N, above cable.breaking_load"
                     f"{load} (safety factor {factor:.2f}): the line would break")
    return lines
