"""The slave module of every umpcosim FMU: what pythonfmu's binary loads first.

`python build_fmu.py` packs this file into each FMU as resources/<module>.py, under a module
name unique to the FMU and its build (resources/slavemodule.txt names it), beside the FMU's
script (resources/umpcosim_<model>.py) and the kernels (resources/umpcosim_packed/).

pythonfmu's binary (0.7), for every instance it creates: puts the resources folder at the
front of sys.path, imports the slave module (run once, at the first instance), then reads the
file again and runs it in the module's namespace with fresh local variables, takes the class
found among those locals that derives from a class named Fmi2Slave, and drops one reference to
the module's namespace that it does not own. So this file does its work once, at the import,
and every later run only hands back the class made then, takes the resources folder off
sys.path again and gives the namespace its reference back: nothing is executed or appended per
instance, and findClass keeps as little as it can (_Found).

The import, before anything else:
  1. checks the Python (the minor version the FMU was built with, umpcosim_packed/ENVIRONMENT)
     and, where UMPCOSIM_FMU_PYTHON names a Python executable other than the one running, adds
     that Python's package folders after the running one's (in a host that is not Python the
     FMU's binary, umpcosim/fmi2guard.c, has already started that Python itself);
  2. checks that NumPy is there and notes a warning, logged by every instance, where numba is
     not: one line each, naming the Python, the package and the fix (docs/hosts.md).
     (The FMU's binary has made the Python library's symbols visible to extension modules,
     RTLD_GLOBAL, whichever host loaded the FMU and however.)
  3. loads the kernels and the pythonfmu Python modules packed with them under a package name
     unique to this FMU and build, and runs the FMU's script with them.
It never imports pythonfmu, umpcosim or anything else by a name another FMU or the host could
hold: whatever those have imported is left alone and not used. An error of its own reaches the
host as its message alone (pythonfmu's binary logs the repr of the exception).
"""
import sys

if "Slave" not in globals():         # the import: everything happens here, once

    class _SetupError(ImportError):
        """What the FMU cannot find: its repr, which pythonfmu's binary logs, is the message."""

        def __repr__(self) -> str:
            return str(self)

    def _record(here: str) -> tuple[str | None, list[tuple[str, str, str]]]:
        """umpcosim_packed/ENVIRONMENT: the Python version, and (module, kind, bound) of each requirement."""
        import os
        version, needs = None, []
        with open(os.path.join(here, "umpcosim_packed", "ENVIRONMENT"), encoding="utf-8") as fh:
            for line in fh:
                key, _, value = line.strip().partition(" ")
                if key == "python":
                    version = value
                elif key in ("requires", "recommends", "optional"):
                    module, _, bound = value.partition(" ")
                    needs.append((module, key, bound))
        return version, needs

    def _where() -> str:
        return "Python %s at %s" % (sys.version.split()[0], sys.executable or sys.prefix)

    def _add_chosen_python(model: str, version: str) -> None:
        """The package folders of the Python UMPCOSIM_FMU_PYTHON names, after the running one's."""
        import os
        chosen = os.environ.get("UMPCOSIM_FMU_PYTHON")
        if not chosen:
            return
        if sys.executable and os.path.realpath(chosen) == os.path.realpath(sys.executable):
            return          # the one running (a host that is not Python: the FMU's binary started it)
        if not (os.path.isfile(chosen) and os.access(chosen, os.X_OK)):
            raise _SetupError(f"{model}.fmu: UMPCOSIM_FMU_PYTHON = {chosen} is not an executable file: set it to "
                              f"a Python {version} executable (a virtual environment's bin/python), or unset it")
        import json
        import subprocess
        try:
            done = subprocess.run([chosen, "-E", "-c", "import sys, json; print(json.dumps("
                                   "[list(sys.version_info[:2]), sys.path[1:]]))"],
                                  capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
            (major, minor), folders = json.loads(done.stdout)
        except (OSError, ValueError, subprocess.SubprocessError) as e:
            raise _SetupError(f"{model}.fmu: UMPCOSIM_FMU_PYTHON = {chosen} did not run as a Python ({e}); "
                              "set it to a Python executable, or unset it") from None
        if "%d.%d" % (major, minor) != version:
            raise _SetupError(f"{model}.fmu: UMPCOSIM_FMU_PYTHON = {chosen} is Python {major}.{minor}, and the "
                              f"FMU (and the host) run Python {version}: name a Python {version}, or unset it")
        for folder in folders:
            if folder and folder not in sys.path:
                sys.path.append(folder)

    def _environment(here: str, model: str) -> list[str]:
        """Check the Python and its packages (1, 2 of the docstring); the warnings to log."""
        version, needs = _record(here)
        running = "%d.%d" % sys.version_info[:2]
        if version is not None and version != running:
            raise _SetupError(f"{model}.fmu was built for Python {version} and is loaded into {_where()}: load it "
                              f"into a Python {version} host, or rebuild it with this Python (python build_fmu.py)")
        _add_chosen_python(model, version or running)
        import importlib.util
        pip = (f"{sys.executable} -m pip install " if sys.executable else "pip install ") + " ".join(
            f"'{m}{b}'" for m, _, b in needs)
        warnings = []
        for module, kind, bound in needs:
            if kind == "optional":
                continue              # SciPy: looked for only where it is used (the Cable's static_start)
            try:
                if importlib.util.find_spec(module) is not None:
                    continue
            except (ImportError, ValueError):       # a finder that refuses it, a broken install
                pass
            if kind == "requires":
                raise _SetupError(f"{model}.fmu needs {module}{bound}, which the {_where()} does not have: "
                                  f"install it there ({pip}), or set UMPCOSIM_FMU_PYTHON to a Python {running} "
                                  "executable that has it")
            else:                     # "recommends": numba, which only makes the kernels faster
                warnings.append(f"{model}.fmu: numba is not installed in the {_where()}, so the kernels run "
                                f"uncompiled, {_SLOWER.get(model, 'much')} slower (same results): {pip}")
        return warnings

    def _load() -> type:
        here = _RESOURCES
        import importlib.util
        import os
        packed = os.path.join(here, "umpcosim_packed")
        with open(os.path.join(packed, "BUILD_ID"), encoding="utf-8") as fh:
            build_id = fh.read().strip()                 # "<Model>_<digest>"
        model = build_id.partition("_")[0]
        warnings = _environment(here, model)
        global _MODEL, _PYSTATE_OFFSET, _PACKED
        _MODEL, _PYSTATE_OFFSET, _PACKED = model, None, "_umpcosim_packed_" + build_id
        if os.path.isfile(os.path.join(packed, "PYSTATE")):
            with open(os.path.join(packed, "PYSTATE"), encoding="utf-8") as fh:
                _PYSTATE_OFFSET = int(fh.read().strip(), 16)

        def load(name, path, package=None, **namespace):
            spec = importlib.util.spec_from_file_location(name, path, submodule_search_locations=package)
            module = importlib.util.module_from_spec(spec)
            module.__dict__.update(namespace)
            sys.modules[name] = module
            try:
                spec.loader.exec_module(module)
            except BaseException:
                del sys.modules[name]
                raise
            return module

        try:
            pack = load(_PACKED, os.path.join(packed, "__init__.py"), [packed])
            for name in ("interface", "datafile", "fmi", "slave"):     # everything, while the files exist
                pack.load(name)
        except ImportError as e:
            if isinstance(e, _SetupError) or not e.name or e.name.startswith("_umpcosim"):
                raise
            first = (str(e).strip().splitlines() or [""])[0]
            raise _SetupError(f"{model}.fmu cannot import {e.name} in the {_where()}: {first}") from None
        pack.slave.STARTUP_WARNINGS[:] = warnings
        script = load(f"_umpcosim_{model.lower()}_{build_id.partition('_')[2]}",
                      os.path.join(here, f"umpcosim_{model.lower()}.py"), packed=pack)
        return getattr(script, model)

    def _off_sys_path() -> None:
        """Take off the front of sys.path the resources folder pythonfmu put there (of this or
        another extraction of this FMU: a folder holding this module's file)."""
        import os
        while sys.path and os.path.isfile(os.path.join(sys.path[0], __name__ + ".py")):
            del sys.path[0]

    def _reference_keeper():
        """A function that adds one reference to an object: Py_IncRef, or a list that holds it."""
        try:
            import ctypes
            incref = ctypes.pythonapi.Py_IncRef
            incref.argtypes, incref.restype = [ctypes.py_object], None
            return incref
        except (ImportError, AttributeError, OSError):
            held = []
            return held.append

    def _hold_py_state(resources: str) -> None:
        """Hold one more reference to the interpreter state of pythonfmu's library, so that the
        process can end cleanly (Linux, once per loaded copy of the library).

        The library keeps its interpreter state in a static std::shared_ptr (its only owner).
        At process exit the C++ exit handlers destroy that shared_ptr, freeing the state, and
        then the library's destructor (finalizePythonInterpreter) assigns nullptr to it again:
        it decrements a counter inside the freed block, which corrupts the heap when the block
        is in one of malloc's bins ("corrupted double-linked list", "free(): corrupted unsorted
        chunks": an abort after all work is done, upstream PythonFMU issue 228). With one more
        reference the exit handler only drops the count to 1 and the destructor releases the
        state, as the library intends. The shared_ptr's offset in the binary is recorded at
        build time (umpcosim_packed/PYSTATE); every value is checked before it is touched."""
        import os
        if _PYSTATE_OFFSET is None or not os.path.exists("/proc/self/maps"):
            return
        binary = os.path.realpath(os.path.join(resources, os.pardir, "binaries", "linux64", _MODEL + "_pythonfmu.so"))
        base, end = None, 0
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                fields = line.split(None, 5)
                if len(fields) == 6 and fields[5].strip() == binary:
                    lo, hi = (int(x, 16) for x in fields[0].split("-"))
                    if int(fields[2], 16) == 0 and (base is None or lo < base):
                        base = lo
                    end = max(end, hi)
        if base is None or base in _HELD_STATES:
            return
        import ctypes
        pointer = base + _PYSTATE_OFFSET
        if not base < pointer < end:
            return
        state, control = ctypes.c_void_p.from_address(pointer).value, ctypes.c_void_p.from_address(pointer + 8).value
        if not state or not control:
            return
        vtable = ctypes.c_void_p.from_address(control).value
        use_count = ctypes.c_int.from_address(control + 8)
        if vtable and base <= vtable < end and 1 <= use_count.value < 1000:   # a shared_ptr control block of this library
            use_count.value += 1
            _HELD_STATES.add(base)

    def _repoint(resources: str) -> None:
        """The packed package and its subpackages search this instance's resources folder for
        what they import later (the Cable's physics.statics, imported when a static start asks
        for it) when the folder they were imported from is gone: an earlier extraction of this
        FMU removed after its run, as fmpy's simulate_fmu removes its own."""
        import os
        pack = sys.modules.get(_PACKED)
        if pack is None or all(os.path.isdir(p) for p in pack.__path__):
            return                          # the usual case: nothing to look through
        packed = os.path.join(resources, "umpcosim_packed")
        for name, module in list(sys.modules.items()):
            if (name == _PACKED or name.startswith(_PACKED + ".")) and hasattr(module, "__path__"):
                module.__path__ = [os.path.join(packed, *name.split(".")[1:])]

    def _instance_run(namespace: dict) -> None:
        """pythonfmu's run of this file for an instance: undo what it did to sys.path and give
        the module's namespace back the reference that pythonfmu's findClass releases; point
        the packed package at this instance's resources if its first folder is gone (_repoint)."""
        import os
        if sys.path and os.path.isfile(os.path.join(sys.path[0], __name__ + ".py")):
            _hold_py_state(sys.path[0])    # this instance's resources folder, which pythonfmu put first
            _repoint(sys.path[0])
        _off_sys_path()
        _KEEP_REFERENCE(namespace)

    class _Text:
        """An object whose repr is a string made once."""
        __slots__ = ("text",)

        def __init__(self, text: str):
            self.text = text

        def __repr__(self):
            return self.text

    class _Found(type):
        """The type of _FOUND, what a later run leaves in its locals for pythonfmu's findClass.

        findClass looks, among the classes in those locals, for one whose __mro__ has an entry
        whose repr reads "<class 'X.Fmi2Slave'" after its first, and takes the class the module
        holds under that local's name. For each class in the locals it keeps, and never frees,
        a list made of its __mro__, a new reference to each entry's repr and a bytes copy of
        each repr, and a bytes copy of the name it takes (PythonFMU issue 229). So _FOUND's
        __mro__ (an attribute here: its real one is not changed) is two entries whose reprs
        are made once, the first one empty, and its local's name, S, is one character: the
        bytes copies of those are Python's own empty and one-character bytes. What is left per
        instance is a list of two and one bytes copy of 20 characters (and the resources
        folder's path pythonfmu put on sys.path)."""
        __mro__ = property(lambda cls: _FOUND_MRO)

    # how much slower each FMU's step is without numba (python benchmarks/bench_no_numba.py: 97 ms
    # against 0.23 ms a step for the Cable, 0.16 against 0.006 ms for the Platform)
    _SLOWER = {"Cable": "about 400 times", "Platform": "about 30 times", "Rotor": "about 3 times",
               "Turbine": "about 2 times"}
    _RESOURCES = __file__[:max(__file__.rfind("/"), __file__.rfind("\\"))]
    _HELD_STATES: set = set()
    Slave = _load()
    S = Slave                        # what pythonfmu's findClass takes from the module (_Found)
    _FOUND_MRO = (_Text(""), _Text("<class 'u.Fmi2Slave'"))
    _FOUND = _Found("S", (), {})
    _KEEP_REFERENCE = _reference_keeper()
    _hold_py_state(_RESOURCES)
    _off_sys_path()
else:                                # a later run (one per instance): nothing is made again
    S = _FOUND                       # pythonfmu then takes the module's S, the class made at the import
    _instance_run(globals())
