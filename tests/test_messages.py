"""The words of the small helpers whose output a user reads (a hint after a failure, a folder's
default name, a guess at a misspelt name, a value written back into a case), each against the
sentence or value it must give, on both sides of each rule's bound. The expected values are
written out here from what docs/errors.md and docs/outputs.md promise, not computed with the
helpers' own code."""
from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from umpcosim import cli, runner
from umpcosim import parameters as P


@pytest.mark.parametrize("n, text", [(0.0, "0 N"), (999.4, "999 N"), (-999.0, "-999 N"), (1000.0, "1 kN"),
                                     (-1000.0, "-1 kN"), (1234.0, "1.23 kN"), (2.5e6, "2.5e+03 kN")])
def test_forces_read_in_newtons_below_a_kilonewton(n, text):
    assert runner._force_text(n) == text


def _hint(rotor: str, sets: list[str], h: float):
    system, params, _grid = runner.plan(sets=sets, system_path=runner.system_folder(rotor))
    values = P.parameter_values(system, params)
    return values, runner.coupling_hint(values, "Turbine" if rotor == "turbine" else "Rotor", h)


NUMBER = r"([0-9.e+-]+)"


def _numbers(hint: str) -> dict[str, float]:
    m = re.fullmatch(rf"the likely cause: the rotor's thrust, up to about {NUMBER} (k?N) \((.*)\), changes by about "
                     rf"{NUMBER} (k?N) per m/s of the hub's motion \(relative_inflow\), too steeply for the platform's "
                     rf"{NUMBER} kg at --step {NUMBER} s \(loads held over a step follow it below about {NUMBER} s\): "
                     rf"try --step {NUMBER} or less, or a smaller rotor", hint)
    assert m, hint
    k = {"kN": 1e3, "N": 1.0}
    return {"thrust": float(m[1]) * k[m[2]], "what": m[3], "slope": float(m[4]) * k[m[5]], "mass": float(m[6]),
            "h": float(m[7]), "limit": float(m[8]), "smaller": float(m[9])}


def test_the_paper_rotors_hint_gives_its_thrust_slope_and_a_step_that_works():
    """With relative_inflow on and a large thrust of the paper's rotor, a step above the limit gets
    the hint: the thrust T0 (1 + |ripple|) (U/U0)^2, its slope 2 T / U, the limit 2 m / slope and
    h / ceil(h / limit); U differs from U0."""
    sets = ["rotor.relative_inflow=true", "rotor.mean_thrust=40000", "rotor.thrust_ripple=0.25",
            "current_speed=0.8", "rotor.reference_speed=0.5"]
    values, hint = _hint("paper", sets, 0.5)
    got = _numbers(hint)
    thrust = 40000 * 1.25 * (0.8 / 0.5) ** 2
    assert got["thrust"] == pytest.approx(thrust, rel=5e-3)
    assert got["what"] == "mean_thrust 40000 N"
    assert got["slope"] == pytest.approx(2 * thrust / 0.8, rel=5e-3)
    from umpcosim.reference import CoupledSystem
    platform = CoupledSystem(values, "Rotor").platform
    mass = float(platform.m_body[0, 0] + platform.m_added[0, 0])         # the surge mass, added mass included
    assert got["mass"] == pytest.approx(mass, rel=5e-4)
    limit = 2 * mass / (2 * thrust / 0.8)
    assert got["limit"] == pytest.approx(limit, rel=5e-2)
    assert got["smaller"] == pytest.approx(0.5 / math.ceil(0.5 / limit), rel=5e-3)
    # at the limit itself (h equal to it) and below: no hint; without relative_inflow: none
    assert _hint("paper", sets, limit)[1] is None
    assert _hint("paper", sets, limit * 0.99)[1] is None
    assert _hint("paper", sets, limit * 1.02)[1] is not None
    assert _hint("paper", [s for s in sets if "relative_inflow" not in s], 0.5)[1] is None


def test_the_turbines_hint_names_its_diameter_and_its_thrust():
    """The turbine's thrust is 1/2 rho A max(CT) U^2 (its table's largest thrust coefficient)."""
    values, hint = _hint("turbine", ["rotor.rotor_diameter=30", "current_speed=0.9"], 0.05)
    got = _numbers(hint)
    assert got["what"] == "rotor_diameter 30 m"
    from umpcosim.reference import CoupledSystem
    table = CoupledSystem(values, "Turbine").rotor.table
    rho = values["rotor"].get("water_density", 1025.0)
    thrust = 0.5 * rho * math.pi * 15.0 ** 2 * float(table[:, 2].max()) * 0.9 ** 2
    assert got["thrust"] == pytest.approx(thrust, rel=5e-3)
    assert got["slope"] == pytest.approx(2 * thrust / 0.9, rel=5e-3)


@pytest.mark.parametrize("args, folder", [
    (("paper_n1000_u0514",), "runs/paper_n1000_u0514"),
    (("c", "paper", "paper", "_reference"), "runs/c_reference"),
    (("c", "turbine"), "runs/c-turbine"),
    (("c", "paper", "equilibrium"), "runs/c-equilibrium"),
    (("c", "turbine", "equilibrium", "", "spread"), "runs/c-spread-turbine-equilibrium"),
    (("c", "paper", "paper", "", "bridle"), "runs/c-bridle"),
    (("c", "paper", "paper", "", "single"), "runs/c"),
    (("c", "paper", "paper", "", "studies/my_layout"), "runs/c-my_layout"),
    (("c", "paper", "paper", "", "/abs/bridle"), "runs/c-bridle"),
])
def test_the_default_folder_names_each_variant(args, folder):
    assert runner.default_out(*args) == Path(folder)


def test_run_settings_read_back_from_run_json_or_refused():
    st = runner.RunSettings(case="c", sets=("a=1", "b=2"), stop_time=3.0)
    assert runner.RunSettings.from_json(st.to_json()) == st
    assert runner.RunSettings.from_json({"case": "c", "sets": None}).sets == ()
    assert runner.RunSettings.from_json({"case": "c"}).sets == ()
    for bad in ([], "x", {"case": "c", "nonsense": 1}):
        with pytest.raises(ValueError, match=r"^not the settings of a run$"):
            runner.RunSettings.from_json(bad)


@pytest.mark.parametrize("text, unit, hint", [
    ("", "m", ""), ("  ", "m", ""),
    ("١٢٠٠", "N", " (write the digits 0-9: 1200)"),
    ("1,5", "m", " (the decimal separator is a point: 1.5)"),
    ("1_200", "N", " (write it without digit separators: 1200)"),
    ("1200 N", "N", " (write the number alone, in N: 1200, not 'N')"),
    ("0.5m", "", " (write the number alone, without a unit: 0.5, not 'm')"),
    ("0.5 m", "1", " (write the number alone, without a unit: 0.5, not 'm')"),
    ("2E3 kg", "kg", " (write the number alone, in kg: 2E3, not 'kg')"),
    ("2e3 kg", "kg", " (write the number alone, in kg: 2e3, not 'kg')"),
    ("5 µm", "m", " (write the number alone, in m: 5, not 'µm')"),        # a letter beyond ASCII, no digit
    ("0x1F", "1", ""), ("0XAB", "1", ""), ("0B1", "1", ""), ("abc", "m", ""),
])
def test_a_number_mistyped_gets_the_spelling_it_meant(text, unit, hint):
    assert P.number_hint(text, unit) == hint


def test_a_number_hint_without_a_unit_asks_for_none():
    assert P.number_hint("0.5m") == " (write the number alone, without a unit: 0.5, not 'm')"


def test_is_double_is_the_xs_double_grammar():
    assert P._is_double("1e3") and P._is_double("INF") and not P._is_double("1,5") and not P._is_double("")


def test_a_misspelt_name_gets_up_to_three_near_names_or_the_list():
    valid = ["mass", "masses", "mast", "massive", "length"]     # four near "mas": three are given, the nearest first
    assert P.nearest_names("mas", valid, prefix="p.") == "; did you mean p.mast or p.mass or p.masses?"
    assert P.nearest_names("zzz", ["a", "b"], listed=True) == "; its parameters are: a, b"
    assert P.nearest_names("zzz", ["a", "b"]) == ("; no parameter has a name like it (each FMU's parameters are "
                                                  "listed in docs/fmus/ and its modelDescription.xml, and a run's "
                                                  "in its summary.json)")
    # difflib's cutoff 0.6: "lenght" is near "length" (ratio 0.83), "lxxxxx" is not (0.33)
    assert P.nearest_names("lenght", valid) == "; did you mean length?"
    assert "did you mean" not in P.nearest_names("lxxxxx", valid)


def test_a_value_is_written_back_as_a_case_file_spells_it():
    assert [P._text(v) for v in (True, False, 0.1, 1e-20, 3, "x")] == ["true", "false", "0.1", "1e-20", "3", "x"]


def test_a_case_files_label_is_its_stem_a_named_cases_its_name(tmp_path):
    f = tmp_path / "stiff.ssv"
    f.write_text("<x/>")
    assert P.case_label(str(f)) == "stiff"
    assert P.case_label("paper_n1000_u0514") == "paper_n1000_u0514"


def test_check_fmu_says_each_fmus_lines_and_exits_with_the_worst(monkeypatch, capsys):
    """`umpcosim check-fmu A B C`: every FMU's lines in order; 0 if each runs, 1 if one does not
    (the others are still checked), 2 for a file that is not an FMU of ours."""
    from umpcosim import guard
    from umpcosim.cli import main
    answers = {"a.fmu": (True, ["a: ok"]), "b.fmu": (False, ["b: no", "b: why"]), "c.fmu": (True, ["c: ok"])}

    def check(path):
        if path.name == "x.fmu":
            raise guard.CheckError("x.fmu: not an FMU built by umpcosim")
        return answers[path.name]

    monkeypatch.setattr(guard, "check_fmu", check)
    assert main(["check-fmu", "a.fmu", "c.fmu"]) == 0
    assert capsys.readouterr().out == "a: ok\nc: ok\n"
    assert main(["check-fmu", "a.fmu", "b.fmu", "c.fmu"]) == 1
    assert capsys.readouterr().out == "a: ok\nb: no\nb: why\nc: ok\n"
    assert main(["check-fmu", "b.fmu", "a.fmu"]) == 1
    capsys.readouterr()
    assert main(["check-fmu", "a.fmu", "x.fmu"]) == 2
    assert capsys.readouterr().err.strip() == "umpcosim: error: x.fmu: not an FMU built by umpcosim"


@pytest.mark.parametrize("missing, said", [("dask", "dask"), ("distributed", "distributed"),
                                           ("distributed.comm", "distributed.comm"), ("toolz", None)])
def test_a_sweep_without_dask_names_the_extra_to_install(monkeypatch, missing, said):
    """A missing dask or distributed (or a module of theirs) is said in one line naming the extra;
    any other missing module is an internal error, not blamed on the extra."""
    import builtins
    from umpcosim.cli import _need_dask
    from umpcosim.errors import SimulationError
    real = builtins.__import__

    def imports(name, *args, **kwargs):
        if name in ("dask", "distributed"):
            raise ModuleNotFoundError(f"No module named {missing!r}", name=missing)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", imports)
    if said is None:
        with pytest.raises(ModuleNotFoundError):
            _need_dask()
        return
    with pytest.raises(SimulationError) as e:
        _need_dask()
    assert str(e.value) == (f"umpcosim sweep runs its cases on Dask, which this Python cannot import ({said}): "
                            "install the sweep extra (pip install 'umpcosim[sweep]'), or pass --workers 0 to run "
                            "them here, one after another")


def _summary(out, **more):
    """A summary.json's fields as runner.summarise writes them, with hand-picked numbers."""
    return {"case": "paper_n1000_u0514", "stop_time": 150.0, "step_size": 0.05, "algorithm": "gauss-seidel",
            "wall_time_s": 1.234, "out": str(out),
            "final": {"platform.x": 1.23456, "platform.y": -0.0012, "platform.z": -0.0042},
            "mean_last_100s": {"platform.roll": 0.01, "platform.yaw": -0.002, "platform.pitch": 0.0,
                               "cable.top_tension": 1234.56},
            "amplitude_last_100s": {"platform.roll": 0.001, "cable.top_tension": 12.34}, **more}


def test_a_runs_printed_summary_says_each_number_as_its_field(tmp_path):
    """`umpcosim run`'s summary from summary.json's fields: the pose in m and mm, the angles in
    degrees (0.01 rad = 0.573 deg), the window, the tension, the files written (names sorted)."""
    (tmp_path / "summary.json").write_text("{}")
    (tmp_path / "results.csv").write_text("")
    (tmp_path / "plots").mkdir()                                    # a folder is not a file written
    assert cli._fmt_summary(_summary(tmp_path)).splitlines() == [
        "case paper_n1000_u0514: 150 s at 0.05 s (gauss-seidel) in 1.23 s wall",
        "  final X = 1.235 m, Y = -0.001 m, Z = -4.20 mm",
        "  last 100 s: roll mean 0.573 deg, amplitude 0.057 deg; yaw mean -0.115 deg; pitch mean 0.000 deg",
        "  top tension mean 1234.6 N, amplitude 12.3 N",
        f"  written to {tmp_path}/ (results.csv, summary.json)"]
    lines = cli._fmt_summary(_summary(tmp_path, summary_window="t = 50-150 s")).splitlines()
    assert lines[2].startswith("  t = 50-150 s: roll mean 0.573 deg")


def test_the_tension_of_one_line_or_of_each():
    assert cli._tension_text({"cable.top_tension": 1000.04}, {"cable.top_tension": 2.26}) == [
        "  top tension mean 1000.0 N, amplitude 2.3 N"]
    assert cli._tension_text({"platform.roll": 0.0, "line1.top_tension": 1000.04, "line2.top_tension": 2000.06},
                             {"line1.top_tension": 1.26, "line2.top_tension": 2.34}) == [
        "  top tension mean (amplitude): line1 1000.0 N (1.3 N), line2 2000.1 N (2.3 N)"]


def test_a_catalogue_lines_properties_are_printed_in_its_units():
    line = {"line_type": "polyester", "nominal_diameter_m": 0.024, "mass_per_length_kg_m": 0.48123,
            "wet_weight_N_m": 1.2345678, "diameter_m": 0.0213, "axial_stiffness_N": 1.23456e7,
            "breaking_load_N": 2.5e5}
    assert cli._line_text(line) == [
        "  line: polyester 24 mm (MoorPy's database): 0.4812 kg/m, wet 1.235 N/m, diameter 21.3 mm, "
        "EA 1.235e+07 N, MBL 2.5e+05 N"]
    assert cli._line_text(None) == [] and cli._line_text(dict(line, nominal_diameter_m=None)) == []


def test_a_runs_printed_summary_names_its_catalogue_line(tmp_path):
    line = {"line_type": "wire", "nominal_diameter_m": 0.03, "mass_per_length_kg_m": 4.2, "wet_weight_N_m": 35.0,
            "diameter_m": 0.03, "axial_stiffness_N": 5e7, "breaking_load_N": 7e5}
    printed = cli._fmt_summary(_summary(tmp_path, line=line)).splitlines()
    assert printed[4:] == ["  line: wire 30 mm (MoorPy's database): 4.2 kg/m, wet 35 N/m, diameter 30 mm, EA 5e+07 N, "
                           "MBL 7e+05 N", f"  written to {tmp_path}/ ()"]


def test_the_most_loaded_line_is_named_with_several_lines():
    s = {"design_lines": {"line1": {}, "line2": {}, "line3": {}}, "design": {"line": "line2"},
         "design_whole_run": {"line": "line1"}}
    assert cli._most_loaded_text(s) == [
        "  the design lines are of the most loaded line, line2 (of 3; the whole run's: line1); each line's are "
        "in summary.json's design_lines"]
    assert cli._most_loaded_text(dict(s, design_lines=None)) == [] and cli._most_loaded_text(dict(s, design=None)) == []


def test_fmu_warnings_are_one_line_each_with_their_count_and_first_time(monkeypatch):
    monkeypatch.setattr(runner, "SAID", ["said before the run"])
    warnings = [{"instance": "cable", "message": "tension above\n  the breaking load", "count": 3, "first_time_s": 12.5},
                {"instance": "rotor", "message": "slow", "count": 1, "first_time_s": None},
                {"instance": "platform", "message": "said before the run", "count": 9, "first_time_s": 0.0}]
    assert cli._warning_lines(warnings) == [
        "umpcosim: warning: cable: tension above the breaking load (logged 3 times, first at t = 12.5 s)",
        "umpcosim: warning: rotor: slow (logged 1 time)"]
    assert cli._warning_lines(warnings[::-1]) == [          # a warning said before does not end the list
        "umpcosim: warning: rotor: slow (logged 1 time)",
        "umpcosim: warning: cable: tension above the breaking load (logged 3 times, first at t = 12.5 s)"]
    assert cli._warning_lines(None) == []


def test_a_finished_run_prints_its_summary_then_its_warnings_on_stderr(tmp_path, capsys):
    s = _summary(tmp_path, warnings=[{"instance": "cable", "message": "m", "count": 2, "first_time_s": 1.0}])
    assert cli._finished(s) == 0
    out, err = capsys.readouterr()
    assert out == cli._fmt_summary(s) + "\n"
    assert err == "umpcosim: warning: cable: m (logged 2 times, first at t = 1 s)\n"


def test_a_failures_line_says_where_the_results_so_far_are(tmp_path):
    from umpcosim.errors import Interrupted, OutputError, SimulationError
    e = Interrupted("interrupted at t = 12.5 s")
    assert cli._failure_text(e) == "umpcosim: interrupted at t = 12.5 s"
    e.out = tmp_path
    assert cli._failure_text(e) == f"umpcosim: interrupted at t = 12.5 s; results so far in {tmp_path}/"
    e = SimulationError("the cable diverged")
    e.out, e.time = tmp_path, 42.0
    assert cli._failure_text(e) == "umpcosim: error: the cable diverged"             # nothing recorded
    e.result = object()
    assert cli._failure_text(e) == f"umpcosim: error: the cable diverged; results up to t = 42 s in {tmp_path}/"
    e = OutputError("cannot write x: disk full (results.csv whole up to t = 3 s)")
    e.out, e.time, e.result = tmp_path, 3.0, object()
    assert cli._failure_text(e) == "umpcosim: error: cannot write x: disk full (results.csv whole up to t = 3 s)"


def test_a_line_for_a_reader_that_has_gone_is_dropped(monkeypatch):
    """`umpcosim run | head -1`: once the pipe is closed its descriptor goes to the null device and
    the command goes on; a closed stream is no error either."""
    import io
    import sys
    r, w = os.pipe()
    os.close(r)
    stream = open(w, "w")
    try:
        monkeypatch.setattr(sys, "stdout", stream)
        cli._say("nobody reads this")
        assert os.path.samestat(os.fstat(w), os.stat(os.devnull))
        cli._say("nor this")
    finally:
        monkeypatch.undo()
        stream.close()
    closed = io.StringIO()
    closed.close()
    monkeypatch.setattr(sys, "stderr", closed)
    cli._say("a closed stream", err=True)


@pytest.mark.parametrize("stop, dt, window, first, text", [
    (150.0, 0.5, 100.0, 50.0, "last 100 s"), (150.0, 0.3, 100.0, 50.1, "last 100 s"),    # 0.3 s rows: 99.9 s
    (100.0, 0.5, 100.0, 0.0, "last 100 s"), (60.0, 0.5, 100.0, 0.0, "whole run"),
    (150.0, 0.5, 30.0, 120.0, "last 30 s")])
def test_the_summary_window_is_the_rows_at_or_after_the_end_less_the_window(stop, dt, window, first, text):
    """summarise: final value, mean and half the range over the rows from t_end - window on
    (the whole run when shorter), said as "last W s" or "whole run"."""
    t = np.arange(round(stop / dt) + 1) * dt
    data = np.column_stack([t, np.sin(t)])
    s = runner.summarise({"time": t, "data": data, "columns": ["a", "b"]}, window=window)
    k = int(np.argmin(abs(t - first)))                               # the window's first row, by hand
    assert t[k] == pytest.approx(first)
    assert s["summary_window"] == text and s["summary_window_s"] == pytest.approx(stop - first)
    assert s["final"] == {"a": t[-1], "b": np.sin(t[-1])}
    assert s["mean_last_100s"]["a"] == pytest.approx((first + stop) / 2)
    assert s["amplitude_last_100s"]["a"] == pytest.approx((stop - first) / 2)
    assert s["mean_last_100s"]["b"] == pytest.approx(sum(np.sin(t[k:])) / len(t[k:]))
    assert s["amplitude_last_100s"]["b"] == pytest.approx((max(np.sin(t[k:])) - min(np.sin(t[k:]))) / 2)


def test_the_summary_of_a_run_that_kept_its_last_rows_only():
    """With fewer rows kept than written (window_time, window_data): the window from the kept
    rows, and "last 100 s" because the run itself began at t = 0."""
    t = np.arange(301) * 0.5
    kept = t[t >= 40.0]
    s = runner.summarise({"time": t, "data": np.zeros((len(t), 1)), "columns": ["a"], "window_time": kept,
                          "window_data": np.column_stack([kept])})
    assert s["summary_window"] == "last 100 s" and s["summary_window_s"] == 100.0
    assert s["mean_last_100s"]["a"] == pytest.approx(100.0) and s["final"]["a"] == 150.0


def test_a_start_is_checked_before_an_equilibrium_is_looked_for():
    from umpcosim import ssp
    from umpcosim.errors import SimulationError
    system = ssp.read_ssd(runner.SSP_DIR)
    assert runner.check_start("paper", system, ["platform.initial.x=1"]) is None
    assert runner.check_start("equilibrium", system, ["cable.segments=10"]) is None
    for start, sets, option, error in [
            ("x", None, "--set", "--start 'x' is not one of paper, equilibrium"),
            ("equilibrium", ["platform.initial.x=1"], "--set",
             "--set platform.initial.x: --start equilibrium sets the platform's initial pose itself"),
            ("equilibrium", ["initial.roll=0.1"], "--grid",
             "--grid initial.roll: --start equilibrium sets the platform's initial pose itself"),
            ("equilibrium", ["cable.static_start=true"], "--set",
             "--set cable.static_start: --start equilibrium sets every line's static_start=true itself")]:
        with pytest.raises(SimulationError) as e:
            runner.check_start(start, system, sets, option)
        assert str(e.value) == error


@pytest.mark.parametrize("deg, text", [
    (0.573, "0.573 deg"), (-0.573, "-0.573 deg"), (180.0, "180.000 deg"), (-180.0, "180.000 deg (-1 turns)"),
    (360.573, "0.573 deg (+1 turns)"), (540.0, "180.000 deg (+1 turns)"), (-720.5, "-0.500 deg (-2 turns)"),
    (179.9996, "180.000 deg"), (-179.9, "-179.900 deg"), (-361.99, "-1.990 deg (-1 turns)"),
    (725.0, "5.000 deg (+2 turns)")])
def test_an_angle_is_said_within_a_half_turn_either_way_with_its_whole_turns(deg, text):
    """(-180, 180] deg, the whole turns apart: a yaw mean after a full turn is -1.99 deg (-1 turns),
    not -361.99 deg; -180 deg is 180 deg (-1 turns) (it was -180.000 deg)."""
    assert runner._angle_text(math.radians(deg)) == text


def test_a_runs_line_is_summarised_with_its_catalogue_diameter_only_for_a_catalogue_type():
    props = {name: np.float64(k + 1.5) for k, name in enumerate(runner.LINE_KEYS)}
    paper = runner.line_summary({"line_type": "paper", "material": "steel", "nominal_diameter": 0.05, **props})
    assert paper == {"line_type": "paper", "material": "steel", "nominal_diameter_m": None,
                     **{key: k + 1.5 for k, key in enumerate(runner.LINE_KEYS.values())}}
    assert all(type(v) is float for k, v in paper.items() if k not in ("line_type", "material", "nominal_diameter_m"))
    chain = runner.line_summary({"line_type": "chain", "material": "steel", "nominal_diameter": np.float64(0.076),
                                 **props})
    assert chain["nominal_diameter_m"] == 0.076 and type(chain["nominal_diameter_m"]) is float


def test_a_system_folder_is_named_by_its_mooring_and_rotor(tmp_path, monkeypatch):
    assert runner.variant_of(None) == ("single", "paper")
    assert runner.variant_of(runner.SSP_DIR) == ("single", "paper")
    assert runner.variant_of(runner.SSP_DIR / "variants" / "bridle-turbine") == ("bridle", "turbine")
    monkeypatch.chdir(runner.SSP_DIR)
    assert runner.variant_of("variants/spread") == ("spread", "paper")          # a relative path, resolved
    assert runner.variant_of(tmp_path / "mine") == (str(tmp_path / "mine"), "paper")


def test_an_output_folder_is_made_or_refused_in_one_line(tmp_path):
    from umpcosim.errors import SimulationError
    made = runner._make_folder(tmp_path / "a" / "b", "--out")
    assert made == tmp_path / "a" / "b" and made.is_dir()
    (tmp_path / "f").write_text("")
    for out, error in [("", "--out '': an empty folder name"), ("  ", "--out '  ': an empty folder name"),
                       (tmp_path / "f", f"--out {tmp_path / 'f'}: is a file, not a folder"),
                       (tmp_path / "f" / "x", f"--out {tmp_path / 'f' / 'x'}: cannot create the folder (Not a directory)")]:
        with pytest.raises(SimulationError) as e:
            runner._make_folder(out, "--out")
        assert str(e.value) == error


def test_a_folder_with_another_runs_files_is_refused_or_cleared(tmp_path):
    from umpcosim.errors import SimulationError
    for name in ("summary.json", "results.csv", "notes.txt"):
        (tmp_path / name).write_text("x")
    with pytest.raises(SimulationError) as e:
        runner._check_and_clear(tmp_path, False, "--out")
    assert str(e.value) == (f"--out {tmp_path} holds the files of another run (results.csv, summary.json); "
                            "pass --overwrite to replace them, or choose another folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "results.csv", "summary.json"]
    runner._check_and_clear(tmp_path, True, "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def _step_warning(monkeypatch, h, period, mooring="single"):
    """runner.step_warning with umpcosim.modes.analyse stood in for: its fastest platform mode has
    the period given; returns (the warning, the lines analyse was given or None if not called)."""
    from umpcosim import modes
    given = []

    def analyse(params, lines=(("cable", 1),)):
        given.append(lines)
        return {"platform_modes": [{"natural_period_s": 3 * period, "label": "surge"},
                                   {"natural_period_s": period, "label": "heave"},
                                   {"natural_period_s": None, "label": "yaw"}]}

    monkeypatch.setattr(modes, "analyse", analyse)
    system, params, _grid = runner.plan(system_path=runner.system_folder(mooring=mooring))
    return runner.step_warning(system, params, h), (given[0] if given else None)


def test_a_step_is_warned_of_above_a_tenth_of_the_fastest_platform_mode(monkeypatch):
    """Steps up to 0.2 s are not checked; above, a step longer than a tenth of the shortest
    natural period (a tenth itself is not) is warned of, naming the mode; the layout's lines
    are analysed."""
    assert _step_warning(monkeypatch, 0.2, 1.0) == (None, None)
    assert _step_warning(monkeypatch, 0.5, 5.0) == (None, (("cable", 1),))
    warning, lines = _step_warning(monkeypatch, 0.5, 4.0, mooring="bridle")
    assert lines == (("cable", 1), ("cable2", 2))                # each line and its attachment group
    assert warning == ("warning: --step 0.5 s is more than a tenth of the shortest natural period of the platform's "
                       "modes, 4 s (heave, as umpcosim modes gives it): the loads held over a step follow that mode "
                       "poorly or not at all; use --step 0.4 or less")


def test_a_parameter_of_an_fmu_that_is_not_ours_is_typed_by_the_ssd_alone():
    """A component whose FMU the project does not declare (one swapped in by the user) has no
    declarations: its value is typed by the SSD's connector (Real where it gives no type or has
    no such connector), a unit named as the SSD's, and no range."""
    from umpcosim import ssp
    from umpcosim.errors import SimulationError
    connectors = {"gain": ("parameter", "Integer", "N"), "ratio": ("parameter", "", ""),
                  "length": ("parameter", "Real", "m")}
    system = ssp.System(Path("x"), {"ext": ssp.Component("ext", "resources/Foreign.fmu", connectors)}, [])
    assert P.declarations(system.components["ext"]) == {}
    got = [P.check_value(system, "ext", n, v, "--set") for n, v in
           [("gain", "3"), ("ratio", "0.5"), ("missing", "2.5"), ("length", "-1e9")]]
    assert got == [3, 0.5, 2.5, -1e9] and type(got[0]) is int and type(got[1]) is float
    for name, text, said in [
            ("length", "1.5 m", "'1.5 m' is not a number (write the number alone, in m: 1.5, not 'm')"),
            ("gain", "3N", "'3N' is not a number (an Integer is expected) (write the number alone, in N: 3, not 'N')"),
            ("missing", "1.5 m", "'1.5 m' is not a number (write the number alone, without a unit: 1.5, not 'm')")]:
        with pytest.raises(SimulationError) as refused:
            P.check_value(system, "ext", name, text, "--grid")
        assert str(refused.value) == f"--grid ext.{name}: {said}"


@pytest.mark.parametrize("kind, value, typed", [
    ("Boolean", True, True), ("Boolean", np.bool_(False), False), ("Boolean", 1, True), ("Boolean", " Off ", False),
    ("Integer", 3.0, 3), ("Integer", np.int64(-2), -2), ("Real", 2, 2.0), ("String", 5, "5")])
def test_a_python_value_is_typed_as_its_parameter(kind, value, typed):
    """A value given from Python (a case built in code, a sweep's spec) rather than as text."""
    got = P.typed_value(kind, value, "w")
    assert got == typed and type(got) is type(typed)


@pytest.mark.parametrize("kind, value, said", [
    ("Integer", True, "w: True is not a number (an Integer is expected)"),
    ("Integer", None, "w: None is not a number (an Integer is expected)"),
    ("Real", None, "w: None is not a number"), ("Real", [1.0], "w: [1.0] is not a number"),
    ("Integer", 2.5, "w: 2.5 is not a whole number (an Integer is expected)"),
    ("Integer", math.inf, "w: inf is not a whole number (an Integer is expected)"),
    ("Boolean", 2, "w: 2 is not a Boolean (true/false, yes/no, on/off or 1/0)")])
def test_a_python_value_that_is_not_of_its_parameters_type_is_refused(kind, value, said):
    from umpcosim.errors import SimulationError
    with pytest.raises(SimulationError) as refused:
        P.typed_value(kind, value, "w")
    assert str(refused.value) == said


_NOT_AN_INTEGER = "is not an Integer (a whole number: digits 0-9 with an optional sign, no point or exponent)"


@pytest.mark.parametrize("kind, text, said", [
    ("Integer", "2147483648", "'2147483648' is outside the range of an Integer (-2147483648 to 2147483647)"),
    ("Integer", " -2147483649", "' -2147483649' is outside the range of an Integer (-2147483648 to 2147483647)"),
    ("Integer", "2.5", f"'2.5' {_NOT_AN_INTEGER}"), ("Integer", " 1e3 ", f"' 1e3 ' {_NOT_AN_INTEGER}"),
    ("Integer", "abc", "'abc' is not a number (an Integer is expected)"),
    ("Real", "NaN", "'NaN' is not a finite number"), ("Real", "-INF", "'-INF' is not a finite number"),
    ("Real", "1,5", "'1,5' is not a number (the decimal separator is a point: 1.5)")])
def test_a_text_that_is_not_of_its_parameters_type_is_refused_saying_why(kind, text, said):
    """A text read as the SSP reads its type: xs:int's range is -2^31 .. 2^31 - 1 (XML Schema 1.0);
    a number with a point or an exponent is a number, but not an Integer; NaN and INF are doubles,
    but no parameter takes them."""
    from umpcosim.errors import SimulationError
    with pytest.raises(SimulationError) as refused:
        P.typed_value(kind, text, "w", "m")
    assert str(refused.value) == f"w: {said}"
    assert P.typed_value("Integer", "2147483647", "w") == 2 ** 31 - 1
    assert P.typed_value("Integer", "-2147483648", "w") == -2 ** 31


def test_an_unknown_parameter_of_a_named_instance_lists_its_parameters_when_none_is_near():
    """instance.name with no parameter of that name near: the instance's parameters are listed
    (sorted; inputs and outputs are not parameters); a near one is suggested instead."""
    from umpcosim import ssp
    from umpcosim.errors import SimulationError
    connectors = {"gain": ("parameter", "Integer", "N"), "length": ("parameter", "Real", "m"),
                  "force": ("output", "Real", "N")}
    system = ssp.System(Path("x"), {"ext": ssp.Component("ext", "resources/Foreign.fmu", connectors)}, [])
    for name, said in [("ext.zzz", "--set: ext has no parameter 'zzz'; its parameters are: gain, length"),
                       ("ext.force", "--set: ext has no parameter 'force'; its parameters are: gain, length"),
                       ("ext.lenght", "--set: ext has no parameter 'lenght'; did you mean ext.length?")]:
        with pytest.raises(SimulationError) as refused:
            P.distribute(system, {name: "1"}, "--set")
        assert str(refused.value) == said
    assert P.distribute(system, {"ext.gain": "2", "length": "0.5"}, "--set") == {"ext": {"gain": 2, "length": 0.5}}


def test_a_compiled_code_cache_that_cannot_be_written_is_said_once(tmp_path, monkeypatch, capsys):
    """The first run of a process asks whether the numba cache under the user's cache folder can
    be written; a problem is said once on stderr, in cache_warning's words, and kept in SAID."""
    from umpcosim import paths
    from umpcosim.packed.physics import jit
    monkeypatch.setattr(runner, "_CACHE_CHECKED", [])
    monkeypatch.setattr(runner, "SAID", [])
    monkeypatch.setattr(paths, "cache_dir", lambda: tmp_path)
    asked = []

    def problem(folder):
        asked.append(folder)
        return "it is on a read-only file system"

    monkeypatch.setattr(jit, "cache_problem", problem)
    runner.warn_about_the_cache()
    runner.warn_about_the_cache()
    said = jit.cache_warning(tmp_path / "numba", "it is on a read-only file system")
    assert asked == [tmp_path / "numba"] and runner.SAID == [said] and str(tmp_path / "numba") in said
    assert capsys.readouterr().err == f"umpcosim: warning: {said}\n"


def test_the_equilibrium_start_grows_the_ripple_in_unless_a_ramp_is_given():
    """start_sets("equilibrium"): the pose and each line's static start, and
    rotor.ripple_ramp=60 unless the user's sets give one."""
    grown = runner.start_sets("equilibrium", "paper_n1000_u0514", ["platform.net_buoyancy=1200"])
    given = runner.start_sets("equilibrium", "paper_n1000_u0514", ["rotor.ripple_ramp=10"])
    assert grown[0] == "platform.net_buoyancy=1200" and grown[-2:] == ["cable.static_start=true", "rotor.ripple_ramp=60"]
    assert given[0] == "rotor.ripple_ramp=10" and given[-1] == "cable.static_start=true"
    assert [s for s in given if "ripple_ramp" in s] == ["rotor.ripple_ramp=10"]
    assert {s.partition("=")[0] for s in grown if s.startswith("platform.initial.")} == {
        f"platform.initial.{k}" for k in ("x", "y", "z", "roll", "pitch", "yaw")}


def test_a_missing_case_file_beside_a_system_points_at_its_layout_folder(tmp_path):
    """--case FOLDER/x.ssv that does not exist, in a folder holding a SystemStructure.ssd (a layout
    folder of import-moordyn): run it with --mooring FOLDER."""
    from umpcosim.errors import SimulationError
    (tmp_path / "SystemStructure.ssd").write_text("<x/>")
    with pytest.raises(SimulationError) as refused:
        P.resolve_case(str(tmp_path / "case.ssv"))
    said = str(refused.value)
    assert said.startswith(f"--case {tmp_path / 'case.ssv'}: a case is one of the named cases (")
    assert said.endswith(f"; No such file or directory: {tmp_path} holds a system (umpcosim import-moordyn writes a "
                         f"layout folder): run it with --mooring {tmp_path}")


@pytest.mark.parametrize("filename, said", [
    ("/x/out/summary.json", "cannot write out/summary.json: No space left on device (results.csv is complete)"),
    (None, "cannot write the summary or the plots into out: No space left on device (results.csv is complete)")])
def test_a_summary_that_a_full_disk_stops_is_an_output_error_naming_the_file(monkeypatch, filename, said):
    """finish_run: the run done, summary.json (or a plot) cannot be written: an OutputError with
    the errno, the file and the folder, and run.json told "failed" with it, at the run's end."""
    import errno
    from types import SimpleNamespace

    from umpcosim.errors import OutputError

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", *([filename] if filename else []))

    monkeypatch.setattr(runner, "write_run", full)
    told = []
    with pytest.raises(OutputError) as stopped:
        runner.finish_run(Path("out"), "c", lambda: {"time": [0.0]}, {}, SimpleNamespace(h=0.05, stop=9.0), "jacobi",
                          False, {}, record=lambda status, **details: told.append((status, details)))
    e = stopped.value
    assert (str(e), e.errno, e.filename, e.out) == (said, errno.ENOSPC, filename, Path("out"))
    assert told == [("failed", {"error": said, "stopped_at": 9.0})]


def test_a_folder_name_may_have_255_bytes_and_no_more(tmp_path):
    """NAME_MAX is 255 bytes per name on Linux, macOS and Windows file systems: a name of 255
    bytes, multi-byte characters counted by their bytes, is a folder the run can make."""
    from umpcosim.errors import SimulationError
    for name in ("a" * 255, "é" * 127 + "a"):                 # 255 bytes each
        runner.check_names(tmp_path / name / "x")
        (tmp_path / name).mkdir()
    for name in ("a" * 256, "é" * 128):
        with pytest.raises(SimulationError) as refused:
            runner.check_names(tmp_path / name / "x", "--out")
        assert str(refused.value) == (f"--out: a folder name of 256 bytes ({name[:20]}...); "
                                      "a file system takes at most 255 per name")


def test_a_case_file_may_have_a_million_bytes_and_no_more(tmp_path):
    """A case given by path is read whole: up to 1,000,000 bytes (the shipped ones have a few kB)."""
    from umpcosim.errors import SimulationError
    case = tmp_path / "big.ssv"
    case.write_bytes(b" " * 1_000_000)
    assert P.resolve_case(str(case)) == str(case.resolve())
    case.write_bytes(b" " * 1_000_001)
    with pytest.raises(SimulationError) as refused:
        P.resolve_case(str(case))
    assert str(refused.value) == f"--case {case}: 1000001 bytes, more than a parameter file's 1000000 bytes"
    shipped = sorted(f.stem for f in (Path(__file__).resolve().parent.parent / "ssp" / "cases").glob("*.ssv"))
    with pytest.raises(SimulationError) as refused:
        P.resolve_case("x/y.txt")
    assert str(refused.value) == (f"--case x/y.txt: a case is one of the named cases ({', '.join(shipped)}) or the "
                                  "path of an .ssv parameter file, ending in .ssv")


def test_an_unknown_case_lists_the_shipped_cases_and_a_malformed_set_says_its_form():
    """The cases are the .ssv files of ssp/cases, sorted, comma-separated; a --set or --grid item
    without `=` or without a name is quoted with the form it must have."""
    from umpcosim.errors import SimulationError
    shipped = sorted(f.stem for f in (Path(__file__).resolve().parent.parent / "ssp" / "cases").glob("*.ssv"))
    assert len(shipped) > 3
    with pytest.raises(SimulationError) as refused:
        P.case_parameters("nope")
    assert str(refused.value) == (f"unknown case 'nope'; cases are: {', '.join(shipped)} "
                                  "(or the path of an .ssv parameter file)")
    for option, items, bad in (("--set", ["abc"], "abc"), ("--grid", ["a.b=1", "=2"], "=2"),
                               ("--set", [" =1"], " =1")):
        with pytest.raises(SimulationError) as refused:
            P.parse_sets(items, option)
        assert str(refused.value) == f"{option} {bad!r}: expected instance.variable=value"
    assert P.parse_sets([" a.b = 1 ", "c="], "--set") == {"a.b": "1", "c": ""}
    from umpcosim import ssp
    with pytest.raises(SimulationError) as refused:          # the items' syntax, first, with its option
        P.checked_sets(ssp.read_ssd(runner.SSP_DIR), ["cable.length=40", "abc"], "--grid")
    assert str(refused.value) == "--grid 'abc': expected instance.variable=value"


def test_a_value_outside_its_declared_range_is_refused_in_the_declarations_words(tmp_path):
    """check_value: the option and the instance, then the declaration's own check without its
    leading "parameter " (the variable is named once)."""
    from umpcosim import ssp
    from umpcosim.errors import SimulationError
    system = ssp.read_ssd(runner.SSP_DIR)
    for name, text, said in (("length", "-1", "length = -1.0 is outside the allowed range (0, 100000] m"),
                             ("segments", "0", "segments = 0 is outside the allowed range [2, 1000]")):
        with pytest.raises(SimulationError) as refused:
            P.check_value(system, "cable", name, text, "--set")
        assert str(refused.value) == f"--set cable.{name}: {said}"


def test_a_build_that_fails_is_said_in_its_own_words(monkeypatch):
    """runner.ensure_built: the build's error (a folder it cannot write, pythonfmu missing, ...) as
    the command's one-line error, its text unchanged."""
    from umpcosim import build
    from umpcosim.errors import SimulationError

    def fails(quiet=True):
        raise build.BuildError("cannot build the FMUs into /nowhere (Read-only file system)")

    monkeypatch.setattr(build, "ensure_built", fails)
    with pytest.raises(SimulationError) as refused:
        runner.ensure_built()
    assert str(refused.value) == "cannot build the FMUs into /nowhere (Read-only file system)"
