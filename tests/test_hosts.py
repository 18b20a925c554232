"""The FMUs in hosts other than our master (docs/hosts.md).

* A host written in C (tests/hosts/fmi2host.c, compiled here with the system C compiler) runs
  each FMU alone and the three coupled (with the paper's rotor and with the turbine), in a
  process with an empty environment (no LD_PRELOAD, PYTHONHOME or PYTHONPATH); every output
  equals fmpy's run of the same to 1e-12 relative, and the process ends with status 0.
* A host process that imported another pythonfmu first (or forbids importing one) runs them
  unchanged.
* 1000 instantiate/free cycles of each FMU in one process grow its resident memory by less
  than 2 MB, sys.path not at all.
* A host that sets no input before initialisation ends (fmpy, as fmu-manipulation-toolbox's
  container 1.9.2.2 does) starts the paper's case as our master does: the inputs' start values
  are the outputs connected to them at t0.
"""
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from umpcosim import ssp
from umpcosim.build import SCRIPTS
from umpcosim.packed import interface

pytestmark = pytest.mark.fmu

HOSTS = Path(__file__).resolve().parent / "hosts"
ROOT = Path(__file__).resolve().parent.parent
MODELS = list(SCRIPTS)
STOP, STEP = 60.0, 0.05
RTOL = 1e-12


# -- the C host --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    """The compiled C host (skipped where there is no C compiler)."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler (cc or gcc) on this machine to build tests/hosts/fmi2host.c")
    import fmpy
    headers = Path(fmpy.__file__).parent / "c-code"
    exe = tmp_path_factory.mktemp("c_host") / "fmi2host"
    result = subprocess.run([cc, "-O2", "-o", str(exe), str(HOSTS / "fmi2host.c"), f"-I{headers}", "-ldl"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return exe


def _extract(fmu: Path, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return folder


class Unit:
    """One FMU of a plan: its extracted folder, model description and start values."""

    def __init__(self, name: str, fmu: Path, folder: Path, parameters: dict | None = None):
        self.name, self.fmu, self.dir = name, fmu, _extract(fmu, folder)
        self.md = read_model_description(str(fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.parameters = parameters or {}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]


def write_plan(path: Path, units: list[Unit], connections: list[tuple], stop: float, step: float) -> list[tuple]:
    """The C host's plan; returns the recorded (unit, variable) columns."""
    index = {u.name: u for u in units}
    lines = [f"stop {stop!r}", f"step {step!r}"]
    for u in units:
        lines.append(f"unit {u.name} {u.dir} {u.md.coSimulation.modelIdentifier} {u.md.guid}")
        for name, value in u.parameters.items():
            v = u.vars[name]
            if v.type == "String" and value == (v.start or ""):
                continue                     # the default string: nothing to set
            kind = {"Real": "real", "Integer": "int", "Boolean": "bool"}.get(v.type)
            assert kind is not None, f"the C host sets no {v.type} ({name})"
            lines.append(f"{kind} {u.name} {v.valueReference} {float(value)!r}")
    for (su, sv), (du, dv) in connections:
        lines.append(f"connect {su} {index[su].vars[sv].valueReference} {du} {index[du].vars[dv].valueReference}")
    columns = [(u.name, o) for u in units for o in u.outputs]
    lines += [f"output {u} {index[u].vars[o].valueReference}" for u, o in columns]
    path.write_text("\n".join(lines) + "\n")
    return columns


def run_c_host(exe: Path, plan: Path, out: Path) -> np.ndarray:
    result = subprocess.run([str(exe), str(plan), str(out)], env={}, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, f"C host exit status {result.returncode}: {result.stderr[-2000:]}"
    return np.loadtxt(out, delimiter=",", ndmin=2)


def run_fmpy(units: list[Unit], connections: list[tuple], stop: float, step: float,
             initial_exchanges: int = 3) -> np.ndarray:
    """fmpy's run of the C host's algorithm, call for call (with initial_exchanges=0: no input set
    before initialisation ends)."""
    index = {u.name: u for u in units}
    fmus = {}
    for u in units:
        f = FMU2Slave(guid=u.md.guid, unzipDirectory=str(u.dir), modelIdentifier=u.md.coSimulation.modelIdentifier,
                      instanceName=u.name)
        f.instantiate()
        f.setupExperiment(startTime=0.0, stopTime=stop)
        fmus[u.name] = f
    for u in units:
        for name, value in u.parameters.items():
            v = u.vars[name]
            if v.type == "String" and value == (v.start or ""):
                continue
            setter = {"Real": fmus[u.name].setReal, "Integer": fmus[u.name].setInteger,
                      "Boolean": fmus[u.name].setBoolean}[v.type]
            setter([v.valueReference], [{"Real": float, "Integer": int, "Boolean": bool}[v.type](value)])
    wires = [(fmus[su], index[su].vars[sv].valueReference, fmus[du], index[du].vars[dv].valueReference)
             for (su, sv), (du, dv) in connections]

    def exchange():
        values = [src.getReal([vr])[0] for src, vr, _, _ in wires]
        for (_, _, dst, vr), value in zip(wires, values):
            dst.setReal([vr], [value])

    for f in fmus.values():
        f.enterInitializationMode()
    for _ in range(initial_exchanges):
        exchange()
    for f in fmus.values():
        f.exitInitializationMode()
    exchange()
    columns = [(fmus[u.name], u.vars[o].valueReference) for u in units for o in u.outputs]
    n = int(round(stop / step))
    rows = np.empty((n + 1, len(columns) + 1))
    rows[0] = [0.0] + [f.getReal([vr])[0] for f, vr in columns]
    for k in range(n):
        for f in fmus.values():
            f.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
        exchange()
        rows[k + 1] = [(k + 1) * step] + [f.getReal([vr])[0] for f, vr in columns]
    for f in fmus.values():
        f.terminate()
        f.freeInstance()
    return rows


def assert_same(c: np.ndarray, ref: np.ndarray, columns: list[tuple]):
    assert c.shape == ref.shape
    np.testing.assert_allclose(c[:, 0], ref[:, 0], rtol=0, atol=1e-12)
    bad = ~np.isclose(c[:, 1:], ref[:, 1:], rtol=RTOL, atol=0.0)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        pytest.fail(f"{columns[col]} at t = {ref[row, 0]:g} s: C host {c[row, col + 1]!r}, fmpy {ref[row, col + 1]!r}")


@pytest.mark.parametrize("model", MODELS)
def test_c_host_runs_each_fmu_alone(built, c_host, tmp_path, model):
    unit = Unit(model.lower(), built[model], tmp_path / model)
    columns = write_plan(tmp_path / "plan.txt", [unit], [], STOP, STEP)
    c = run_c_host(c_host, tmp_path / "plan.txt", tmp_path / "out.csv")
    ref = run_fmpy([Unit(model.lower(), built[model], tmp_path / "fmpy")], [], STOP, STEP)
    assert c.shape[0] == int(round(STOP / STEP)) + 1
    assert np.ptp(c[:, 1:], axis=0).max() > 0, "nothing moved"
    assert_same(c, ref, columns)


@pytest.mark.parametrize("ssd", ["SystemStructure.ssd",
                                 pytest.param("variants/turbine/SystemStructure.ssd",    # 6 s: the slow tier
                                              marks=pytest.mark.slow)],
                         ids=["paper-rotor", "turbine"])
def test_c_host_runs_the_coupled_system(built, c_host, tmp_path, ssd):
    """Jacobi over the SSD's connections, with the SSD's parameter bindings: the system and its
    turbine variant (Turbine.fmu in the rotor's place)."""
    system = ssp.read_ssd(ROOT / "ssp" / ssd)
    models = {name: Path(comp.source).stem for name, comp in system.components.items()}

    def units(where):
        return [Unit(name, built[models[name]], tmp_path / where / name, system.components[name].parameters)
                for name in system.components]

    connections = [(c.start, c.end) for c in system.connections]
    assert all(c.factor == 1.0 and c.offset == 0.0 for c in system.connections)
    plan_units = units("c")
    columns = write_plan(tmp_path / "plan.txt", plan_units, connections, STOP, STEP)
    c = run_c_host(c_host, tmp_path / "plan.txt", tmp_path / "out.csv")
    ref = run_fmpy(units("fmpy"), connections, STOP, STEP)
    x = columns.index(("platform", "x")) + 1
    assert c[:, x].max() > 1.0, "the platform drifts metres downstream in the first minute"
    assert_same(c, ref, columns)


@pytest.mark.slow
def test_c_host_ends_cleanly_with_the_cable_started_static(built, c_host, tmp_path):
    """Cable.fmu with static_start imports scipy.optimize; the final garbage collection of the
    interpreter pythonfmu finalises when the C host unloads the FMUs crashed in SciPy's uarray
    extension (SIGSEGV in most runs; statics._guard_the_exit). Now every run ends with status 0,
    its results complete."""
    system = ssp.read_ssd(ROOT / "ssp" / "SystemStructure.ssd")
    models = {name: Path(comp.source).stem for name, comp in system.components.items()}
    units = [Unit(name, built[models[name]], tmp_path / "c" / name,
                  {**system.components[name].parameters, **({"static_start": True} if name == "cable" else {})})
             for name in system.components]
    plan = tmp_path / "plan.txt"
    write_plan(plan, units, [(c.start, c.end) for c in system.connections], 1.0, STEP)
    for _ in range(5):
        c = run_c_host(c_host, plan, tmp_path / "out.csv")       # asserts the exit status 0
        assert c.shape[0] == int(round(1.0 / STEP)) + 1


# -- a host that sets no input at initialisation ---------------------------------------------
def _coupled_units(built, folder: Path) -> tuple[list[Unit], list[tuple]]:
    """The shipped system's units (with the SSD's parameter values) and connections."""
    system = ssp.read_ssd(ROOT / "ssp" / "SystemStructure.ssd")
    units = [Unit(name, built[Path(comp.source).stem], folder / name, comp.parameters)
             for name, comp in system.components.items()]
    return units, [(c.start, c.end) for c in system.connections]


def test_a_host_that_sets_no_input_at_initialisation_starts_the_papers_case(built, tmp_path):
    """Each FMU leaves initialisation with its inputs at their start values; the host then reads
    the outputs and passes them on before the first step, and steps Jacobi (what
    fmu-manipulation-toolbox's container 1.9.2.2 does). The start values being the outputs
    connected to them at t0, the platform follows our master's Jacobi, which settles the inputs
    at initialisation, to 1e-6 m over 60 s (measured: identical; 3.5e-6 m when the platform's
    loads started at 0)."""
    from umpcosim.master import Simulation, load_system
    units, connections = _coupled_units(built, tmp_path / "fmpy")
    rows = run_fmpy(units, connections, STOP, STEP, initial_exchanges=0)
    columns = [(u.name, o) for u in units for o in u.outputs]
    pose = rows[:, [columns.index(("platform", a)) + 1 for a in "xyz"]]
    ours = Simulation(load_system(built["ssp"], workdir=tmp_path / "ssp")).run(
        stop_time=STOP, algorithm="jacobi", keep=[f"platform.{a}" for a in "xyz"], progress=False)
    assert pose[-1, 0] > 1.0, "the platform drifts metres downstream in the first minute"
    diff = np.abs(pose - ours["data"]).max(axis=0)
    assert diff.max() < 1e-6, f"max |host - master| = {diff} m (x, y, z)"


def test_input_start_values_are_the_outputs_connected_to_them_at_t0(built, tmp_path):
    """Every input's start value (model description) is the value our master gives it at t0, the
    connected output's (to the 16 digits a model description holds); the cable's fairlead
    acceleration starts at rest (umpcosim/start_values.py) while the platform's is not 0 at t0."""
    from umpcosim.master import Simulation, load_system
    units, connections = _coupled_units(built, tmp_path / "units")
    start = {(u.name, n): float(v.start) for u in units for n, v in u.vars.items() if v.causality == "input"}
    connected = {end for _, end in connections}
    free = {("platform", f"cable_force{g}.{a}") for g in range(2, interface.ATTACHMENTS + 1) for a in "xyz"}
    assert set(start) == connected | free and not connected & free   # all but mooring groups 2-4
    assert all(start[end] == 0.0 for end in free)                     # no line there: no force
    run = Simulation(load_system(built["ssp"], workdir=tmp_path / "ssp")).run(
        stop_time=STEP, algorithm="jacobi", keep=[f"{a}.{ac}" for (a, ac), _ in connections], progress=False)
    at_t0 = dict(zip(((a, ac) for (a, ac), _ in connections), run["data"][0].tolist()))
    for (a, ac), (b, bc) in connections:
        if bc.startswith("fairlead_acceleration."):
            assert start[(b, bc)] == 0.0
        else:
            assert start[(b, bc)] == float(f"{at_t0[(a, ac)]:.16g}"), f"{b}.{bc} <- {a}.{ac}"
    assert at_t0[("platform", "fairlead_acceleration.y")] > 0.1     # the platform accelerates upwards at t0


# -- another pythonfmu in the host -------------------------------------------------------------
HOST_SCRIPT = textwrap.dedent("""
    import os, sys
    mode = sys.argv[1]
    if mode == "other":                 # a pythonfmu of another version, imported first
        sys.path.insert(0, sys.argv[2])
        import pythonfmu
        assert pythonfmu.__version__ == "0.0.1-other", pythonfmu.__file__
    elif mode == "none":                # no pythonfmu can be imported at all
        sys.modules["pythonfmu"] = None
    from fmpy import simulate_fmu
    for path in sys.argv[3:]:
        result = simulate_fmu(path, stop_time=2.0, step_size=0.05, output_interval=0.05)
        print(os.path.basename(path), repr(result[-1].tolist()))
    if mode == "other":
        assert sys.modules["pythonfmu"].__version__ == "0.0.1-other"
    sys.stdout.flush()
    os._exit(0)
""")

OTHER_PYTHONFMU = textwrap.dedent('''
    """A pythonfmu that is not the one the FMUs were built with: every use of it fails."""
    __version__ = "0.0.1-other"


    class Fmi2Slave:
        def __init__(self, *args, **kwargs):
            raise RuntimeError("the host's pythonfmu was used")


    def __getattr__(name):
        raise ImportError(f"the host's pythonfmu has no {name}")
''')


def test_fmus_run_whatever_pythonfmu_the_host_imported(built, tmp_path):
    other = tmp_path / "other" / "pythonfmu"
    other.mkdir(parents=True)
    (other / "__init__.py").write_text(OTHER_PYTHONFMU)
    (tmp_path / "host.py").write_text(HOST_SCRIPT)
    paths = [str(built[m]) for m in MODELS]
    outputs = {}
    for mode in ("installed", "other", "none"):
        if mode == "installed":
            pre = "import pythonfmu\n"       # the installed one, imported by the host first
            (tmp_path / "host_installed.py").write_text(pre + HOST_SCRIPT)
            script = tmp_path / "host_installed.py"
        else:
            script = tmp_path / "host.py"
        result = subprocess.run([sys.executable, str(script), mode, str(other.parent), *paths],
                                capture_output=True, text=True, timeout=600, cwd=tmp_path)
        assert result.returncode == 0, f"{mode}: {result.stderr[-3000:]}"
        outputs[mode] = result.stdout
    assert outputs["other"] == outputs["installed"] == outputs["none"]
    assert outputs["other"].count(".fmu") == len(MODELS)


# -- memory per instance -----------------------------------------------------------------------
CYCLES_SCRIPT = textwrap.dedent("""
    import os, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    def rss_kib():
        with open("/proc/self/status") as fh:
            return next(int(line.split()[1]) for line in fh if line.startswith("VmRSS"))

    path, n = sys.argv[1], int(sys.argv[2])
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="x")

    def cycle():
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 0.05)
        fmu.terminate()
        fmu.freeInstance()

    for _ in range(30):
        cycle()
    before, path_len = rss_kib(), len(sys.path)
    for _ in range(n):
        cycle()
    print(rss_kib() - before, len(sys.path) - path_len)
    sys.stdout.flush()
    os._exit(0)
""")


@pytest.mark.slow                   # 300 instances each, 6-9 s (the slow tier, beside test_instances.py)
@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads the resident memory from /proc")
@pytest.mark.parametrize("model", MODELS)
def test_no_memory_growth_per_instance(built, tmp_path, model):
    script = tmp_path / "cycles.py"
    script.write_text(CYCLES_SCRIPT)
    result = subprocess.run([sys.executable, str(script), str(built[model]), "1000"],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    growth_kib, path_growth = map(int, result.stdout.split())
    assert path_growth == 0
    assert growth_kib < 2048, f"{model}: 1000 instantiate/free cycles grew the resident memory by {growth_kib} KiB"


# -- every named case as an SSP, in libcosim (and Ecos) ----------------------------------------
CASE_POSE = ["platform.x", "platform.y", "platform.z"]


def _cases():
    from umpcosim.build import case_names
    return case_names()


def run_libcosim_ssp(ssp_path: Path, n_steps: int) -> np.ndarray:
    """The platform's x, y, z after each of n_steps steps of libcosim (tests/test_libcosim.py's driver)."""
    from test_libcosim import run_libcosim
    return run_libcosim(ssp_path, n_steps)[1]


@pytest.fixture(scope="module")
def case_builds(built):
    """The case SSPs `python build_fmu.py` writes beside the FMUs (build/cases/CASE.ssp)."""
    folder = Path(built["ssp"]).parent / "cases"
    return {case: folder / f"{case}.ssp" for case in _cases()}


@pytest.mark.parametrize("case", _cases())
def test_case_ssp_runs_unchanged_in_libcosim(built, case_builds, tmp_path, case):
    pytest.importorskip("libcosimpy")
    from umpcosim import runner
    from umpcosim.master import Simulation, load_system
    n = int(round(STOP / STEP))
    lib = run_libcosim_ssp(case_builds[case], n)
    # what `umpcosim run --case CASE --algorithm jacobi` runs (runner.plan's parameters)
    system = load_system(built["ssp"], workdir=tmp_path / "ssp")
    ours = Simulation(system, runner.overrides(system, case, None)).run(
        stop_time=STOP, algorithm="jacobi", keep=CASE_POSE, progress=False)
    assert ours["columns"] == CASE_POSE
    diff = np.abs(lib - ours["data"][1:])
    assert diff.max() < 1e-9, f"{case}: max |libcosim - master| = {diff.max(axis=0)} m (x, y, z)"


def test_case_ssp_parameter_sets_share_one_name(case_builds):
    """Ecos applies a parameter set by its name: every component's set in a case SSP has the same one."""
    import xml.etree.ElementTree as ET
    from umpcosim.build import CASE_PARAMETER_SET
    for case, path in case_builds.items():
        with zipfile.ZipFile(path) as z:
            names = {ET.fromstring(z.read(f)).get("name") for f in z.namelist() if f.endswith(".ssv")}
        assert names == {CASE_PARAMETER_SET}, case


def run_ecos_ssp(ssp_path: Path, n_steps: int) -> np.ndarray:
    """The platform's x, y, z after each step of the Ecos engine (ecospy) on an SSP. Ecos applies
    a parameter set only when it is named at initialisation (measured with ecospy: none by
    default, whatever its name), so every set of a case SSP carries the one name
    CASE_PARAMETER_SET, and naming it applies the whole case."""
    from ecospy import EcosSimulation

    from umpcosim.build import CASE_PARAMETER_SET
    sim = EcosSimulation(step_size=STEP, ssp_path=str(ssp_path))
    try:
        sim.init(parameter_set=CASE_PARAMETER_SET)
        pose = np.empty((n_steps, 3))
        for k in range(n_steps):
            sim.step()
            pose[k] = [sim.get_real(f"platform::{a}") for a in "xyz"]
        sim.terminate()
    finally:
        sim.free()
    return pose


def _ecospy_or_skip():
    try:
        import ecospy  # noqa: F401
    except (ImportError, OSError) as e:      # OSError: the TBB runtime (libtbb12) is missing
        pytest.skip(f"the Ecos engine's Python binding does not load here: {e}")


@pytest.mark.parametrize("case", _cases())
def test_case_ssp_runs_unchanged_in_ecos(built, case_builds, tmp_path, case):
    _ecospy_or_skip()
    from umpcosim import runner
    from umpcosim.master import Simulation, load_system
    n = int(round(STOP / STEP))
    ecos = run_ecos_ssp(case_builds[case], n)
    system = load_system(built["ssp"], workdir=tmp_path / "ssp")
    ours = Simulation(system, runner.overrides(system, case, None)).run(
        stop_time=STOP, algorithm="jacobi", keep=CASE_POSE, progress=False)
    diff = np.abs(ecos - ours["data"][1:])
    assert diff.max() < 1e-9, f"{case}: max |Ecos - master| = {diff.max(axis=0)} m (x, y, z)"


# -- every mooring variant's SSP in Ecos -------------------------------------------------------
MOORING_VARIANTS = [v for v, (mooring, _rotor) in ssp.VARIANTS.items() if mooring != "single"]


@pytest.mark.parametrize("variant", MOORING_VARIANTS)
def test_mooring_variant_ssp_runs_in_ecos(built, tmp_path, variant):
    """variants/VARIANT.ssp of every mooring layout, as built, in Ecos over 60 s (its parameter sets
    all named ssp.PARAMETER_SET, which run_ecos_ssp names), against our master's Jacobi: to 1e-9 m."""
    _ecospy_or_skip()
    from umpcosim.master import Simulation, load_system
    from umpcosim.ump import mooring_lines
    n = int(round(STOP / STEP))
    shipped = built[f"variants/{variant}"]
    ecos = run_ecos_ssp(shipped, n)
    system = load_system(shipped, workdir=tmp_path / "ssp")
    assert len(mooring_lines(system)) == {"bridle": 2, "spread": 4}[ssp.VARIANTS[variant][0]]
    ours = Simulation(system).run(stop_time=STOP, algorithm="jacobi", keep=CASE_POSE, progress=False)
    assert np.abs(ecos[-1] - ecos[0]).max() > 0.01          # the platform moved in the minute
    diff = np.abs(ecos - ours["data"][1:])
    assert diff.max() < 1e-9, f"{variant}: max |Ecos - master| = {diff.max(axis=0)} m (x, y, z)"


def test_ecos_applies_no_set_of_a_variant_unless_named(built, tmp_path):
    """Why the sets are named: the bridle's SSP initialised with no set named runs the FMUs' own
    defaults (both lines the single line's, anchored below the hull): metres from our master, not a
    rounding."""
    _ecospy_or_skip()
    from ecospy import EcosSimulation

    from umpcosim.master import Simulation, load_system
    n = int(round(STOP / STEP))
    sim = EcosSimulation(step_size=STEP, ssp_path=str(built["variants/bridle"]))
    try:
        sim.init()
        for _ in range(n):
            sim.step()
        last = np.array([sim.get_real(f"platform::{a}") for a in "xyz"])
        sim.terminate()
    finally:
        sim.free()
    system = load_system(built["variants/bridle"], workdir=tmp_path / "ssp")
    ours = Simulation(system).run(stop_time=STOP, algorithm="jacobi", keep=CASE_POSE, progress=False)
    assert np.abs(last - ours["data"][-1]).max() > 1.0
