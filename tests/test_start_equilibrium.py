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
from umpcosim.physics import interface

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
