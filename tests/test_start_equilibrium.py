"""`--start equilibrium`, Cable.fmu's static_start and `umpcosim modes` through the FMUs and the
command line; the free decay of every platform mode against its linearised period (slow)."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from umpcosim import equilibrium, modes, runner
from umpcosim.cli import main
from umpcosim.fmu import FmuInstance
from umpcosim.packed import interface

CASE = runner.DEFAULT_CASE


def rows(folder):
    with open(folder / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def column(table, name):
    return np.array([float(r[name]) for r in table])


def test_cable_fmu_static_start_is_the_catenary_at_t0(built):
    """Alone, at t0: MoorPy's elastic catenary (no current), without settling; and it stays."""
    from moorpy.Catenary import catenary
    p = interface.parameters(interface.CABLE)
    params = {"current_speed": 0.0, "anchor.x": 0.0, "anchor.y": -33.5, "anchor.z": 0.0, "static_start": True}
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise(params, inputs={"fairlead.x": 8.0, "fairlead.y": -15.0})
        t0 = f.get("top_tension")
        force0 = f.get_vector("fairlead_force")
        for k in range(50):
            f.fmu.doStep(0.1 * k, 0.1)
        t5 = f.get("top_tension")
    ea = p["youngs_modulus"] * np.pi * p["diameter"] ** 2 / 4
    w = (p["mass_per_length"] - p["water_density"] * np.pi * p["diameter"] ** 2 / 4) * p["gravity"]
    _, _, fbh, fbv, _ = catenary(8.0, 18.5, p["length"], ea, w, CB=0)
    # the lumped line's top force is the top segment's tension plus half its wet weight
    assert t0 == pytest.approx(np.hypot(fbh, fbv), rel=0.01)
    assert force0[0] == pytest.approx(fbh, rel=0.01)
    assert t5 == pytest.approx(t0, rel=1e-5)


def test_run_from_equilibrium_has_no_snap(tmp_path):
    out = tmp_path / "eq"
    assert main(["run", "--start", "equilibrium", "--stop-time", "10", "--no-plots", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    record = json.loads((out / "run.json").read_text())
    _system, eq = equilibrium.find(runner.parameter_values(runner.ssp.read_ssd(runner.SSP_DIR), {}))
    tension = column(rows(out), "cable.top_tension")
    assert tension[0] == pytest.approx(eq.top_tension, rel=1e-6)
    assert np.abs(tension / eq.top_tension - 1.0).max() < 0.02     # the ripple's wobble only
    assert summary["design_whole_run"]["snap_events"] == 0
    assert summary["parameters"]["cable.static_start"] is True
    assert summary["parameters"]["platform.initial.x"] == eq.pose[0]
    assert record["settings"]["start"] == "equilibrium"
    assert "cable.static_start=true" in record["settings"]["sets"]


@pytest.mark.parametrize("command", ["run", "reference"])
def test_an_equilibrium_start_keeps_a_step_that_does_not_divide_the_default_times(tmp_path, command):
    """--step 0.07 with --stop-time 0.42 (6 steps): the time options reach the equilibrium's own
    check whole; the default step (0.05 s) does not divide 0.42 s, nor 0.07 s the default stop
    time (600 s), so either one lost there refuses a valid run."""
    out = tmp_path / command
    assert main([command, "--start", "equilibrium", "--stop-time", "0.42", "--step", "0.07", "--no-plots",
                 "--out", str(out)]) == 0
    _system, eq = equilibrium.find(runner.parameter_values(runner.ssp.read_ssd(runner.SSP_DIR), {}))
    table = rows(out)
    assert float(table[-1]["time"]) == pytest.approx(0.42, abs=1e-12)
    assert float(table[0]["platform.x"]) == pytest.approx(eq.pose[0], abs=1e-9)
    assert float(table[0]["cable.top_tension"]) == pytest.approx(eq.top_tension, rel=1e-6)


def test_paper_start_snaps(tmp_path):
    out = tmp_path / "paper"
    assert main(["run", "--stop-time", "5", "--no-plots", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["design_whole_run"]["snap_events"] >= 1 and summary["design_whole_run"]["top_tension_max_N"] > 1500


def test_reference_from_equilibrium(tmp_path):
    out = tmp_path / "ref"
    assert main(["reference", "--start", "equilibrium", "--stop-time", "2", "--no-plots", "--out", str(out)]) == 0
    tension = column(rows(out), "cable.top_tension")
    assert np.abs(tension / tension[0] - 1.0).max() < 0.01


@pytest.mark.parametrize("args, words", [
    (["run", "--start", "equilibrium", "--set", "platform.initial.x=1"], "sets the platform's initial pose"),
    (["run", "--start", "equilibrium", "--set", "platform.net_buoyancy=-100"], "sinks"),
    (["reference", "--start", "equilibrium", "--set", "cable.length=40"], "above the sea surface"),
    (["modes", "--set", "platform.net_buoyancy=-100"], "sinks"),
    (["run", "--rotor", "turbine", "--start", "equilibrium"], "needs the paper's rotor"),
    (["reference", "--rotor", "turbine", "--start", "equilibrium"], "needs the paper's rotor"),
    (["run", "--start", "equilibrium", "--set", "rotor.force_table=loads.csv"],
     "--start equilibrium needs the paper's parametric rotor (mean_thrust, mean_torque); "
     "rotor.force_table = 'loads.csv' is not supported"),
])
def test_no_equilibrium_is_a_usage_error(args, words, tmp_path, capsys):
    assert main(args + ["--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "x" / "results.csv").exists()


def test_modes_command(tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["modes", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    data = json.loads((out / "modes.json").read_text())
    assert set(m["dof"] for m in data["platform_modes"]) == set(modes.DOFS)       # every DOF, the spin twice
    rows = {line.split("  ")[1].strip(): line for line in text.splitlines() if line.startswith("  ") and "  " in line[2:]}
    for m in data["platform_modes"] + data["cable_modes"]:
        if m["period_s"] is not None:
            assert f"{m['period_s']:9.3f}" in text
        else:                # no period of either kind is printed for a mode that does not oscillate
            line = next(v for k, v in rows.items() if k.startswith(m["label"]))
            assert line.split()[len(m["label"].split()):][:3] == ["-", "-", "-"], line
    assert "neutral: eigenvalue 0" in text and "time constant 7.8 s" in text    # the heading (spin)
    assert data["equilibrium"]["platform_residual"] < 1e-6
    assert main(["modes", "--out", str(out)]) == 2          # a folder holds one run's files
    assert main(["modes", "--out", str(out), "--overwrite"]) == 0


NO_RIPPLE = ["rotor.thrust_ripple=0", "rotor.torque_ripple=0"]


def _displaced(pick, j: int, amount: float):
    """(mode, equilibrium, pose): the first platform mode `pick` accepts of the baseline without
    ripple, and the equilibrium pose displaced along its shape by `amount` in pose coordinate j."""
    system_desc, overrides, _grid = runner.plan(CASE, NO_RIPPLE)
    result = modes.analyse(runner.parameter_values(system_desc, overrides))
    system, eq = result["system"], result["eq"]
    mode = next(m for m in result["platform_modes"] if pick(m))
    lam, vecs = np.linalg.eig(modes.jacobian(system, eq.state))
    k = int(np.argmin(np.abs(lam - complex(*mode["eigenvalue"]))))
    return mode, eq, eq.pose + amount * (vecs[:, k] / vecs[j, k]).real[:6]


def _run_from(pose, stop: float, out):
    """The co-simulation's rows from this pose at rest, the line at its static shape, no ripple."""
    runner.run_case(CASE, NO_RIPPLE + [f"platform.initial.{a}={float(v)!r}" for a, v in zip(equilibrium.POSE, pose)]
                    + ["cable.static_start=true"], stop_time=stop, out=out, plots=False)
    return rows(out)


def _free_decay_period(mode_dof: str, tmp_path) -> tuple[float, float]:
    """(linearised period, measured period) of a platform mode: the co-simulation started at the
    equilibrium displaced along the mode's shape (its pose part, 2 cm or 0.005 rad in the
    dominant DOF; the cable at its static shape), no ripple, over three periods."""
    j = modes.DOFS.index(mode_dof)
    mode, eq, pose = _displaced(lambda m: m["dof"] == mode_dof and m["period_s"] is not None, j, 0.02 if j < 3 else 0.005)
    table = _run_from(pose, round(3 * mode["period_s"] / 0.05) * 0.05, tmp_path / "decay")
    d = column(table, f"platform.{equilibrium.POSE[j]}") - eq.pose[j]
    return mode["period_s"], modes.measured_period(column(table, "time"), d)


@pytest.mark.slow
def test_a_displaced_heading_stays(tmp_path):
    """The heading is neutral on the default case: displaced along its mode (yaw 0.005 rad, with
    the sway the turned thrust holds), the platform stays there (no ripple, 60 s)."""
    mode, eq, pose = _displaced(lambda m: m["neutral"], 4, 0.005)
    table = _run_from(pose, 60.0, tmp_path / "heading")
    yaw = column(table, "platform.yaw")
    assert np.abs(yaw - 0.005).max() < 0.02 * 0.005
    z = column(table, "platform.z")
    assert np.abs(z - pose[2]).max() < 0.02 * abs(pose[2] - eq.pose[2])


@pytest.mark.slow
@pytest.mark.parametrize("dof", [d for d in modes.DOFS if d != "spin"])
def test_free_decay_matches_the_linearised_period(dof, tmp_path):
    predicted, measured = _free_decay_period(dof, tmp_path)
    assert measured == pytest.approx(predicted, rel=0.03)


@pytest.mark.slow
def test_equilibrium_start_settles_where_the_paper_start_does(tmp_path):
    """600 s from either start: the same mean pose over the last 100 s (the same equilibrium);
    the ripple's forced motion is on both."""
    means = {}
    for start in ("paper", "equilibrium"):
        out = tmp_path / start
        assert main(["run", "--start", start, "--no-plots", "--out", str(out)]) == 0
        means[start] = json.loads((out / "summary.json").read_text())["mean_last_100s"]
    a, b = means["paper"], means["equilibrium"]
    assert abs(a["platform.x"] - b["platform.x"]) < 0.005
    assert abs(a["platform.y"] - b["platform.y"]) < 0.001
    assert abs(a["platform.roll"] - b["platform.roll"]) < np.radians(0.005)
    assert abs(a["platform.pitch"] - b["platform.pitch"]) < np.radians(0.01)
    assert abs(a["cable.top_tension"] - b["cable.top_tension"]) < 1.0


def test_equilibrium_start_is_quiet_for_its_first_10_s(tmp_path):
    """--start equilibrium ramps the ripple in (rotor.ripple_ramp = runner.EQUILIBRIUM_RIPPLE_RAMP):
    over the first 10 s the CB stays within 1 mm in X and the roll within 0.01 deg of the start
    (switched on at once, the ripple moved X by 63 mm and roll by 0.42 deg in that time)."""
    out = tmp_path / "quiet"
    assert main(["run", "--start", "equilibrium", "--stop-time", "10", "--no-plots", "--out", str(out)]) == 0
    table = rows(out)
    x, roll = column(table, "platform.x"), column(table, "platform.roll")
    assert np.abs(x - x[0]).max() <= 1e-3
    assert np.degrees(np.abs(roll - roll[0]).max()) <= 0.01
    summary = json.loads((out / "summary.json").read_text())
    assert summary["parameters"]["rotor.ripple_ramp"] == runner.EQUILIBRIUM_RIPPLE_RAMP
    # the ripple is there, ramped: its share at 10 s of 60 is 10 s^3 - 15 s^4 + 6 s^5 = 0.035
    thrust, inflow = column(table, "rotor.thrust"), column(table, "rotor.inflow_speed")
    ripple = thrust / (181.0 * (inflow / 0.514) ** 2) - 1.0
    late = column(table, "time") > 9.0
    assert 0.2 * 0.02 < np.abs(ripple[late]).max() <= 0.2 * 0.036


def test_paper_start_has_its_ripple_from_t0(tmp_path):
    """The paper start is as it was: no ramp (rotor.ripple_ramp 0), the full 20 % ripple at the
    first peak (t = 1/(4 f_p) = 0.95 s)."""
    out = tmp_path / "paper"
    assert main(["run", "--stop-time", "2", "--no-plots", "--out", str(out)]) == 0
    table = rows(out)
    ripple = column(table, "rotor.thrust") / (181.0 * (column(table, "rotor.inflow_speed") / 0.514) ** 2) - 1.0
    assert ripple.max() == pytest.approx(0.2, rel=1e-3)
    assert json.loads((out / "summary.json").read_text())["parameters"]["rotor.ripple_ramp"] == 0.0
    assert not any("ripple_ramp" in s for s in json.loads((out / "run.json").read_text())["settings"]["sets"])


def test_a_sinking_hull_stops_the_run_at_the_seabed(tmp_path, capsys):
    """platform.net_buoyancy = -500 N sinks the hull: the run stops with one line naming the
    seabed when the hull's bottom passes it (exit status 1, results so far kept, summary failed)."""
    out = tmp_path / "sink"
    assert main(["run", "--set", "platform.net_buoyancy=-500", "--stop-time", "120", "--no-plots",
                 "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("umpcosim: error: platform at t = "), err
    assert "below the seabed at Y = -33.5 m (seabed_depth)" in err[0] and "no hull-seabed contact" in err[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and 5.0 < summary["stopped_at"] < 120.0
    table = rows(out)
    y, roll, pitch = column(table, "platform.y"), column(table, "platform.roll"), column(table, "platform.pitch")
    # the bottom of the hull (length 7 m, diameter 0.5 m) in every recorded row is above the seabed
    axis_y = np.cos(roll) * np.cos(pitch)               # Y of body y: R_y(yaw) R_z(pitch) R_x(roll) e_y
    bottom = y - 3.5 * np.abs(axis_y) - 0.25 * np.sqrt(1.0 - axis_y ** 2)
    assert bottom.min() >= -33.5 and bottom[-1] < -33.3


def test_modes_refuses_an_equilibrium_below_the_seabed(tmp_path, capsys):
    """A 32 m line lets the platform settle with its hull's bottom at -34.8 m, below the seabed
    at -33.5 m: refused in one line (exit status 2); at 130 N the hull settles 5.5 cm above the
    seabed, accepted (its bottom within a few mm of Y_CB - 3.5 m at a small roll)."""
    assert main(["modes", "--set", "cable.length=32", "--set", "platform.net_buoyancy=100",
                 "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("umpcosim: error: no equilibrium clear of the seabed: "), err
    assert "bottom of its hull at Y = -34.8" in err[0] and "below the seabed at Y = -33.5 m" in err[0]
    assert "more net buoyancy (platform.net_buoyancy = 100 N)" in err[0]
    assert main(["modes", "--set", "cable.length=32", "--set", "platform.net_buoyancy=130",
                 "--out", str(tmp_path / "above")]) == 0
    y = json.loads((tmp_path / "above" / "modes.json").read_text())["equilibrium"]["pose"]["y"]
    assert -33.5 < y - 3.5 < -33.4


@pytest.mark.parametrize("along", [True, False], ids=["eq9-along-current", "shaft"])
def test_literal_attachment_weathervanes_only_under_eq9(tmp_path, along):
    """With the line at Table 1's (0.25, 0, 0) and the thrust along the current (eq. 9 as printed)
    the equilibrium is stable (modes) and a run from it, ripple off, keeps its heading; the thrust
    along the shaft (the default) from that pose turns the body away by more than 90 deg in 40 s,
    and its own equilibrium is unstable."""
    case, law = "literal_n1000_u0514", f"rotor.thrust_along_current={'true' if along else 'false'}"
    system = runner.ssp.read_ssd(runner.SSP_DIR)
    eq9 = runner.parameter_values(system, runner.overrides(system, case, ["rotor.thrust_along_current=true"]))
    _s, eq = equilibrium.find(eq9)
    assert np.degrees(eq.pose[4]) == pytest.approx(-1.88, abs=0.01)      # yaw
    assert np.degrees(eq.pose[5]) == pytest.approx(-0.763, abs=0.001)    # pitch: not the paper's zero
    sets = [law, "rotor.thrust_ripple=0", "rotor.torque_ripple=0", "cable.static_start=true", *eq.initial_sets()]
    out = tmp_path / "run"
    assert main(["run", "--case", case, *sum((["--set", s] for s in sets), []), "--stop-time", "40",
                 "--output-interval", "0.5", "--no-plots", "--out", str(out)]) == 0
    yaw = np.degrees(column(rows(out), "platform.yaw"))
    if along:
        assert np.abs(yaw - yaw[0]).max() < 1e-3
    else:
        assert np.abs(yaw - yaw[0]).max() > 90.0
    assert main(["modes", "--case", case, "--set", law, "--out", str(tmp_path / "modes")]) == 0
    assert json.loads((tmp_path / "modes" / "modes.json").read_text())["stable"] is along


def test_modes_json_records_what_was_asked_and_its_folder_rules(tmp_path, monkeypatch):
    """modes.json holds the case, the --set items and the mooring asked for, indented as the
    other JSON files; the default folder is runs/CASE-MOORING_modes; a folder being written is
    held as `modes`'s; a modes.json that cannot be written is named in one line."""
    from umpcosim import folders
    from umpcosim.errors import OutputError, SimulationError
    monkeypatch.chdir(tmp_path)
    sets = ["platform.net_buoyancy=1100"]
    _result, lines = runner.run_modes("paper_n1000_u0514", sets, mooring="bridle")
    out = tmp_path / "runs" / "paper_n1000_u0514-bridle_modes"
    text = (out / "modes.json").read_text()
    data = json.loads(text)
    assert (data["case"], data["sets"], data["mooring"]) == ("paper_n1000_u0514", sets, "bridle")
    assert text == json.dumps(data, indent=2) + "\n"
    assert lines[-1] == "written to runs/paper_n1000_u0514-bridle_modes/modes.json"
    with pytest.raises(SimulationError):                      # not overwritten unless asked
        runner.run_modes("paper_n1000_u0514", None, out=out)
    seen = []
    real = folders.write_whole

    def writes(path, text):
        with pytest.raises(SimulationError) as e:
            folders.lock(path.parent, "run", "--out")
        seen.append(str(e.value))
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(folders, "write_whole", writes)
    with pytest.raises(OutputError) as e:
        runner.run_modes("paper_n1000_u0514", None, out=tmp_path / "m")
    assert str(e.value) == f"cannot write {tmp_path / 'm' / 'modes.json'}: No space left on device"
    assert "modes)" in seen[0], seen
    monkeypatch.setattr(folders, "write_whole", real)
    runner.run_modes("paper_n1000_u0514", None, out=out, overwrite=True)
    assert json.loads((out / "modes.json").read_text())["sets"] == []
