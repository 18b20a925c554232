"""Shared fixtures: the FMUs are built once per test session into a temporary folder."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


# Tiers: unit (kernels, declarations, docs: no FMU), fmu (each FMU alone through fmpy or its
# slave class), system (the master and the command line), slow (packaging, fuzzing, Dask
# clusters, long runs, the command line abused in processes of its own). `python3 -m pytest`
# runs all but slow; `-m slow` runs the rest; CI runs both. A file's tier is set here; a test
# marked slow is slow whatever its file.
TIERS = {
    "unit": {"test_cable_kernel.py", "test_platform_kernel.py", "test_frames.py", "test_ssp.py", "test_docs.py",
             "test_design.py", "test_equilibrium.py", "test_turbine_kernel.py", "test_parameter_effects.py",
             "test_parameter_coverage.py", "test_oracles_independent.py", "test_line_types.py", "test_recording.py",
             "test_import_graph.py", "test_moorpy_layouts.py", "test_cli_help.py", "test_estimate.py", "test_messages.py", "test_sweep_parts.py", "test_cli_entry.py"},
    "fmu": {"test_fmu_cable.py", "test_fmu_platform.py", "test_fmu_rotor.py", "test_fmu_state.py",
            "test_fmu_errors.py", "test_fmu_turbine.py", "test_fmpy_cli.py", "test_model_description.py", "test_parameter_bounds.py",
            "test_init_checks.py", "test_moordyn.py", "test_moordyn_layouts.py", "test_fuzz.py", "test_model_structure.py", "test_cross_check.py",
            "test_slave_paths.py", "test_fmu_misuse.py", "test_instances.py"},
    "system": {"test_system.py", "test_cli.py", "test_checkpoint.py", "test_checkpoint_format.py", "test_sweep.py",
               "test_libcosim.py", "test_validation_scripts.py", "test_packaging.py", "test_sweep_faults.py", "test_hosts.py",
               "test_design_run.py", "test_start_equilibrium.py", "test_turbine_system.py", "test_fmu_python.py",
               "test_container.py", "test_doc_commands.py", "test_line_types_run.py", "test_moordyn_file.py",
               "test_printed.py", "test_layouts.py", "test_layouts_coupling.py"},
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        name = Path(str(item.fspath)).name
        for tier, files in TIERS.items():
            if name in files:
                item.add_marker(getattr(pytest.mark, tier))


@pytest.fixture(scope="session")
def build_fmu():
    """The build code (umpcosim/build.py; `python build_fmu.py` is its command-line wrapper)."""
    from umpcosim import build
    return build


@pytest.fixture(scope="session")
def built(tmp_path_factory, build_fmu):
    """{'Platform': path, 'Cable': path, 'Rotor': path, 'Turbine': path, 'ssp': path, 'variants/turbine': path}
    in a session temp folder."""
    if "mutmut" in sys.modules:
        return _mutmut_build(build_fmu)
    out = tmp_path_factory.mktemp("build")
    return build_fmu.build(out, quiet=True)


def _mutmut_build(build_fmu) -> dict:
    """Under mutmut every mutant is a test session of its own: its workers share one build of
    these sources (in the temporary folder, made once under a lock) instead of each building
    its own (2-4 s a mutant). The FMUs hold nothing that mutmut mutates."""
    import fcntl
    import json
    import tempfile
    out = Path(tempfile.gettempdir()) / f"umpcosim-mutmut-build-{build_fmu.sources_digest()}"
    out.mkdir(exist_ok=True)
    index = out / "built.json"
    with open(out / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not index.is_file():
            made = build_fmu.build(out, quiet=True)
            index.write_text(json.dumps({k: str(v) for k, v in made.items()}))
    return {k: Path(v) for k, v in json.loads(index.read_text()).items()}


@pytest.fixture
def mount_tmpfs(tmp_path):
    """mount_tmpfs(name, size): tmp_path/name with a tmpfs of that size ("8k", "1m") mounted on
    it, unmounted after the test; the test is skipped where none can be mounted (not root)."""
    mounted = []

    def mount(name: str, size: str) -> Path:
        folder = tmp_path / name
        folder.mkdir()
        if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                                               capture_output=True).returncode != 0:
            pytest.skip("cannot mount a tmpfs here")
        mounted.append(folder)
        return folder

    yield mount
    for folder in mounted:
        subprocess.run(["umount", "-l", str(folder)])


_EXIT = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


def pytest_unconfigure(config):
    """After the last report: end the process past pythonfmu's exit-time destructors, which can
    abort it after every test has passed (umpcosim.fmu.exit_process; docs/hosts.md, "Ending the process").
    Not under mutmut, which runs pytest in its own process and goes on after it (docs/testing.md)."""
    if "status" in _EXIT and "mutmut" not in sys.modules:
        from umpcosim.fmu import exit_process
        exit_process(_EXIT["status"])
