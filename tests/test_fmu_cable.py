"""Cable.fmu alone: static catenary, force following the fairlead, direction of the force."""
import numpy as np
import pytest

from umpcosim.fmu import FMICallException, FmuInstance
from umpcosim.packed import interface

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


# Run in a fresh Python: a finder first on sys.meta_path refuses (ModuleNotFoundError) and records,
# with the module asking, every import of scipy or a scipy submodule. argv: mode ("refuse" or
# "allow"), what to run ("cable": Cable.fmu alone through fmpy; "system": the default run's system
# through the master), the FMU or .ssp, a working folder.
_WITHOUT_SCIPY = r'''
import json, sys

attempts = []


class RefuseScipy:
    def find_spec(self, name, path=None, target=None):
        if name != "scipy" and not name.startswith("scipy."):
            return None
        frame = sys._getframe(1)
        while frame is not None and frame.f_globals.get("__name__", "").startswith(("importlib", "_frozen_importlib")):
            frame = frame.f_back
        attempts.append([name, frame.f_globals.get("__name__", "?") if frame is not None else "?"])
        if sys.argv[1] == "refuse":
            raise ModuleNotFoundError(f"No module named {name!r} (refused)", name=name)
        return None


sys.meta_path.insert(0, RefuseScipy())
import numpy as np
from umpcosim.fmu import FmuInstance, exit_process

if sys.argv[2] == "cable":
    values = []
    with FmuInstance(sys.argv[3], "cable") as f:
        f.initialise(inputs={"fairlead.x": 0.25, "fairlead.y": -13.5})
        for k in range(40):
            f.set("fairlead.x", 0.25 + 0.01 * k)
            f.set("fairlead_velocity.x", 0.2)
            f.fmu.doStep(0.05 * k, 0.05)
            values.append([f.get(n) for n in f.outputs])
        problem = f.problem()
else:
    from umpcosim.master import Simulation, load_system
    from umpcosim.runner import DEFAULT_CASE, overrides
    system = load_system(sys.argv[3], workdir=sys.argv[4])
    result = Simulation(system, overrides(system, DEFAULT_CASE, None)).run(stop_time=1.0, progress=False)
    values, problem = np.asarray(result["data"]).tolist(), None
print(json.dumps({"values": values, "problem": problem, "attempts": attempts,
                  "scipy_loaded": sorted(m for m in sys.modules if m == "scipy" or m.startswith("scipy."))}))
exit_process(0)
'''


def _run_without_scipy(mode, what, path, workdir):
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parent.parent
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-c", _WITHOUT_SCIPY, mode, what, str(path), str(workdir)],
                          capture_output=True, text=True, timeout=600, env=env, cwd=workdir)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("what", ["cable", "system"])
def test_runs_without_scipy(built, tmp_path, what):
    """Cable.fmu (and the default run's whole system, Cable.fmu with the others, through the
    master) run in a Python where every import of scipy fails; scipy is needed only by the static
    start (umpcosim/packed/physics/statics.py). The only module that asks for scipy at all is numba's own,
    which takes it when it is there, for BLAS, and does without it (docs/speed.md); the results are
    the same bit for bit as with scipy."""
    path = built["Cable"] if what == "cable" else built["ssp"]
    refused = _run_without_scipy("refuse", what, path, tmp_path)
    assert refused["problem"] is None and refused["scipy_loaded"] == []
    values = np.array(refused["values"])
    assert values.shape[0] >= 20 and np.isfinite(values).all()
    assert _askers(refused) <= {"numba", "numba.np.linalg"}, refused["attempts"]
    allowed = _run_without_scipy("allow", what, path, tmp_path)
    assert _askers(allowed) <= {"numba", "numba.np.linalg"}, allowed["attempts"]
    np.testing.assert_array_equal(np.array(allowed["values"]), values)


def _askers(run):
    """The modules outside scipy that imported scipy or one of its modules."""
    return {module for _, module in run["attempts"] if module != "scipy" and not module.startswith("scipy.")}


def test_a_catalogue_chain_settles_to_moorpys_catenary_of_its_properties(built):
    """line_type=chain at 10 mm: the FMU's line is MoorPy's (getLineProps: EA, wet weight), so it
    settles to MoorPy's catenary of those (1 %, the 20-segment line against the continuous one,
    as above), logs the catalogue's values at initialisation and carries the chain's top node."""
    from moorpy.Catenary import catenary
    from moorpy.helpers import getLineProps
    chain = getLineProps(10.0, "chain", source="default")
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise({"current_speed": 0.0, "line_type": "chain", "nominal_diameter": 0.010, **ANCHOR},
                     inputs={"fairlead.x": 8.0, "fairlead.y": -15.0})
        settle(f, 200.0)
        force = f.get_vector("fairlead_force")
        top_node_mass = f.get("top_node_mass")
        logged = [m for m in f.messages if "from MoorPy's line property database" in m]
    _, _, fbh, fbv, _ = catenary(8.0, 18.5, 20.0, chain["EA"], chain["w"], CB=0)
    assert np.linalg.norm(force) == pytest.approx(np.hypot(fbh, fbv), rel=0.01)
    assert force[0] == pytest.approx(fbh, rel=0.01)
    area = np.pi * chain["d_vol"] ** 2 / 4
    assert top_node_mass == pytest.approx(0.5 * 1.0 * (chain["m"] + 1025.0 * area * chain["Ca"]), rel=1e-12)
    assert len(logged) == 1 and "line_type = 'chain' at nominal_diameter = 0.01 m" in logged[0]
    assert f"breaking_load {chain['MBL']:.6g} N" in logged[0]


def test_a_parameter_that_contradicts_the_line_type_is_refused_at_initialisation(built):
    with FmuInstance(built["Cable"], "cable") as f:
        f.initialise({"line_type": "polyester", "mass_per_length": 2.0, **ANCHOR},
                     inputs={"fairlead.x": 0.0, "fairlead.y": -13.5})
        problem = f.problem()
        with pytest.raises(FMICallException) as err:
            f.fmu.doStep(0.0, 0.05)
    assert problem.startswith("[error]") and "cable: mass_per_length = 2 kg/m contradicts line_type = 'polyester'" \
        in problem, problem
    assert err.value.status == 2
