"""umpcosim sweep: the grid, a 4-case sweep on 2 local Dask workers, failures, re-runs, the CLI."""
import json
import math

import pytest

from umpcosim.cli import main
from umpcosim.master import SimulationError
from umpcosim.sweep import case_name, expand, parse_grid, read_table, run_sweep

pytest.importorskip("distributed")

GRID = ["platform.net_buoyancy=1000,1400", "current_speed=0.386,0.514"]
STOP = 5.0


# -- the grid (no FMUs) ------------------------------------------------------------------------
def test_grid_parsing_and_expansion():
    grid = parse_grid(GRID)
    assert grid == [("platform.net_buoyancy", ["1000", "1400"]), ("current_speed", ["0.386", "0.514"])]
    cases = expand(grid)
    assert cases == [{"platform.net_buoyancy": a, "current_speed": b} for a in ("1000", "1400")
                     for b in ("0.386", "0.514")]
    assert case_name(cases[1]) == "net_buoyancy-1000__current_speed-0.514"
    # same variable on two instances: the instance stays in the name; odd characters get a hash
    assert case_name({"cable.x": "1", "platform.x": "2"}) == "cable.x-1__platform.x-2"
    odd = case_name({"rotor.table_file": "/data/cfd run.csv"})
    assert "/" not in odd and " " not in odd and odd != case_name({"rotor.table_file": "/data/cfd_run.csv"})
    for bad in (["platform.net_buoyancy"], ["platform.net_buoyancy="], ["x=1,,2"], ["x=1,1"], ["x=1", "x=2"], []):
        with pytest.raises(SimulationError):
            parse_grid(bad)


# -- a real sweep ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sweep4(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    rows = run_sweep(parse_grid(GRID), out=out, stop_time=STOP, workers=2, progress=False)
    return out, rows


@pytest.mark.slow
def test_four_case_sweep_on_two_workers(sweep4):
    out, rows = sweep4
    table = read_table(out / "sweep.csv")
    assert [r["case"] for r in table] == [r["case"] for r in rows] and len(table) == 4
    assert {(r["platform.net_buoyancy"], r["current_speed"]) for r in table} == {
        (1000, 0.386), (1000, 0.514), (1400, 0.386), (1400, 0.514)}
    header = (out / "sweep.csv").read_text().splitlines()[0].split(",")
    for col in ("case", "status", "platform.net_buoyancy", "current_speed", "final.platform.x",
                "mean.platform.roll", "amplitude.platform.roll", "final.cable.top_tension",
                "mean.cable.top_tension", "amplitude.cable.top_tension", "wall_time_s", "error"):
        assert col in header
    pids = {}
    for r in table:
        assert r["status"] == "ok" and r["error"] == "" and not r["reused"]
        assert r["wall_time_s"] > 0
        case = out / r["folder"]
        for f in ("results.csv", "summary.json", "case.json"):
            assert (case / f).exists()
        for f in ("trajectory.png", "cable_shape.png"):
            assert (case / f).stat().st_size > 10_000
        s = json.loads((case / "summary.json").read_text())
        assert s["stop_time"] == STOP
        assert r["final.platform.x"] == pytest.approx(s["final"]["platform.x"])
        assert r["mean.platform.roll"] == pytest.approx(s["mean_last_100s"]["platform.roll"])
        assert s["parameters"]["platform.net_buoyancy"] == r["platform.net_buoyancy"]
        for inst in ("platform", "cable", "rotor"):     # a bare name reaches all three FMUs
            assert s["parameters"][f"{inst}.current_speed"] == r["current_speed"]
        record = json.loads((case / "case.json").read_text())
        pids.setdefault(record["worker_pid"], []).append(record["fmu_extractions_in_process"])
    # two worker processes, each extracting the three FMUs once however many cases it ran
    assert len(pids) <= 2 and sum(len(v) for v in pids.values()) == 4
    assert all(v == 3 for counts in pids.values() for v in counts)
    by = {(r["platform.net_buoyancy"], r["current_speed"]): r for r in table}
    for n in (1000, 1400):   # a faster current pushes the platform further downstream
        assert by[(n, 0.514)]["final.platform.x"] > by[(n, 0.386)]["final.platform.x"] > 0
    for f in ("trajectories.png", "cable_shapes.png", "offset_roll_vs_platform.net_buoyancy.png",
              "offset_roll_vs_current_speed.png"):
        assert (out / f).stat().st_size > 10_000


@pytest.mark.slow
def test_rerun_skips_the_cases_already_done(sweep4):
    out, rows = sweep4
    before = {f: (out / f / "results.csv").stat().st_mtime_ns for f in (r["folder"] for r in rows)}
    again = run_sweep(parse_grid(GRID), out=out, stop_time=STOP, workers=0, progress=False)
    assert all(r["reused"] and r["status"] == "ok" for r in again)
    assert [r["final.platform.x"] for r in again] == [r["final.platform.x"] for r in rows]
    assert before == {f: (out / f / "results.csv").stat().st_mtime_ns for f in before}
    assert all(r["reused"] for r in read_table(out / "sweep.csv"))


@pytest.mark.slow
def test_a_failing_case_does_not_stop_the_others(tmp_path):
    # a modulus of 1 MPa is within the declared range, but the line over-stretches at 0.8 s
    grid = parse_grid(["cable.youngs_modulus=1e6,3.9e8,5e8"])
    rows = run_sweep(grid, out=tmp_path, stop_time=2.0, workers=2, progress=False, case_plots=False)
    status = {r["cable.youngs_modulus"]: r for r in rows}
    bad = status[1e6]
    assert bad["status"] == "error"
    assert "cable at t = 0.8 s" in bad["error"] and "strain" in bad["error"]
    assert math.isnan(bad["final.platform.x"])
    for good in (status[3.9e8], status[5e8]):
        assert good["status"] == "ok" and good["error"] == ""
        assert (tmp_path / good["folder"] / "summary.json").exists()
    table = read_table(tmp_path / "sweep.csv")
    assert [r["status"] for r in table] == ["error", "ok", "ok"]
    assert json.loads((tmp_path / bad["folder"] / "case.json").read_text())["status"] == "error"
    assert (tmp_path / "trajectories.png").exists() and (tmp_path / "cable_shapes.png").exists()
    # a re-run retries the failed case only
    again = run_sweep(grid, out=tmp_path, stop_time=2.0, workers=0, progress=False, case_plots=False)
    assert [(r["status"], r["reused"]) for r in again] == [("error", False), ("ok", True), ("ok", True)]
    # another grid and horizon into the same folder: refused, unless it is overwritten first
    with pytest.raises(SimulationError, match="another sweep .*--overwrite"):
        run_sweep(parse_grid(["cable.mass_per_length=1.2"]), out=tmp_path, stop_time=1.0, workers=0,
                  progress=False, case_plots=False, plots=False)
    other = run_sweep(parse_grid(["cable.mass_per_length=1.2"]), out=tmp_path, stop_time=1.0, workers=0,
                      progress=False, case_plots=False, plots=False, overwrite=True)
    assert not other[0]["reused"] and other[0]["status"] == "ok"


def test_cli_sweep(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["sweep", "--grid", "platform.net_buoyancy=1000,1200", "--stop-time", "1", "--workers", "0",
                 "--no-case-plots", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "net_buoyancy-1200" in text and "2 cases, 0 failed" in text
    assert len(read_table(out / "sweep.csv")) == 2
    assert main(["sweep", "--grid", "platform.nett_buoyancy=1,2", "--workers", "0", "--out", str(out)]) == 2
    assert "net_buoyancy" in capsys.readouterr().err
    assert main(["sweep", "--grid", "cable.youngs_modulus=1e6,3.9e8", "--stop-time", "1", "--workers", "0",
                 "--no-case-plots", "--out", str(out), "--overwrite"]) == 1
    assert "1 failed" in capsys.readouterr().out


@pytest.mark.parametrize("grid, words", [
    ("platform.net_buoyancy=1000,abc", ["net_buoyancy", "'abc'", "not a number"]),
    ("cable.mass_per_length=1.2,0", ["mass_per_length", "0.0", "allowed range (0, 10000] kg/m"]),
    ("cable.segments=10,2.5", ["segments", "'2.5'", "whole number"]),
    ("rotor.relative_inflow=no,maybe", ["relative_inflow", "'maybe'", "Boolean"]),
])
def test_sweep_checks_every_value_before_anything_runs(tmp_path, capsys, grid, words):
    out = tmp_path / "s"
    assert main(["sweep", "--grid", grid, "--stop-time", "1", "--workers", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(w in err for w in words), err
    assert not out.exists()


@pytest.mark.parametrize("args, words", [
    (["--set", "current_speed=0.3", "--grid", "platform.current_speed=0.4,0.5"],
     ["--set current_speed=0.3", "--grid platform.current_speed=0.4,0.5", "platform.current_speed"]),
    (["--set", "platform.net_buoyancy=1100", "--grid", "platform.net_buoyancy=1000,1200"],
     ["--set platform.net_buoyancy=1100", "--grid platform.net_buoyancy=1000,1200"]),
    (["--grid", "current_speed=0.4,0.5", "--grid", "cable.current_speed=0.3,0.6"],
     ["--grid current_speed=0.4,0.5", "--grid cable.current_speed=0.3,0.6", "cable.current_speed"]),
    (["--set", "current_speed=0.3", "--set", "rotor.current_speed=0.4", "--grid", "platform.net_buoyancy=1000,1200"],
     ["--set current_speed=0.3", "--set rotor.current_speed=0.4"]),
])
def test_a_parameter_set_by_two_settings_of_a_sweep_is_refused(tmp_path, capsys, args, words):
    """A --set of what a --grid sweeps (or two grids, or two --sets, reaching one parameter of
    one FMU): refused in one line naming both, before anything runs."""
    out = tmp_path / "s"
    assert main(["sweep", *args, "--stop-time", "1", "--workers", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("umpcosim: error: ") and all(w in err for w in words), err
    assert not out.exists()


@pytest.mark.parametrize("grid, same", [
    ("current_speed=0.5,0.50", ("0.5", "0.50")),
    ("platform.net_buoyancy=1000,1200,1e3", ("1000", "1e3")),
    ("cable.segments=10,20,+010", ("10", "+010")),   # xs:int allows a sign and leading zeros
    ("rotor.relative_inflow=yes,true", ("yes", "true")),
])
def test_a_grid_value_repeated_in_another_spelling_is_refused(tmp_path, capsys, grid, same):
    """Values are compared, not their spelling: 0.5 and 0.50 would run the same case twice."""
    out = tmp_path / "s"
    assert main(["sweep", "--grid", grid, "--stop-time", "1", "--workers", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "same value" in err and all(v in err for v in same), err
    assert not out.exists()


def test_plot_envelope_keeps_every_peak_in_order():
    """Long runs are drawn through their envelope: no more than about MAX_POINTS points, the
    extremes of every bucket kept, time still increasing; short runs untouched."""
    import numpy as np

    from umpcosim.plots import envelope
    t = np.arange(300_001) * 0.05
    y = np.sin(2 * np.pi * 0.262 * t) + 1e-3 * np.cos(7 * t)
    tt, yy = envelope(t, y, 4000)
    assert len(tt) <= 4000 + 151 and np.all(np.diff(tt) > 0)      # 2000 buckets of 151, a tail
    assert yy.max() == y.max() and yy.min() == y.min()
    i = np.searchsorted(t, tt)
    assert np.array_equal(y[i], yy)                      # every kept point is a point of the line
    ts, ys = t[:100], y[:100]
    assert envelope(ts, ys, 4000)[0] is ts


def test_cable_shape_is_drawn_to_scale(tmp_path, monkeypatch):
    """cable_shape.png: one metre is as long along X as along Y."""
    from umpcosim import plots
    figures = []
    monkeypatch.setattr(plots.plt, "close", figures.append)
    last = {f"cable.shape[{k}].{a}": v for k in range(plots.N_SHAPE)
            for a, v in zip("xyz", (0.2 * k, -13.5 - k, 0.0))}
    plots.plot_cable_shape([("a", last)], tmp_path / "shape.png")
    (ax,) = figures[0].axes
    assert ax.get_aspect() == 1.0


def test_sweep_axis_labels_carry_units_and_the_window():
    from umpcosim.sweeps.plots import _axis_label, _window_text
    assert _axis_label("platform.net_buoyancy") == "platform.net_buoyancy (N)"
    assert _axis_label("current_speed") == "current_speed (m/s)"
    assert _axis_label("cable.segments") == "cable.segments"           # a count has no unit
    assert _axis_label("cable2.nominal_diameter") == "cable2.nominal_diameter (m)"    # a layout's second line
    assert _axis_label("platform.inertia.xx") == "platform.inertia.xx (kg.m2)"
    assert _axis_label("inertia.xx") == "inertia.xx (kg.m2)" and _axis_label("platform.cg.x") == "platform.cg.x (m)"
    assert _axis_label("line1.no_such_thing") == "line1.no_such_thing"
    assert _window_text([{"stop_time": 30.0}]) == "whole run"
    assert _window_text([{"stop_time": None}]) == "last 100 s"          # the SSD's 600 s


# -- --rotor and --start -----------------------------------------------------------------------
SPEEDS = ["current_speed=0.386,0.514"]
BUOYANCIES = [1000, 1400]


def first_row(folder, name):
    """The value of column `name` in the first row (t0) of a case's results.csv."""
    import csv
    with open(folder / "results.csv", newline="") as fh:
        return float(next(csv.DictReader(fh))[name])


def static_tension(net_buoyancy):
    """The top tension of the quasi-static equilibrium of the base case at this net buoyancy."""
    from umpcosim import equilibrium, runner
    system, given, _grid = runner.plan(sets=[f"platform.net_buoyancy={net_buoyancy}"])
    return equilibrium.find(runner.parameter_values(system, given))[1].top_tension


@pytest.fixture(scope="module")
def turbine_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep_turbine")
    rows = run_sweep(parse_grid(SPEEDS), out=out, stop_time=3.0, workers=0, progress=False, case_plots=False,
                     plots=False, rotor="turbine")
    return out, rows


def test_a_turbine_sweep_runs_turbine_fmu(turbine_sweep):
    out, rows = turbine_sweep
    assert json.loads((out / "sweep.json").read_text())["settings"]["rotor"] == "turbine"
    table = read_table(out / "sweep.csv")
    assert [r["status"] for r in table] == ["ok", "ok"]
    for r in table:
        case = out / r["folder"]
        assert json.loads((case / "run.json").read_text())["settings"]["system_path"].endswith("variants/turbine")
        summary = json.loads((case / "summary.json").read_text())
        assert "rotor.rotor_diameter" in summary["parameters"]          # a Turbine.fmu parameter
        assert json.loads((case / "case.json").read_text())["settings"]["rotor"] == "turbine"
        # the turbine's generator columns, from summary.json's design block
        assert r["design.power_mean_W"] == pytest.approx(summary["design"]["power_mean_W"]) and r["design.power_mean_W"] > 0
        assert r["design.energy_J"] == pytest.approx(summary["design"]["energy_J"]) and r["design.energy_J"] > 0
    slow, fast = table
    assert fast["design.power_mean_W"] > slow["design.power_mean_W"]   # a faster current, more power


def test_a_sweep_never_reuses_a_case_of_another_rotor(turbine_sweep, tmp_path):
    import shutil
    out = tmp_path / "s"
    shutil.copytree(turbine_sweep[0], out)
    paper = dict(stop_time=3.0, workers=0, progress=False, case_plots=False, plots=False)
    with pytest.raises(SimulationError, match=r"another sweep \(other rotor\)"):
        run_sweep(parse_grid(SPEEDS), out=out, **paper)
    # without sweep.json (a folder of an earlier umpcosim), whether a case is reused is its case.json's
    (out / "sweep.json").unlink()
    rows = run_sweep(parse_grid(SPEEDS), out=out, **paper)
    assert [(r["status"], r["reused"]) for r in rows] == [("ok", False), ("ok", False)]
    for r in rows:
        assert math.isnan(r["design.power_mean_W"])                    # the paper's rotor has no generator
        assert json.loads((out / r["folder"] / "run.json").read_text())["settings"]["system_path"] is None
    # records written before --rotor/--start were sweep options were the paper's rotor and start
    for path in [out / "sweep.json"] + [out / r["folder"] / "case.json" for r in rows]:
        record = json.loads(path.read_text())
        del record["settings"]["rotor"], record["settings"]["start"]
        path.write_text(json.dumps(record))
    again = run_sweep(parse_grid(SPEEDS), out=out, **paper)
    assert all(r["reused"] for r in again)
    with pytest.raises(SimulationError, match=r"another sweep \(other rotor\)"):
        run_sweep(parse_grid(SPEEDS), out=out, **paper, rotor="turbine")


def test_a_sweep_from_equilibrium_starts_each_case_at_its_own(tmp_path):
    grid = parse_grid([f"platform.net_buoyancy={','.join(map(str, BUOYANCIES))},-100"])
    options = dict(stop_time=2.0, workers=0, progress=False, case_plots=False, plots=False)
    rows = run_sweep(grid, out=tmp_path / "eq", start="equilibrium", **options)
    by = {r["platform.net_buoyancy"]: r for r in rows}
    # a case without an equilibrium fails alone, with its one line
    assert by[-100]["status"] == "error" and "it sinks" in by[-100]["error"] and "\n" not in by[-100]["error"]
    paper = {r["platform.net_buoyancy"]: r for r in run_sweep(parse_grid([f"platform.net_buoyancy="
                                                                           f"{','.join(map(str, BUOYANCIES))}"]),
                                                              out=tmp_path / "paper", **options)}
    tensions = []
    for n in BUOYANCIES:
        static = static_tension(n)
        tensions.append(static)
        eq, pp = by[n], paper[n]
        assert eq["status"] == pp["status"] == "ok"
        case = tmp_path / "eq" / eq["folder"]
        assert first_row(case, "cable.top_tension") == pytest.approx(static, rel=1e-6)
        assert eq["design_whole_run.top_tension_max_N"] < 1.02 * static and eq["design_whole_run.snap_events"] == 0
        # from the paper's start the line is straight and slack at t0, then snaps taut (in the
        # whole run; the steady window, the second half, leaves the start-up out)
        assert first_row(tmp_path / "paper" / pp["folder"], "cable.top_tension") < 0.01 * static
        assert pp["design_whole_run.snap_events"] >= 1 and pp["design.snap_events"] == 0
        assert eq["design_whole_run.top_tension_min_N"] > 0.98 * static
        settings = json.loads((case / "run.json").read_text())["settings"]
        assert settings["start"] == "equilibrium" and "cable.static_start=true" in settings["sets"]
    assert tensions[1] > tensions[0] + 300          # each case's own parameters, not the base case's
    with pytest.raises(SimulationError, match=r"another sweep \(other start\)"):
        run_sweep(grid, out=tmp_path / "eq", **options)


def test_a_sweep_refuses_what_run_refuses_for_the_turbine_from_equilibrium(tmp_path, capsys):
    both = ["--rotor", "turbine", "--start", "equilibrium"]
    assert main(["run", *both, "--out", str(tmp_path / "r")]) == 2
    run_err = capsys.readouterr().err
    assert main(["sweep", "--grid", "current_speed=0.3,0.5", *both, "--workers", "0", "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert err == run_err and "needs the paper's rotor" in err and err.count("\n") == 1
    assert main(["sweep", "--grid", "platform.initial.x=1,2", "--start", "equilibrium", "--workers", "0",
                 "--out", str(tmp_path / "s")]) == 2
    assert "--grid platform.initial.x: --start equilibrium sets the platform's initial pose" in capsys.readouterr().err
    # a turbine parameter is a name of the turbine's system only
    assert main(["sweep", "--grid", "rotor.rotor_diameter=1,2", "--workers", "0", "--out", str(tmp_path / "s")]) == 2
    assert "no parameter 'rotor_diameter'" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


@pytest.mark.slow
def test_rotor_and_start_on_dask_workers(turbine_sweep, tmp_path, capsys):
    out = tmp_path / "t"
    assert main(["sweep", "--grid", SPEEDS[0], "--rotor", "turbine", "--stop-time", "3", "--workers", "2",
                 "--no-case-plots", "--out", str(out)]) == 0
    assert "power" in capsys.readouterr().out
    serial = turbine_sweep[1]
    for r, s in zip(read_table(out / "sweep.csv"), serial):      # the same cases as in this process
        assert r["final.platform.x"] == s["final.platform.x"] and r["design.energy_J"] == s["design.energy_J"]
    eq = tmp_path / "eq"
    assert main(["sweep", "--grid", "platform.net_buoyancy=1000,-100", "--start", "equilibrium", "--stop-time", "2",
                 "--workers", "2", "--no-case-plots", "--out", str(eq)]) == 1
    assert "it sinks" in capsys.readouterr().out
    ok, bad = read_table(eq / "sweep.csv")
    assert ok["status"] == "ok" and bad["status"] == "error"
    assert first_row(eq / ok["folder"], "cable.top_tension") == pytest.approx(static_tension(1000), rel=1e-6)


def _many_runs(n):
    import numpy as np

    from umpcosim.plots import N_SHAPE, PANELS
    t = np.linspace(0.0, 10.0, 21)
    columns = [name for name, _, _ in PANELS]
    runs, shapes = [], []
    for k in range(n):
        data = np.column_stack([np.sin(t + 0.01 * k + j) for j in range(len(columns))])
        runs.append((f"current_speed={0.2 + 0.001 * k:g}", t, data, columns))
        shapes.append((runs[-1][0], {f"cable.shape[{i}].{a}": v for i in range(N_SHAPE)
                                     for a, v in zip("xyz", (0.2 * i + 0.001 * k, -13.5 - i, 0.0))}))
    return runs, shapes


def _legend_entries(fig):
    return sum(len(ax.get_legend().get_texts()) for ax in fig.axes if ax.get_legend() is not None)


def test_many_overlaid_cases_get_a_colour_bar_not_a_legend_of_each(tmp_path, monkeypatch, capfd):
    """A 300-case sweep's overlays: no legend of 300 entries but a colour bar of the swept value,
    and nothing from matplotlib on stderr; a few cases keep their legend."""
    import warnings

    from umpcosim import plots
    figures = []
    real_close = plots.plt.close
    monkeypatch.setattr(plots.plt, "close", lambda fig: (figures.append(fig), real_close(fig)))
    runs, shapes = _many_runs(300)
    speeds = [0.2 + 0.001 * k for k in range(300)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plots.plot_trajectory(runs, tmp_path / "t.png")
        plots.plot_cable_shape(shapes, tmp_path / "s.png")
        plots.plot_trajectory(runs[:3], tmp_path / "t3.png")
    for fig in figures[:2]:
        assert _legend_entries(fig) <= 10, _legend_entries(fig)
    assert _legend_entries(figures[2]) == 3
    figures.clear()
    plots.plot_trajectory(runs, tmp_path / "t.png", ("current_speed (m/s)", speeds))
    plots.plot_cable_shape(shapes, tmp_path / "s.png", ("current_speed (m/s)", speeds))
    for fig in figures:
        assert _legend_entries(fig) == 0
        bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
        assert len(bars) == 1 and bars[0].get_ylabel() == "current_speed (m/s)"
        assert bars[0].get_ylim() == pytest.approx((0.2, 0.499))
    assert capfd.readouterr().err == ""
    assert (tmp_path / "t.png").stat().st_size > 10_000 and (tmp_path / "s.png").stat().st_size > 10_000


def test_parameter_plots_label_at_most_a_few_lines(tmp_path, monkeypatch):
    """offset_roll_vs_<x>.png with 40 combinations of the other parameter: at most MAX_LEGEND
    labelled lines per panel, the legend saying how many there are."""
    import math

    from umpcosim import plots
    from umpcosim.sweep import plot_parameters
    figures = []
    real_close = plots.plt.close
    monkeypatch.setattr(plots.plt, "close", lambda fig: (figures.append(fig), real_close(fig)))
    grid = [("platform.net_buoyancy", ["1000", "1200"]), ("current_speed", [f"{0.2 + 0.01 * k:g}" for k in range(40)])]
    specs, rows = [], []
    for n in grid[0][1]:
        for u in grid[1][1]:
            specs.append({"values": {"platform.net_buoyancy": n, "current_speed": u}, "stop_time": 50.0})
            rows.append({"status": "ok", "platform.net_buoyancy": float(n), "current_speed": float(u),
                         "final.platform.x": float(u) * 9, "mean.platform.roll": math.radians(float(u))})
    plot_parameters(rows, grid, specs, tmp_path)
    by_n = figures[0]                    # against net buoyancy: one line per current speed
    for ax in by_n.axes:
        legend = ax.get_legend()
        assert len(legend.get_texts()) == plots.MAX_LEGEND and legend.get_title().get_text() == \
            f"{plots.MAX_LEGEND} of 40 shown"
    assert (tmp_path / "offset_roll_vs_platform.net_buoyancy.png").is_file()


def test_a_drawing_warning_is_one_line_on_stderr(tmp_path, capfd):
    import warnings

    from umpcosim.plots import one_line_warnings
    with one_line_warnings(tmp_path / "x.png"):
        warnings.warn("first line\nsecond line", UserWarning)
        warnings.warn("first line\nsecond line", UserWarning)
    err = capfd.readouterr().err
    assert err == f"umpcosim: warning: drawing {tmp_path / 'x.png'}: first line second line\n"
    with one_line_warnings(tmp_path / ".trajectories.123-4.tmp.png"):     # a sweep's temporary name
        warnings.warn("late", UserWarning)
    assert capfd.readouterr().err == f"umpcosim: warning: drawing {tmp_path / 'trajectories.png'}: late\n"


def test_a_sweep_over_a_case_file_given_by_path(tmp_path, monkeypatch, capsys):
    """--case PATH.ssv as the base case: every case reads it (recorded by its absolute path, for
    workers in other folders), and a re-run from another folder with another spelling of the
    same path resumes the same sweep."""
    from pathlib import Path

    from umpcosim.runner import SSP_DIR
    studies = tmp_path / "studies"
    studies.mkdir()
    case = studies / "stiff.ssv"
    case.write_text((Path(SSP_DIR) / "cases" / "paper_n1200_u0514.ssv").read_text())
    monkeypatch.chdir(studies)
    out = tmp_path / "s"
    args = ["--grid", "current_speed=0.386,0.514", "--stop-time", "0.1", "--workers", "0", "--no-case-plots",
            "--out", str(out)]
    assert main(["sweep", "--case", "stiff.ssv", *args]) == 0, capsys.readouterr().err
    assert json.loads((out / "sweep.json").read_text())["settings"]["case"] == str(case.resolve())
    for row in read_table(out / "sweep.csv"):
        summary = json.loads((out / row["folder"] / "summary.json").read_text())
        assert summary["parameters"]["platform.net_buoyancy"] == 1200.0
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "--case", "studies/stiff.ssv", *args]) == 0
    assert all(r["reused"] for r in read_table(out / "sweep.csv"))
    assert sorted(p.name for p in studies.iterdir()) == ["stiff.ssv"]


def test_a_mooring_sweep_runs_its_lines_and_is_not_another_moorings(tmp_path):
    """--mooring bridle: every case through ssp/variants/bridle/, its table's design columns the
    most loaded line's, its case.json and sweep.json naming the mooring; the same grid with the
    single line into that folder is another sweep."""
    out = tmp_path / "b"
    opts = dict(stop_time=2.0, workers=0, progress=False, case_plots=False, plots=False)
    rows = run_sweep(parse_grid(SPEEDS), out=out, mooring="bridle", **opts)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert json.loads((out / "sweep.json").read_text())["settings"]["mooring"] == "bridle"
    for r in rows:
        case = out / r["folder"]
        assert json.loads((case / "run.json").read_text())["settings"]["system_path"].endswith("variants/bridle")
        assert json.loads((case / "case.json").read_text())["settings"]["mooring"] == "bridle"
        summary = json.loads((case / "summary.json").read_text())
        assert set(summary["design_lines"]) == {"cable", "cable2"}
        assert r["design.top_tension_max_N"] == pytest.approx(summary["design"]["top_tension_max_N"])
    with pytest.raises(SimulationError, match=r"another sweep \(other mooring\)"):
        run_sweep(parse_grid(SPEEDS), out=out, **opts)
