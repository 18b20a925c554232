"""Which hosts run the FMUs in which environment, and how far each is from our master's Jacobi.

    python validation/host_matrix.py [--stop-time 60] [--hosts fmpy,c,libcosim,ecos,container]
        [--envs empty,debian,fake-python3,other-venv,relocated] [--out runs/host_matrix]

Builds the FMUs and UMPSystem.ssp, runs our master's Jacobi (`--algorithm jacobi`, the reference:
libcosim's algorithm) in this process, then each host in a fresh process with each environment:

* fmpy: a plain Jacobi over the SSD's connections through fmpy's FMU2Slave (tests/test_hosts.py's);
* c: the C host tests/hosts/fmi2host.c, compiled here, with the SSD's connections and parameters;
* libcosim: libcosimpy on UMPSystem.ssp as it is; ecos: ecospy on cases/paper_n1000_u0514.ssp;
* container: the FMU Manipulation Toolbox's container of UMPSystem.ssp (its `fmucontainer`), run by
  fmpy (tests/test_container.py's); container-primed: the same with its link variables set to the
  start values of the inputs they feed before initialisation (the toolbox 2.0 sets the inputs it
  finds behind a cut loop to 0 otherwise: docs/hosts.md).

Environments: empty (no variable at all), debian (PATH=/usr/bin:/bin), fake-python3 (a python3 of
another version first on PATH; for the C host also PYTHONHOME and PYTHONPATH at a fake standard
library that ends any interpreter importing it; a Python host would die of those itself), other-venv
(another virtual environment first on PATH, activated) and relocated: FMUs built in a build
environment that is then moved out of reach, run from a fresh virtual environment holding only the
FMUs' requirements and the host's package (the C host with UMPCOSIM_FMU_PYTHON naming that venv's
Python, the one variable the rule needs there). Python hosts always run the same interpreter, by its
path. Prints, and writes to OUT/host_matrix.md, the largest |difference| of the platform's x, y, z
from our Jacobi over the run for each pair, or why the pair did not run.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import textwrap
import venv
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

STEP = 0.05
HOSTS = ("fmpy", "c", "libcosim", "ecos", "container", "container-primed")
ENVS = ("empty", "debian", "fake-python3", "other-venv", "relocated")
PY = f"{sys.version_info[0]}.{sys.version_info[1]}"

# each host script: argv = build folder, stop time, output .npy (platform x, y, z after each step)
FMPY_HOST = """
import sys
sys.path[:0] = [{tests!r}, {root!r}]
from pathlib import Path
import numpy as np
from test_hosts import Unit, run_fmpy
from umpcosim import ssp
build, stop, out = Path(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
system = ssp.read_ssd(Path({root!r}) / "ssp" / "SystemStructure.ssd")
units = [Unit(n, build / "fmu" / Path(c.source).name, Path(out + ".d") / n, c.parameters)
         for n, c in system.components.items()]
rows = run_fmpy(units, [(c.start, c.end) for c in system.connections], stop, {step!r})
columns = [(u.name, o) for u in units for o in u.outputs]
np.save(out, rows[1:, [1 + columns.index(("platform", a)) for a in "xyz"]])
"""

LIBCOSIM_HOST = """
import sys
import numpy as np
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
build, stop, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
log_output_level(CosimLogLevel.WARNING)
execution = CosimExecution.from_ssp_file(build + "/UMPSystem.ssp")
observer = CosimObserver.create_last_value()
execution.add_observer(observer)
platform = execution.slave_index_from_instance_name("platform")
refs = {{v.name.decode(): v.reference for v in execution.slave_variables(platform)}}
n = int(round(stop / {step!r}))
pose = np.empty((n, 3))
for k in range(n):
    assert execution.step(1)
    pose[k] = observer.last_real_values(platform, [refs[a] for a in "xyz"])
np.save(out, pose)
"""

ECOS_HOST = """
import sys
import numpy as np
from ecospy import EcosSimulation
build, stop, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
sim = EcosSimulation(step_size={step!r}, ssp_path=build + "/cases/paper_n1000_u0514.ssp")
sim.init(parameter_set="initialValues")
n = int(round(stop / {step!r}))
pose = np.empty((n, 3))
for k in range(n):
    sim.step()
    pose[k] = [sim.get_real(f"platform::{{a}}") for a in "xyz"]
sim.terminate()
sim.free()
np.save(out, pose)
"""

CONTAINER_HOST = """
import sys
sys.path[:0] = [{tests!r}, {root!r}]
from pathlib import Path
import numpy as np
from fmpy import read_model_description
from test_container import make_container, run_container
from umpcosim import ssp
build, stop, out, primed = Path(sys.argv[1]), float(sys.argv[2]), sys.argv[3], sys.argv[4:] == ["primed"]
import test_container
test_container.STOP, test_container.N_STEPS = stop, int(round(stop / {step!r}))
work = Path(out + ".d")
import shutil
shutil.rmtree(work, ignore_errors=True)
container, log = make_container(build / "UMPSystem.ssp", work / "container")
links = None
if primed:          # the link variables set to the start values of the inputs they feed
    system = ssp.read_ssd(Path({root!r}) / "ssp" / "SystemStructure.ssd")
    starts = {{}}
    for name, comp in system.components.items():
        md = read_model_description(str(build / "fmu" / Path(comp.source).name))
        starts.update({{(name, v.name): float(v.start) for v in md.modelVariables if v.causality == "input"}})
    links = {{f"{{a}}.{{ac}}": starts[(b, bc)] for (a, ac), (b, bc) in ((c.start, c.end) for c in system.connections)}}
try:
    rows = run_container(container, work, links)
except AssertionError as e:       # fewer rows: the child says where the container stopped
    said = [line for line in str(e).splitlines() if "failed" in line] or str(e).splitlines()[-1:]
    raise SystemExit(said[0][:200]) from None
np.save(out, rows[1:])
"""


def _fakes(work: Path) -> dict:
    fake = work / "fake"
    stdlib = fake / "lib" / f"python{PY}"
    (fake / "bin").mkdir(parents=True, exist_ok=True)
    (stdlib / "encodings").mkdir(parents=True, exist_ok=True)
    for f in (stdlib / "os.py", stdlib / "encodings" / "__init__.py"):
        f.write_text('raise SystemExit("the fake standard library was used")\n')
    (fake / "bin" / "python3").write_text("#!/bin/sh\necho 'Python 3.99.0'\n")
    (fake / "bin" / "python3").chmod(0o755)
    other = work / "othervenv"
    if not other.exists():
        venv.EnvBuilder(with_pip=False).create(other)
    return {"fake": fake, "venv": other}


def _environment(name: str, host: str, fakes: dict, fresh: Path | None) -> dict:
    base = {"HOME": os.environ.get("HOME", "/root")}
    if name == "empty":
        return {}
    if name == "debian":
        return dict(base, PATH="/usr/bin:/bin")
    if name == "fake-python3":
        env = dict(base, PATH=f"{fakes['fake']}/bin:/usr/bin:/bin")
        if host == "c":
            env.update(PYTHONHOME=str(fakes["fake"]), PYTHONPATH=str(fakes["fake"] / "lib" / f"python{PY}"))
        return env
    if name == "other-venv":
        return dict(base, PATH=f"{fakes['venv']}/bin:/usr/bin:/bin", VIRTUAL_ENV=str(fakes["venv"]))
    if name == "relocated":
        env = dict(base, PATH="/usr/bin:/bin")
        if host == "c":
            env["UMPCOSIM_FMU_PYTHON"] = str(fresh / "bin" / "python")
        return env
    raise ValueError(name)


def _relocated(work: Path, hosts: list[str]) -> tuple[Path, Path]:
    """(the build of a build environment moved out of reach, a fresh venv with only the requirements
    and the hosts' packages)."""
    from test_packaging import site_folders     # the running interpreter's package folders
    build_env = work / "buildenv"
    if (work / "relocated_build" / "UMPSystem.ssp").exists() and (work / "fresh" / "bin" / "python").exists():
        return work / "relocated_build", work / "fresh"
    shutil.rmtree(build_env, ignore_errors=True)
    shutil.rmtree(work / "buildenv.out-of-reach", ignore_errors=True)
    venv.EnvBuilder(with_pip=False).create(build_env)
    site = next((build_env / "lib").glob("python*/site-packages"))
    (site / "build_deps.pth").write_text("\n".join(site_folders()) + "\n")
    subprocess.run([str(build_env / "bin" / "python"), str(ROOT / "build_fmu.py"), "--out", str(work / "built_there")],
                   check=True, capture_output=True)
    shutil.rmtree(work / "relocated_build", ignore_errors=True)
    shutil.copytree(work / "built_there", work / "relocated_build")
    build_env.rename(work / "buildenv.out-of-reach")
    fresh = work / "fresh"
    shutil.rmtree(fresh, ignore_errors=True)
    venv.EnvBuilder(with_pip=True).create(fresh)
    packages = ["numpy>=1.24", "numba>=0.59", "scipy>=1.10", "fmpy", "pytest"]
    for host in hosts:
        packages += {"libcosim": ["libcosimpy"], "ecos": ["ecospy"], "container": ["fmu-manipulation-toolbox"],
                     "container-primed": ["fmu-manipulation-toolbox"]}.get(host, [])
    subprocess.run([str(fresh / "bin" / "python"), "-m", "pip", "install", "-q", *packages], check=True,
                   capture_output=True)
    return work / "relocated_build", fresh


def _c_host(work: Path) -> Path:
    import fmpy
    exe = work / "fmi2host"
    subprocess.run([os.environ.get("CC") or "cc", "-O2", "-o", str(exe), str(ROOT / "tests" / "hosts" / "fmi2host.c"),
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-ldl"], check=True)
    return exe


def _run_c(exe: Path, build: Path, stop: float, out: Path, env: dict) -> np.ndarray:
    from test_hosts import Unit, write_plan
    from umpcosim import ssp
    system = ssp.read_ssd(ROOT / "ssp" / "SystemStructure.ssd")
    units = [Unit(n, build / "fmu" / Path(c.source).name, out.with_suffix(".d") / n, c.parameters)
             for n, c in system.components.items()]
    columns = write_plan(out.with_suffix(".plan"), units, [(c.start, c.end) for c in system.connections], stop, STEP)
    done = subprocess.run([str(exe), str(out.with_suffix(".plan")), str(out.with_suffix(".csv"))], env=env,
                          capture_output=True, text=True, timeout=3600)
    if done.returncode != 0:
        raise RuntimeError((done.stderr.strip().splitlines() or ["status %d" % done.returncode])[0])
    rows = np.loadtxt(out.with_suffix(".csv"), delimiter=",", ndmin=2)
    return rows[1:, [1 + columns.index(("platform", a)) for a in "xyz"]]


def _run_python(python: Path, script: str, build: Path, stop: float, out: Path, env: dict,
                extra: list[str]) -> np.ndarray:
    path = out.with_suffix(".py")
    path.write_text(textwrap.dedent(script).format(root=str(ROOT), tests=str(ROOT / "tests"), step=STEP))
    done = subprocess.run([str(python), str(path), str(build), repr(stop), str(out.with_suffix(".npy")), *extra], env=env,
                          capture_output=True, text=True, timeout=3600, cwd=out.parent)
    if done.returncode != 0:
        raise RuntimeError((done.stderr.strip().splitlines() or ["status %d" % done.returncode])[-1])
    return np.load(out.with_suffix(".npy"))


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop-time", type=float, default=60.0)
    ap.add_argument("--hosts", default=",".join(HOSTS))
    ap.add_argument("--envs", default=",".join(ENVS))
    ap.add_argument("--out", default="runs/host_matrix")
    args = ap.parse_args(argv)
    hosts, envs = args.hosts.split(","), args.envs.split(",")
    work = Path(args.out).resolve()
    work.mkdir(parents=True, exist_ok=True)
    from umpcosim import build as builder
    from umpcosim.master import Simulation, load_system
    build = work / "build"
    builder.build(build, quiet=True)
    system = load_system(build / "UMPSystem.ssp", workdir=work / "ssp")
    ours = Simulation(system).run(stop_time=args.stop_time, algorithm="jacobi",
                                  keep=["platform.x", "platform.y", "platform.z"], progress=False)["data"][1:]
    fakes = _fakes(work)
    exe = _c_host(work) if "c" in hosts else None
    relocated = _relocated(work, hosts) if "relocated" in envs else (None, None)
    scripts = {"fmpy": FMPY_HOST, "libcosim": LIBCOSIM_HOST, "ecos": ECOS_HOST, "container": CONTAINER_HOST,
               "container-primed": CONTAINER_HOST}
    table = {}
    for host in hosts:
        for env_name in envs:
            where = build if env_name != "relocated" else relocated[0]
            python = Path(sys.executable) if env_name != "relocated" else relocated[1] / "bin" / "python"
            env = _environment(env_name, host, fakes, relocated[1])
            out = work / f"{host}_{env_name}"
            try:
                if host == "c":
                    pose = _run_c(exe, where, args.stop_time, out, env)
                else:
                    pose = _run_python(python, scripts[host], where, args.stop_time, out, env,
                                       ["primed"] if host == "container-primed" else [])
                if pose.shape != ours.shape:
                    raise RuntimeError(f"{pose.shape[0]} steps, not {ours.shape[0]}")
                table[host, env_name] = f"{np.abs(pose - ours).max():.1e} m"
            except (RuntimeError, OSError, subprocess.SubprocessError) as e:
                table[host, env_name] = f"does not run: {str(e)[:160]}"
            print(f"{host:10s} {env_name:14s} {table[host, env_name]}", flush=True)
    lines = [f"largest |platform x, y, z - our master's Jacobi| over {args.stop_time:g} s", "",
             "| host | " + " | ".join(envs) + " |", "|---" * (len(envs) + 1) + "|"]
    lines += [f"| {h} | " + " | ".join(table[h, e] for e in envs) + " |" for h in hosts]
    (work / "host_matrix.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return {f"{h}/{e}": v for (h, e), v in table.items()}


if __name__ == "__main__":
    main()
