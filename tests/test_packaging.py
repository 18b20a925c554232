"""The package works when installed from a wheel, from any folder.

A wheel is built from this checkout and installed (without its dependencies, which come from
the environment running the tests) into a fresh virtual environment; `umpcosim run` and
`umpcosim sweep` then run in an empty folder. An editable install would hide exactly the bugs
this looks for (data files left out of the wheel, paths into the checkout), so the test
checks that the installed copy is the one that runs.

The dependencies are those of the interpreter running the tests, wherever they are installed:
a virtual environment's site-packages, the base interpreter's, the user's. `venv
--system-site-packages` would not do: made from a virtual environment's Python it exposes the
base interpreter's packages, not that environment's. So the new environment is made without
them and given a .pth file naming the running interpreter's site folders (only the folders: the
.pth files in them, an editable install of umpcosim among them, are not run), written after the
wheel is installed so that pip sees no other umpcosim; the folder of the running environment's
scripts goes at the end of PATH. The FMUs the wheel builds carry their binary's C source
(umpcosim/fmi2guard.c, package data) and compile it there.
"""
from __future__ import annotations

import json
import os
import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

pytestmark = [pytest.mark.fmu, pytest.mark.slow]
ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    base = tmp_path_factory.mktemp("wheel")
    wheels = base / "dist"
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(ROOT)],
                         capture_output=True, text=True, timeout=600)
    if res.returncode != 0 and "No matching distribution" in res.stderr + res.stdout:
        pytest.skip(f"cannot fetch the build backend to build a wheel: {res.stderr.strip()[-300:]}")
    assert res.returncode == 0, res.stderr
    wheel = next(wheels.glob("umpcosim-*.whl"))
    venv = base / "venv"
    # the package only from the wheel; the dependencies from the test environment (module docstring)
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)],
                   check=True, timeout=300, capture_output=True)
    empty = base / "empty"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["UMPCOSIM_CACHE_DIR"] = str(base / "cache")
    env["PATH"] = os.pathsep.join([env.get("PATH", os.defpath), sysconfig.get_path("scripts")])
    site_folder = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                                      cwd=empty, env=env, capture_output=True, text=True, check=True).stdout.strip())
    assert site_folder.is_relative_to(venv), site_folder
    (site_folder / "_umpcosim_test_dependencies.pth").write_text("".join(f + "\n" for f in site_folders()))
    probe = ("import json, sys, fmpy, numpy, pythonfmu, umpcosim\n"
             "print(json.dumps({'umpcosim': umpcosim.__file__, 'fmpy': fmpy.__file__, 'prefix': sys.prefix}))")
    res = subprocess.run([str(python), "-c", probe], cwd=empty, env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    where = json.loads(res.stdout)
    assert Path(where["prefix"]).resolve() == venv.resolve(), where
    return {"venv": venv, "bin": venv / "bin", "empty": empty, "env": env, "cache": base / "cache",
            "package": Path(where["umpcosim"]).parent, "fmpy": Path(where["fmpy"])}


def site_folders() -> list[str]:
    """The site folders the running interpreter imports installed packages from: its
    environment's site-packages (a virtual environment's, and the base interpreter's where that
    environment includes them) and the user's, those that exist."""
    folders = list(site.getsitepackages())
    if site.ENABLE_USER_SITE:
        folders.append(site.getusersitepackages())
    return [f for f in dict.fromkeys(folders) if os.path.isdir(f)]


def test_the_dependencies_are_the_running_environments(installed):
    """fmpy, in the new environment, is the one the tests run with (not one of the base
    interpreter, which a venv made with --system-site-packages from a venv would give)."""
    import fmpy
    assert installed["fmpy"] == Path(fmpy.__file__), (installed["fmpy"], fmpy.__file__)


def test_the_wheel_is_what_runs(installed):
    assert installed["package"].is_relative_to(installed["venv"]), installed["package"]
    assert (installed["package"] / "data" / "ssp" / "SystemStructure.ssd").is_file()
    assert len(list((installed["package"] / "data" / "ssp" / "cases").glob("*.ssv"))) >= 6
    assert (installed["package"] / "data" / "fmu_src" / "umpcosim_cable.py").is_file()
    turbine = installed["package"] / "data" / "ssp" / "variants" / "turbine"
    assert (turbine / "SystemStructure.ssd").is_file() and (turbine / "parameters" / "rotor.ssv").is_file()
    assert (installed["package"] / "data" / "fmu_src" / "umpcosim_turbine.py").is_file()


def test_run_and_sweep_in_an_empty_folder(installed):
    env, empty = installed["env"], installed["empty"]
    umpcosim = str(installed["bin"] / "umpcosim")
    res = subprocess.run([umpcosim, "run", "--stop-time", "5"], cwd=empty, env=env, capture_output=True,
                         text=True, timeout=900)
    assert res.returncode == 0, res.stderr
    out = empty / "runs" / "paper_n1000_u0514"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["stop_time"] == 5.0
    assert (out / "trajectory.png").is_file() and (out / "cable_shape.png").is_file()
    # the FMUs went to the cache: nothing in the current folder but runs/, nothing in site-packages
    assert sorted(p.name for p in empty.iterdir()) == ["runs"]
    assert list((installed["cache"] / "fmu").glob("*/fmu/Cable.fmu"))
    site = Path(sysconfig.get_paths(vars={"base": str(installed["venv"]), "platbase": str(installed["venv"])})
                ["purelib"])
    assert not list(site.rglob("*.fmu")) and not (site / "build_fmu.py").exists()
    res = subprocess.run([umpcosim, "sweep", "--grid", "platform.net_buoyancy=1000,1200", "--stop-time", "2",
                          "--workers", "1", "--no-case-plots", "--out", "sw"], cwd=empty, env=env,
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr
    assert "2 cases, 0 failed" in res.stdout
    assert (empty / "sw" / "sweep.csv").is_file()
    res = subprocess.run([umpcosim, "run", "--rotor", "turbine", "--stop-time", "2", "--no-plots", "--out", "tu"],
                         cwd=empty, env=env, capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr
    assert json.loads((empty / "tu" / "summary.json").read_text())["design"]["energy_J"] > 0.0
    # the built FMUs can be exported from the installed package too
    res = subprocess.run([umpcosim, "build", "--out", "exported"], cwd=empty, env=env, capture_output=True,
                         text=True, timeout=900)
    assert res.returncode == 0, res.stderr
    assert (empty / "exported" / "UMPSystem.ssp").is_file() and (empty / "exported" / "variants" / "turbine.ssp").is_file()
    res = subprocess.run([umpcosim, "build", "--ssp-only"], cwd=empty, env=env, capture_output=True, text=True)
    assert res.returncode == 2 and "checkout" in res.stderr and "Traceback" not in res.stderr
