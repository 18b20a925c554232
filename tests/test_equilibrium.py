"""The cable's static shape, the system's equilibrium and its modes (kernels only, no FMU)."""
import numpy as np
import pytest

from umpcosim import equilibrium, modes
from umpcosim.errors import SimulationError
from umpcosim.packed import interface
from umpcosim.packed.physics.cable import CableModel
from umpcosim.packed.physics.statics import StaticsError, node_residual, static_shape


def cable(**changes):
    return CableModel.from_parameters({**interface.parameters(interface.CABLE), **changes})


@pytest.mark.parametrize("top", [(4.93, -13.11, 0.0),     # taut: the baseline's equilibrium fairlead
                                 (0.25, -13.5, 0.0),      # the paper's start: straight down, just slack
                                 (10.25, -30.0, 3.0),     # very slack, partly on the seabed
                                 (0.25, -33.0, 0.3)])     # fairlead at the anchor: the line lies on the seabed
def test_static_shape_is_at_rest(top):
    m = cable()
    top = np.array(top)
    r, left = static_shape(m, top)
    assert left <= 1e-8 * m.ea
    assert np.abs(node_residual(m, top, r)).max() == pytest.approx(left)
    assert np.all(r[:, 1] > -m.seabed_depth - 0.01)          # resting on the seabed, not through it
    # the dynamic line started there stays there: no transient at all
    r1, v1, mean, _dt, _end, *_ = m.advance(top, np.zeros(3), r, np.zeros_like(r), 5.0)
    assert np.abs(r1 - r).max() < 1e-6
    assert np.abs(v1).max() < 1e-6
    force0 = m.fairlead_force(top, np.zeros(3), r, np.zeros_like(r))[0]
    assert np.abs(mean - force0).max() < 1e-4 * max(1.0, np.linalg.norm(force0))


def test_static_shape_current_pushes_the_slack_line_downstream():
    top = np.array([0.25, -13.5, 0.0])
    still = static_shape(cable(current_speed=0.0), top)[0]
    flowing = static_shape(cable(), top)[0]
    assert np.allclose(still[:, 0], 0.25, atol=1e-6)          # hangs straight down in still water
    assert flowing[:, 0].max() > 0.25 + 0.1                   # bowed downstream by the drag


def test_static_shape_refuses_what_it_cannot_solve():
    m = cable()
    with pytest.raises(StaticsError):
        static_shape(m, np.array([4.93, -13.11, 0.0]), tolerance=0.0)   # nothing is exactly zero


def paper_params(**platform):
    return {"platform": dict(platform)} if platform else {}


def test_equilibrium_is_at_rest_and_independent_of_the_guess_but_for_a_neutral_heading():
    system, eq = equilibrium.find(paper_params())
    assert eq.platform_residual < 1e-6 and eq.cable_residual < 1e-6
    d = system.rhs(0.0, eq.state)
    assert np.abs(d[:-1]).max() < 1e-9                         # every acceleration and velocity zero
    # started from another position, the same equilibrium
    _s2, eq2 = equilibrium.find(paper_params(**{"initial.x": -3.0, "initial.y": -15.0}))
    assert np.abs(eq2.pose - eq.pose).max() < 1e-7
    # the heading is neutral (line on the axis, thrust along the shaft): it is held where it starts,
    # and the sway follows the thrust's turn
    _s3, eq3 = equilibrium.find(paper_params(**{"initial.yaw": 0.3}))
    assert eq.pose[4] == 0.0 and eq3.pose[4] == 0.3 and eq3.platform_residual < 1e-6
    assert eq3.pose[2] < -0.5                                  # the thrust along the turned shaft pushes -Z
    # the line's pull balances the buoyancy and the thrust: its vertical part is near the net buoyancy
    line = eq.shapes["cable"]
    force = system.cables["cable"].fairlead_force(eq.fairleads["cable"], np.zeros(3), line, np.zeros_like(line))[0]
    assert -force[1] == pytest.approx(1000.0, rel=0.02)
    assert -force[0] == pytest.approx(181.0, rel=0.06)       # the thrust (plus the small hull drag)


def test_equilibrium_sets_round_trip():
    _s, eq = equilibrium.find({})
    sets = eq.initial_sets()
    assert [s.split("=")[0] for s in sets] == [f"platform.initial.{k}" for k in equilibrium.POSE]
    assert np.array_equal([float(s.split("=")[1]) for s in sets], eq.pose)


@pytest.mark.parametrize("params, words", [
    ({"platform": {"net_buoyancy": -100.0}}, "sinks"),
    ({"platform": {"net_buoyancy": 0.0}}, "sinks"),
    ({"cable": {"length": 40.0}}, "above the sea surface"),          # the line lets it float up
    ({"rotor": {"force_table": "loads.csv"}}, "force_table"),
])
def test_no_equilibrium_is_one_line(params, words):
    with pytest.raises(SimulationError) as e:
        equilibrium.find(params)
    assert words in str(e.value) and "\n" not in str(e.value)


def test_ripple_is_left_out():
    p = equilibrium.mean_load_parameters({"rotor": {"thrust_ripple": 0.5}})
    assert p["rotor"]["thrust_ripple"] == 0.0 and p["rotor"]["torque_ripple"] == 0.0


def test_modes_of_the_baseline():
    r = modes.analyse({})
    every = r["platform_modes"]
    platform = [m for m in every if m["period_s"] is not None]
    heading = [m for m in every if m["period_s"] is None]
    # one oscillating mode per DOF but the spin; the heading is neutral (nothing restores it, the
    # line being on the axis and the thrust along the shaft) and its rate decays on the spin
    # damping alone, with the time constant (Iyy + l55) / spin_damping = 39 / 5 s
    assert sorted(m["dof"] for m in platform) == sorted(set(modes.DOFS) - {"spin"})
    assert [m["dof"] for m in heading] == ["spin", "spin"]
    assert heading[0]["neutral"] and heading[0]["eigenvalue"][0] == pytest.approx(0.0, abs=1e-9)
    assert heading[1]["time_constant_s"] == pytest.approx(39.0 / 5.0, rel=0.01)
    assert r["stable"] and all(m["damping_ratio"] > 0 for m in platform + r["cable_modes"])
    for m in platform:
        lam = complex(*m["eigenvalue"])
        assert m["period_s"] == pytest.approx(2 * np.pi / lam.imag)
        assert m["damping_ratio"] == pytest.approx(-lam.real / abs(lam))
        assert m["platform_share"] > 0.5
    # the cable's own modes are faster than any platform mode
    assert min(m["period_s"] for m in platform) > max(m["period_s"] for m in r["cable_modes"])
    assert r["ripple_frequency_Hz"] == pytest.approx(0.262)
    lines = modes.table(r)
    assert any(line.strip().startswith("heave Y") for line in lines)


def test_heave_period_from_the_line_stiffness():
    """Heave: the platform's vertical mass (mass + l22 + top node) on the line's axial
    stiffness, softened a little by its lean and sag (docs/physics.md 9.4)."""
    system, eq = equilibrium.find({})
    heave = next(m for m in modes.analyse({})["platform_modes"] if m["dof"] == "heave Y")
    cable = system.cables["cable"]
    m = system.platform.mass + system.p["platform"]["added_mass.l22"] + cable.top_node_mass
    k = cable.ea / (cable.n * cable.l0)
    estimate = 2 * np.pi * np.sqrt(m / k)
    assert estimate < heave["natural_period_s"] < 1.1 * estimate


def test_a_restored_heading_is_solved_for_not_held():
    """With Table 1's literal attachment the line's pull at the off-axis fairlead makes a yaw
    moment, so the heading is one of the unknowns: from two initial headings, one equilibrium."""
    literal = {"platform": {"fairlead_location.x": 0.25}, "cable": {"anchor.x": 0.25}}
    _s, a = equilibrium.find(literal)
    _s, b = equilibrium.find({"platform": {"fairlead_location.x": 0.25, "initial.yaw": 0.2}, "cable": {"anchor.x": 0.25}})
    assert a.platform_residual < 1e-6 and abs(a.pose[4]) > 0.1          # it turns away (physics.md 12.2)
    assert np.abs(a.pose - b.pose).max() < 1e-6
