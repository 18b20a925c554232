"""The design summary (umpcosim/design.py) on synthetic series: what it counts and how."""
import math

import numpy as np
import pytest

from oracles import rainflow_astm
from umpcosim import design
from umpcosim.design import DesignAccumulator, accumulate, design_summary

M_TOP = 0.6                      # kg: slack threshold 1 + 9.81 * 0.6 = 6.886 N


def series(n=2001, dt=0.05):
    t = np.arange(n) * dt
    rng = np.random.default_rng(5)
    tension = 500 + 300 * np.sin(0.7 * t) + rng.normal(scale=5, size=n)
    yaw = np.radians(400) * np.sin(0.02 * t)            # past a full turn: not wrapped
    cols = {"cable.top_tension": tension, "cable.top_node_mass": np.full(n, M_TOP),
            "platform.roll": np.radians(2) * np.sin(0.3 * t) - np.radians(0.5),
            "platform.pitch": -np.radians(3) * np.cos(0.2 * t), "platform.yaw": yaw,
            "platform.shaft_axis.x": np.cos(yaw), "platform.shaft_axis.y": np.zeros(n),
            "platform.shaft_axis.z": -np.sin(yaw), "rotor.electrical_power": 100 + 20 * np.sin(t),
            "platform.x": 4.0 + 0.1 * np.sin(0.5 * t)}
    return t, cols


def test_statistics_of_a_series():
    t, c = series()
    d = design_summary(accumulate(t, c), breaking_load=19604.0)
    assert list(d) == list(design.KEYS)
    T = c["cable.top_tension"]
    assert d["window_s"] == [0.0, t[-1]]                 # no window start: every row
    assert d["top_tension_max_N"] == T.max() and d["top_tension_min_N"] == T.min()
    assert d["top_tension_mean_N"] == pytest.approx(T.mean(), rel=1e-13)
    assert d["top_tension_std_N"] == pytest.approx(T.std(), rel=1e-11)
    assert d["safety_factor"] == pytest.approx(19604.0 / T.max(), rel=1e-15)
    assert d["breaking_load_N"] == 19604.0
    assert d["snap_events"] == 0 and d["snap_load_max_N"] is None        # never slack
    assert d["roll_max_deg"] == pytest.approx(np.degrees(np.abs(c["platform.roll"]).max()), rel=1e-13)
    assert d["pitch_max_deg"] == pytest.approx(np.degrees(np.abs(c["platform.pitch"]).max()), rel=1e-13)
    assert d["yaw_max_deg"] == pytest.approx(np.degrees(np.abs(c["platform.yaw"]).max()), rel=1e-13)
    assert d["yaw_max_deg"] > 360
    assert d["misalignment_max_deg"] == pytest.approx(180.0, abs=0.2)     # the shaft turned right round
    energy = np.trapezoid(c["rotor.electrical_power"], t)
    assert d["energy_J"] == pytest.approx(energy, rel=1e-12)
    assert d["power_mean_W"] == pytest.approx(energy / t[-1], rel=1e-12)
    assert d["snap_threshold_N"] == pytest.approx(1.0 + 9.81 * M_TOP, rel=1e-15)
    # no ripple: nothing forced, the free rest is all of it (sqrt(2) x the standard deviation)
    assert d["ripple_frequency_Hz"] is None and d["pitch_forced_amplitude_deg"] is None
    assert d["top_tension_free_amplitude_N"] == pytest.approx(math.sqrt(2) * T.std(), rel=1e-9)
    assert d["surge_free_amplitude_m"] == pytest.approx(math.sqrt(2) * c["platform.x"].std(), rel=1e-9)


def test_paper_rotor_has_no_power():
    """The paper's Rotor has a `power` (prescribed torque times prescribed speed) but no generator:
    without `rotor.electrical_power` (the turbine's) power and energy are null."""
    t, c = series(101)
    c["rotor.power"] = c.pop("rotor.electrical_power")
    d = design_summary(accumulate(t, c), 19604.0)
    assert d["power_mean_W"] is None and d["energy_J"] is None


def test_snap_events_are_slack_to_taut_transitions():
    """Slack rows (at or below the threshold, 6.886 N here) then taut rows: one event per
    transition; the start counts when the line starts slack; a return to slack ends an episode;
    the snap load is the largest tension of any episode a snap began."""
    thr = 1.0 + 9.81 * M_TOP
    T = np.array([5.6, 5.7, 900.0, 1900.0, 400.0,      # starts slack: snap 1, peak 1900
                  6.0, thr, 300.0, 350.0, 200.0,        # slack (the threshold itself is slack), snap 2
                  5.0, thr + 1e-9, 5.0, 2500.0,         # slack, snap 3 (just above), slack, snap 4: 2500
                  2400.0, 10.0, 6.5, 7.0])              # 6.5 slack, 7.0 taut: snap 5
    t = np.arange(len(T)) * 0.1
    d = design_summary(accumulate(t, {"cable.top_tension": T, "cable.top_node_mass": np.full(len(T), M_TOP)}), 19604.0)
    assert d["snap_events"] == 5
    assert d["snap_load_max_N"] == 2500.0
    assert d["top_tension_min_N"] == 5.0 and d["top_tension_max_N"] == 2500.0
    # a line taut from the first row: no event, no snap load, even with large peaks
    d = design_summary(accumulate(t, {"cable.top_tension": T[2:5], "cable.top_node_mass": np.full(3, M_TOP)}), 19604.0)
    assert d["snap_events"] == 0 and d["snap_load_max_N"] is None
    # a peak after an episode has ended without a snap is not a snap load
    T2 = np.array([500.0, 3.0, 100.0, 4.0, 50.0])
    d = design_summary(accumulate(np.arange(5.0), {"cable.top_tension": T2, "cable.top_node_mass": np.full(5, M_TOP)}), None)
    assert d["snap_events"] == 2 and d["snap_load_max_N"] == 100.0 and d["safety_factor"] is None


def test_missing_columns_give_null_and_nan_rows_are_skipped():
    t = np.arange(5.0)
    d = design_summary(accumulate(t, {"cable.top_tension": np.array([1.0, math.nan, 50.0, 20.0, 30.0])}), 100.0)
    assert d["snap_threshold_N"] == 1.0                     # no top_node_mass column: SLACK_N alone
    assert d["snap_events"] == 1 and d["top_tension_max_N"] == 50.0 and d["safety_factor"] == 2.0
    assert d["top_tension_mean_N"] == pytest.approx(25.25)
    for key in ("roll_max_deg", "pitch_max_deg", "yaw_max_deg", "misalignment_max_deg", "power_mean_W", "energy_J",
                "pitch_free_amplitude_deg", "roll_forced_amplitude_deg", "surge_free_amplitude_m"):
        assert d[key] is None


def test_the_window_takes_the_rows_from_its_start_on():
    """Rows before the window's start (a start-up spike, a slack row) are in the whole run only;
    the row at the start itself, also as the time grid rounds it, is in the window."""
    t = np.arange(2001) * 0.05                          # 0 .. 100 s
    T = 1000 + 10 * np.sin(0.9 * t)
    T[200] = 1800.0                                     # t = 10 s: the release's peak
    T[100] = 0.5                                        # t = 5 s: slack (below 1 N), then taut: a snap
    start = 40.0 - 1e-12                                # 40 s as the grid's t0 + k h may give it
    assert t[800] == 40.0
    totals = accumulate(t, {"cable.top_tension": T}, window_start=start, rule="test")
    window, whole = design_summary(totals, 19604.0), design_summary(totals, 19604.0, whole=True)
    assert list(whole) == list(window) == list(design.KEYS)
    assert window["window_s"] == [40.0, 100.0] and whole["window_s"] == [0.0, 100.0]
    assert window["window_rule"] == "test" and whole["window_rule"] == "the whole run"
    assert window["top_tension_max_N"] == T[800:].max() and whole["top_tension_max_N"] == 1800.0
    assert window["top_tension_mean_N"] == pytest.approx(T[800:].mean(), rel=1e-13)
    assert window["snap_events"] == 0 and whole["snap_events"] == 1
    assert window["safety_factor"] == 19604.0 / T[800:].max() and whole["safety_factor"] == 19604.0 / 1800.0
    # a window from just after a row leaves that row out
    totals = accumulate(t, {"cable.top_tension": T}, window_start=40.0 + 1e-6)
    assert design_summary(totals)["window_s"] == [t[801], 100.0]


def test_settle_time_rule_and_refusals():
    assert design.settle_time(0.0, 600.0) == (300.0, "min(600 s, 0.5 x run) = 300 s after t0")
    assert design.settle_time(0.0, 3600.0)[0] == 600.0
    assert design.settle_time(10.0, 30.0)[0] == 20.0                # after t0
    assert design.settle_time(0.0, 600.0, "equilibrium")[0] == 300.0       # without a ramp: as the paper's start
    assert design.settle_time(0.0, 600.0, "equilibrium", ramp=60.0) == (
        60.0, "the ripple's ramp, min(rotor.ripple_ramp = 60 s, 0.5 x run) = 60 s after t0")
    assert design.settle_time(0.0, 100.0, "equilibrium", ramp=60.0)[0] == 50.0  # capped at half the run
    assert design.settle_time(0.0, 600.0, "paper", ramp=60.0)[0] == 300.0      # the release is not the ramp
    assert design.settle_time(0.0, 600.0, settle=0) == (0.0, "--settle 0")
    assert design.settle_time(5.0, 600.0, settle=100.0) == (105.0, "--settle 100")
    for bad in (-1.0, 595.0, 600.0, math.inf, math.nan):
        with pytest.raises(ValueError, match=r"--settle .*: the settle time must be >= 0 and below the run's "
                                             r"length \(595 s\)"):
            design.settle_time(5.0, 600.0, settle=bad)


def test_forced_and_free_amplitudes_of_a_known_series():
    """x = mean + A sin(2 pi f t + phi) + B sin(2 pi f2 t), f the ripple: forced A, free B. Over
    200 s (4000 samples, the end point left out) both have whole periods (50 and 45): on the
    sampled grid the two are orthogonal (discrete Fourier bins 50 and 45), so the fit separates
    them to rounding (1e-9)."""
    f, f2, A, B = 0.25, 0.225, 0.221, 0.112
    t = 100.0 + np.arange(4000) * 0.05                  # a window that does not start at 0
    pitch = np.radians(0.4 + A * np.sin(2 * np.pi * f * t + 0.7) + B * np.sin(2 * np.pi * f2 * t))
    tension = 1017.0 + 2.9 * np.cos(2 * np.pi * f * t) + 16.0 * np.sin(2 * np.pi * f2 * t + 1.1)
    surge = 4.68 + 0.008 * np.sin(2 * np.pi * f * t - 2.0)          # forced only: the free rest is 0
    d = design_summary(accumulate(t, {"platform.pitch": pitch, "cable.top_tension": tension, "platform.x": surge},
                                  ripple_hz=f))
    assert d["ripple_frequency_Hz"] == f
    assert d["pitch_forced_amplitude_deg"] == pytest.approx(A, rel=1e-9)
    assert d["pitch_free_amplitude_deg"] == pytest.approx(B, rel=1e-9)
    assert d["top_tension_forced_amplitude_N"] == pytest.approx(2.9, rel=1e-9)
    assert d["top_tension_free_amplitude_N"] == pytest.approx(16.0, rel=1e-9)
    assert d["surge_forced_amplitude_m"] == pytest.approx(0.008, rel=1e-9)
    assert d["surge_free_amplitude_m"] == pytest.approx(0.0, abs=1e-9)
    assert d["roll_forced_amplitude_deg"] is None                   # no roll column


def test_uls_utilisation_and_slack_criterion_by_hand():
    """DNV-OS-E301: T_d = gamma_mean T_mean + gamma_dyn T_dyn over 0.95 MBS, T_dyn = T_max - T_mean;
    class 1 with T_mean > 2/3 T_dyn: 1.3 (T_mean + T_dyn). DNV-RP-H103: T_mean - T_min against
    0.9 T_mean."""
    t = np.arange(5.0)
    T = np.array([1000.0, 1100.0, 1000.0, 950.0, 950.0])          # mean 1000, max 1100, min 950
    d = design_summary(accumulate(t, {"cable.top_tension": T}), 20000.0)
    assert d["uls_cc1_utilisation"] == pytest.approx(1.3 * 1100.0 / (0.95 * 20000.0), rel=1e-14)
    assert d["uls_cc2_utilisation"] == pytest.approx((1.4 * 1000.0 + 2.1 * 100.0) / 19000.0, rel=1e-14)
    assert d["slack_dynamic_N"] == pytest.approx(50.0) and d["slack_limit_N"] == pytest.approx(900.0)
    assert d["slack_margin_N"] == pytest.approx(850.0)
    # a dynamic part larger than the mean: the two factors of class 1
    T = np.array([100.0, 400.0, 50.0, 0.0, 0.0])                  # mean 110, max 400: T_dyn 290
    d = design_summary(accumulate(t, {"cable.top_tension": T}), 1000.0)
    assert d["uls_cc1_utilisation"] == pytest.approx((1.1 * 110.0 + 1.5 * 290.0) / 950.0, rel=1e-14)
    assert d["slack_margin_N"] == pytest.approx(0.9 * 110.0 - 110.0)       # it goes slack: negative


def constant_amplitude(n_periods=50, f=0.25, dt=0.05, mean=1000.0, amp=100.0):
    t = np.arange(int(round(n_periods / f / dt)) + 1) * dt
    return t, mean + amp * np.sin(2 * np.pi * f * t)


def test_fatigue_of_a_constant_amplitude_tension_by_hand():
    """1000 + 100 sin(2 pi 0.25 t) over 200 s: its turning points are 1000, 1100, 900, ... 900,
    1000 (50 peaks, 50 valleys), and ASTM E1049 counts each range between two of them as half a
    cycle (each holds the start): 99 halves of 200 N and two of 100 N. DEL_m =
    ((49.5 200^m + 100^m) / 200)^(1/m); with the studless chain of 8 mm (two bars, 100.53 mm2)
    the damage is sum n (S/A)^3 / 6e10, per year x (365.25 d / 200 s)."""
    t, T = constant_amplitude()
    totals = accumulate(t, {"cable.top_tension": T})
    f = design_summary(totals, 20000.0, "chain", 0.008)["fatigue"]
    assert f["equivalent_cycles"] == 200.0 and f["cycles"] == 50.5
    for m in (3, 5):
        assert f[f"del_m{m}_N"] == pytest.approx(((49.5 * 200.0 ** m + 100.0 ** m) / 200.0) ** (1 / m), rel=1e-9)
    area = 2 * math.pi * 8.0 ** 2 / 4
    damage = (49.5 * (200.0 / area) ** 3 + (100.0 / area) ** 3) / 6.0e10
    assert f["damage_per_year"] == pytest.approx(damage * 365.25 * 86400 / 200.0, rel=1e-9)
    assert f["life_years"] == pytest.approx(1 / f["damage_per_year"], rel=1e-12)
    assert (f["material"], f["a_D"], f["m"]) == ("chain", 6.0e10, 3.0) and f["note"] is None
    # polyester: the range over the breaking strength, a_D 0.259, m 13.46
    f = design_summary(totals, 20000.0, "polyester", 0.008)["fatigue"]
    damage = (49.5 * (200.0 / 20000.0) ** 13.46 + (100.0 / 20000.0) ** 13.46) / 0.259
    assert f["damage_per_year"] == pytest.approx(damage * 365.25 * 86400 / 200.0, rel=1e-9)
    # the other steel curves differ by their a_D and m only
    wire = design_summary(totals, 20000.0, "wire_spiral", 0.008)["fatigue"]
    area = math.pi * 8.0 ** 2 / 4
    damage = (49.5 * (200.0 / area) ** 4.8 + (100.0 / area) ** 4.8) / 1.7e17
    assert wire["damage_per_year"] == pytest.approx(damage * 365.25 * 86400 / 200.0, rel=1e-9)


@pytest.mark.parametrize("material", ["nylon", "hmpe", None])
def test_no_damage_without_a_dnv_curve(material):
    t, T = constant_amplitude(5)
    f = design_summary(accumulate(t, {"cable.top_tension": T}), 20000.0, material, 0.008)["fatigue"]
    assert f["damage_per_year"] is None and f["del_m3_N"] > 0 and f["note"]
    assert (repr(material) in f["note"]) if material else "not known" in f["note"]


def test_fatigue_against_an_independent_rainflow():
    """A random tension over a window, against tests/oracles.py's rainflow (ASTM E1049 written
    again, from the whole series, not from the accumulator's turning points)."""
    rng = np.random.default_rng(11)
    t = np.arange(6001) * 0.05
    T = (1000 + 30 * np.sin(2 * np.pi * 0.262 * t) + 80 * np.sin(2 * np.pi * 0.02 * t)
         + np.cumsum(rng.normal(scale=2.0, size=t.size)))
    start = 60.0
    f = design_summary(accumulate(t, {"cable.top_tension": T}, window_start=start), 20000.0, "wire", 0.01)["fatigue"]
    cycles = rainflow_astm(T[t >= start])
    ranges, counts = np.array([r for r, _ in cycles]), np.array([c for _, c in cycles])
    duration = t[-1] - start
    assert f["cycles"] == counts.sum()
    for m in (3, 5):
        assert f[f"del_m{m}_N"] == pytest.approx((np.sum(counts * ranges ** m) / duration) ** (1 / m), rel=1e-12)
    stress = ranges / (math.pi * 10.0 ** 2 / 4)
    assert f["damage_per_year"] == pytest.approx(np.sum(counts * stress ** 4) / 3.4e14 * 365.25 * 86400 / duration,
                                                 rel=1e-12)


def test_state_restores_the_accumulation_exactly():
    """A checkpoint's totals: stopping half way (before the window, then within it), restoring
    into a new accumulator and going on gives the same totals as one pass."""
    t, c = series(400)
    names = list(c)
    data = np.column_stack([c[n] for n in names])
    window = {"window_start": 10.0, "ripple_hz": 0.3, "rule": "test"}
    whole = DesignAccumulator(names, **window)
    for k in range(400):
        whole.add(t[k], data[k])
    for stop in (150, 300):
        first = DesignAccumulator(names, **window)
        for k in range(stop):
            first.add(t[k], data[k])
        second = DesignAccumulator(names, **window)
        second.restore(first.state())
        for k in range(stop, 400):
            second.add(t[k], data[k])
        assert np.array_equal(second.state(), whole.state())
        for block in (False, True):
            a = design_summary(second.totals(), 1e4, "chain", 0.01, whole=block)
            assert a == design_summary(whole.totals(), 1e4, "chain", 0.01, whole=block)
    with pytest.raises(ValueError):
        second.restore(np.zeros(3))
    with pytest.raises(ValueError, match="window start"):       # another run's window
        DesignAccumulator(names, window_start=20.0, ripple_hz=0.3).restore(whole.state())
    with pytest.raises(ValueError):
        second.restore(np.append(whole.state(), 1.0))


def test_ripple_frequency_of_the_rotors():
    p = {"current_speed": 0.386, "reference_speed": 0.514, "ripple_frequency": 0.262, "thrust_ripple": 0.2,
         "torque_ripple": 0.2, "force_table": ""}
    assert design.ripple_frequency("Rotor", p) == pytest.approx(0.262 * 0.386 / 0.514, rel=1e-15)
    assert design.ripple_frequency("Rotor", {**p, "thrust_ripple": 0.0, "torque_ripple": 0.0}) is None
    assert design.ripple_frequency("Rotor", {**p, "ripple_frequency": 0.0}) is None
    assert design.ripple_frequency("Turbine", {"current_speed": 0.514}) is None


def test_ripple_frequency_of_a_force_table(tmp_path):
    """A table of one period, 0 to 4 s at U0: its fundamental is 0.25 Hz at U0, x U/U0 in the run."""
    table = tmp_path / "loads.csv"
    table.write_text("time,thrust,torque\n0,180,148\n1,200,150\n2,180,148\n3,160,146\n4,180,148\n")
    p = {"current_speed": 0.257, "reference_speed": 0.514, "ripple_frequency": 0.262, "thrust_ripple": 0.2,
         "torque_ripple": 0.2, "force_table": str(table)}
    assert design.ripple_frequency("Rotor", p) == pytest.approx(0.25 * 0.5, rel=1e-15)
    assert design.ripple_frequency("Rotor", {**p, "force_table": str(tmp_path / "none.csv")}) is None


def test_line_of_reads_the_cable_parameters():
    assert design.line_of({"breaking_load": 19604.0, "diameter": 0.008}) == (19604.0, None, 0.008)
    assert design.line_of({"breaking_load": 5e5, "line_type": "chain", "nominal_diameter": 0.02,
                           "diameter": 0.036}) == (5e5, "chain", 0.02)


def test_format_design_prints_its_lines():
    t, c = series(101)
    totals = accumulate(t, c, window_start=2.0)
    d, whole = design_summary(totals, 19604.0), design_summary(totals, 19604.0, whole=True)
    lines = design.format_design(d, 19604.0, whole)
    assert len(lines) == 4 and lines[0].startswith("design (2-5 s): top tension") and "snap events" in lines[0]
    assert "misalignment" in lines[1] and "pitch forced - + free" in lines[1]
    assert "whole run: top tension max" in lines[3]
    energy = np.trapezoid(c["rotor.electrical_power"][40:], t[40:])
    assert f"mean power {energy / 3.0:.1f} W, energy {energy:.0f} J" in lines[2]
    c.pop("rotor.electrical_power")                     # the paper's rotor: no generator
    assert "mean power -, energy -" in design.format_design(design_summary(accumulate(t, c), 19604.0))[2]


# -- exact behaviour at the edges (each case worked by hand; mutmut's survivors, docs/testing.md) --------------
def test_a_run_without_a_tension_column_has_no_tension_numbers():
    """No top tension (another SSD): every number that needs it is null, the fatigue block too."""
    t = np.arange(3.0)
    d = design_summary(accumulate(t, {"platform.roll": np.radians([1.0, -2.0, 0.5])}), 20000.0, "chain", 0.01)
    for key in ("top_tension_max_N", "top_tension_min_N", "top_tension_mean_N", "top_tension_std_N", "snap_events",
                "snap_load_max_N", "snap_threshold_N", "safety_factor", "uls_cc1_utilisation", "slack_dynamic_N",
                "slack_limit_N", "slack_margin_N"):
        assert d[key] is None, key
    assert d["fatigue"] == dict.fromkeys(design.FATIGUE_KEYS)
    assert d["roll_max_deg"] == pytest.approx(2.0, rel=1e-14) and d["breaking_load_N"] == 20000.0
    # a tension column of NaN only: no tension row either
    d = design_summary(accumulate(t, {"cable.top_tension": np.full(3, math.nan)}), 20000.0)
    assert d["top_tension_max_N"] is None and d["top_tension_mean_N"] is None and d["snap_events"] == 0


def test_one_row_and_a_constant_tension():
    """One row: the window is [t, t], its tension is the extremes and the mean, std 0, no cycle;
    the power is the row's (no duration to average over), the energy 0. A constant tension over
    several rows: std 0, free amplitude 0, no cycle, damage 0, no life."""
    d = design_summary(accumulate([7.0], {"cable.top_tension": [300.0], "rotor.electrical_power": [42.0],
                                          "cable.top_node_mass": [0.5]}), 600.0, "chain", 0.01)
    assert d["window_s"] == [7.0, 7.0] and d["snap_threshold_N"] == 1.0 + 9.81 * 0.5
    assert (d["top_tension_max_N"], d["top_tension_min_N"], d["top_tension_std_N"]) == (300.0, 300.0, 0.0)
    assert d["safety_factor"] == 2.0 and d["power_mean_W"] == 42.0 and d["energy_J"] == 0.0
    assert d["top_tension_free_amplitude_N"] == 0.0
    f = d["fatigue"]
    assert f["cycles"] == 0.0 and f["equivalent_cycles"] == 0.0 and f["del_m3_N"] is None
    assert f["damage_per_year"] is None and f["curve"] == "DNV-OS-E301 studless chain"
    t = np.arange(4.0)
    d = design_summary(accumulate(t, {"cable.top_tension": np.full(4, 250.0)}), 500.0, "chain", 0.01)
    assert d["top_tension_std_N"] == 0.0 and d["top_tension_free_amplitude_N"] == 0.0
    f = d["fatigue"]
    assert (f["cycles"], f["equivalent_cycles"], f["del_m3_N"], f["del_m5_N"]) == (0.0, 3.0, 0.0, 0.0)
    assert f["damage_per_year"] == 0.0 and f["life_years"] is None


def test_power_over_one_second_and_nan_power_rows():
    """Power 10 W then 30 W one second apart: 20 J over 1 s, 20 W. A NaN power row at the start or
    the end is skipped (the trapezoid over the others)."""
    d = design_summary(accumulate([0.0, 1.0], {"rotor.electrical_power": [10.0, 30.0]}))
    assert d["energy_J"] == 20.0 and d["power_mean_W"] == 20.0
    for p in ([math.nan, 10.0, 30.0], [10.0, 30.0, math.nan]):
        t = [0.0, 1.0, 2.0] if p[0] == p[0] else [-1.0, 0.0, 1.0]
        d = design_summary(accumulate(t, {"rotor.electrical_power": p}))
        assert d["energy_J"] == 20.0, p
    # a NaN row inside: the trapezoid joins the rows on each side of it, 10 W for 2 s
    d = design_summary(accumulate([0.0, 1.0, 2.0], {"rotor.electrical_power": [10.0, math.nan, 10.0]}))
    assert d["energy_J"] == 20.0 and d["power_mean_W"] == 10.0


def test_breaking_loads_at_the_edges():
    """A breaking load of 0 or below is none; 1 N is one; a top tension of at most 0 gives no
    safety factor, of 0.5 N a factor 2 on 1 N."""
    t = np.arange(2.0)
    for mbl in (0.0, -5.0):
        d = design_summary(accumulate(t, {"cable.top_tension": [400.0, 600.0]}), mbl, "polyester")
        assert d["breaking_load_N"] is None and d["safety_factor"] is None and d["uls_cc2_utilisation"] is None
        assert d["fatigue"]["note"] == "no breaking load: the polyester curve needs it"
        assert d["fatigue"]["damage_per_year"] is None
    d = design_summary(accumulate(t, {"cable.top_tension": [0.25, 0.5]}), 1.0)
    assert d["breaking_load_N"] == 1.0 and d["safety_factor"] == 2.0
    d = design_summary(accumulate(t, {"cable.top_tension": [0.0, 0.0]}), 1.0)
    assert d["safety_factor"] is None and d["breaking_load_N"] == 1.0


def test_uls_class_1_at_a_mean_of_exactly_two_thirds_of_the_dynamic_part():
    """T_mean = 2 N, T_dyn = 3 N: 2/3 x 3 = 2 exactly, not above: the two factors, 1.1 x 2 + 1.5 x 3."""
    assert design.uls_utilisation(2.0, 3.0, 100.0, 1) == pytest.approx(6.7 / 95.0, rel=1e-15)
    assert design.uls_utilisation(2.0, 3.0, 100.0, 2) == pytest.approx((1.4 * 2 + 2.1 * 3) / 95.0, rel=1e-15)


def test_one_snap_has_its_load_and_the_window_can_be_empty():
    d = design_summary(accumulate(np.arange(3.0), {"cable.top_tension": [0.5, 80.0, 60.0]}))
    assert d["snap_events"] == 1 and d["snap_load_max_N"] == 80.0
    # a window that starts after the last row has none; the whole run has them
    totals = accumulate(np.arange(3.0), {"cable.top_tension": [0.5, 80.0, 60.0], "rotor.electrical_power": [1.0] * 3},
                        window_start=5.0)
    d, whole = design_summary(totals), design_summary(totals, whole=True)
    assert d["window_s"] is None and d["energy_J"] is None and d["power_mean_W"] is None
    assert d["snap_threshold_N"] is None and d["top_tension_max_N"] is None
    assert whole["window_s"] == [0.0, 2.0] and whole["energy_J"] == 2.0
    # an infinite start: -inf takes every row, +inf none
    for start, rows in ((-math.inf, [0.0, 2.0]), (math.inf, None)):
        assert design_summary(accumulate(np.arange(3.0), {"cable.top_tension": [1.0] * 3},
                                         window_start=start))["window_s"] == rows


def test_the_window_start_tolerance_is_1e_9_relative_with_1_s_at_least():
    """A row belongs to the window if it is at most 1e-9 max(1 s, |start|) before the start."""
    T = {"cable.top_tension": [5.0, 5.0]}
    first = lambda t, start: design_summary(accumulate(t, T, window_start=start))["window_s"][0]   # noqa: E731
    assert first([40.0, 41.0], 40.0 + 1e-9) == 40.0              # 1e-9 < 4e-8
    assert first([40.0, 41.0], 40.0 + 1e-7) == 41.0
    assert first([1.0, 2.0], 1.0 + 1.5e-9) == 2.0                # 1.5e-9 > 1e-9 x 1 s
    assert first([1.0, 2.0], 1.0 + 0.5e-9) == 1.0
    assert first([-1e-9, 1.0], 0.0) == -1e-9                     # exactly at the tolerance: in


def test_each_column_is_found_in_the_first_place_too():
    """A column recognised at index 0 of the row as anywhere else (the accumulator's -1 is 'absent')."""
    n = 3
    t = np.arange(float(n))
    for name, key in (("platform.roll", "roll_max_deg"), ("platform.pitch", "pitch_max_deg"),
                      ("platform.yaw", "yaw_max_deg"), ("rotor.electrical_power", "energy_J")):
        d = design_summary(accumulate(t, {name: np.radians([1.0, 3.0, 2.0]), "cable.top_tension": np.ones(n)}))
        assert d[key] is not None, name
    axis = {"platform.shaft_axis.x": np.full(n, 0.6), "platform.shaft_axis.y": np.full(n, 0.8),
            "platform.shaft_axis.z": np.zeros(n)}
    # the axis (0.6, 0.8, 0) is atan2(0.8, 0.6) = 53.13 deg off x, also without a power column
    assert design_summary(accumulate(t, axis))["misalignment_max_deg"] == pytest.approx(
        math.degrees(math.atan2(0.8, 0.6)), rel=1e-14)
    axis["platform.shaft_axis.y"], axis["platform.shaft_axis.z"] = np.zeros(n), np.full(n, -0.8)
    assert design_summary(accumulate(t, axis))["misalignment_max_deg"] == pytest.approx(
        math.degrees(math.atan2(0.8, 0.6)), rel=1e-14)
    del axis["platform.shaft_axis.x"]
    assert design_summary(accumulate(t, axis))["misalignment_max_deg"] is None
    d = design_summary(accumulate(t, {"cable.top_node_mass": np.full(n, 2.0), "cable.top_tension": np.ones(n)}))
    assert d["snap_threshold_N"] == 1.0 + 9.81 * 2.0


def test_three_rows_fit_the_ripple_exactly():
    """x = 10 + 3 sin wt + 4 cos wt at t = 0, 1, 2 s, f = 0.1 Hz: three unknowns, three rows, an
    exact fit: forced 5, free 0; the whole run's block fits the ripple as the window's does."""
    w = 2 * math.pi * 0.1
    t = np.array([0.0, 1.0, 2.0])
    x = 10 + 3 * np.sin(w * t) + 4 * np.cos(w * t)
    totals = accumulate(t, {"cable.top_tension": x}, ripple_hz=0.1)
    for whole in (False, True):
        d = design_summary(totals, whole=whole)
        assert d["top_tension_forced_amplitude_N"] == pytest.approx(5.0, rel=1e-12)
        assert d["top_tension_free_amplitude_N"] == pytest.approx(0.0, abs=1e-6)
    # two rows are too few: nothing
    d = design_summary(accumulate(t[:2], {"cable.top_tension": x[:2]}, ripple_hz=0.1))
    assert d["top_tension_forced_amplitude_N"] is None and d["top_tension_free_amplitude_N"] is None
    # rows at one phase only (t = k/f): the ripple cannot be told from the mean
    d = design_summary(accumulate([0.0, 10.0, 20.0, 30.0], {"cable.top_tension": [1.0, 2.0, 3.0, 4.0]}, ripple_hz=0.1))
    assert d["top_tension_forced_amplitude_N"] is None
    # a ripple of 0 Hz is no ripple
    assert design_summary(accumulate(t, {"cable.top_tension": x}, ripple_hz=0.0))["ripple_frequency_Hz"] is None


def test_the_fit_against_numpy_least_squares():
    """Seven irregular rows, one NaN among them (skipped): forced and free against np.linalg.lstsq
    of x ~ a + b sin + c cos over the others (free: sqrt(2 SSR / n))."""
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0.0, 9.0, 8))
    x = 50.0 + rng.normal(scale=4.0, size=8)
    x[4] = math.nan
    w = 2 * math.pi * 0.13
    d = design_summary(accumulate(t, {"cable.top_tension": x}, ripple_hz=0.13))
    ok = x == x
    a = np.column_stack([np.ones(ok.sum()), np.sin(w * t[ok]), np.cos(w * t[ok])])
    beta, ssr, *_ = np.linalg.lstsq(a, x[ok], rcond=None)
    assert d["top_tension_forced_amplitude_N"] == pytest.approx(math.hypot(beta[1], beta[2]), rel=1e-9)
    assert d["top_tension_free_amplitude_N"] == pytest.approx(math.sqrt(2 * ssr[0] / ok.sum()), rel=1e-9)
    # without a ripple: sqrt(2) x the standard deviation of the values that are not NaN
    d = design_summary(accumulate(t, {"cable.top_tension": x}))
    assert d["top_tension_free_amplitude_N"] == pytest.approx(math.sqrt(2) * np.std(x[ok]), rel=1e-12)


def test_turning_points_of_short_series():
    """The reversals ASTM E1049 counts: first and last points and every change of direction; a
    repeated value is no point."""
    rev = lambda T: list(accumulate(np.arange(float(len(T))), {"cable.top_tension": T})["whole"]["reversals"])  # noqa
    assert rev([1.0, 2.0, 3.0, 2.0, 1.0]) == [1.0, 3.0, 1.0]
    assert rev([1.0, 1.0, 2.0, 2.0, 0.0]) == [1.0, 2.0, 0.0]
    assert rev([5.0, 5.0]) == [5.0] and rev([5.0]) == [5.0]


def test_fatigue_of_two_and_three_turning_points():
    """Two points 100 N apart: one half cycle of 100 N (ASTM), over 1 s: DEL_3 = (0.5 x 100^3)^(1/3).
    Three (100, 300, 200): rainflow's halves of 200 and 100 N. One point: nothing."""
    f = design.fatigue_block(np.array([100.0, 200.0]), 1.0, 1e4, "chain", 0.01)
    assert f["cycles"] == 0.5 and f["del_m3_N"] == pytest.approx((0.5 * 100.0 ** 3) ** (1 / 3), rel=1e-14)
    area = 2 * math.pi * 10.0 ** 2 / 4
    assert f["damage_per_year"] == pytest.approx(0.5 * (100.0 / area) ** 3 / 6e10 * design.YEAR_S, rel=1e-12)
    f = design.fatigue_block(np.array([100.0, 300.0, 200.0]), 2.0, 1e4, "chain", 0.01)
    assert f["cycles"] == 1.0
    assert f["del_m5_N"] == pytest.approx(((0.5 * 200.0 ** 5 + 0.5 * 100.0 ** 5) / 2.0) ** 0.2, rel=1e-14)
    f = design.fatigue_block(np.array([100.0]), 2.0, 1e4, "chain", 0.01)
    assert (f["cycles"], f["del_m3_N"], f["damage_per_year"], f["life_years"]) == (0.0, 0.0, 0.0, None)
    f = design.fatigue_block(np.array([100.0]), 0.0, 1e4, "chain", 0.01)     # no duration: no rates
    assert (f["equivalent_cycles"], f["del_m3_N"], f["damage_per_year"]) == (0.0, None, None)


def test_fatigue_notes_say_what_is_missing():
    rev = np.array([100.0, 200.0])
    assert design.fatigue_block(rev, 1.0, 1e4, "chain", None)["note"] == \
        "no nominal diameter: the steel curves need the area"
    assert design.fatigue_block(rev, 1.0, None, "polyester", 0.01)["note"] == \
        "no breaking load: the polyester curve needs it"
    assert design.fatigue_block(rev, 1.0, 1e4, "nylon", 0.01)["note"] == (
        "no DNV-OS-E301 T-N curve for 'nylon' (it gives chain, wire and polyester; the paper's line is taken as nylon)")
    assert design.fatigue_block(rev, 1.0, 1e4, None, 0.01)["note"] == \
        "the line's material is not known (cable.line_type): no T-N curve"
    assert set(design.fatigue_block(rev, 1.0, 1e4, "wire", None)) == set(design.FATIGUE_KEYS)


def test_settle_messages():
    with pytest.raises(ValueError, match=r"^--settle -1: the settle time must be >= 0 and below the run's length "
                                         r"\(600 s\)$"):
        design.settle_time(0.0, 600.0, settle=-1.0)
    with pytest.raises(ValueError, match=r"^--settle 'x': the settle time"):
        design.settle_time(0.0, 600.0, settle="x")
    with pytest.raises(ValueError, match=r"^unknown start 'moon'$"):
        design.settle_time(0.0, 600.0, "moon")
    assert design.settle_time(0.0, 600.0, "equilibrium", ramp=0.5)[0] == 0.5


def test_ripple_frequency_edges(tmp_path):
    """No force_table key is no table; a table from 1 to 3 s has a period of 2 s; a table of one
    period of 1 s gives 1 Hz at U0; no current, no ripple."""
    p = {"current_speed": 0.514, "reference_speed": 0.514, "ripple_frequency": 0.262, "thrust_ripple": 0.2,
         "torque_ripple": 0.0}
    assert design.ripple_frequency("Rotor", p) == pytest.approx(0.262, rel=1e-15)
    assert design.ripple_frequency("Rotor", {**p, "current_speed": 0.0}) is None
    table = tmp_path / "t.csv"
    table.write_text("time,thrust,torque\n1,180,148\n2,200,150\n3,180,148\n")
    assert design.ripple_frequency("Rotor", {**p, "force_table": str(table)}) == pytest.approx(0.5, rel=1e-15)
    assert design.ripple_frequency("Rotor", {**p, "force_table": str(table), "current_speed": 0.0}) is None
    table.write_text("time,thrust,torque\n0,180,148\n1,200,150\n")
    assert design.ripple_frequency("Rotor", {**p, "force_table": str(table)}) == pytest.approx(1.0, rel=1e-15)


def test_line_of_material_and_missing_entries():
    assert design.line_of({}) == (None, None, None)
    assert design.line_of({"material": "wire", "line_type": "wire_6x36"}) == (None, "wire", None)


def test_state_checks_name_what_is_wrong():
    """restore() refuses another run's totals with the numbers that differ; a state without a
    ripple (NaN in it) goes back into an accumulator without one."""
    names = ["cable.top_tension"]
    acc = DesignAccumulator(names, window_start=10.0)
    for k in range(5):
        acc.add(float(k) * 5, [100.0 + k])
    s = acc.state()
    other = DesignAccumulator(names, window_start=10.0)
    other.restore(s)
    assert np.array_equal(other.state(), s, equal_nan=True)
    with pytest.raises(ValueError, match=r"^design totals of window start 10 s and ripple nan Hz, not 10 s and 0.3 Hz$"):
        DesignAccumulator(names, window_start=10.0, ripple_hz=0.3).restore(s)
    with pytest.raises(ValueError, match=r"^design totals of window start 20 s and ripple 0.3 Hz, not 10 s and nan Hz$"):
        acc.restore(DesignAccumulator(names, window_start=20.0, ripple_hz=0.3).state())
    with pytest.raises(ValueError, match=r"^design totals have shape \(1, \d+\), not a vector$"):
        other.restore(s.reshape(1, -1))
    with pytest.raises(ValueError, match=r"^design totals have shape \(\d+, 1\), not a vector$"):
        other.restore(s.reshape(-1, 1))
    fixed = design._FIXED
    with pytest.raises(ValueError, match=rf"^design totals have 0 entries, fewer than {fixed + 1}$"):
        other.restore(s[:2])
    with pytest.raises(ValueError, match=rf"^design totals have {fixed} entries, fewer than {fixed + 1}$"):
        other.restore(s[:2 + fixed])
    with pytest.raises(ValueError, match=r"^design totals have 1 entries too many$"):
        other.restore(np.append(s, 0.0))
    empty = DesignAccumulator(names).state()           # no rows: no reversals in either block
    assert empty[2 + fixed] == 0.0 and len(empty) == 2 * (fixed + 1) + 2
    for n_rev, shown in ((1.0, "1.0"), (0.5, "0.5"), (-1.0, "-1.0"), (math.nan, "nan"), (math.inf, "inf")):
        bad = empty.copy()
        bad[-1] = n_rev
        with pytest.raises(ValueError, match=rf"^design totals: {shown} reversals in 0 entries$"):
            DesignAccumulator(names).restore(bad)
    assert DesignAccumulator(names).totals()["rule"] == "from the first row"


def test_design_blocks_table_entries_and_monitor():
    """design_blocks: the window's block and the whole run's with the cable's line; table_entries:
    the sweep table's keys, None where the block has none; monitor: the factory with the window's
    rule and the rotor's ripple."""
    t = np.arange(6.0)
    totals = accumulate(t, {"cable.top_tension": [100.0, 300.0, 200.0, 300.0, 100.0, 200.0]}, window_start=2.0,
                        rule="test")
    window, whole = design.design_blocks(totals, {"breaking_load": 900.0, "line_type": "chain",
                                                  "nominal_diameter": 0.01})
    assert window == design_summary(totals, 900.0, "chain", 0.01)
    assert whole == design_summary(totals, 900.0, "chain", 0.01, whole=True)
    assert window["safety_factor"] == 3.0 and window["window_s"] == [2.0, 5.0] and whole["window_s"] == [0.0, 5.0]
    row = design.table_entries(window)
    assert list(row) == list(design.TABLE_KEYS)
    assert row["window_start_s"] == 2.0 and row["window_end_s"] == 5.0 and row["safety_factor"] == 3.0
    assert row["fatigue.del_m3_N"] == window["fatigue"]["del_m3_N"] > 0
    assert row["fatigue.damage_per_year"] == window["fatigue"]["damage_per_year"] > 0
    assert design.table_entries(whole, design.WHOLE_RUN_TABLE_KEYS) == {
        k: whole[k] for k in design.WHOLE_RUN_TABLE_KEYS}
    assert design.table_entries(None) == dict.fromkeys(design.TABLE_KEYS)
    # a layout's other line: both blocks name it (summary.json's design_lines)
    params = {"breaking_load": 900.0, "line_type": "chain", "nominal_diameter": 0.01}
    assert [b["line"] for b in design.design_blocks(totals, params, "cable2")] == ["cable2", "cable2"]
    assert window["line"] == whole["line"] == "cable"
    assert design.table_entries({"window_s": None, "fatigue": None}) == dict.fromkeys(design.TABLE_KEYS)
    rotor = {"current_speed": 0.514, "reference_speed": 0.514, "ripple_frequency": 0.25, "thrust_ripple": 0.1,
             "torque_ripple": 0.0, "ripple_ramp": 60.0}
    make = design.monitor({"rotor": rotor}, "Rotor", 0.0, 600.0, "equilibrium")
    acc = make(["cable.top_tension"])
    assert (acc.window_start, acc.ripple_hz) == (60.0, 0.25)
    assert acc.rule == "the ripple's ramp, min(rotor.ripple_ramp = 60 s, 0.5 x run) = 60 s after t0"
    acc = design.monitor({"rotor": rotor}, "Turbine", 10.0, 610.0, settle=100.0)(["cable.top_tension"])
    assert (acc.window_start, acc.ripple_hz, acc.rule) == (110.0, None, "--settle 100")
    acc = design.monitor({}, "Rotor", 0.0, 600.0)(["cable.top_tension"])
    assert (acc.window_start, acc.ripple_hz) == (300.0, None)
    acc = design.monitor({"rotor": {}}, "Rotor", 0.0, 600.0, "equilibrium")(["cable.top_tension"])
    assert acc.window_start == 300.0                   # no ripple_ramp: no ramp, as the paper's start


def test_format_design_lines_exactly():
    """The printed lines of a hand-made block, character for character; a block of nulls prints
    "-"; the warning when the safety factor is below 1 (the whole run's when given), with the
    breaking load when known."""
    d = {"window_s": [300.0, 600.0], "top_tension_min_N": 10.4, "top_tension_max_N": 1234.6,
         "top_tension_mean_N": 700.25, "top_tension_std_N": 12.34, "snap_events": 3, "safety_factor": 15.891,
         "uls_cc2_utilisation": 0.0815, "slack_margin_N": 879.4, "pitch_forced_amplitude_deg": 0.2241,
         "pitch_free_amplitude_deg": 0.2039, "roll_forced_amplitude_deg": 0.2173, "roll_free_amplitude_deg": 0.0891,
         "roll_max_deg": 0.456, "pitch_max_deg": 0.333, "yaw_max_deg": 1.25, "misalignment_max_deg": 2.75,
         "power_mean_W": 81.26, "energy_J": 24378.4, "fatigue": {"del_m3_N": 19.13, "damage_per_year": 1.23456e-5}}
    whole = {"top_tension_max_N": 1822.6, "snap_events": 1, "snap_load_max_N": 1822.6, "safety_factor": 2.151}
    assert design.format_design(d, 3920.7, whole) == [
        "design (300-600 s): top tension 10 .. 1235 N (mean 700.2, std 12.3), snap events 3, safety factor 15.89, "
        "ULS CC2 0.082, slack margin 879 N",
        "        pitch forced 0.224 + free 0.204 deg, roll 0.217 + 0.089 deg; max |roll| 0.46, |pitch| 0.33, "
        "|yaw| 1.2, misalignment 2.8 deg",
        "        DEL m=3 19.1 N, damage/year 1.23e-05; mean power 81.3 W, energy 24378 J",
        "        whole run: top tension max 1823 N, snap events 1 (max 1823 N), safety factor 2.15"]
    assert design.format_design({}) == [
        "design (-): top tension - .. - N (mean -, std -), snap events -, safety factor -, ULS CC2 -, slack margin -",
        "        pitch forced - + free - deg, roll - + - deg; max |roll| -, |pitch| -, |yaw| -, misalignment - deg",
        "        DEL m=3 -, damage/year -; mean power -, energy -"]
    assert design.format_design({"window_s": None}, None, {})[3] == (
        "        whole run: top tension max -, snap events - (max -), safety factor -")
    broken = {"top_tension_max_N": 25000.4, "safety_factor": 0.784}
    warning = ("warning: the top tension reached 25000 N, above cable.breaking_load = 19604 N (safety factor 0.78): "
               "the line would break")
    assert design.format_design(d, 19604.0, broken)[-1] == warning          # the whole run's, not the window's
    assert design.format_design(broken, 19604.0)[-1] == warning
    assert design.format_design(broken)[-1] == warning.replace(" = 19604 N", "")
    for factor in (1.0, 1.5):                        # 1 is not below 1
        assert len(design.format_design(dict(broken, safety_factor=factor), 19604.0)) == 3


@pytest.mark.parametrize("blocks, worst", [
    ({"a": {"safety_factor": 3.0, "top_tension_max_N": 100.0}, "b": {"safety_factor": 2.0, "top_tension_max_N": 50.0}},
     "b"),                                                                  # the lowest safety factor
    ({"a": {"safety_factor": None, "top_tension_max_N": 1e9}, "b": {"safety_factor": 5.0, "top_tension_max_N": 1.0}},
     "b"),                                                                  # a line with a factor first
    ({"a": {"safety_factor": None, "top_tension_max_N": 10.0}, "b": {"safety_factor": None, "top_tension_max_N": 20.0}},
     "b"),                                                                  # without: the highest maximum
    ({"a": {"safety_factor": None, "top_tension_max_N": None}, "b": {"top_tension_max_N": 5.0}}, "b"),
    ({"a": {"top_tension_max_N": 5.0}, "b": {}}, "a"),
    ({"a": {"safety_factor": 2.0}, "b": {"safety_factor": 2.0}, "c": {"safety_factor": 4.0}}, "a"),   # equals: the first
])
def test_the_most_loaded_line_comes_nearest_its_breaking_load(blocks, worst):
    assert design.most_loaded(blocks) == worst


def _two_lines():
    columns = ["platform.x", "platform.roll", "cable.top_tension", "cable2.top_tension"]
    made = design.LinesAccumulator(columns, lines=("cable", "cable2"), window_start=5.0)
    for k in range(20):
        made.add(0.5 * k, np.arange(4.0) + k)
    return made.state(), design.LinesAccumulator(columns, lines=("cable", "cable2"), window_start=5.0)


def test_the_line_monitors_refuse_a_state_that_is_not_theirs_in_one_line():
    """LinesAccumulator.restore: [lines, n1, entries 1, n2, entries 2]; each way it can be wrong
    says what it found (numbers as numbers: an entry count of 2 was np.float64(2.0), an infinite one
    raised OverflowError), and a line's wrong entries get the line's own refusal."""
    saved, fresh = _two_lines()
    n1 = int(saved[1])

    def count(v):
        return np.concatenate([[2.0, v], saved[2:]])
    for bad, message in [
            (np.zeros((2, 2)), "design totals of ? lines, not 2"), (np.zeros(0), "design totals of ? lines, not 2"),
            (np.concatenate([[3.0], saved[1:]]), "design totals of 3 lines, not 2"),
            (np.array([2.0]), "design totals: a line's entry count nan does not fit the 1 entries"),
            (count(1.5), f"design totals: a line's entry count 1.5 does not fit the {len(saved)} entries"),
            (count(-1.0), f"design totals: a line's entry count -1 does not fit the {len(saved)} entries"),
            (count(len(saved) - 1.0), f"design totals: a line's entry count {len(saved) - 1} does not fit the "
                                      f"{len(saved)} entries"),
            (count(math.inf), f"design totals: a line's entry count inf does not fit the {len(saved)} entries"),
            (np.concatenate([[2.0, 0.0], saved[2 + n1:]]), "design totals have 0 entries, fewer than 2 (the "
                                                           "window's settings)"),
            (np.concatenate([saved, [0.0]]), "design totals have 1 entries too many")]:
        with pytest.raises(ValueError) as e:
            fresh.restore(bad)
        assert str(e.value) == message
    fresh.restore(saved)
    assert np.array_equal(fresh.state(), saved, equal_nan=True)
