"""The whole system through the master and the CLI, on short horizons."""
import json
import math

import numpy as np
import pytest

from umpcosim.cli import main
from umpcosim.runner import run_case

pytestmark = pytest.mark.fmu


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    summary = run_case(stop_time=30.0, out=out, progress=False)
    return out, summary


def test_run_writes_results_summary_and_plots(short_run):
    out, summary = short_run
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time"
    for name in ("platform.x", "platform.roll", "cable.fairlead_force.y", "cable.top_tension",
                 "cable.shape[20].y", "rotor.thrust", "rotor.power"):
        assert name in header
    data = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    assert data.shape == (601, len(header))
    np.testing.assert_allclose(data[:, 0], np.arange(601) * 0.05, atol=1e-12)   # integer grid
    s = json.loads((out / "summary.json").read_text())
    for key in ("case", "stop_time", "step_size", "wall_time_s", "final", "mean_last_100s",
                "amplitude_last_100s", "parameters"):
        assert key in s
    assert s["case"] == "paper_n1000_u0514" and s["stop_time"] == 30.0
    assert s["parameters"]["platform.net_buoyancy"] == 1000.0
    assert s["parameters"]["cable.segments"] == 20
    assert s["final"]["platform.x"] == pytest.approx(data[-1, header.index("platform.x")])
    assert (out / "trajectory.png").stat().st_size > 10_000
    assert (out / "cable_shape.png").stat().st_size > 10_000


def test_initialisation_is_consistent(short_run):
    out, _ = short_run
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    row0 = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1, max_rows=1)
    col = {n: row0[i] for i, n in enumerate(header)}
    # the cable starts at the platform's fairlead, straight down to the anchor, unstretched
    assert col["cable.shape[0].x"] == pytest.approx(col["platform.fairlead.x"])
    assert col["cable.shape[0].y"] == pytest.approx(col["platform.fairlead.y"])
    assert col["cable.shape[20].y"] == pytest.approx(-33.5)
    assert col["platform.y"] == -13.5
    assert col["rotor.thrust"] == pytest.approx(181.0)


def test_platform_drifts_downstream_in_the_first_half_minute(short_run):
    _, s = short_run
    assert s["final"]["platform.x"] > 2.0
    assert abs(s["final"]["platform.z"]) < 0.2


def test_jacobi_and_gauss_seidel_converge_together(tmp_path):
    """Over the violent first 10 s (the unstretched cable snaps taut) the two couplings differ by
    a few cm at 0.05 s; halving the step brings them together (both are consistent)."""
    gap = {}
    for h in (0.05, 0.025):
        a = run_case(stop_time=10.0, step=h, out=tmp_path / "gs", plots=False, progress=False)
        b = run_case(stop_time=10.0, step=h, out=tmp_path / "j", algorithm="jacobi", plots=False, progress=False)
        gap[h] = max(abs(a["final"][k] - b["final"][k]) for k in ("platform.x", "platform.y"))
    assert gap[0.05] < 0.1
    assert gap[0.025] < 0.6 * gap[0.05]


def test_current_speed_without_instance_reaches_all_three_fmus(tmp_path):
    s = run_case(stop_time=1.0, sets=["current_speed=0.257"], out=tmp_path, plots=False, progress=False)
    for inst in ("platform", "cable", "rotor"):
        assert s["parameters"][f"{inst}.current_speed"] == 0.257


def test_cli_run_and_errors(tmp_path, capsys):
    assert main(["run", "--stop-time", "1", "--out", str(tmp_path / "ok"), "--no-plots"]) == 0
    assert "final X" in capsys.readouterr().out
    assert main(["run", "--case", "no_such_case", "--out", str(tmp_path / "x")]) == 2
    assert "paper_n1000_u0514" in capsys.readouterr().err
    assert main(["run", "--set", "platform.nett_buoyancy=1", "--out", str(tmp_path / "x")]) == 2
    assert "net_buoyancy" in capsys.readouterr().err
    assert main(["run", "--set", "cable.mass_per_length=0", "--stop-time", "1", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "cable" in err and "mass_per_length" in err and "allowed range" in err


def test_failure_mid_run_keeps_the_results_so_far(tmp_path, capsys):
    out = tmp_path / "div"
    assert main(["run", "--set", "rotor.mean_thrust=30000", "--stop-time", "100", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "cable at t = " in err and "strain" in err
    lines = (out / "results.csv").read_text().splitlines()
    t_fail = float(err.split("cable at t = ")[1].split(" s")[0])
    assert len(lines) > 10 and math.isclose(float(lines[-1].split(",")[0]), t_fail)
