"""The design summary of a run: what a designer of the mooring and the turbine asks of it.

Every recorded row of the run (every row of results.csv: every step, or every output interval
with --output-interval) feeds a `DesignAccumulator`, which keeps two blocks of running totals:
one over the whole run and one over the steady window, the rows from the settle time on
(`settle_time`: a rule fixed before the run, or `--settle S`). `design_summary` turns a block into
the `"design"` (the window) or `"design_whole_run"` entry of summary.json; both have KEYS
(docs/outputs.md describes each key, its unit, how it is computed and its source):

* tension extremes, mean and standard deviation (Welford), snaps (slack-to-taut transitions of
  the top segment), attitude maxima, misalignment, the turbine's power and energy;
* the amplitudes at the rotor's ripple frequency (`ripple_frequency`) of pitch, roll, surge and
  top tension, fitted online by linear least squares (x ~ a + b sin wt + c cos wt from running
  sums: constant memory), and the free rest: sqrt(2) times the fit residual's rms, the amplitude
  of a sinusoid of that rms;
* checks named by their standard: safety factor MBL / T_max (API RP 2SK), the ULS utilisation
  of DNV-OS-E301 for consequence classes 1 and 2, the slack criterion of DNV-RP-H103;
* fatigue of the line (`fatigue_block`): rainflow counting (ASTM E1049, the `rainflow` package) of
  the top tension's turning points, damage-equivalent loads, and the damage per year with the
  line type's T-N curve of DNV-OS-E301.

Memory: constant but for the top tension's turning points (reversals), which rainflow needs;
each block keeps them as float64 (8 bytes each): in the baseline's steady state 0.53 a second of
simulated time (two a ripple period, 0.262 Hz; 0.32 a second over the first 600 s), so 45 500
a day, 0.36 MB a block (0.73 MB for both).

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
from functools import partial

import numpy as np

SLACK_N = 1.0         # margin of the slack threshold over the top node's weight (N)
G = 9.81              # m/s2, for the top node's weight
LINE = "cable"            # the instance of the default system's line

TENSION = f"{LINE}.top_tension"
ANGLES = ("platform.roll", "platform.pitch", "platform.yaw")
AXIS = ("platform.shaft_axis.x", "platform.shaft_axis.y", "platform.shaft_axis.z")
POWER = "rotor.electrical_power"      # the turbine's generator output; the paper's Rotor has none
SURGE = "platform.x"

# the window's start: SETTLE_S after t0, at most SETTLE_FRACTION of the run (settle_time)
SETTLE_S = 600.0
SETTLE_FRACTION = 0.5

# the signals whose response at the ripple frequency is fitted: (key prefix, column, unit factor, unit)
FITTED = (("pitch", "platform.pitch", math.degrees(1.0), "deg"), ("roll", "platform.roll", math.degrees(1.0), "deg"),
          ("surge", SURGE, 1.0, "m"), ("top_tension", TENSION, 1.0, "N"))
AMPLITUDE_KEYS = tuple(f"{name}_{part}_amplitude_{unit}" for name, _c, _f, unit in FITTED for part in ("forced", "free"))

KEYS = ("window_s", "window_rule", "top_tension_max_N", "top_tension_min_N", "top_tension_mean_N",
        "top_tension_std_N", "snap_events", "snap_load_max_N", "snap_threshold_N", "roll_max_deg", "pitch_max_deg",
        "yaw_max_deg", "misalignment_max_deg", "power_mean_W", "energy_J", "ripple_frequency_Hz", *AMPLITUDE_KEYS,
        "breaking_load_N", "safety_factor", "uls_cc1_utilisation", "uls_cc2_utilisation", "slack_dynamic_N",
        "slack_limit_N", "slack_margin_N", "fatigue", "line")
FATIGUE_KEYS = ("del_m3_N", "del_m5_N", "equivalent_cycles", "cycles", "material", "curve", "a_D", "m",
                "damage_per_year", "life_years", "note")

# the sweep table's design columns (design.<key>): the numbers of a block, the window's bounds and
# fatigue's apart; and of the whole run's block (design_whole_run.<key>) the extremes and the checks
TABLE_KEYS = ("window_start_s", "window_end_s",
              *(k for k in KEYS if k not in ("window_s", "window_rule", "fatigue", "line")),
              "fatigue.del_m3_N", "fatigue.del_m5_N", "fatigue.damage_per_year")
WHOLE_RUN_TABLE_KEYS = ("top_tension_max_N", "top_tension_min_N", "snap_events", "snap_load_max_N", "safety_factor",
                        "uls_cc1_utilisation", "uls_cc2_utilisation", "pitch_max_deg", "roll_max_deg")

# DNV-OS-E301 Ch.2 Sec.2, ULS: (gamma_mean, gamma_dyn) by consequence class; S_c = 0.95 MBS; for
# class 1, a mean tension above 2/3 of the dynamic one takes one factor 1.3 on their sum
ULS_FACTORS = {1: (1.1, 1.5), 2: (1.4, 2.1)}
ULS_CC1_COMMON, ULS_CC1_MEAN_RATIO = 1.3, 2.0 / 3.0
STRENGTH_FACTOR = 0.95
SLACK_FRACTION = 0.9          # DNV-RP-H103: dynamic tension <= 0.9 x static tension (no slack, no snap)

# DNV-OS-E301 Ch.2 Sec.2 T-N curves n_c(s) = a_D s^-m: (a_D, m, what s is, area factor on pi d^2/4)
TN_CURVES = {
    "chain": (6.0e10, 3.0, "MPa", 2.0),              # studless chain: two bars of the nominal diameter
    "chain_studlink": (1.2e11, 3.0, "MPa", 2.0),
    "wire": (3.4e14, 4.0, "MPa", 1.0),               # six-strand wire rope, nominal area
    "wire_spiral": (1.7e17, 4.8, "MPa", 1.0),        # spiral-strand wire rope
    "polyester": (0.259, 13.46, "MBS", None),        # s: the tension range over the breaking strength
}
CURVE_NAMES = {"chain": "DNV-OS-E301 studless chain", "chain_studlink": "DNV-OS-E301 studlink chain",
               "wire": "DNV-OS-E301 six-strand wire rope", "wire_spiral": "DNV-OS-E301 spiral-strand wire rope",
               "polyester": "DNV-OS-E301 polyester rope"}
YEAR_S = 365.25 * 86400.0
EQUIVALENT_HZ = 1.0           # the damage-equivalent loads' cycle rate


# -- what the run's settings give -----------------------------------------------------------
def settle_time(t0: float, stop: float, start: str = "paper", settle: float | None = None,
                ramp: float = 0.0) -> tuple[float, str]:
    """The steady window's start (s) and the rule that chose it. `settle` (--settle S, s after t0):
    that. Otherwise, from the paper's start (or any start without a ramp of the ripple), SETTLE_S
    after t0 capped at SETTLE_FRACTION of the run. Measured on the baseline (docs/outputs.md, "The
    steady window"): the release's transient decays with a time constant of about 110 s; the 20-s
    standard deviation of the top tension is 23 N at 300 s, 2.7 N at 600 s and 2.0-2.3 N from
    650 s on. From the equilibrium with the ripple grown in over `ramp` s (rotor.ripple_ramp,
    60 s for --start equilibrium) there is no release, and nothing transient is left after the
    ramp (X within its forced range from 60 s on): the window starts after the ramp, capped the
    same way."""
    length = stop - t0
    if settle is not None:
        if not (isinstance(settle, (int, float)) and math.isfinite(settle) and 0.0 <= settle < length):
            shown = f"{settle:g}" if isinstance(settle, (int, float)) else repr(settle)
            raise ValueError(f"--settle {shown}: the settle time must be >= 0 and below the run's length "
                             f"({length:g} s)")
        return t0 + float(settle), f"--settle {settle:g}"
    if start not in ("paper", "equilibrium"):
        raise ValueError(f"unknown start {start!r}")
    if start == "equilibrium" and ramp > 0.0:
        settle = min(float(ramp), SETTLE_FRACTION * length)
        return t0 + settle, (f"the ripple's ramp, min(rotor.ripple_ramp = {ramp:g} s, {SETTLE_FRACTION:g} x run) = "
                             f"{settle:g} s after t0")
    settle = min(SETTLE_S, SETTLE_FRACTION * length)
    return t0 + settle, f"min({SETTLE_S:g} s, {SETTLE_FRACTION:g} x run) = {settle:g} s after t0"


def ripple_frequency(rotor: str, params: dict) -> float | None:
    """The frequency (Hz) of the rotor's load ripple in the run: the paper's Rotor's
    ripple_frequency f_p at its reference speed U0 runs at f_p U/U0 (rotor.py: the phase is
    2 pi f_p travel/U0); with a force table (a file the host can read: as given), 1/(its
    period) times U/U0, the table's fundamental. None for no ripple (both ripples 0, f_p 0), a
    table only in an FMU's resources, and the Turbine, whose loads follow the inflow and the
    rotor speed and have no ripple of their own."""
    if rotor != "Rotor":
        return None
    try:
        scale = abs(float(params["current_speed"]) / float(params["reference_speed"]))
        table = str(params.get("force_table", "") or "").strip()
        if table:
            from .packed.physics.rotor import RotorError, read_force_table, table_file
            try:
                times = read_force_table(table_file("force_table", table, None))[:, 0]
            except RotorError:
                return None
            period = float(times[-1] - times[0])
            return scale / period if period > 0 and scale > 0 else None
        f = float(params["ripple_frequency"])
        ripples = abs(float(params["thrust_ripple"])) + abs(float(params["torque_ripple"]))
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        return None
    return f * scale if f > 0 and ripples > 0 and scale > 0 else None


def line_of(cable_params: dict) -> tuple[float | None, str | None, float | None]:
    """The line's breaking load (N), material (a TN_CURVES name, or another, or None) and
    nominal diameter (m) from the cable's parameters, resolved (runner.resolved_cable: the
    catalogue's `material` of a line_type, "nylon" for the paper's line) or as given."""
    mbl = cable_params.get("breaking_load")
    material = cable_params.get("material") or cable_params.get("line_type") or None
    diameter = cable_params.get("nominal_diameter", cable_params.get("diameter"))
    return (float(mbl) if mbl is not None else None, str(material) if material else None,
            float(diameter) if diameter is not None else None)


def monitor(parameters: dict[str, dict], rotor: str, t0: float, stop: float, start: str = "paper",
            settle: float | None = None, lines: tuple[str, ...] = (LINE,)):
    """The accumulator factory (columns -> accumulator) of a run with these parameters: a
    DesignAccumulator of the one line `cable`, else a LinesAccumulator of the lines (instances)."""
    window_start, rule = settle_time(t0, stop, start, settle, float(parameters.get("rotor", {}).get("ripple_ramp", 0.0)))
    return accumulator(lines, window_start=window_start, ripple_hz=ripple_frequency(rotor, parameters.get("rotor", {})),
                       rule=rule)


def accumulator(lines: tuple[str, ...] = (LINE,), **window):
    """The accumulator factory (columns -> accumulator) of these lines (Cable instances): a
    DesignAccumulator of the one line `cable`, else a LinesAccumulator; window: their
    window_start, ripple_hz, rule."""
    if tuple(lines) == (LINE,):
        return partial(DesignAccumulator, **window)
    return partial(LinesAccumulator, lines=tuple(lines), **window)


# -- the running totals ---------------------------------------------------------------------
# a block's totals, in the order of its state vector
FIELDS = ("rows", "t_first", "t_last", "n", "mean", "m2", "t_max", "t_min", "slack", "taut_episode", "snaps",
          "snap_max", "roll_max", "pitch_max", "yaw_max", "mis_max", "p_prev", "energy", "slack_n", "p_time")
FIT_FIELDS = ("n", "ref", "s", "c", "ss", "cc", "sc", "x", "xs", "xc", "xx")
TRACK = ("last", "cand", "dir")            # the reversal tracker: last reversal, candidate, direction
_START = [0.0, math.nan, math.nan, 0.0, 0.0, 0.0, -math.inf, math.inf, 0.0, 0.0, 0.0, -math.inf, -math.inf,
          -math.inf, -math.inf, -math.inf, math.nan, 0.0, math.nan, math.nan]
_NF, _NFIT, _NT = len(FIELDS), len(FIT_FIELDS), len(TRACK)
_FIXED = _NF + len(FITTED) * _NFIT + _NT


class _Block:
    """Running totals over a stretch of rows (the whole run, or the window)."""

    def __init__(self, present: dict, omega: float | None):
        self.present, self.omega = present, omega
        self.v = list(_START)
        self.fits = [[0.0, math.nan] + [0.0] * (_NFIT - 2) for _ in FITTED]
        self.track = [math.nan, math.nan, 0.0]
        self.rev: list[float] = []

    def add(self, t, tension, roll, pitch, yaw, ex, ey, ez, power, top_mass, surge):
        v = self.v
        first = v[0] == 0.0
        if first:
            v[18] = SLACK_N + (G * top_mass if self.present["top_mass"] and math.isfinite(top_mass) else 0.0)
            v[1] = t
        v[0] += 1.0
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
            self._turn(tension)
        for k, (ok, a) in enumerate(zip(self.present["angles"], (roll, pitch, yaw))):
            if ok and a == a:
                v[12 + k] = max(v[12 + k], abs(a))
        if self.present["axis"]:
            angle = math.atan2(math.hypot(ey, ez), ex)
            if angle == angle:
                v[15] = max(v[15], angle)
        if self.present["power"] and power == power:
            if v[16] == v[16] and not first:          # trapezoid from the last row with a power (p_time)
                v[17] += 0.5 * (v[16] + power) * (t - v[19])
            v[16], v[19] = power, t
        if self.omega is not None:
            s, c = math.sin(self.omega * t), math.cos(self.omega * t)
        else:
            s = c = 0.0
        for fit, ok, x in zip(self.fits, self.present["fitted"], (pitch, roll, surge, tension)):
            if ok and x == x:
                if fit[0] == 0.0:
                    fit[1] = x                            # the first value: sums of x - ref (precision)
                x -= fit[1]
                fit[0] += 1.0
                fit[2] += s
                fit[3] += c
                fit[4] += s * s
                fit[5] += c * c
                fit[6] += s * c
                fit[7] += x
                fit[8] += x * s
                fit[9] += x * c
                fit[10] += x * x

    def _turn(self, x):
        """The turning points of the top tension (ASTM E1049's peaks and valleys, the first and
        the last point included): a candidate extremum is kept until the series turns."""
        last, cand, direction = self.track
        if last != last:
            self.track[0] = x                             # the first point
            self.rev.append(x)
            return
        ref = cand if cand == cand else last
        if x == ref:
            return
        step = 1.0 if x > ref else -1.0
        if cand != cand:
            self.track[1], self.track[2] = x, step
        elif step == direction:
            self.track[1] = x
        else:
            self.rev.append(cand)
            self.track[0], self.track[1], self.track[2] = cand, x, step

    def reversals(self) -> np.ndarray:
        cand = self.track[1]
        return np.array(self.rev + ([cand] if cand == cand else []))

    def state(self) -> np.ndarray:
        return np.concatenate([self.v, *self.fits, self.track, [len(self.rev)], self.rev]).astype(np.float64)

    def restore(self, saved: np.ndarray) -> int:
        """Take this block's entries from the front of saved; returns how many it took."""
        if len(saved) < _FIXED + 1:
            raise ValueError(f"design totals have {len(saved)} entries, fewer than {_FIXED + 1}")
        n_rev = float(saved[_FIXED])
        if not (math.isfinite(n_rev) and n_rev == int(n_rev) and 0 <= n_rev <= len(saved) - _FIXED - 1):
            raise ValueError(f"design totals: {n_rev!r} reversals in {len(saved) - _FIXED - 1} entries")
        n_rev = int(n_rev)
        values = [float(x) for x in saved[:_FIXED + 1 + n_rev]]
        self.v = values[:_NF]
        self.fits = [values[_NF + k * _NFIT:_NF + (k + 1) * _NFIT] for k in range(len(FITTED))]
        self.track = values[_FIXED - _NT:_FIXED]
        self.rev = values[_FIXED + 1:]
        return _FIXED + 1 + n_rev

    def totals(self) -> dict:
        out = dict(zip(FIELDS, self.v))
        out["fits"] = {name: dict(zip(FIT_FIELDS, fit)) for (name, *_), fit in zip(FITTED, self.fits)}
        out["reversals"] = self.reversals()
        return out


class DesignAccumulator:
    """Running totals of the design quantities over the rows of a run (columns: the names of a
    row's entries, in order): over the whole run and over the window from window_start (s) on,
    with the fits at ripple_hz (None: no ripple). state()/restore() give and take a float64
    vector (checkpoints)."""

    def __init__(self, columns: list[str], window_start: float = -math.inf, ripple_hz: float | None = None,
                 rule: str = "from the first row", line: str = LINE):
        columns = list(columns)
        pick = lambda name: columns.index(name) if name in columns else -1     # noqa: E731
        self.idx = [pick(f"{line}.top_tension"), *(pick(a) for a in ANGLES), *(pick(a) for a in AXIS), pick(POWER),
                    pick(f"{line}.top_node_mass"), pick(SURGE)]
        fitted = [pick(f"{line}.top_tension" if col == TENSION else col) >= 0 for _n, col, _f, _u in FITTED]
        self.present = {"tension": self.idx[0] >= 0, "angles": [i >= 0 for i in self.idx[1:4]],
                        "axis": all(i >= 0 for i in self.idx[4:7]), "power": self.idx[7] >= 0,
                        "top_mass": self.idx[8] >= 0, "fitted": fitted}
        self._take = np.array([max(i, 0) for i in self.idx], dtype=np.intp)
        self.window_start, self.ripple_hz, self.rule = float(window_start), ripple_hz, rule
        omega = 2.0 * math.pi * ripple_hz if ripple_hz else None
        self.whole, self.window = _Block(self.present, omega), _Block(self.present, omega)
        # a row at the window's start by the time grid's rounding belongs to it
        # (an infinite start is itself: -inf takes every row, +inf none)
        self._from = self.window_start - 1e-9 * max(1.0, abs(self.window_start)) if math.isfinite(window_start) \
            else self.window_start

    def add(self, t: float, row) -> None:
        """One row (all columns, in order) at time t."""
        values = np.asarray(row)[self._take].tolist()
        self.whole.add(t, *values)
        if t >= self._from:
            self.window.add(t, *values)

    def _config(self) -> list[float]:
        return [self.window_start, self.ripple_hz if self.ripple_hz else math.nan]

    def state(self) -> np.ndarray:
        return np.concatenate([self._config(), self.whole.state(), self.window.state()]).astype(np.float64)

    def restore(self, saved: np.ndarray) -> None:
        saved = np.asarray(saved, dtype=np.float64)
        if saved.ndim != 1:
            raise ValueError(f"design totals have shape {np.shape(saved)}, not a vector")
        if len(saved) < 2:
            raise ValueError(f"design totals have {len(saved)} entries, fewer than 2 (the window's settings)")
        same = lambda a, b: a == b or (a != a and b != b)       # noqa: E731
        if not all(same(a, b) for a, b in zip(saved[:2].tolist(), self._config())):
            raise ValueError(f"design totals of window start {saved[0]:g} s and ripple {saved[1]:g} Hz, "
                             f"not {self._config()[0]:g} s and {self._config()[1]:g} Hz")
        used = 2 + self.whole.restore(saved[2:])
        used += self.window.restore(saved[used:])
        if used != len(saved):
            raise ValueError(f"design totals have {len(saved) - used} entries too many")

    def totals(self) -> dict:
        """The running totals of both blocks by name (FIELDS; "fits", "reversals"), with which
        quantities the columns had and the window's settings."""
        has = {"tension": self.present["tension"], "roll": self.present["angles"][0],
               "pitch": self.present["angles"][1], "yaw": self.present["angles"][2],
               "axis": self.present["axis"], "power": self.present["power"],
               **{name: ok for (name, *_), ok in zip(FITTED, self.present["fitted"])}}
        return {"whole": self.whole.totals(), "window": self.window.totals(), "has": has,
                "window_start": self.window_start, "ripple_hz": self.ripple_hz, "rule": self.rule}


class LinesAccumulator:
    """A DesignAccumulator per mooring line (lines: the Cable instances), with the same window;
    the platform's quantities are the same in each. state()/restore() as DesignAccumulator's: the
    lines' vectors one after the other, each behind its length."""

    def __init__(self, columns: list[str], lines: tuple[str, ...], **window):
        self.lines = {inst: DesignAccumulator(columns, line=inst, **window) for inst in lines}

    def add(self, t: float, row) -> None:
        for acc in self.lines.values():
            acc.add(t, row)

    def state(self) -> np.ndarray:
        parts = [acc.state() for acc in self.lines.values()]
        return np.concatenate([[len(parts)], *([len(p), *p] for p in parts)]).astype(np.float64)

    def restore(self, saved: np.ndarray) -> None:
        saved = np.asarray(saved, dtype=np.float64)
        if saved.ndim != 1 or len(saved) < 1 or saved[0] != len(self.lines):
            raise ValueError(f"design totals of {f'{saved[0]:g}' if saved.ndim == 1 and len(saved) else '?'} lines, "
                             f"not {len(self.lines)}")
        at = 1
        for acc in self.lines.values():
            n = float(saved[at]) if at < len(saved) else math.nan
            if not (math.isfinite(n) and n == int(n) and 0 <= n <= len(saved) - at - 1):
                raise ValueError(f"design totals: a line's entry count {n:g} does not fit the {len(saved)} entries")
            acc.restore(saved[at + 1:at + 1 + int(n)])
            at += 1 + int(n)
        if at != len(saved):
            raise ValueError(f"design totals have {len(saved) - at} entries too many")

    def totals(self) -> dict:
        """{"lines": {instance: DesignAccumulator.totals()}}."""
        return {"lines": {inst: acc.totals() for inst, acc in self.lines.items()}}


def most_loaded(blocks: dict[str, dict]) -> str:
    """The line (instance) of a {instance: design block} whose top tension comes nearest its
    breaking load: the lowest safety factor; a line without one (no breaking load, no taut row)
    after every line with one, by its highest maximum; the first line of equals."""
    def load(block):
        factor, t_max = block.get("safety_factor"), block.get("top_tension_max_N")
        return (1, -factor) if factor is not None else (0, t_max if t_max is not None else -math.inf)
    return max(blocks, key=lambda inst: load(blocks[inst]))


def accumulate(time, columns: dict[str, np.ndarray], **window) -> dict:
    """The totals of whole series ({column name: (n,) array}, time (n,)), row by row;
    window: DesignAccumulator's window_start, ripple_hz, rule."""
    names = list(columns)
    acc = DesignAccumulator(names, **window)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    for t, row in zip(np.asarray(time, dtype=float).tolist(), data):
        acc.add(t, row)
    return acc.totals()


# -- from totals to the design block --------------------------------------------------------
def _num(x) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def fitted_amplitudes(fit: dict, with_ripple: bool) -> tuple[float | None, float | None]:
    """(forced, free) amplitudes of a fit's sums: the least-squares x ~ a + b sin + c cos (only a
    without a ripple), forced sqrt(b^2 + c^2), free sqrt(2) x the residual's rms. None where the
    window is too short to tell the ripple from the mean (a singular normal matrix)."""
    n = fit["n"]
    if n < 1:
        return None, None
    if not with_ripple:
        ssr = fit["xx"] - fit["x"] ** 2 / n
        return None, math.sqrt(2.0 * max(ssr, 0.0) / n)
    a = np.array([[n, fit["s"], fit["c"]], [fit["s"], fit["ss"], fit["sc"]], [fit["c"], fit["sc"], fit["cc"]]])
    rhs = np.array([fit["x"], fit["xs"], fit["xc"]])
    if n < 3 or np.linalg.cond(a) > 1e10:
        return None, None
    beta = np.linalg.solve(a, rhs)
    ssr = fit["xx"] - float(beta @ rhs)
    return math.hypot(beta[1], beta[2]), math.sqrt(2.0 * max(ssr, 0.0) / n)


def uls_utilisation(mean: float, dynamic: float, mbl: float, consequence_class: int) -> float:
    """DNV-OS-E301 ULS: T_d = gamma_mean T_c,mean + gamma_dyn T_c,dyn over S_c = 0.95 MBS (N, N, N);
    consequence class 1 with a mean above 2/3 of the dynamic tension: T_d = 1.3 (T_mean + T_dyn)."""
    g_mean, g_dyn = ULS_FACTORS[consequence_class]
    if consequence_class == 1 and mean > ULS_CC1_MEAN_RATIO * dynamic:
        design = ULS_CC1_COMMON * (mean + dynamic)
    else:
        design = g_mean * mean + g_dyn * dynamic
    return design / (STRENGTH_FACTOR * mbl)


def fatigue_block(reversals: np.ndarray, duration: float, mbl: float | None, material: str | None,
                  diameter: float | None) -> dict:
    """Fatigue of the line from the top tension's turning points over `duration` s: rainflow
    counting (ASTM E1049, `rainflow`; half cycles count 0.5), the damage-equivalent loads
    DEL_m = (sum n_i S_i^m / N_eq)^(1/m) for m = 3 and 5 (N_eq = EQUIVALENT_HZ x duration), and
    with the material's T-N curve (TN_CURVES) the damage per year, Miner's sum
    sum n_i / n_c(s_i) scaled from the duration to a year; null with a note otherwise."""
    import rainflow
    out = dict.fromkeys(FATIGUE_KEYS)
    if len(reversals) > 2:
        cycles = [(rng, count) for rng, _mean, count, _i, _j in rainflow.extract_cycles(reversals.tolist())]
    else:       # rainflow 3.2 drops a two-point series' last point; ASTM: one half cycle
        cycles = [(abs(reversals[1] - reversals[0]), 0.5)] if len(reversals) == 2 else []
    ranges = np.array([r for r, _ in cycles])
    counts = np.array([c for _, c in cycles])
    n_eq = EQUIVALENT_HZ * duration
    out["cycles"] = float(counts.sum()) if cycles else 0.0
    out["equivalent_cycles"] = n_eq
    if n_eq > 0:
        for m in (3, 5):
            out[f"del_m{m}_N"] = float((np.sum(counts * ranges ** m) / n_eq) ** (1.0 / m)) if cycles else 0.0
    out["material"] = material
    curve = TN_CURVES.get(material) if material else None
    if curve is None:
        out["note"] = (f"no DNV-OS-E301 T-N curve for {material!r} (it gives chain, wire and polyester; the "
                       "paper's line is taken as nylon)" if material else
                       "the line's material is not known (cable.line_type): no T-N curve")
        return out
    a_d, m, unit, bars = curve
    out.update(curve=CURVE_NAMES[material], a_D=a_d, m=m)
    if unit == "MBS":
        if not mbl:
            out["note"] = "no breaking load: the polyester curve needs it"
            return out
        s = ranges / mbl
    else:
        if not diameter:
            out["note"] = "no nominal diameter: the steel curves need the area"
            return out
        s = ranges / (bars * math.pi * (diameter * 1e3) ** 2 / 4.0)         # MPa: N over mm^2
    if duration > 0:
        damage = float(np.sum(counts * s ** m) / a_d) if cycles else 0.0
        out["damage_per_year"] = damage * YEAR_S / duration
        out["life_years"] = 1.0 / out["damage_per_year"] if out["damage_per_year"] > 0 else None
    return out


def design_summary(totals: dict, breaking_load: float | None = None, material: str | None = None,
                   diameter: float | None = None, whole: bool = False, line: str = LINE) -> dict:
    """The design block (KEYS, units in the names) of the window (whole=False) or of the whole
    run, from an accumulator's totals and the line's breaking load (N), material and nominal
    diameter (m) (line_of); `line` names the line's instance. What the run did not record is
    null: power_mean_W and energy_J without a POWER column (the paper's rotor)."""
    has = totals["has"]
    b = totals["whole" if whole else "window"]
    n = b["n"]
    taut = has["tension"] and n > 0
    t_max = b["t_max"] if taut else math.nan
    mean = b["mean"] if taut else math.nan
    t_min = b["t_min"] if taut else math.nan
    out = {
        "window_s": [_num(b["t_first"]), _num(b["t_last"])] if b["rows"] > 0 else None,
        "window_rule": "the whole run" if whole else totals["rule"],
        "top_tension_max_N": _num(t_max),
        "top_tension_min_N": _num(t_min),
        "top_tension_mean_N": _num(mean),
        "top_tension_std_N": _num(math.sqrt(max(b["m2"], 0.0) / n)) if taut else None,
        "snap_events": int(b["snaps"]) if has["tension"] else None,
        "snap_load_max_N": _num(b["snap_max"]) if taut and b["snaps"] > 0 else None,
        "snap_threshold_N": _num(b["slack_n"]) if has["tension"] and b["rows"] > 0 else None,
    }
    for name in ("roll", "pitch", "yaw"):
        out[f"{name}_max_deg"] = _num(math.degrees(b[f"{name}_max"])) if has[name] else None
    out["misalignment_max_deg"] = _num(math.degrees(b["mis_max"])) if has["axis"] else None
    duration = b["t_last"] - b["t_first"] if b["rows"] > 0 else math.nan
    if has["power"] and b["rows"] > 0:
        out["energy_J"] = _num(b["energy"])
        out["power_mean_W"] = _num(b["energy"] / duration) if duration > 0 else _num(b["p_prev"])
    else:
        out["power_mean_W"] = out["energy_J"] = None
    ripple = totals["ripple_hz"]
    out["ripple_frequency_Hz"] = _num(ripple) if ripple else None
    for name, _col, factor, unit in FITTED:
        forced, free = fitted_amplitudes(b["fits"][name], bool(ripple)) if has[name] else (None, None)
        out[f"{name}_forced_amplitude_{unit}"] = _num(forced * factor) if forced is not None else None
        out[f"{name}_free_amplitude_{unit}"] = _num(free * factor) if free is not None else None
    strong = breaking_load is not None and breaking_load > 0
    out["breaking_load_N"] = _num(breaking_load) if strong else None
    out["safety_factor"] = _num(breaking_load / t_max) if strong and taut and t_max > 0 else None
    for cc in (1, 2):
        out[f"uls_cc{cc}_utilisation"] = (_num(uls_utilisation(mean, t_max - mean, breaking_load, cc))
                                          if strong and taut else None)
    out["slack_dynamic_N"] = _num(mean - t_min)
    out["slack_limit_N"] = _num(SLACK_FRACTION * mean)
    out["slack_margin_N"] = _num(SLACK_FRACTION * mean - (mean - t_min))
    out["fatigue"] = (fatigue_block(b["reversals"], duration, breaking_load if strong else None, material, diameter)
                      if taut else dict.fromkeys(FATIGUE_KEYS))
    out["line"] = line
    return {k: out[k] for k in KEYS}


def design_blocks(totals: dict, cable_params: dict, line: str = LINE) -> tuple[dict, dict]:
    """summary.json's ("design", "design_whole_run") of a line from its accumulator's totals and
    the cable's parameters (resolved: runner.resolved_cable)."""
    mbl, material, diameter = line_of(cable_params)
    return (design_summary(totals, mbl, material, diameter, line=line),
            design_summary(totals, mbl, material, diameter, whole=True, line=line))


def table_entries(block: dict | None, keys=TABLE_KEYS) -> dict:
    """A design block's numbers by the sweep table's keys (TABLE_KEYS), None where it has none."""
    block = block or {}
    window = block.get("window_s") or [None, None]
    fatigue = block.get("fatigue") or {}
    flat = {"window_start_s": window[0], "window_end_s": window[1],
            **{f"fatigue.{k}": v for k, v in fatigue.items()}, **block}
    return {k: flat.get(k) for k in keys}


def format_design(design: dict, breaking_load: float | None = None, whole: dict | None = None) -> list[str]:
    """The CLI summary's lines of the design block (the window), with the whole run's tension
    extremes and snaps when given, and a warning when the top tension went above the cable's
    breaking load anywhere in the run (a safety factor below 1): the Cable FMU's own warning
    goes to its host's logger, which `umpcosim run` does not print. breaking_load (N) names the
    line's in the warning; by default the block's own `breaking_load_N`."""
    def f(key, fmt, unit="", d=design):
        x = d.get(key)
        return "-" if x is None else (fmt % x) + unit
    window = design.get("window_s") or [None, None]
    span = "-" if window[0] is None else f"{window[0]:g}-{window[1]:g} s"
    fat = design.get("fatigue") or {}
    lines = [f"design ({span}): top tension {f('top_tension_min_N', '%.0f')} .. {f('top_tension_max_N', '%.0f')} N "
             f"(mean {f('top_tension_mean_N', '%.1f')}, std {f('top_tension_std_N', '%.1f')}), "
             f"snap events {f('snap_events', '%d')}, safety factor {f('safety_factor', '%.2f')}, "
             f"ULS CC2 {f('uls_cc2_utilisation', '%.3f')}, slack margin {f('slack_margin_N', '%.0f', ' N')}",
             f"        pitch forced {f('pitch_forced_amplitude_deg', '%.3f')} + free "
             f"{f('pitch_free_amplitude_deg', '%.3f')} deg, roll {f('roll_forced_amplitude_deg', '%.3f')} + "
             f"{f('roll_free_amplitude_deg', '%.3f')} deg; max |roll| {f('roll_max_deg', '%.2f')}, "
             f"|pitch| {f('pitch_max_deg', '%.2f')}, |yaw| {f('yaw_max_deg', '%.1f')}, "
             f"misalignment {f('misalignment_max_deg', '%.1f')} deg",
             f"        DEL m=3 {f('del_m3_N', '%.1f', ' N', fat)}, damage/year {f('damage_per_year', '%.3g', '', fat)}; "
             f"mean power {f('power_mean_W', '%.1f', ' W')}, energy {f('energy_J', '%.0f', ' J')}"]
    if whole is not None:
        lines.append(f"        whole run: top tension max {f('top_tension_max_N', '%.0f', ' N', whole)}, "
                     f"snap events {f('snap_events', '%d', '', whole)} (max {f('snap_load_max_N', '%.0f', ' N', whole)}), "
                     f"safety factor {f('safety_factor', '%.2f', '', whole)}")
    worst = whole if whole is not None else design
    factor = worst.get("safety_factor")
    if factor is not None and factor < 1.0:
        if breaking_load is None:
            breaking_load = worst.get("breaking_load_N")        # the line's, as the blocks took it
        load = f" = {breaking_load:g} N" if breaking_load is not None else ""
        lines.append(f"warning: the top tension reached {f('top_tension_max_N', '%.0f', '', worst)} N, above "
                     f"{worst.get('line') or LINE}.breaking_load{load} (safety factor {factor:.2f}): the line would break")
    return lines
