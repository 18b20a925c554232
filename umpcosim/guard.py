"""The FMUs' binary: the guard in front of pythonfmu's (umpcosim/fmi2guard.c), its record, and
the rule of which Python an FMU runs in (docs/hosts.md, "Which Python an FMU runs in").

Each FMU's binaries/linux64/<Model>.so is the guard, compiled from umpcosim/fmi2guard.c;
pythonfmu's binary is packed beside it as <Model>_pythonfmu.so, and the guard loads it. The
guard reads resources/umpcosim_guard.txt (written here): the model, its GUID, the Python minor
version, the executable of the Python that built the FMU, pythonfmu's binary and the variable
table (value reference, type, causality, variability, name) it checks every call against.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from . import paths

SOURCE = paths.PACKAGE / "fmi2guard.c"
RECORD = "umpcosim_guard.txt"            # in the FMU's resources/
PYTHON_VARIABLE = "UMPCOSIM_FMU_PYTHON"  # a Python executable the FMU runs in (rule b)
# what an FMU needs in the Python it runs in (the same bounds as pyproject.toml's dependencies)
REQUIREMENTS = (("numpy", "NumPy", ">=1.24", "required"),
                ("numba", "numba", ">=0.59", "compiles the kernels; without it they run uncompiled, much slower"),
                ("scipy", "SciPy", ">=1.10", "only for the Cable's static_start"))


class GuardError(RuntimeError):
    """The guard cannot be compiled here."""


def source_digest() -> str:
    return hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]


def inner_binary(model: str) -> str:
    """pythonfmu's binary in binaries/linux64/, beside the guard."""
    return f"{model}_pythonfmu.so"


def _compiler() -> list[str]:
    cc = os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc"
    words = cc.split()
    if shutil.which(words[0]) is None:
        for name in ("cc", "gcc", "clang"):
            if shutil.which(name):
                return [name]
        raise GuardError("building the FMUs needs a C compiler for their binary (umpcosim/fmi2guard.c), and "
                         f"none was found ({words[0]}, cc, gcc, clang); install one (Debian: apt install gcc)")
    return words


def compile_guard(target: Path) -> Path:
    """Compile fmi2guard.c into target (a shared library for linux64)."""
    digest = source_digest()
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="umpcosim_guard_") as tmp:
        out = Path(tmp) / "guard.so"
        command = [*_compiler(), "-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall", "-Wextra", "-Wl,-z,nodelete",
                   f'-DGUARD_SOURCE_DIGEST="{digest}"', "-o", str(out), str(SOURCE), "-ldl", "-lpthread"]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0 or not out.is_file():
            raise GuardError(f"compiling {SOURCE.name} failed ({' '.join(command[:1])}): "
                             f"{(done.stderr or done.stdout).strip().splitlines()[-1:] or ['no output']}")
        shutil.copy2(out, target)
    return target


def guard_library() -> Path:
    """The compiled guard of the current source: the one in the user cache, compiled there once."""
    digest = source_digest()
    cached = paths.cache_dir() / "guard" / f"fmi2guard-{digest}.so"
    if cached.is_file() and f"umpcosim-guard-digest:{digest}".encode() in cached.read_bytes():
        return cached
    try:
        return compile_guard(cached)
    except OSError:                     # a read-only cache: compile into a temporary folder
        return compile_guard(Path(tempfile.mkdtemp(prefix="umpcosim_guard_")) / cached.name)


def build_python() -> str:
    """The executable of the Python the FMUs are built with (rule c), as the user calls it: a
    virtual environment's own bin/python, not the base interpreter it links to."""
    return os.path.abspath(sys.executable)


def record_text(model: str, model_description: bytes) -> str:
    """resources/umpcosim_guard.txt for a completed model description."""
    root = ET.fromstring(model_description)
    lines = [f"# read by the FMU's binary (umpcosim/fmi2guard.c); written by umpcosim's build",
             f"model {model}", f"guid {root.get('guid')}",
             f"python {sys.version_info[0]}.{sys.version_info[1]}",
             f"executable {build_python()}", f"binary {inner_binary(model)}"]
    for sv in root.find("ModelVariables"):
        typed = sv[0].tag
        lines.append(f"variable {sv.get('valueReference')} {typed} {sv.get('causality', 'local')} "
                     f"{sv.get('variability', 'continuous')} {sv.get('name')}")
    return "\n".join(lines) + "\n"


def requirements_text(python: str) -> str:
    """What the FMU's documentation says it needs."""
    lines = [f"Python {python} (64-bit Linux; for a host that is not Python, one with its shared library "
             f"libpython{python}.so.1.0), with:"]
    lines += [f"  {pip}{bound}: {why}" for _, pip, bound, why in REQUIREMENTS]
    return "\n".join(lines)


def pip_line() -> str:
    return "pip install " + " ".join(f"'{name}{bound}'" for name, _, bound, _ in REQUIREMENTS)


def runtime_rule(python: str) -> list[str]:
    """The rule, as the FMU's documentation states it (paragraphs)."""
    return [
        f"In a Python host (fmpy, libcosimpy, a script): that Python, which must be Python {python}, with the "
        f"packages it has. If {PYTHON_VARIABLE} names a Python {python} executable, that Python's package "
        "folders are added after the host's own.",
        "In a host that is not Python, the FMU starts the first of: (1) the Python executable "
        f"{PYTHON_VARIABLE} names; (2) the Python that built the FMU (recorded in "
        f"resources/{RECORD}), if it is still there; (3) the libpython{python}.so.1.0 the system's dynamic "
        "loader finds, with the standard library of the installation it belongs to. It runs as that "
        "executable runs with -E: its own standard library and site-packages (a virtual environment's own "
        "for a virtual environment's bin/python), none of the host's PYTHON* variables, whatever PATH holds.",
        "Whatever it cannot find (that Python, its shared library, NumPy, numba, SciPy) is one line in the "
        "FMI log naming it and the fix, at error severity (a warning for numba, which only makes it slower), "
        "whether or not the host turned debug logging on. `umpcosim check-fmu FMU` tells whether a machine "
        "can run the FMU, and why not.",
    ]
