"""The whole system through the master and the CLI, on short horizons."""
import json
import math

import numpy as np
import pytest

from umpcosim.cli import main
from umpcosim.runner import run_case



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


_REFERENCES: dict = {}


def reference_30s(case):
    """The single-process reference over the first 30 s of a case (computed once per case)."""
    if case not in _REFERENCES:
        from umpcosim.recording import TimeGrid
        from umpcosim.reference import CoupledSystem, integrate
        from umpcosim.runner import parameter_values, plan
        system, overrides, _ = plan(case, [], 30.0, None)
        r = integrate(CoupledSystem(parameter_values(system, overrides)), TimeGrid.make(0.0, 30.0, 0.05), rtol=1e-8, atol=1e-9)
        _REFERENCES[case] = {c: r["data"][:, j] for j, c in enumerate(r["columns"])}
    return _REFERENCES[case]


# largest |co-simulation - reference| allowed over the first 30 s: (X, Y, Z in m, roll in deg);
# measured (docs/VALIDATION.md section 3), X / Y / Z and roll:
#   default case, Gauss-Seidel 0.020 / 0.087 / 0.002 cm, 0.0005 deg; Jacobi 0.22 / 0.49 / 0.024 cm, 0.0008 deg
#   literal case, Gauss-Seidel 0.058 / 0.104 / 0.054 cm, 0.0036 deg; Jacobi 0.26 / 0.53 / 0.15 cm, 0.014 deg
BOUNDS = {"gauss-seidel": (0.003, 0.012), "jacobi": (0.015, 0.5)}


@pytest.mark.parametrize("case", ["paper_n1000_u0514", "literal_n1000_u0514"])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_cosimulation_tracks_the_single_process_reference(tmp_path, algorithm, case):
    """The first 30 s hold the violent start: the unstretched cable snaps taut (top tension 0 to
    1.8 kN). With Table 1's attachment read literally (0.25 m off the axis) the platform also
    spins about its long axis past -200 deg, with the rotor's thrust and torque turning with the
    shaft, which is where the coupling errs most (the loads must turn with the body within a
    step, and their size with the inflow along the turning shaft). Gauss-Seidel gives the
    platform the sources' exact means over its step, Jacobi their predictions (`*_next`)."""
    run_case(case, stop_time=30.0, algorithm=algorithm, out=tmp_path, plots=False, progress=False)
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    data = np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1)
    reference = reference_30s(case)
    position, roll = BOUNDS[algorithm]
    spin = np.degrees(np.abs(data[:, header.index("platform.yaw")]).max())
    if case.startswith("literal"):
        assert spin > 90.0                                   # the spin happened
    else:
        assert spin < 1.0                                    # on the axis, the body keeps its heading
    for name in ("platform.x", "platform.y", "platform.z"):
        err = np.abs(data[:, header.index(name)] - reference[name]).max()
        assert err < position, (name, err)
    roll_err = np.degrees(np.abs(data[:, header.index("platform.roll")] - reference["platform.roll"]).max())
    assert roll_err < roll, roll_err


def test_gauss_seidel_uses_the_exact_step_means_jacobi_the_predictions():
    from umpcosim.master import Simulation, load_system
    from umpcosim.runner import SSP_DIR, ensure_built
    system = load_system(SSP_DIR, fmu_dir=ensure_built())
    sim = Simulation(system)
    position = {"cable": 0, "rotor": 1, "platform": 2}
    conn = next(c for c in system.connections if c.end == ("platform", "cable_force.x"))
    assert conn.start == ("cable", "fairlead_force_next.x")
    sim.algorithm = "gauss-seidel"
    assert sim._route(conn, position).start == ("cable", "fairlead_force_mean.x")
    sim.algorithm = "jacobi"
    assert sim._route(conn, position).start == ("cable", "fairlead_force_next.x")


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
    assert main(["run", "--set", "rotor.mean_thrust=30000", "--stop-time", "100", "--out", str(out)]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    # on its way to the strain limit the line passes its breaking load (3.92 kN), said once before the error
    assert len(lines) == 2 and lines[0].startswith("umpcosim: warning: cable: top tension ") \
        and "exceeds breaking_load" in lines[0], lines
    err = lines[1]
    assert "cable at t = " in err and "strain" in err
    lines = (out / "results.csv").read_text().splitlines()
    t_fail = float(err.split("cable at t = ")[1].split(" s")[0])
    assert len(lines) > 10 and math.isclose(float(lines[-1].split(",")[0]), t_fail)
    assert f"results up to t = {t_fail:g} s in {out}" in err
    # the summary says that the run failed, where and why; its statistics cover what was computed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["stopped_at"] == t_fail and "strain" in summary["error"]
    x_csv = float(lines[-1].split(",")[lines[0].split(",").index("platform.x")])     # written with 12 digits
    assert math.isclose(summary["final"]["platform.x"], x_csv, rel_tol=1e-11)
    assert json.loads((out / "run.json").read_text())["status"] == "failed"


def test_anchor_moved_up_leaves_a_slack_line_that_the_platform_pulls_taut(tmp_path):
    """Anchor 8.5 m below the platform (seabed there too): the 20 m line starts slack, folded on
    the seabed; the platform rises until it is taut again, without divergence."""
    s = run_case(stop_time=40.0, sets=["cable.anchor.y=-22", "cable.seabed_depth=22"], out=tmp_path,
                 plots=False, progress=False)
    assert s["final"]["platform.y"] > -22.0 + 15.0
    assert s["final"]["cable.top_tension"] > 0.0


def test_memory_of_a_run_does_not_grow_with_its_length(tmp_path, monkeypatch):
    """The in-memory trajectory is capped (every n-th row) while the summary still uses the last
    100 s at full resolution: the same summary as with no cap."""
    from umpcosim import recording
    full = run_case(stop_time=120.0, out=tmp_path / "full", plots=False, progress=False)
    monkeypatch.setattr(recording, "MAX_KEPT", 300)
    capped = run_case(stop_time=120.0, out=tmp_path / "capped", plots=True, progress=False)
    assert capped["final"] == full["final"]
    assert capped["mean_last_100s"] == full["mean_last_100s"]
    assert capped["amplitude_last_100s"] == full["amplitude_last_100s"]
    assert (tmp_path / "capped" / "results.csv").read_bytes() == (tmp_path / "full" / "results.csv").read_bytes()


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_every_recorded_row_is_one_consistent_snapshot(tmp_path, algorithm):
    """In each row of results.csv the cable's top node (shape[0]) is the platform's fairlead and
    not where the cable's step extrapolated it to: the units with direct
    feedthrough were given the platform's state of that time before the row was read (in
    Gauss-Seidel the master settles them; in Jacobi the exchange did). Unsettled, the cable's
    top node would be where its own step extrapolated the fairlead to."""
    out = tmp_path / "r"
    assert main(["run", "--stop-time", "5", "--no-plots", "--algorithm", algorithm, "--out", str(out)]) == 0
    lines = (out / "results.csv").read_text().splitlines()
    header = lines[0].split(",")
    data = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    col = {name: data[:, header.index(name)] for name in header}
    for a in "xyz":
        np.testing.assert_array_equal(col[f"cable.shape[0].{a}"], col[f"platform.fairlead.{a}"], err_msg=a)


def test_cosimulation_tracks_the_reference_with_the_thrust_along_the_current(tmp_path):
    """rotor.thrust_along_current (eq. 9 as printed) in both: the reference's thrust is along +X
    (no Y or Z component while the body turns), the co-simulation's within the Gauss-Seidel bounds
    of it over the first 30 s (measured 0.056 / 0.17 / 0.004 cm, 0.0008 deg: about twice the shaft
    law's, the platform holding the rotor force in its body frame over a step while the thrust
    keeps its inertial direction)."""
    from umpcosim.recording import TimeGrid
    from umpcosim.reference import CoupledSystem, integrate
    from umpcosim.runner import parameter_values, plan
    sets = ["rotor.thrust_along_current=true"]
    system, overrides, _ = plan("paper_n1000_u0514", sets, 30.0, None)
    keep = [f"platform.{k}" for k in ("x", "y", "z", "roll", "pitch")] + [
        "rotor.force.x", "rotor.force.y", "rotor.force.z", "rotor.thrust"]
    r = integrate(CoupledSystem(parameter_values(system, overrides)), TimeGrid.make(0.0, 30.0, 0.05), rtol=1e-8,
                  atol=1e-9, keep=keep)
    reference = {c: r["data"][:, j] for j, c in enumerate(r["columns"])}
    assert np.all(reference["rotor.force.y"] == 0.0) and np.all(reference["rotor.force.z"] == 0.0)
    np.testing.assert_allclose(reference["rotor.force.x"], reference["rotor.thrust"], rtol=0, atol=0)
    assert np.degrees(np.abs(reference["platform.pitch"]).max()) > 0.1     # the shaft did turn away from +X
    run_case("paper_n1000_u0514", sets, stop_time=30.0, out=tmp_path, plots=False, progress=False)
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    data = np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1)
    position, roll = BOUNDS["gauss-seidel"]
    for name in ("platform.x", "platform.y", "platform.z"):
        err = np.abs(data[:, header.index(name)] - reference[name]).max()
        assert err < position, (name, err)
    assert np.degrees(np.abs(data[:, header.index("platform.roll")] - reference["platform.roll"]).max()) < roll


@pytest.mark.slow                   # a run to the seabed, 18 s (the slow tier: docs/testing.md)
def test_the_reference_stops_at_the_seabed_as_the_platform_fmu_does(tmp_path):
    """A sinking hull (net_buoyancy -500 N): the reference stops at the first row with the hull's
    bottom below the seabed, as Platform.fmu refuses that step, keeping the rows before it."""
    from umpcosim.errors import StepFailure
    from umpcosim.runner import run_reference
    with pytest.raises(StepFailure, match=r"reference at t = [0-9.]+ s: the bottom of the hull reached Y = -33\.5"):
        run_reference("paper_n1000_u0514", ["platform.net_buoyancy=-500"], stop_time=20.0, out=tmp_path / "ref",
                      plots=False, progress=False)
    summary = json.loads((tmp_path / "ref" / "summary.json").read_text())
    assert summary["status"] == "failed" and "below the seabed" in summary["error"]
    assert 8.0 < summary["stopped_at"] < 10.0


def test_the_reference_refuses_an_overstretched_line_as_the_cable_fmu_does(tmp_path):
    """A thrust far beyond the line's strength stretches it past the strain limit: the reference
    stops there with the strain and the time, as Cable.fmu refuses that step, and keeps the rows
    before it (summary status "failed")."""
    from umpcosim.errors import StepFailure
    from umpcosim.runner import run_reference
    with pytest.raises(StepFailure, match=r"cable strain [0-9.]+ exceeds 1 at t = ") as err:
        run_reference("paper_n1000_u0514", ["rotor.mean_thrust=1e6"], stop_time=2.0, out=tmp_path / "ref",
                      plots=False, progress=False)
    summary = json.loads((tmp_path / "ref" / "summary.json").read_text())
    assert summary["status"] == "failed" and "strain" in summary["error"]
    assert 0.0 < summary["stopped_at"] < 2.0 and err.value.result is not None


def test_results_csv_is_written_as_docs_outputs_md_says(tmp_path):
    """results.csv (the recorder of the master and of the reference): a header line of the names,
    then every value, time too, as %.12g: 12 significant digits, no trailing zeros, exponent form
    below 1e-4 and from 1e12."""
    from umpcosim.recording import Recorder, TimeGrid
    rec = Recorder(TimeGrid.make(0.0, 0.1, 0.05), ["platform.x", "cable.top_tension"], ["platform.x"],
                   tmp_path / "results.csv")
    rec.open()
    with rec.session(0.0):
        rec.add(0.0, np.array([1.0 / 3.0, -2.0]))
        rec.add(0.05, np.array([1e-5, 1.5e12]))
        rec.add(0.1, np.array([123456789.0123456, 0.0]))
    assert (tmp_path / "results.csv").read_text() == ("time,platform.x,cable.top_tension\n"
                                                      "0,0.333333333333,-2\n"
                                                      "0.05,1e-05,1.5e+12\n"
                                                      "0.1,123456789.012,0\n")
