"""libcosim runs the packed system (UMPSystem.ssp, unchanged) and agrees with our master.

Both run the same algorithm, Jacobi at 0.05 s, for 60 s: every FMU steps from the inputs of
t_k, then every connected output is read and passed on. libcosim takes the step size from the
SSD's osp:FixedStepAlgorithm annotation, initialises by N = 3 rounds of "set inputs, read
outputs" in initialisation mode (which our `_initialise` reproduces), and after a step hands
the platform the cable and rotor outputs read right after their step, i.e. evaluated with the
inputs of t_k.

Our master does the same: no settling of feedthrough between Jacobi steps, and the SSV's
platform.top_node_mass is the default cable's value, which our master would otherwise copy
from the cable (libcosim cannot).
"""
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("libcosimpy")
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402

from umpcosim import ssp  # noqa: E402
from umpcosim.master import Simulation, load_system  # noqa: E402
from umpcosim.packed import interface  # noqa: E402
from umpcosim.ump import mooring_lines  # noqa: E402


STOP, STEP = 60.0, 0.05
N_STEPS = int(round(STOP / STEP))
POSE = ["platform.x", "platform.y", "platform.z"]


def run_libcosim(ssp_path, n_steps: int = N_STEPS) -> tuple[np.ndarray, np.ndarray]:
    """(times in s, platform x/y/z after each of n_steps steps) from libcosim."""
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp_path))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    platform = execution.slave_index_from_instance_name("platform")
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(platform)}
    vrs = [refs[name.split(".", 1)[1]] for name in POSE]
    times, pose = np.empty(n_steps), np.empty((n_steps, 3))
    for k in range(n_steps):
        assert execution.step(1), f"libcosim step {k + 1} of {ssp_path} failed"
        times[k] = execution.status().current_time * 1e-9  # ns
        pose[k] = observer.last_real_values(platform, vrs)
    del execution, observer
    return times, pose


@pytest.fixture(scope="module")
def runs(built, tmp_path_factory):
    t_lib, x_lib = run_libcosim(built["ssp"])
    system = load_system(built["ssp"], workdir=tmp_path_factory.mktemp("libcosim_ssp"))
    top_node_mass = system.components["platform"].parameters["top_node_mass"]  # what libcosim uses
    ours = Simulation(system).run(stop_time=STOP, algorithm="jacobi", keep=POSE, progress=False)
    return {"t_lib": t_lib, "x_lib": x_lib, "ours": ours, "ssp_top_node_mass": top_node_mass}


def test_libcosim_matches_master_jacobi(runs):
    ours, x_lib = runs["ours"], runs["x_lib"]
    assert ours["columns"] == POSE
    # libcosim read the 0.05 s step from the SSD: the same time grid as ours, to 60 s
    np.testing.assert_allclose(runs["t_lib"], ours["time"][1:], rtol=0, atol=1e-9)
    assert runs["t_lib"][-1] == pytest.approx(STOP)
    # the run is not trivial: the platform drifts metres downstream in the first minute
    assert x_lib[-1, 0] > 1.0
    diff = np.abs(x_lib - ours["data"][1:])
    assert diff.max() < 1e-6, f"max |libcosim - master| = {diff.max(axis=0)} m (x, y, z)"


def test_libcosim_runs_the_turbine_variant(built, tmp_path):
    """variants/turbine.ssp (the same SSD, Turbine.fmu as the rotor) in libcosim over 20 s, against
    our master's Jacobi: the one-line swap works in another host too."""
    n = 400
    t_lib, x_lib = run_libcosim(built["variants/turbine"], n)
    system = load_system(built["variants/turbine"], workdir=tmp_path / "ssp")
    assert Path(system.components["rotor"].source).name == "Turbine.fmu"
    ours = Simulation(system).run(stop_time=n * STEP, algorithm="jacobi", keep=POSE + ["rotor.electrical_power"],
                                  progress=False)
    diff = np.abs(x_lib - ours["data"][1:, :3])
    assert diff.max() < 1e-6, f"max |libcosim - master| = {diff.max(axis=0)} m (x, y, z)"
    assert ours["data"][:, 3].max() > 20.0                # W: the turbine spun up (before the platform turns round)


MOORING_VARIANTS = [v for v, (mooring, _rotor) in ssp.VARIANTS.items() if mooring != "single"]


@pytest.mark.parametrize("variant", MOORING_VARIANTS)
def test_libcosim_runs_each_mooring_variant(built, tmp_path, variant):
    """variants/VARIANT.ssp of every mooring layout (two or four Cable instances on the platform's
    attachment groups) in libcosim over 60 s, against our master's Jacobi, to 1e-9 m. libcosim takes
    each line's top_node_mass<k> from the platform's SSV (moorings.parameters writes it); our master
    copies it from the line's cable, so the two agree only if the SSV holds each line's value."""
    t_lib, x_lib = run_libcosim(built[f"variants/{variant}"])
    system = load_system(built[f"variants/{variant}"], workdir=tmp_path / "ssp")
    lines = mooring_lines(system)
    assert len(lines) == {"bridle": 2, "spread": 4}[ssp.VARIANTS[variant][0]]
    keep = POSE + [f"{inst}.top_tension" for inst, _ in lines] + [f"{inst}.top_node_mass" for inst, _ in lines]
    ours = Simulation(system).run(stop_time=STOP, algorithm="jacobi", keep=keep, progress=False)
    np.testing.assert_allclose(t_lib, ours["time"][1:], rtol=0, atol=1e-9)
    platform = system.components["platform"].parameters
    for inst, group in lines:                 # what libcosim uses is what our master copies
        assert platform[interface.attachment_name("top_node_mass", group)] == \
            pytest.approx(ours["last"][f"{inst}.top_node_mass"], rel=1e-12), inst
    # not trivial: every line carries load at the end (each starts straight and unstretched), and the
    # platform moves in the minute
    tensions = ours["data"][-1, 3:3 + len(lines)]
    assert tensions.min() > 10.0, f"a slack line: {tensions} N"
    assert np.abs(x_lib[-1] - x_lib[0]).max() > 0.01
    diff = np.abs(x_lib - ours["data"][1:, :3])
    assert diff.max() < 1e-9, f"{variant}: max |libcosim - master| = {diff.max(axis=0)} m (x, y, z)"


def test_ssp_top_node_mass_is_the_cables(runs):
    """libcosim cannot copy cable.top_node_mass into the platform; the SSV must carry it."""
    assert runs["ssp_top_node_mass"] == pytest.approx(runs["ours"]["last"]["cable.top_node_mass"], rel=1e-12)
