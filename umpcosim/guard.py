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
PYTHON = "%d.%d" % sys.version_info[:2]  # the minor version the FMUs are built for: this Python's
# what an FMU needs in the Python it runs in (the same bounds as pyproject.toml's dependencies):
# (module, name, bound, kind, why). The kind says what the FMU's bootstrap does where the module
# is missing: "requires", an error; "recommends", a warning; "optional", nothing until it is used.
REQUIREMENTS = (("numpy", "NumPy", ">=1.24", "requires", "required"),
                ("numba", "numba", ">=0.59", "recommends",
                 "compiles the kernels; without it they run uncompiled, much slower"),
                ("scipy", "SciPy", ">=1.10", "optional", "only for the Cable's static_start"))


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
    lines = ["# read by the FMU's binary (umpcosim/fmi2guard.c); written by umpcosim's build",
             f"model {model}", f"guid {root.get('guid')}",
             f"python {PYTHON}",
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
    lines += [f"  {name}{bound}: {why}" for _, name, bound, _, why in REQUIREMENTS]
    return "\n".join(lines)


def pip_line() -> str:
    return "pip install " + " ".join(f"'{module}{bound}'" for module, _, bound, _, _ in REQUIREMENTS)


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


# --- `umpcosim check-fmu FMU`: whether this machine can run an FMU, by the rule above -----------
# What a Python has of the requirements: run in this Python (_this_python) and, as a script, in
# another one (_probe); {"version", "full", "executable", "found": {module: version or None}}.
_INSTALLED = """
import importlib.metadata, importlib.util, sys


def installed(modules):
    found = {}
    for name in modules:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):        # a finder that refuses it, a broken install
            spec = None
        version = None
        if spec is not None:
            try:
                version = importlib.metadata.version(name)
            except Exception:
                version = "?"
        found[name] = version
    return {"version": "%d.%d" % sys.version_info[:2], "full": sys.version.split()[0],
            "executable": sys.executable, "found": found}
"""
PROBE = _INSTALLED + "\nimport json\nprint(json.dumps(installed(sys.argv[1:])))\n"


class CheckError(RuntimeError):
    """The file is not an FMU this module can check."""


def read_fmu_record(fmu: Path) -> dict:
    """The guard's record of an FMU file: model, python, executable."""
    import zipfile
    try:
        with zipfile.ZipFile(fmu) as z:
            text = z.read(f"resources/{RECORD}").decode("utf-8")
    except FileNotFoundError:
        raise CheckError(f"{fmu}: no such file") from None
    except IsADirectoryError:
        raise CheckError(f"{fmu}: is a folder, not an FMU") from None
    except PermissionError:
        raise CheckError(f"{fmu}: cannot be read (permission denied)") from None
    except zipfile.BadZipFile:
        raise CheckError(f"{fmu}: not an FMU (not a zip archive)") from None
    except KeyError:
        raise CheckError(f"{fmu}: not an FMU built by umpcosim (no resources/{RECORD})") from None
    record = {}
    for line in text.splitlines():
        key, _, value = line.partition(" ")
        if key in ("model", "python", "executable", "guid"):
            record[key] = value
    if not {"model", "python"} <= set(record):
        raise CheckError(f"{fmu}: its resources/{RECORD} is incomplete; rebuild it (python build_fmu.py)")
    return record


def _this_python() -> dict:
    namespace: dict = {}
    exec(_INSTALLED, namespace)
    return namespace["installed"]([m for m, *_ in REQUIREMENTS])


def _probe(executable: str) -> dict | None:
    try:
        done = subprocess.run([executable, "-E", "-c", PROBE, *(m for m, *_ in REQUIREMENTS)], capture_output=True,
                              text=True, timeout=120, stdin=subprocess.DEVNULL)
        import json
        return json.loads(done.stdout.strip().splitlines()[-1])
    except (OSError, ValueError, IndexError, subprocess.SubprocessError):
        return None


def _is_executable(path: str | None) -> bool:
    return bool(path) and os.path.isfile(path) and os.access(path, os.X_OK)


def _venv_base(executable: str) -> Path:
    """The installation a Python executable belongs to (pyvenv.cfg's home for a virtual environment)."""
    folder = Path(executable).parent
    for cfg in (folder / "pyvenv.cfg", folder.parent / "pyvenv.cfg"):
        if cfg.is_file():
            for line in cfg.read_text(errors="replace").splitlines():
                key, _, value = line.partition("=")
                if key.strip() == "home" and value.strip():
                    return Path(os.path.realpath(value.strip())).parent
    return Path(os.path.realpath(executable)).parent.parent


def _libpython_of(prefix: Path, soname: str) -> Path | None:
    for pattern in (f"lib/{soname}", f"lib64/{soname}", f"lib/*/{soname}"):
        for hit in sorted(prefix.glob(pattern)):
            return hit
    return None


def _loader_libpython(soname: str) -> Path | None:
    """Where the dynamic loader finds soname: LD_LIBRARY_PATH, then its cache."""
    for folder in filter(None, os.environ.get("LD_LIBRARY_PATH", "").split(":")):
        if (Path(folder) / soname).is_file():
            return Path(folder) / soname
    try:
        listing = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        listing = ""
    for line in listing.splitlines():
        name, _, where = line.strip().partition(" => ")
        if name.split(" ")[0] == soname and "x86-64" in name and Path(where).is_file():
            return Path(where)
    return None


def _verdict(probe: dict | None, python: str, where: str) -> tuple[bool, str]:
    if probe is None:
        return False, f"{where} does not run as a Python"
    if probe["version"] != python:
        return False, f"{where} is Python {probe['full']}, and the FMU needs Python {python}"
    have = probe["found"]
    missing = [name for m, name, _, kind, _ in REQUIREMENTS if kind == "requires" and have.get(m) is None]
    if missing:
        return False, (f"{where} (Python {probe['full']}) has no {', '.join(missing)}; install the requirements "
                       f"there: {probe['executable'] or where} -m {pip_line()}")
    notes = ", ".join(f"{m} {have[m]}" if have.get(m) else f"no {m} ({why})" for m, _, _, _, why in REQUIREMENTS)
    return True, f"runs in {where} (Python {probe['full']}: {notes})"


def check_fmu(fmu: Path) -> tuple[bool, list[str]]:
    """Whether this machine runs the FMU, in this Python and in a host that is not Python, and why not."""
    record = read_fmu_record(Path(fmu))
    python = record["python"]
    lines = [f"{fmu}: the {record['model']} FMU, built for Python {python} by {record.get('executable', '?')}"]
    ok = True
    # a Python host: this one, plus UMPCOSIM_FMU_PYTHON's folders
    this = _this_python()
    chosen = os.environ.get(PYTHON_VARIABLE)
    if chosen and os.path.realpath(chosen) != os.path.realpath(sys.executable):
        extra = _probe(chosen) if _is_executable(chosen) else None
        if extra is None or extra["version"] != python:
            good, text = False, f"{PYTHON_VARIABLE} = {chosen} is not a Python {python} executable"
        else:
            for module, version in extra["found"].items():     # found there, where this one has none
                if this["found"].get(module) is None:
                    this["found"][module] = version
            good, text = _verdict(this, python, f"this Python ({sys.executable}) with {chosen}'s packages")
    else:
        good, text = _verdict(this, python, f"this Python ({sys.executable})")
    ok &= good
    lines.append(f"  in a Python host like this one: {text if good else 'cannot run: ' + text}")
    # any other host: the rule's choice
    soname = f"libpython{python}.so.1.0"
    if chosen:
        how, executable = PYTHON_VARIABLE, chosen
    elif _is_executable(record.get("executable")):
        how, executable = "the Python that built the FMU", record["executable"]
    else:
        how, executable = "the system's", None
    if executable is not None:
        if not _is_executable(executable):
            good, text = False, f"{PYTHON_VARIABLE} = {executable} is not an executable file"
        elif _libpython_of(_venv_base(executable), soname) is None:
            good, text = False, (f"{executable} ({how}) has no {soname} under {_venv_base(executable)}/lib: a host "
                                 f"that is not Python needs a Python built with its shared library; set "
                                 f"{PYTHON_VARIABLE} to one")
        else:
            good, text = _verdict(_probe(executable), python, f"{executable} ({how})")
    else:
        library = _loader_libpython(soname)
        home = None
        if library is not None:
            for up in Path(os.path.realpath(library)).parents:
                if (up / "lib" / f"python{python}" / "os.py").is_file():
                    home = up
                    break
        if library is None:
            good, text = False, (f"no {soname} where the dynamic loader looks, and the Python that built the FMU "
                                 f"({record.get('executable', '?')}) is not here: set {PYTHON_VARIABLE} to a "
                                 f"Python {python} executable that has the requirements")
        elif home is None:
            good, text = False, f"{library} has no standard library of Python {python} above it"
        else:
            program = home / "bin" / f"python{python}"
            good, text = _verdict(_probe(str(program)), python, f"{program} ({how}, {library})")
    ok &= good
    lines.append(f"  in a host that is not Python: {text if good else 'cannot run: ' + text}")
    return ok, lines
