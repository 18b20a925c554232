"""The FMU Manipulation Toolbox's container (docs/hosts.md): a C host that does not iterate the loop.

`fmucontainer -container UMPSystem.ssp:0.05` makes one FMU of the shipped SSP: the SSD's three
components, its 27 connections as the container's link variables, a fixed-step Jacobi of 0.05 s
(every FMU takes its inputs from the link variables, steps, and gives its outputs to them). The
SSP reader applies no parameter binding (the SSVs hold the defaults) and exposes no output
(none is wired to the system): the platform is read through the link variable
`platform.fairlead.*`, which is its CB (the fairlead sits at the CB by default).

At initialisation the toolbox 2.0 propagates the links once, in a topological order, and cuts the
loop before its first FMU in the SSD's order, the cable (then the rotor): those leave
initialisation with their inputs set to the link variables' initial 0, whatever their start
values, and their outputs of that instant reach the platform's first step. The container of the
shipped SSP cannot start the paper's case then (test_shipped_container_matches_our_jacobi, an
expected failure where the builder says it cuts the loop); the container of 1.9.2.2 set no input
before the first step, the FMUs started from their inputs' start values, and it passes. Started
from the start values, the loop of 2.0 runs the paper's case, whichever FMU comes first
(test_container_started_from_the_start_values_matches_our_jacobi).
"""
import json
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from umpcosim import ssp
from umpcosim.master import Simulation, load_system

pytest.importorskip("fmu_manipulation_toolbox", reason="fmu-manipulation-toolbox is not installed "
                    "(pip install fmu-manipulation-toolbox); it builds the container")
from fmpy import read_model_description  # noqa: E402

STOP, STEP = 60.0, 0.05
N_STEPS = int(round(STOP / STEP))
FAIRLEAD = [f"platform.fairlead.{a}" for a in "xyz"]
LOOP_CUT = "initialized without the values its inputs get from the loop"   # the builder's warning

# The container runs in a child process: freeing it unloads the FMUs' pythonfmu binaries, which
# must not happen in a process that goes on (docs/hosts.md, "Ending the process"); the child ends
# with os._exit once its results are written.
CHILD = textwrap.dedent("""
    import json, os, sys
    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    container, links_file, out, stop, step = sys.argv[1:6]
    stop, step = float(stop), float(step)
    links = json.loads(open(links_file).read())
    md = read_model_description(container)
    refs = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(container),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="container")
    try:
        fmu.instantiate()
    except Exception as e:      # the toolbox's binary does not load here (a newer C library)
        print(f"cannot load the container: {e}", flush=True)
        os._exit(3)
    if links:
        fmu.setReal([refs[n] for n in links], list(links.values()))
    fmu.setupExperiment(startTime=0.0, stopTime=stop)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    pose = [refs["platform.fairlead." + a] for a in "xyz"]
    rows = [fmu.getReal(pose)]
    try:
        for k in range(int(round(stop / step))):
            fmu.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
            rows.append(fmu.getReal(pose))
    except Exception as e:
        print(f"the container's step {len(rows)} from t = {(len(rows) - 1) * step:g} s failed: {e}", flush=True)
    np.save(out, np.array(rows))
    sys.stdout.flush()
    os._exit(0)
""")


def make_container(ssp_path: Path, folder: Path, first: str | None = None) -> tuple[Path, str]:
    """The container of an SSP, made by the toolbox's command line in folder (with the component
    `first` moved to the front of the SSD's elements); (its path, the builder's log)."""
    folder.mkdir(parents=True)
    source = folder / "UMPSystem.ssp"
    with zipfile.ZipFile(ssp_path) as zin, zipfile.ZipFile(source, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if first is not None and item.filename == "SystemStructure.ssd":
                root = ET.fromstring(data)
                elements = root.find(f"{ssp.q('ssd', 'System')}/{ssp.q('ssd', 'Elements')}")
                component = next(c for c in elements if c.get("name") == first)
                elements.remove(component)
                elements.insert(0, component)
                data = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
            zout.writestr(item, data)
    code = ("import sys; from fmu_manipulation_toolbox.cli.fmucontainer import fmucontainer; "
            "sys.argv[0] = 'fmucontainer'; fmucontainer()")
    run = subprocess.run([sys.executable, "-c", code, "-container", f"{source.name}:{STEP}"], cwd=folder,
                         capture_output=True, text=True, timeout=300)
    log = run.stdout + run.stderr
    container = folder / "UMPSystem.fmu"
    assert run.returncode == 0 and container.is_file(), log[-3000:]
    return container, log


def run_container(container: Path, folder: Path, links: dict[str, float] | None = None) -> np.ndarray:
    """The platform's fairlead after each of the container's steps over STOP (fewer rows if a
    step failed), its link variables set to `links` before initialisation."""
    links_file, out = folder / "links.json", folder / "fairlead.npy"
    links_file.write_text(json.dumps(links or {}))
    run = subprocess.run([sys.executable, "-c", CHILD, str(container), str(links_file), str(out), repr(STOP),
                          repr(STEP)], capture_output=True, text=True, timeout=900)
    if run.returncode == 3:
        pytest.skip(run.stdout.strip())
    assert run.returncode == 0 and out.is_file(), f"exit status {run.returncode}: {(run.stdout + run.stderr)[-3000:]}"
    rows = np.load(out)
    assert len(rows) == N_STEPS + 1, run.stdout.strip()
    return rows


@pytest.fixture(scope="module")
def ours(built, tmp_path_factory):
    """Our master's Jacobi of the shipped SSP over 60 s: the fairlead (the CB), every step."""
    system = load_system(built["ssp"], workdir=tmp_path_factory.mktemp("ours"))
    result = Simulation(system).run(stop_time=STOP, algorithm="jacobi", keep=FAIRLEAD, progress=False)
    assert result["data"][-1, 0] > 1.0, "the platform drifts metres downstream in the first minute"
    return result["data"]


def test_shipped_container_matches_our_jacobi(built, ours, tmp_path, request):
    container, log = make_container(built["ssp"], tmp_path / "container")
    if LOOP_CUT in log:
        request.applymarker(pytest.mark.xfail(strict=True, reason=(
            "the toolbox cuts the loop before the cable and the rotor and sets their inputs to 0 at "
            "initialisation, not to their start values: the cable starts from a fairlead at the origin "
            "(-13 238 N), the rotor refuses a zero shaft axis and the container stops at t = 0")))
    diff = np.abs(run_container(container, tmp_path) - ours).max(axis=0)
    assert diff.max() < 1e-6, f"max |container - master| = {diff} m (x, y, z)"


@pytest.mark.parametrize("first", [None, "platform"], ids=["as-shipped", "platform-first"])
def test_container_started_from_the_start_values_matches_our_jacobi(built, ours, tmp_path, first):
    """The container's link variables set, before initialisation, to the start values of the
    inputs they feed (the values the loop takes at t0), the container steps the paper's case as
    our master's Jacobi, to 1e-6 m over 60 s (measured: identical, in either order of the FMUs;
    with the platform first and its loads starting at 0, 3.5e-6 m). FMI 2.0 lets no importer set
    a local variable; the toolbox's runtime takes the value."""
    container, _log = make_container(built["ssp"], tmp_path / "container", first)
    system = load_system(built["ssp"], workdir=tmp_path / "ssp")      # the shipped SSD's connections
    starts = {}
    for name, comp in system.components.items():
        md = read_model_description(str(built[Path(comp.source).stem]))
        starts.update({(name, v.name): float(v.start) for v in md.modelVariables if v.causality == "input"})
    names = {v.name for v in read_model_description(str(container)).modelVariables}
    links = {f"{a}.{ac}": starts[(b, bc)] for (a, ac), (b, bc) in ((c.start, c.end) for c in system.connections)}
    assert set(links) <= names and len(links) == 27
    diff = np.abs(run_container(container, tmp_path, links) - ours).max(axis=0)
    assert diff.max() < 1e-6, f"max |container - master| = {diff} m (x, y, z)"
