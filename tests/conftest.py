"""Shared fixtures: the FMUs are built once per test session into a temporary folder."""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="session")
def build_fmu():
    """The build code (umpcosim/build.py; `python build_fmu.py` is its command-line wrapper)."""
    from umpcosim import build
    return build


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
