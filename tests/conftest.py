"""Shared fixtures: the FMUs are built once per test session into a temporary folder."""
import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def _build_module():
    spec = importlib.util.spec_from_file_location("umpcosim_build_fmu_tests", ROOT / "build_fmu.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def build_fmu():
    return _build_module()


@pytest.fixture(scope="session")
def built(tmp_path_factory, build_fmu):
    """{'Platform': path, 'Cable': path, 'Rotor': path, 'ssp': path} in a session temp folder."""
    out = tmp_path_factory.mktemp("build")
    return build_fmu.build(out, quiet=True)


_EXIT = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


def pytest_unconfigure(config):
    """After the last report: end the process past pythonfmu's exit-time destructors, which can
    abort it after every test has passed (umpcosim.fmu.exit_process; docs/hosts.md, "Ending the process")."""
    if "status" in _EXIT:
        from umpcosim.fmu import exit_process
        exit_process(_EXIT["status"])
