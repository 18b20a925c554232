"""The words of the small helpers whose output a user reads (a hint after a failure, a folder's
default name, a guess at a misspelt name, a value written back into a case), each against the
sentence or value it must give, on both sides of each rule's bound. The expected values are
written out here from what docs/errors.md and docs/outputs.md promise, not computed with the
helpers' own code."""
from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from umpcosim import parameters as P
from umpcosim import runner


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
