"""Line types through the command line: a catalogue line reaches Cable.fmu (and the equilibrium
it starts from), its breaking load the design block; each refusal is one line, before anything runs."""
import json
import math

import numpy as np
import pytest

from umpcosim.cli import main

helpers = pytest.importorskip("moorpy.helpers")

POLYESTER = ["--set", "cable.line_type=polyester", "--set", "cable.nominal_diameter=0.024"]
AT_REST = ["--set", "current_speed=0", "--set", "rotor.mean_thrust=0", "--set", "rotor.mean_torque=0"]


def test_a_polyester_line_at_rest_has_moorpys_weight_and_stretch(tmp_path):
    """24 mm polyester, no current, no rotor loads, started in the equilibrium: the line hangs
    straight, so the top tension exceeds the anchor's by the line's wet weight w L, and the
    platform (fairlead at the CB) sits at anchor + L (1 + (T_top - w L / 2) / EA), the stretch
    of a tension falling linearly by w along the line. w and EA are MoorPy's: the paper's line
    (w L = 225 N, EA = 19.6 kN) would be 205 N and 1.0 m away."""
    out = tmp_path / "run"
    assert main(["run", *POLYESTER, *AT_REST, "--start", "equilibrium", "--stop-time", "20", "--no-plots",
                 "--out", str(out)]) == 0
    theirs = helpers.getLineProps(24.0, "polyester", source="default")
    length, anchor_y = 20.0, -33.5
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    data = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    col = {n: data[:, i] for i, n in enumerate(header)}
    top = col["cable.top_tension"]
    anchor = np.sqrt(sum(col[f"cable.anchor_force.{a}"] ** 2 for a in "xyz"))
    # 0.2 N: the line's own small axial motion in the 20 s (w L = 19.74 N)
    assert np.max(np.abs(top - anchor - theirs["w"] * length)) < 0.2
    expected_y = anchor_y + length * (1.0 + (top - 0.5 * theirs["w"] * length) / theirs["EA"])
    assert np.max(np.abs(col["platform.y"] - expected_y)) < 1e-5         # m, of a stretch of 8.0 mm
    # the platform carries the catalogue line's top node (master: cable.top_node_mass at initialisation)
    summary = json.loads((out / "summary.json").read_text())
    l0 = length / 20
    top_node = 0.5 * l0 * (theirs["m"] + 1025.0 * math.pi * theirs["d_vol"] ** 2 / 4 * theirs["Ca"])
    assert math.isclose(summary["parameters"]["platform.top_node_mass"], top_node, rel_tol=1e-12)
    # the design block's safety factor is the catalogue's MBL over the largest tension
    d = summary["design"]
    assert math.isclose(d["safety_factor"], theirs["MBL"] / d["top_tension_max_N"], rel_tol=1e-12)
    # ... its breaking load and its fatigue curve are the catalogue line's (DNV-OS-E301's polyester curve)
    for block in (d, summary["design_whole_run"]):
        assert math.isclose(block["breaking_load_N"], theirs["MBL"], rel_tol=1e-12)
        fatigue = block["fatigue"]
        assert fatigue["material"] == "polyester" and fatigue["m"] == 13.46 and fatigue["a_D"] == 0.259
        assert type(fatigue["damage_per_year"]) is float and fatigue["damage_per_year"] >= 0.0
    # the line the run used, as MoorPy has it
    line = summary["line"]
    assert (line["line_type"], line["material"], line["nominal_diameter_m"]) == ("polyester", "polyester", 0.024)
    for key, theirs_key in (("mass_per_length_kg_m", "m"), ("diameter_m", "d_vol"), ("axial_stiffness_N", "EA"),
                            ("wet_weight_N_m", "w"), ("breaking_load_N", "MBL"), ("cd_normal", "Cd"), ("ca_normal", "Ca")):
        assert math.isclose(line[key], theirs[theirs_key], rel_tol=1e-12), key


def test_the_default_runs_summary_names_the_paper_line(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--stop-time", "1", "--no-plots", "--out", str(out)]) == 0
    assert "line:" not in capsys.readouterr().out         # printed only for a catalogue line
    line = json.loads((out / "summary.json").read_text())["line"]
    assert line["line_type"] == "paper" and line["material"] == "nylon" and line["nominal_diameter_m"] is None
    ea = 3.9e8 * math.pi * 0.008 ** 2 / 4
    assert math.isclose(line["axial_stiffness_N"], ea, rel_tol=1e-12)
    assert math.isclose(line["breaking_load_N"], 3920.7) and line["mass_per_length_kg_m"] == 1.2


@pytest.mark.parametrize("sets, start", [
    (["cable.line_type=polyster"], "cable.line_type = 'polyster' is not a known line type: known are paper, chain"),
    (["cable.line_type=polyester", "cable.diameter=0.008"], "cable.diameter is given (0.008 m) with cable.line_type = "
                                                            "'polyester', which sets it"),
    (["cable.line_type=chain", "cable.breaking_load=1e6"], "cable.breaking_load = 1e+06 N contradicts line_type = "
                                                           "'chain', which sets it (76326 N at nominal_diameter"),
    (["cable.nominal_diameter=0.024"], "cable.nominal_diameter = 0.024 m is read only with a catalogue line_type"),
    (["cable.line_type=wire", "cable.nominal_diameter=0.5"], "--set cable.nominal_diameter: nominal_diameter = 0.5 is "
                                                            "outside the allowed range [0.004, 0.36] m"),
])
@pytest.mark.parametrize("command", ["run", "reference", "modes"])
def test_a_bad_line_is_refused_in_one_line(tmp_path, capsys, command, sets, start):
    args = [command, *[x for s in sets for x in ("--set", s)], "--out", str(tmp_path / "out")]
    if command != "modes":
        args += ["--stop-time", "1", "--no-plots"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and start in err[0], err
    assert not (tmp_path / "out").exists()
