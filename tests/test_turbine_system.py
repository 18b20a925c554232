"""The turbine variant of the system end to end (`--rotor turbine`: ssp/variants/turbine/, Turbine.fmu
in the rotor's place): the command line, the design summary, the reference, and what it refuses."""
import json
import math

import numpy as np
import pytest

from umpcosim import ssp
from umpcosim.cli import main
from umpcosim.packed import interface
from umpcosim.runner import SSP_DIR, system_folder

P = interface.parameters(interface.TURBINE)
AREA = math.pi * (0.5 * P["rotor_diameter"]) ** 2
CP = 0.4551                                   # the default table's C_P at its design tip-speed ratio 5.8
# the paper's fairlead at the hull's axis (docs/physics.md section 12.2): the platform does not turn
# round (docs/physics.md section 15.7), so the turbine keeps facing the current
ON_AXIS = ["--set", "platform.fairlead_location.x=0"]


def columns(out):
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    data = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    return {n: data[:, i] for i, n in enumerate(header)}


@pytest.fixture(scope="module")
def default_case(tmp_path_factory):
    out = tmp_path_factory.mktemp("turbine") / "run"
    assert main(["run", "--rotor", "turbine", "--stop-time", "30", "--out", str(out), "--no-plots"]) == 0
    return out


@pytest.fixture(scope="module")
def on_axis(tmp_path_factory):
    out = tmp_path_factory.mktemp("turbine") / "on_axis"
    assert main(["run", "--rotor", "turbine", "--stop-time", "40", "--out", str(out), "--no-plots", *ON_AXIS]) == 0
    return out


def test_the_variant_is_the_system_with_another_rotor():
    main_ssd, variant = ssp.read_ssd(SSP_DIR), ssp.read_ssd(system_folder("turbine"))
    assert [c.source for c in variant.components.values()] == \
        ["resources/Cable.fmu", "resources/Turbine.fmu", "resources/Platform.fmu"]
    assert [(c.start, c.end) for c in variant.connections] == [(c.start, c.end) for c in main_ssd.connections]
    for name in ("cable", "platform"):
        assert variant.components[name].parameters == main_ssd.components[name].parameters
    assert variant.components["rotor"].parameters == P


def test_a_run_through_the_command_line(default_case, capsys):
    out = default_case
    c = columns(out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["parameters"]["rotor.rotor_diameter"] == P["rotor_diameter"]
    # the design block of the whole run: the electrical power's mean and energy, the trapezoid of the recorded rows
    d = summary["design_whole_run"]
    energy = np.trapezoid(c["rotor.electrical_power"], c["time"])
    assert d["energy_J"] == pytest.approx(energy, rel=1e-9) and d["power_mean_W"] == pytest.approx(energy / 30.0)
    assert d["energy_J"] == pytest.approx(c["rotor.energy"][-1], rel=0.01)     # the FMU's own integral
    # plausible: from rest, never more than rated, the rotor spun up within seconds
    pe = c["rotor.electrical_power"]
    assert pe[0] == 0.0 and np.all(pe >= 0.0) and np.all(pe <= P["rated_power"])
    assert c["rotor.tip_speed_ratio"][(c["time"] > 2.0) & (c["time"] < 8.0)].min() > 5.0
    assert 2.0 < d["power_mean_W"] < 48.0


def test_the_generator_holds_the_design_tip_speed_ratio_in_the_coupled_run(on_axis):
    """With the platform facing the current the rotor follows its inflow (the current less the
    hub's motion along the shaft) at about lambda* = 5.8: its time constant, 0.1 s, is short
    against the platform's periods (5 s and more); over the last 20 s the mean electrical power
    is that of lambda* at the inflow of each row, within 2 % (the lag averages out)."""
    c = columns(on_axis)
    late = c["time"] >= 20.0
    assert np.all(np.abs(c["rotor.tip_speed_ratio"][late] / 5.8 - 1.0) < 0.1)
    ideal = P["generator_efficiency"] * 0.5 * P["water_density"] * AREA * CP * c["rotor.inflow_speed"][late] ** 3
    assert c["rotor.electrical_power"][late].mean() == pytest.approx(ideal.mean(), rel=0.02)
    assert 30.0 < c["rotor.electrical_power"][late].mean() < 50.0


def test_the_reference_agrees(on_axis, tmp_path):
    """`umpcosim reference --rotor turbine` (rotor speed and energy in the ODE's state, the shaft
    axis and the hub velocity of each instant) and the co-simulation over 30 s: X within 1 mm,
    pitch within 2e-4 rad, the energy within 5e-4, the rotor speed within 1e-2 rad/s (measured
    0.15 mm, 6.5e-5 rad, 9e-5 and 2.8e-3 in the spin-up; with the turbine's inflow held over each
    step at that of its start they were 4.1 mm, 2.8e-4 rad, 1.6e-3 and 1.8e-2). The error does not
    grow: the rotor speed's over the last 10 s is below its spin-up's, the platform's over the last
    10 s within twice that of the 10 s before (measured 1.35 for X, 1.6 for pitch; over 90 s they
    level off at 1.7e-4 m and 7.5e-5 rad)."""
    out = tmp_path / "ref"
    assert main(["reference", "--rotor", "turbine", "--stop-time", "30", "--out", str(out), "--no-plots",
                 *ON_AXIS]) == 0
    ref, cosim = columns(out), columns(on_axis)
    n = len(ref["time"])
    t = ref["time"]
    np.testing.assert_allclose(t, cosim["time"][:n], atol=1e-12)
    error = {k: np.abs(ref[k] - cosim[k][:n]) for k in ("platform.x", "platform.pitch", "rotor.rotor_speed")}
    assert error["platform.x"].max() < 1e-3
    assert error["platform.pitch"].max() < 2e-4
    assert error["rotor.rotor_speed"].max() < 1e-2
    assert ref["rotor.energy"][-1] == pytest.approx(cosim["rotor.energy"][n - 1], rel=5e-4)
    assert ref["rotor.energy"][-1] > 500.0
    first, middle, last = (t <= 10.0), (t >= 10.0) & (t <= 20.0), (t >= 20.0)
    assert error["rotor.rotor_speed"][last].max() < error["rotor.rotor_speed"][first].max()
    for key in ("platform.x", "platform.pitch"):
        assert error[key][last].max() < 2.0 * error[key][middle].max(), key
    summary = json.loads((out / "summary.json").read_text())
    assert summary["design_whole_run"]["energy_J"] == pytest.approx(ref["rotor.energy"][-1], rel=0.01)


def test_a_case_for_the_papers_rotor_is_refused_by_name(tmp_path, capsys):
    code = main(["run", "--rotor", "turbine", "--case", "calibrated_n1000_u0514", "--stop-time", "1",
                 "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and "rotor has no parameter 'mean_thrust'" in err and "rotor_diameter" in err
    assert not (tmp_path / "x").exists() or not any((tmp_path / "x").iterdir())


def test_the_papers_coupled_system_keeps_its_state_layout():
    """CoupledSystem.rhs(t, y) and initial_state() for the paper's rotor: the state ends with the
    rotor travel, one number (a linearisation is built on it); the turbine's with speed and energy."""
    from umpcosim.reference import CoupledSystem
    system = ssp.read_ssd(SSP_DIR)
    params = {n: dict(c.parameters) for n, c in system.components.items()}
    paper = CoupledSystem(params)
    y = paper.initial_state()
    assert y.shape == (12 + 6 * 19 + 1,) and y[-1] == 0.0
    dy = paper.rhs(0.0, y)
    assert dy.shape == y.shape and np.all(np.isfinite(dy)) and dy[-1] == pytest.approx(0.514)
    turbine = CoupledSystem({**params, "rotor": P}, rotor="Turbine")
    y = turbine.initial_state()
    assert y.shape == (12 + 6 * 19 + 2,) and list(y[-2:]) == [0.0, 0.0]
    dy = turbine.rhs(0.0, y)
    assert dy[-2] > 0.0 and dy[-1] == 0.0               # it starts to spin; no power at rest
