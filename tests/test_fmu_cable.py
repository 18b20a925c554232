"""Cable.fmu alone: static catenary, force following the fairlead, direction of the force."""
import numpy as np
import pytest

from umpcosim.fmu import FmuInstance
from umpcosim.physics import interface

pytestmark = pytest.mark.fmu
ANCHOR = {"anchor.x": 0.0, "anchor.y": -33.5, "anchor.z": 0.0}


def settle(f, t_end, h=0.1, t0=0.0):
    for k in range(int(round(t_end / h))):
        f.fmu.doStep(t0 + k * h, h)
    return t0 + t_end


def test_settles_to_moorpy_catenary_within_one_percent(built):
    from moorpy.Catenary import catenary
    p = interface.parameters(interface.CABLE)
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise({"current_speed": 0.0, **ANCHOR}, inputs={"fairlead.x": 8.0, "fairlead.y": -15.0})
        settle(f, 200.0)
        force = f.get_vector("fairlead_force")
        top_tension = f.get("top_tension")
    ea = p["youngs_modulus"] * np.pi * p["diameter"] ** 2 / 4
    w = (p["mass_per_length"] - p["water_density"] * np.pi * p["diameter"] ** 2 / 4) * p["gravity"]
    _, _, fbh, fbv, _ = catenary(8.0, 18.5, p["length"], ea, w, CB=0)
    tension_moorpy = np.hypot(fbh, fbv)
    assert np.linalg.norm(force) == pytest.approx(tension_moorpy, rel=0.01)
    assert top_tension == pytest.approx(tension_moorpy, rel=0.01)
    assert force[0] == pytest.approx(fbh, rel=0.01)


def test_force_follows_the_fairlead_and_points_along_the_line(built):
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise({"current_speed": 0.0, **ANCHOR}, inputs={"fairlead.x": 0.0, "fairlead.y": -13.0})
        t = settle(f, 100.0)
        before = f.get_vector("fairlead_force")
        assert abs(before[0]) < 1e-3 and before[1] < -100.0       # straight down, taut
        f.set_vector("fairlead", [4.0, -13.4, 0.0])                # moved downstream
        moved_now = f.get_vector("fairlead_force")                 # direct feedthrough
        t = settle(f, 100.0, t0=t)
        after = f.get_vector("fairlead_force")
        line_dir = f.get_vector("shape[1]") - f.get_vector("shape[0]")
    assert moved_now[0] < -10.0 and after[0] < -10.0               # pulls back toward the anchor
    cos = after @ line_dir / np.linalg.norm(after) / np.linalg.norm(line_dir)
    assert cos > 0.999                                             # from the fairlead toward the line


def test_current_bows_the_line_downstream(built):
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise({"current_speed": 0.5, **ANCHOR}, inputs={"fairlead.x": 0.0, "fairlead.y": -13.0})
        settle(f, 100.0)
        mid = f.get_vector("shape[10]")
        force = f.get_vector("fairlead_force")
        assert mid[0] > 0.05                 # drag pushes the middle of the line downstream
        assert force[0] > 0.0                # and the line pulls the fairlead downstream
        assert f.get("top_node_mass") == pytest.approx(0.5 * 1.0 * (1.2 + 1025 * np.pi * 0.008**2 / 4), rel=1e-9)


def test_slack_line_lies_on_the_seabed(built):
    """Fairlead lowered to 3.5 m above the anchor: the 20 m line piles up on the seabed (at the
    anchor's depth, 33.5 m). It settles without diverging, no node sinks more than 1 cm into the
    seabed, and the fairlead carries about the weight of the suspended 3.5 m (11.27 N/m)."""
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise({"current_speed": 0.0, **ANCHOR}, inputs={"fairlead.x": 3.0, "fairlead.y": -13.5})
        t = settle(f, 5.0)
        f.set("fairlead_velocity.y", -0.5)              # lowered at 0.5 m/s for 33 s
        for k in range(660):
            f.set("fairlead.y", -13.5 - 0.5 * 0.05 * k)
            f.fmu.doStep(t, 0.05)
            t += 0.05
        f.set("fairlead_velocity.y", 0.0)
        f.set("fairlead.y", -30.0)
        settle(f, 100.0, h=0.05, t0=t)
        ys = [f.get(f"shape[{k}].y") for k in range(21)]
        force = f.get_vector("fairlead_force")
    assert min(ys) > -33.5 - 0.01
    assert -force[1] == pytest.approx(3.5 * 11.27, rel=0.35)


def test_breaking_load_warning_is_logged(built):
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise({"current_speed": 0.0, "breaking_load": 500.0, **ANCHOR},
                     inputs={"fairlead.x": 0.0, "fairlead.y": -13.0})
        settle(f, 5.0)
        warnings = [m for m in f.messages if m.startswith("[warning]")]
    assert warnings and "breaking_load" in warnings[0] and "exceeds" in warnings[0]
    assert len(warnings) < 20                      # once per crossing, not every step
