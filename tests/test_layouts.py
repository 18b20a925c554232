"""The mooring layouts end to end: the lines read from the SSD, the heading a bridle holds, the
design block per line, the columns, the options (docs/mooring.md).

The geometry's expectations are hand values: a line's unstretched length is the distance from
its fairlead at the initial pose to its anchor, and the yaw stiffness of two lines apart at both
ends, attached at +-a on the body's x axis with anchors at +-b further out, is about 2 T a b / L
(the moment of each line's pull when the body yaws by psi: -T a sin(psi) b / L).
"""
import json
import math

import numpy as np
import pytest

from umpcosim import design, equilibrium, modes, moorings, ssp
from umpcosim.cli import main
from umpcosim.parameters import parameter_values
from umpcosim.packed import interface
from umpcosim.runner import default_out, plan, system_folder
from umpcosim.ump import mooring_lines, summary_columns, unrecorded, wiring

CALM = ["--set", "rotor.thrust_ripple=0", "--set", "rotor.torque_ripple=0"]


def _lines_of(mooring):
    system, params, _ = plan(system_path=system_folder(mooring=mooring))
    return system, parameter_values(system, params), mooring_lines(system)


def _columns(path):
    """results.csv as {column: (n,) array}."""
    header = path.read_text().split("\n", 1)[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return {name: data[:, j] for j, name in enumerate(header)}


def test_the_layouts_lines_are_read_from_their_ssd():
    assert mooring_lines(ssp.read_ssd(system_folder())) == (("cable", 1),)
    assert mooring_lines(ssp.read_ssd(system_folder(mooring="bridle"))) == (("cable", 1), ("cable2", 2))
    assert mooring_lines(ssp.read_ssd(system_folder("turbine", "spread"))) == tuple(
        (f"cable{k}" if k > 1 else "cable", k) for k in range(1, 5))
    system = ssp.read_ssd(system_folder(mooring="spread"))
    links = dict((dst, src) for src, dst in wiring(system).parameter_links)
    assert links[("platform", "top_node_mass3")] == ("cable3", "top_node_mass")
    # the unused groups' outputs are not recorded; a used group's are
    assert "platform.fairlead2.x" in unrecorded() and "platform.fairlead.x" not in unrecorded()
    assert not unrecorded(mooring_lines(system))
    assert summary_columns(mooring_lines(system))[-1] == "cable4.top_tension"


@pytest.mark.parametrize("mooring", ["bridle", "spread"])
def test_each_line_starts_straight_and_unstretched_from_its_fairlead(mooring):
    _system, params, lines = _lines_of(mooring)
    cb = np.array([0.0, -13.5, 0.0])                     # the default initial pose, zero attitude
    for inst, group in lines:
        at = np.array([params["platform"][f"{interface.attachment_name('fairlead_location', group)}.{a}"]
                       for a in "xyz"])
        anchor = np.array([params[inst][f"anchor.{a}"] for a in "xyz"])
        assert params[inst]["length"] == pytest.approx(float(np.linalg.norm(cb + at - anchor)), rel=1e-15)
        assert anchor[1] == -params[inst]["seabed_depth"]
        assert math.hypot(at[0], at[2]) == pytest.approx(moorings.HULL_RADIUS)   # on the hull's side
    assert {params[i].get("line_type", "paper") for i, _ in lines} == ({"nylon"} if mooring == "spread" else {"paper"})


def test_the_single_line_leaves_the_heading_neutral_the_bridle_and_spread_hold_it():
    single = modes.analyse(_lines_of("single")[1])
    assert any(m["neutral"] for m in single["platform_modes"])
    for mooring in ("bridle", "spread"):
        _system, params, lines = _lines_of(mooring)
        r = modes.analyse(params, lines)
        assert r["stable"] and not any(m["neutral"] for m in r["platform_modes"] + r["cable_modes"])
        spin = [m for m in r["platform_modes"] if m["dof"] == "spin" and m["period_s"] is not None]
        assert spin and all(2.0 < m["period_s"] < 10.0 and m["damping_ratio"] > 0 for m in spin), spin
        k_yaw = r["equilibrium"]["stiffness"]["yaw_N_m_rad"]
        assert k_yaw > 50.0, k_yaw


def test_the_bridles_yaw_stiffness_is_that_of_two_lines_apart_at_both_ends():
    """2 T a b / L summed over the lines (a = 0.25 m, b = 10.25 m at the anchors, L the length),
    against the equilibrium's -dM_yaw/dyaw, which also holds the hull's and the rotor's share:
    within 25 % (the lines lean and sag, the platform has drifted)."""
    _system, params, lines = _lines_of("bridle")
    system, eq = equilibrium.find(params, lines=lines)
    hand = sum(2.0 * eq.top_tensions[inst] * 0.25 * 10.25 / 2.0 / system.p[inst]["length"] for inst in system.cables)
    assert eq.stiffness[4, 4] == pytest.approx(hand, rel=0.25)
    # one anchor below the hull gives none: a pull toward the axis has no moment about it
    sets = {inst: {"anchor.x": 0.0, "length": math.dist((x, -13.5, 0.0), (0.0, -33.5, 0.0))}
            for inst, x in (("cable", -0.25), ("cable2", 0.25))}
    for inst, values in sets.items():
        params[inst].update(values)
    _s, below = equilibrium.find(params, lines=lines)
    assert below.stiffness[4, 4] < 0.1 * eq.stiffness[4, 4]


def test_from_the_papers_start_the_bridle_settles_to_its_equilibrium(tmp_path):
    """Without the ripple, the last 100 s of a 600 s run from the paper's start average to the
    equilibrium that `modes` reports: yaw within 0.01 deg, X, Y, Z within 1 mm (the roll mode,
    damped 0.14 %, still swings, and the yaw with it)."""
    assert main(["run", "--mooring", "bridle", *CALM, "--out", str(tmp_path / "r"), "--no-plots"]) == 0
    assert main(["modes", "--mooring", "bridle", *CALM, "--out", str(tmp_path / "m")]) == 0
    mean = json.loads((tmp_path / "r" / "summary.json").read_text())["mean_last_100s"]
    pose = json.loads((tmp_path / "m" / "modes.json").read_text())["equilibrium"]["pose"]
    assert abs(mean["platform.yaw"] - pose["yaw"]) < math.radians(0.01)
    for k in "xyz":
        assert abs(mean[f"platform.{k}"] - pose[k]) < 1e-3, k
    assert abs(pose["yaw"]) > math.radians(0.1)          # a heading of its own, not the start's 0


def test_a_layout_runs_records_its_lines_and_designs_each(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["run", "--mooring", "spread", "--stop-time", "40", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    data = _columns(out / "results.csv")
    lines = ["cable", "cable2", "cable3", "cable4"]
    assert all(f"{inst}.top_tension" in data and f"{inst}.shape[20].x" in data for inst in lines)
    assert all(f"platform.{interface.attachment_name('fairlead', k)}.x" in data for k in range(1, 5))
    t = data["time"]
    assert set(s["design_lines"]) == set(lines) == set(s["lines"])
    for inst in lines:
        block = s["design_lines"][inst]["design"]
        lo, hi = block["window_s"]
        column = data[f"{inst}.top_tension"]
        inside = (t >= lo - 1e-9) & (t <= hi + 1e-9)
        assert block["line"] == inst and block["top_tension_max_N"] == pytest.approx(column[inside].max(), rel=1e-11)
        assert s["design_lines"][inst]["design_whole_run"]["top_tension_max_N"] == pytest.approx(column.max(), rel=1e-11)
        assert s["design_lines"][inst]["design_whole_run"]["line"] == inst
        assert s["lines"][inst]["line_type"] == "nylon"
    worst = design.most_loaded({i: b["design"] for i, b in s["design_lines"].items()})
    assert s["design"] == s["design_lines"][worst]["design"] and s["design"]["line"] == worst
    assert f"the most loaded line, {worst} (of 4;" in printed
    for inst in lines:
        assert f"{inst} {s['mean_last_100s'][f'{inst}.top_tension']:.1f} N" in printed


def test_the_line_monitors_state_restores_to_the_same_totals():
    rng = np.random.default_rng(3)
    columns = ["platform.x", "platform.roll", "cable.top_tension", "cable2.top_tension"]
    rows = rng.normal(100.0, 10.0, size=(400, 4))
    t = np.arange(400) * 0.5
    whole = design.LinesAccumulator(columns, lines=("cable", "cable2"), window_start=50.0, ripple_hz=0.2)
    first = design.LinesAccumulator(columns, lines=("cable", "cable2"), window_start=50.0, ripple_hz=0.2)
    for k in range(400):
        whole.add(t[k], rows[k])
        if k < 250:
            first.add(t[k], rows[k])
    second = design.LinesAccumulator(columns, lines=("cable", "cable2"), window_start=50.0, ripple_hz=0.2)
    second.restore(first.state())
    for k in range(250, 400):
        second.add(t[k], rows[k])
    a, b = whole.totals()["lines"], second.totals()["lines"]
    for inst in ("cable", "cable2"):
        assert design.design_summary(a[inst], 1e4, line=inst) == design.design_summary(b[inst], 1e4, line=inst)
    with pytest.raises(ValueError, match="lines"):
        design.LinesAccumulator(columns, lines=("cable",), window_start=50.0).restore(first.state())


def test_the_mooring_option_and_its_refusals(tmp_path, capsys):
    assert default_out("c", mooring="bridle") == default_out("c").with_name("c-bridle")
    assert default_out("c", "turbine", "equilibrium", "_reference", "spread").name == \
        "c-spread-turbine-equilibrium_reference"
    assert main(["run", "--mooring", str(tmp_path / "nowhere"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--mooring" in err[0] and "single, bridle, spread" in err[0], err
    (tmp_path / "lay").mkdir()
    (tmp_path / "lay" / "SystemStructure.ssd").write_text("<x/>")
    assert main(["run", "--mooring", str(tmp_path / "lay"), "--rotor", "turbine", "--out", str(tmp_path / "o")]) == 2
    assert "has its own rotor" in capsys.readouterr().err
    # one seabed: a line's seabed_depth reaches the platform and the other lines; two values are refused
    system, params, _ = plan(sets=["cable2.seabed_depth=40"], system_path=system_folder(mooring="bridle"))
    assert params["platform"]["seabed_depth"] == params["cable"]["seabed_depth"] == 40.0
    assert main(["modes", "--mooring", "bridle", "--set", "cable.seabed_depth=40", "--set",
                 "cable2.seabed_depth=41", "--out", str(tmp_path / "m")]) == 2
    assert "one seabed" in capsys.readouterr().err


def test_a_layout_starts_quietly_from_its_equilibrium(tmp_path):
    out = tmp_path / "q"
    assert main(["run", "--mooring", "bridle", "--start", "equilibrium", "--stop-time", "10", "--no-plots",
                 "--out", str(out)]) == 0
    data = _columns(out / "results.csv")
    for name, limit in (("platform.x", 1e-3), ("platform.z", 1e-3), ("platform.roll", math.radians(0.01)),
                        ("platform.yaw", math.radians(0.01))):
        assert np.abs(data[name] - data[name][0]).max() < limit, name
    run = json.loads((out / "run.json").read_text())
    assert "cable2.static_start=true" in run["settings"]["sets"]
