"""Build the FMUs and the SSP archives (`python build_fmu.py` in a checkout, `umpcosim build`).

    python build_fmu.py [--out build] [--ssp-only | --cross-check DIR]

writes OUT/fmu/Platform.fmu, Cable.fmu, Rotor.fmu, Turbine.fmu, OUT/UMPSystem.ssp
(SystemStructure.ssd at its root, resources/*.fmu of the FMUs it names, resources/parameters/*.ssv),
OUT/variants/VARIANT.ssp likewise for every variant of the system (ssp/variants/VARIANT/: another
mooring layout, the physical turbine in place of the paper's rotor, or both) and OUT/cases/CASE.ssp
for every named case (ssp/cases/CASE.ssv as the bindings; not in the runner's cache build). Each
FMU packs umpcosim/packed/ (the physics kernels, the declarations, the pythonfmu adapter, the
state format) and pythonfmu's Python modules under a package name
unique to that FMU and build, so FMUs loaded into one Python interpreter never share, or fight
over, a copy, nor use the host's pythonfmu. Its slave module is the bootstrap
fmu_src/umpcosim_boot.py (under a per-build name too). Its binary is the guard
(umpcosim/fmi2guard.c, umpcosim/guard.py), which chooses the Python the FMU runs in by one
rule, checks every call of the host and forwards it to pythonfmu's binary, packed beside it
(docs/hosts.md).

pythonfmu writes no units and an incomplete ModelStructure; this script completes the model
description from the one declaration of each variable (umpcosim/packed/interface.py):
UnitDefinitions and the unit of every Real that declares one (and the display unit of angles
and angular rates, degrees: interface.DISPLAY_UNITS), descriptions, Outputs and InitialUnknowns with
their dependencies, and a documentation/ folder with the equations and the variable table.
"""
from __future__ import annotations

import hashlib
import html
import os
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from . import guard, paths, ssp
from .parameters import case_names
from .packed import interface

PACKED = paths.PACKAGE / "packed"          # what each FMU packs (umpcosim/packed/__init__.py)
SCRIPTS = {m: c.script for m, c in interface.DECLARATIONS.items()}   # each FMU's slave in fmu_src/
BOOTSTRAP = "umpcosim_boot.py"   # the slave module of every FMU (fmu_src/umpcosim_boot.py explains why)
# pythonfmu's Python modules a slave needs, packed with the kernels (umpcosim/packed/fmi.py)
PYTHONFMU_MODULES = ("_version.py", "default_experiment.py", "enums.py", "fmi2slave.py", "logmsg.py", "variables.py")
KERNEL = {m: c.kernel for m, c in interface.DECLARATIONS.items()}     # and its physics module


def sources_digest() -> str:
    """Hash of everything an FMU is made of; a change anywhere means a rebuild."""
    h = hashlib.sha256()
    files = (sorted(PACKED.rglob("*.py")) + [paths.FMU_SRC_DIR / s for s in SCRIPTS.values()]
             + [paths.FMU_SRC_DIR / BOOTSTRAP, Path(__file__), guard.SOURCE, Path(guard.__file__)])
    for f in files:
        h.update(f.relative_to(PACKED).as_posix().encode() if f.is_relative_to(PACKED) else f.name.encode())
        h.update(f.read_bytes())
    import pythonfmu
    h.update(pythonfmu.__version__.encode())
    h.update(environment_record().encode())    # the Python the FMUs are bound to
    return h.hexdigest()[:16]


def is_stale(out: Path, cases: bool = False) -> bool:
    stamp = Path(out) / "fmu" / "BUILD_ID"
    fmus = [Path(out) / "fmu" / f"{m}.fmu" for m in SCRIPTS]
    ssp_file = Path(out) / "UMPSystem.ssp"
    cases = [Path(out) / "cases" / f"{c}.ssp" for c in case_names()] if cases else []
    return not (stamp.exists() and stamp.read_text().strip() == sources_digest()
                and all(f.exists() for f in fmus + cases) and ssp_file.exists())


def _unit_definitions(units: set[str]) -> ET.Element:
    el = ET.Element("UnitDefinitions")
    for name in sorted(units):
        u = ET.SubElement(el, "Unit", name=name)
        ET.SubElement(u, "BaseUnit", {k: str(v) for k, v in interface.UNITS[name].items()})
        if name in interface.DISPLAY_UNITS:
            display, factor = interface.DISPLAY_UNITS[name]
            ET.SubElement(u, "DisplayUnit", name=display, factor=repr(factor))
    return el


def complete_model_description(xml_bytes: bytes, model: str) -> bytes:
    """Add units, model structure and experiment to what pythonfmu wrote."""
    root = ET.fromstring(xml_bytes)
    root.set("description", f"{root.get('description') or interface.DESCRIPTIONS[model]}. Needs Python {guard.PYTHON} "
             f"with {', '.join(n + b for _, n, b, _, _ in guard.REQUIREMENTS)} (documentation/index.html says "
             "which Python it runs in)")
    decl = interface.by_name(interface.COMPONENTS[model])
    variables = root.find("ModelVariables")
    index, units = {}, set()
    for i, sv in enumerate(variables, start=1):
        var = decl[sv.get("name")]
        index[var.name] = i
        sv.set("description", var.description)
        typed = sv[0]
        if var.type == "Real" and var.unit:
            typed.set("unit", var.unit)
            if var.unit in interface.DISPLAY_UNITS:
                typed.set("displayUnit", interface.DISPLAY_UNITS[var.unit][0])
            units.add(var.unit)
        if var.causality == "parameter":
            sv.set("initial", "exact")
    # element order of fmiModelDescription: CoSimulation, UnitDefinitions, ..., LogCategories, DefaultExperiment
    pos = list(root).index(root.find("CoSimulation")) + 1
    root.insert(pos, _unit_definitions(units))
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs = [v for v in interface.COMPONENTS[model] if v.causality == "output"]
    feedthrough = interface.DEPENDENCIES[model]   # output -> the inputs it reacts to between steps
    out_el = ET.SubElement(structure, "Outputs")
    init_el = ET.SubElement(structure, "InitialUnknowns")
    for v in outputs:
        deps = " ".join(str(i) for i in sorted(index[name] for name in feedthrough.get(v.name, ())))
        ET.SubElement(out_el, "Unknown", index=str(index[v.name]), dependencies=deps)
        ET.SubElement(init_el, "Unknown", index=str(index[v.name]))
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="UTF-8", xml_declaration=False)


def documentation(model: str, folder: Path) -> Path:
    """documentation/index.html: the kernel's equations (its docstring) and the variable table."""
    import importlib
    kernel = importlib.import_module(f"umpcosim.packed.physics.{KERNEL[model]}")
    rows = "\n".join(
        f"<tr><td><code>{html.escape(v.name)}</code></td><td>{v.causality}</td><td>{v.type}</td>"
        f"<td>{html.escape(v.unit)}</td><td>{html.escape(str(v.start))}</td>"
        f"<td>{html.escape(v.range_text()) if v.causality == 'parameter' and v.type in ('Real', 'Integer') else ''}</td>"
        f"<td>{html.escape(v.description)}</td></tr>"
        for v in interface.COMPONENTS[model])
    python = guard.PYTHON
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{model}.fmu</title></head><body>
<h1>{model}.fmu</h1>
<p>{html.escape(interface.DESCRIPTIONS[model])}</p>
<h2>What it needs</h2>
<pre>{html.escape(guard.requirements_text(python))}</pre>
{"".join(f"<p>{html.escape(p)}</p>" for p in guard.runtime_rule(python))}
<h2>Equations</h2>
<pre>{html.escape(kernel.__doc__ or '')}</pre>
<h2>Variables</h2>
<table border="1" cellspacing="0" cellpadding="3">
<tr><th>name</th><th>causality</th><th>type</th><th>unit</th><th>default</th><th>allowed</th><th>description</th></tr>
{rows}
</table>
<p>FMI statuses: a parameter outside its allowed range is logged at error severity at
initialisation and every step is then refused with fmi2Discard; a non-finite input or a
step the physics cannot take is logged and refused with fmi2Discard.</p>
</body></html>
"""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "index.html").write_text(page)
    return folder


def markdown_documentation(model: str) -> str:
    """docs/fmus/<Model>.md: the same content as the FMU's documentation/index.html, for the repository."""
    import importlib
    kernel = importlib.import_module(f"umpcosim.packed.physics.{KERNEL[model]}")
    python = guard.PYTHON
    lines = [f"# {model}.fmu", "", interface.DESCRIPTIONS[model], "",
             "Generated by `python build_fmu.py --ssp-only` from `umpcosim/packed/interface.py` and the "
             f"kernel `umpcosim/packed/physics/{KERNEL[model]}.py`; the FMU carries the same page as "
             "`documentation/index.html`.", "", "## What it needs", "", "```",
             guard.requirements_text(python), "```", "", *(x for p in guard.runtime_rule(python) for x in (p, "")),
             "## Equations", "", "```", (kernel.__doc__ or "").strip(), "```", "",
             "## Variables", "", "| name | causality | type | unit | default | allowed | description |",
             "|---|---|---|---|---|---|---|"]
    for v in interface.COMPONENTS[model]:
        allowed = v.range_text() if v.causality == "parameter" and v.type in ("Real", "Integer") else ""
        lines.append(f"| `{v.name}` | {v.causality} | {v.type} | {v.unit} | {v.start} | {allowed} | "
                     f"{v.description.replace('|', '/')} |")
    lines += ["", "FMI statuses: a parameter outside its allowed range is logged at error severity at "
              "initialisation and every step is then refused with fmi2Discard; a non-finite input or step size, "
              "or a step the physics cannot take, is logged and refused with fmi2Discard.", ""]
    return "\n".join(lines)


def write_markdown_docs(folder: Path) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for model in SCRIPTS:
        path = folder / f"{model}.md"
        path.write_text(markdown_documentation(model))
        paths.append(path)
    return paths


def slave_module(model: str, build_id: str) -> str:
    """The name pythonfmu imports the FMU's bootstrap under: unique to the FMU and the build."""
    return f"_umpcosim_slave_{model.lower()}_{build_id}"


def environment_record() -> str:
    """umpcosim_packed/ENVIRONMENT: the Python an FMU is built for (the bootstrap refuses another
    minor version) and the versions of its requirements it was built and tested with."""
    import importlib.metadata
    lines = ["# The Python this FMU was built with; it needs the same minor version with NumPy (numba, SciPy:\n"
             "# see documentation/index.html). The folders it runs in follow the rule of docs/hosts.md.",
             f"python {guard.PYTHON}"]
    for module, _name, bound, kind, _why in guard.REQUIREMENTS:
        lines.append(f"{kind} {module} {bound}")
        try:
            lines.append(f"built-with {module} {importlib.metadata.version(module)}")
        except importlib.metadata.PackageNotFoundError:
            lines.append(f"built-with {module} none")
    return "\n".join(lines) + "\n"


PYSTATE_SYMBOL = "_ZN12_GLOBAL__N_17pyStateE"   # pythonfmu's static std::shared_ptr<PyState> (PySlaveInstance.cpp)


def static_offset(binary: Path, symbol: str = PYSTATE_SYMBOL) -> int | None:
    """Offset of a 16-byte static object in an ELF64 shared library (from its .symtab), or None."""
    import struct
    data = binary.read_bytes()
    if data[:5] != b"\x7fELF\x02":
        return None
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)]
    for _name, kind, _flags, _addr, offset, size, link, _info, _align, entsize in sections:
        if kind != 2 or not entsize:          # SHT_SYMTAB
            continue
        strtab = sections[link]
        for k in range(size // entsize):
            st_name, _st_info, _other, shndx, value, st_size = struct.unpack_from("<IBBHQQ", data, offset + k * entsize)
            start = strtab[4] + st_name
            if data[start:data.index(b"\0", start)].decode() == symbol and st_size == 16 and shndx:
                return value
    return None


def _pack_pythonfmu(folder: Path) -> None:
    """pythonfmu's Python side (the modules a slave uses), as a subpackage of the packed kernels."""
    import pythonfmu
    src = Path(pythonfmu.__file__).parent
    folder.mkdir()
    for name in PYTHONFMU_MODULES:
        shutil.copy2(src / name, folder / name)
    (folder / "__init__.py").write_text(
        f'"""pythonfmu {pythonfmu.__version__}\'s Python modules, packed with this FMU\'s kernels (umpcosim/packed/fmi.py)."""\n'
        "from ._version import __version__  # noqa: F401\n"
        "from .default_experiment import DefaultExperiment  # noqa: F401\n"
        "from .enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability  # noqa: F401\n"
        "from .fmi2slave import Fmi2Slave  # noqa: F401\n"
        "from .variables import Boolean, Integer, Real, String  # noqa: F401\n")


def build_fmu(model: str, dest: Path, build_id: str) -> Path:
    from pythonfmu import FmuBuilder
    with tempfile.TemporaryDirectory(prefix="umpcosim_build_") as tmp:
        tmp = Path(tmp)
        packed = tmp / "umpcosim_packed"
        shutil.copytree(PACKED, packed, ignore=lambda folder, names: [n for n in names if not (
            n.endswith(".py") or (Path(folder) / n).is_dir()) or n == "__pycache__"])
        (packed / "BUILD_ID").write_text(f"{model}_{build_id}\n")
        (packed / "ENVIRONMENT").write_text(environment_record())
        _pack_pythonfmu(packed / "_pythonfmu")
        doc = documentation(model, tmp / "documentation")
        fmu = FmuBuilder.build_FMU(paths.FMU_SRC_DIR / SCRIPTS[model], dest=dest, project_files=[packed],
                                   documentation_folder=doc, canGetAndSetFMUstate=True,
                                   canSerializeFMUstate=True, needsExecutionTool=True)
        sys.modules.pop(Path(SCRIPTS[model]).stem, None)
        slave = slave_module(model, build_id)
        binary = tmp / f"{model}.so"
        rewritten = tmp / "rewritten.fmu"
        guard_so = guard.guard_library()
        with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(rewritten, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                name = item.filename
                if name.startswith("resources/pythonfmu/"):
                    continue      # pythonfmu's own copy: the slaves use the one packed with the kernels
                data = zin.read(name)
                if name == "modelDescription.xml":
                    data = complete_model_description(data, model)
                    zout.writestr(f"resources/{guard.RECORD}", guard.record_text(model, data))
                elif name == "resources/slavemodule.txt":
                    data = slave.encode()
                elif name == f"binaries/linux64/{model}.so":
                    binary.write_bytes(data)
                    offset = static_offset(binary)
                    if offset is not None:    # for the bootstrap's exit fix (fmu_src/umpcosim_boot.py)
                        zout.writestr("resources/umpcosim_packed/PYSTATE", f"{offset:#x}\n")
                    # pythonfmu's binary beside the guard, which is what hosts load
                    zout.writestr(f"binaries/linux64/{guard.inner_binary(model)}", data)
                    data = guard_so.read_bytes()
                zout.writestr(item, data)
            zout.write(paths.FMU_SRC_DIR / BOOTSTRAP, f"resources/{slave}.py")
        shutil.move(rewritten, fmu)
    return Path(fmu)


def ssd_models(folder: Path) -> set[str]:
    """The FMUs (model names) the SSD in folder names."""
    return {Path(c.source).stem for c in ssp.read_ssd(Path(folder) / "SystemStructure.ssd").components.values()}


def build_ssp(out: Path, fmus: dict[str, Path], src: Path | None = None, name: str = "UMPSystem.ssp") -> Path:
    """An SSP archive of the SSD in src (default ssp/), with the FMUs it names and its parameter files."""
    src = Path(src) if src is not None else paths.SSP_DIR
    used = ssd_models(src)
    target = out / name
    target.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(src / "SystemStructure.ssd", "SystemStructure.ssd")
        for model, fmu in fmus.items():
            if model in used:
                z.write(fmu, f"resources/{model}.fmu")
        for ssv in sorted((src / "parameters").glob("*.ssv")):
            z.write(ssv, f"resources/parameters/{ssv.name}")
    return target


CASE_PARAMETER_SET = ssp.PARAMETER_SET   # the one ParameterSet name of every component in a case SSP, as in every SSP


def case_parameters(case: str) -> dict[str, dict]:
    """{instance: {variable: value}} of a named case (ssp/cases/CASE.ssv) over the SSD's bindings,
    with platform.top_node_mass the case's cable's (what our master copies at initialisation and
    an SSP importer cannot)."""
    from . import parameters
    from .packed.physics.cable import CableModel
    system = ssp.read_ssd(paths.SSP_DIR / "SystemStructure.ssd")
    case_values = parameters.overrides(system, case, None)
    values = parameters.parameter_values(system, case_values)
    models = {name: Path(comp.source).stem for name, comp in system.components.items()}
    cable = next(n for n, m in models.items() if m == "Cable")
    platform = next(n for n, m in models.items() if m == "Platform")
    if "top_node_mass" not in case_values.get(platform, {}):
        full = dict(interface.parameters(interface.CABLE), **values[cable])
        values[platform]["top_node_mass"] = float(CableModel.from_parameters(full).top_node_mass)
    return values


def build_case_ssp(folder: Path, case: str, fmus: dict[str, Path]) -> Path:
    """cases/CASE.ssp: the SSD and the same FMUs, with that case's values as the components'
    parameter bindings, every ParameterSet named CASE_PARAMETER_SET, so that an importer that
    applies a set by name (Ecos) and one that applies each component's first (libcosim) both
    run the case as it is."""
    src = paths.SSP_DIR
    system = ssp.read_ssd(src / "SystemStructure.ssd")
    values = case_parameters(case)
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / f"{case}.ssp"
    used = ssd_models(src)
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(src / "SystemStructure.ssd", "SystemStructure.ssd")
        for model, fmu in fmus.items():
            if model in used:
                z.write(fmu, f"resources/{model}.fmu")
        for name, comp in system.components.items():
            variables = interface.by_name(interface.COMPONENTS[Path(comp.source).stem])
            tree = ssp.ssv_tree(values[name], variables, name=CASE_PARAMETER_SET)
            z.writestr(f"resources/parameters/{name}.ssv",
                       ET.tostring(tree.getroot(), encoding="UTF-8", xml_declaration=True))
    return target


def build(out: Path, quiet: bool = False, cases: bool = True) -> dict[str, Path]:
    """Build everything into out/ (with cases/CASE.ssp for every named case unless not cases);
    returns the paths written.

    Files are made in a private folder and renamed into place, so a process reading out/ while
    another rebuilds it sees either the old or the new file, never a half-written one."""
    out = Path(out)
    build_id = sources_digest()
    (out / "fmu").mkdir(parents=True, exist_ok=True)
    if cases:
        (out / "cases").mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".building_", dir=out) as staging:
        staging = Path(staging)
        (staging / "fmu").mkdir()
        made = {model: build_fmu(model, staging / "fmu", build_id) for model in SCRIPTS}
        made["ssp"] = build_ssp(staging, {m: made[m] for m in SCRIPTS})
        for variant in ssp.VARIANTS:
            made[f"variants/{variant}"] = build_ssp(staging / "variants", {m: made[m] for m in SCRIPTS},
                                                    paths.SSP_DIR / "variants" / variant, f"{variant}.ssp")
        for case in case_names() if cases else []:
            made[f"cases/{case}"] = build_case_ssp(staging / "cases", case, {m: made[m] for m in SCRIPTS})
        (staging / "fmu" / "BUILD_ID").write_text(build_id + "\n")
        result = {}
        for key, path in made.items():
            target = out / path.relative_to(staging)
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(path, target)
            result[key] = target
            if not quiet:
                print(f"built {target}")
        os.replace(staging / "fmu" / "BUILD_ID", out / "fmu" / "BUILD_ID")
    return result


def cached_build_dir() -> Path:
    """The folder in the user cache that holds the build of these very sources."""
    return paths.cache_dir() / "fmu" / sources_digest()


def ensure_built(out: Path | None = None, quiet: bool = True) -> Path:
    """Build the FMUs into out (default: cached_build_dir()) if they are missing or older than
    their sources; return the folder of the FMUs (out/fmu)."""
    cached = out is None
    out = Path(out) if out is not None else cached_build_dir()
    if is_stale(out):
        if cached:
            _prune_cache(out.parent)
        if not quiet:
            print(f"building the FMUs into {out} ...", flush=True)
        try:
            build(out, quiet=True, cases=False)
        except OSError as e:
            where = out if out != cached_build_dir() else f"{out} (the FMU cache; set UMPCOSIM_CACHE_DIR to move it)"
            raise BuildError(f"cannot build the FMUs into {where}: {e.strerror or e}") from None
    return out / "fmu"


KEEP_BUILDS = 6   # builds of other source versions kept in the cache (the newest)


def _prune_cache(folder: Path) -> None:
    """Remove all but the KEEP_BUILDS newest builds of other versions from the FMU cache."""
    try:
        builds = sorted((p for p in folder.iterdir() if p.is_dir() and not p.name.startswith(".")),
                        key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in builds[KEEP_BUILDS:]:
        shutil.rmtree(old, ignore_errors=True)


class BuildError(RuntimeError):
    """The FMUs could not be written (a read-only or full cache folder)."""


def regenerate_sources() -> list[Path]:
    """`--ssp-only`: umpcosim/packed/input_starts.py (the inputs' start values, first: the rest
    shows them), ssp/SystemStructure.ssd, ssp/parameters/*.ssv and docs/fmus/*.md of the
    checkout, written again from the declarations (a test checks they are up to date)."""
    root = paths.checkout()
    if root is None:
        raise BuildError("--ssp-only rewrites the sources of a checkout, and this umpcosim is installed "
                         f"({paths.PACKAGE}); run it in a clone of the repository")
    from . import start_values
    starts = start_values.write_module(paths.PACKAGE)
    return [starts] + ssp.write_ssp_sources(root / "ssp") + write_markdown_docs(root / "docs" / "fmus")


# --- The FMI Cross-Check layout (`--cross-check DIR`) -----------------------------------------
# fmus/2.0/cs/PLATFORM/umpcosim/VERSION/MODEL/ with MODEL.fmu, MODEL_in.csv, MODEL_ref.csv,
# MODEL_ref.opt and ReadMe.md per FMU, as the FMI Cross-Check rules (version 4.1) ask and as
# fmpy.cross_check.validate_vendor_repo checks them; the reference is fmpy's run of the FMU on
# MODEL_in.csv, made the way fmpy's cross-check simulates an FMU (docs/hosts.md, "FMI Cross-Check").

CROSS_CHECK_TOOL = "umpcosim"
CROSS_CHECK_ORDER = ("Rotor", "Turbine", "Cable", "Platform")   # the Platform's constant loads take the Rotor's
CROSS_CHECK_STEP = 0.05        # s, the communication step
CROSS_CHECK_STOP = 20.0        # s
CROSS_CHECK_REL_TOL = 1e-4     # _ref.opt's RelTol (the FMUs are fixed-step co-simulation units)
CSV_LIMIT = 1_000_000          # bytes, a CSV of the rules
FMU_LIMIT = 10_000_000         # bytes, an FMU (fmpy's validator)
# the main outputs in MODEL_ref.csv: the rules recommend at most 10 variables
CROSS_CHECK_OUTPUTS = {
    "Platform": ("x", "y", "z", "roll", "yaw", "pitch", "fairlead.x", "fairlead.y", "fairlead.z", "hub.x"),
    "Cable": ("fairlead_force.x", "fairlead_force.y", "fairlead_force.z", "top_tension", "anchor_force.x",
              "anchor_force.y", "anchor_force.z", "shape[10].x", "shape[10].y", "shape[10].z"),
    "Rotor": ("force.x", "force.y", "force.z", "moment.x", "moment.y", "moment.z", "thrust", "torque", "power",
              "inflow_speed"),
    "Turbine": ("force.x", "moment.x", "thrust", "torque", "power", "rotor_speed", "tip_speed_ratio",
                "generator_torque", "electrical_power", "energy"),
}
FAIRLEAD_AMPLITUDE = (0.5, 0.1, 0.0)   # m, the Cable's fairlead motion about its default position
FAIRLEAD_PERIOD = 10.0                 # s


def tool_version() -> str:
    """umpcosim's version: the installed package's, else the FMUs' own."""
    try:
        from importlib.metadata import version
        return version("umpcosim")
    except Exception:  # noqa: BLE001 - a checkout that is not installed
        from .packed.slave import ComponentSlave
        return ComponentSlave.version


def _input_names(model: str) -> list[str]:
    return [v.name for v in interface.COMPONENTS[model] if v.causality == "input"]


def cross_check_inputs(model: str, rotor_loads: dict[str, float] | None = None):
    """MODEL_in.csv's signals (a structured array: time and every input of the FMU).

    Cable: the fairlead moves on an ellipse about its default position (0.5 m in x, 0.1 m in y,
    period 10 s), with the matching velocity and acceleration. Rotor: a fixed unit shaft axis
    along x, the hub at rest, no angular velocity; the Turbine likewise. Platform: constant loads, the Rotor's load at
    t = 0 (rotor_loads: its reference's first row) and the pull of a line that holds the platform
    against its net buoyancy and that thrust."""
    import numpy as np
    names = _input_names(model)
    default = {v.name: float(v.start) for v in interface.COMPONENTS[model] if v.causality == "input"}
    if model == "Platform":
        t = np.array([0.0, CROSS_CHECK_STOP])
    else:
        t = np.arange(int(round(CROSS_CHECK_STOP / CROSS_CHECK_STEP)) + 1) * CROSS_CHECK_STEP
    signals = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in names])
    signals["time"] = t
    for n in names:
        signals[n] = default[n]
    if model == "Cable":
        w = 2 * np.pi / FAIRLEAD_PERIOD
        for c, a in zip("xyz", FAIRLEAD_AMPLITUDE):
            signals[f"fairlead.{c}"] = default[f"fairlead.{c}"] + a * np.sin(w * t)
            signals[f"fairlead_velocity.{c}"] = a * w * np.cos(w * t)
            signals[f"fairlead_acceleration.{c}"] = -a * w * w * np.sin(w * t)
    elif model in ("Rotor", "Turbine"):
        signals["shaft_axis.x"], signals["shaft_axis.y"], signals["shaft_axis.z"] = 1.0, 0.0, 0.0
    elif model == "Platform":
        loads = rotor_loads or {}
        for c in "xyz":
            signals[f"rotor_force.{c}"] = loads.get(f"force.{c}", 0.0)
            signals[f"rotor_moment.{c}"] = loads.get(f"moment.{c}", 0.0)
        net_buoyancy = float(interface.parameters(interface.PLATFORM)["net_buoyancy"])
        signals["cable_force.x"] = -loads.get("force.x", 0.0)
        signals["cable_force.y"] = -net_buoyancy
        signals["cable_force.z"] = -loads.get("force.z", 0.0)
    return signals


def _number(value: float) -> str:
    import math
    value = float(value)
    if not math.isfinite(value):
        raise BuildError(f"a value to write in a cross-check CSV is not finite ({value})")
    return repr(value + 0.0)     # no "-0.0"


def write_cross_check_csv(path: Path, signals) -> Path:
    """A CSV of the rules: quoted names in the first line, time first, unquoted C literals."""
    names = signals.dtype.names
    lines = [",".join(f'"{n}"' for n in names)]
    lines += [",".join(_number(row[n]) for n in names) for row in signals]
    Path(path).write_text("\n".join(lines) + "\n")
    return Path(path)


def cross_check_reference(fmu: Path, in_csv: Path | None, outputs, stop_time: float = CROSS_CHECK_STOP,
                          step_size: float = CROSS_CHECK_STEP):
    """fmpy's run of fmu as fmpy's cross-check simulates one (fmpy.cross_check's simulate):
    the inputs read back from in_csv, fixed step_size, the outputs named."""
    import fmpy
    from fmpy.util import read_csv
    signals = read_csv(str(in_csv)) if in_csv is not None else None
    return fmpy.simulate_fmu(str(fmu), validate=False, step_size=step_size, stop_time=stop_time,
                             input=signals, output=list(outputs))


def _readme(model: str, version: str, platform: str, ref) -> str:
    import fmpy
    import numpy as np
    import pythonfmu
    outputs = [v.name for v in interface.COMPONENTS[model] if v.causality == "output"]
    inputs = _input_names(model)
    chosen = CROSS_CHECK_OUTPUTS[model]
    start = {v.name: v.start for v in interface.COMPONENTS[model]}
    if model == "Platform":
        what = ("The inputs are constant (two rows, 0 s and the stop time): the rotor's load at t = 0 "
                "(`rotor_force`, `rotor_moment`: the first row of the Rotor's reference) and, as `cable_force`, "
                f"the pull of a mooring line that holds the platform against its net buoyancy ({start['net_buoyancy']:g} N "
                "upwards, +y) and that thrust. The platform starts at rest at its default pose and answers with a "
                "slow drift (the hull's loads in the current, which the inputs do not balance) and a roll "
                "oscillation under the rotor's torque.")
    elif model == "Cable":
        a, fairlead = FAIRLEAD_AMPLITUDE, tuple(start[f"fairlead.{c}"] for c in "xyz")
        settled = ref["top_tension"][ref["time"] >= 1.0]
        what = (f"The fairlead moves on an ellipse about its default position ({fairlead[0]:g}, {fairlead[1]:g}, "
                f"{fairlead[2]:g}) m, {a[0]:g} m in x and {a[1]:g} m in y with a period of {FAIRLEAD_PERIOD:g} s: "
                "`fairlead.*` = default + a sin(wt), `fairlead_velocity.*` and `fairlead_acceleration.*` its exact "
                f"derivatives, one row per communication step. The line ({start['length']:g} m, anchor at "
                f"({start['anchor.x']:g}, {start['anchor.y']:g}, {start['anchor.z']:g}) m) starts in its static shape; "
                f"after the first second its top tension follows the motion between {np.min(settled):.0f} and "
                f"{np.max(settled):.0f} N.")
    elif model == "Turbine":
        settled = ref["electrical_power"][-1]
        what = ("The shaft axis is fixed along x (`shaft_axis` = (1, 0, 0)), the hub at rest, no angular "
                f"velocity, one row per communication step. The rotor ({start['rotor_diameter']:g} m) starts at rest "
                f"in the default current of {start['current_speed']:g} m/s, spins up in about a second and then "
                f"holds its optimal tip-speed ratio, {settled:.1f} W of electrical power.")
    else:
        what = ("The shaft axis is fixed along x (`shaft_axis` = (1, 0, 0)), the hub at rest, no angular "
                "velocity, one row per communication step. The rotor answers with its periodic thrust and "
                f"torque ({start['mean_thrust']:g} N and {start['mean_torque']:g} N.m with a "
                f"{100 * start['thrust_ripple']:g} % ripple at the default current of {start['current_speed']:g} m/s).")
    py = guard.PYTHON
    return f"""# {model}.fmu ({CROSS_CHECK_TOOL} {version})

{interface.DESCRIPTIONS[model]}.

One of the FMI 2.0 co-simulation units of umpcosim, a co-simulation of an underwater
moored platform that carries a current turbine (after Tian, Mao & Song 2018, Adv. Mech. Eng.
10(2)); each runs alone. The FMU's `documentation/index.html` gives its equations and every
variable with unit, default and allowed range. All parameters are left at their defaults.

## Inputs (`{model}_in.csv`)

All {len(inputs)} inputs: {", ".join(f"`{n}`" for n in inputs)}; between rows, linear interpolation.
{what}

## Reference (`{model}_ref.csv`, `{model}_ref.opt`)

Made with fmpy {fmpy.__version__} on {platform} (Python {sys.version.split()[0]}) as fmpy's cross-check
simulates an FMU: `fmpy.simulate_fmu` with the inputs read from `{model}_in.csv`, start time 0 s, stop
time {CROSS_CHECK_STOP:g} s, a fixed communication step of {CROSS_CHECK_STEP:g} s, a row at every step.
The FMU integrates internally; `RelTol` is given because the rules require it. The file holds the
main {len(chosen)} of the FMU's {len(outputs)} outputs (the rules recommend at most 10 variables):
{", ".join(f"`{n}`" for n in chosen)}.

## What the FMU needs

It is a pythonfmu {pythonfmu.__version__} FMU: its physics runs in Python. It needs
{guard.requirements_text(py)}
In a Python host it uses that Python (plus the one `UMPCOSIM_FMU_PYTHON` names, if set); in any
other host it starts `UMPCOSIM_FMU_PYTHON` if set, else the Python that built it if it is still
there, else the system's Python {py}; its `documentation/index.html` gives the rule in full. Without
numba the kernels run uncompiled, much slower; numba compiles them on first use (about 10 s) and
keeps them in `~/.cache/umpcosim/numba/`. Only {platform} binaries
were tested. No license check.
"""


def _opt_text() -> str:
    return (f"StartTime, 0.0\nStopTime, {CROSS_CHECK_STOP!r}\nStepSize, {CROSS_CHECK_STEP!r}\n"
            f"RelTol, {CROSS_CHECK_REL_TOL!r}\nOutputIntervalLength, {CROSS_CHECK_STEP!r}\n")


def cross_check_folder(out_dir: Path, model: str, version: str | None = None, platform: str | None = None) -> Path:
    import fmpy
    return (Path(out_dir) / "fmus" / "2.0" / "cs" / (platform or fmpy.platform) / CROSS_CHECK_TOOL
            / (version or tool_version()) / model)


def cross_check(out_dir: Path, fmu_paths: dict[str, Path]) -> dict[str, Path]:
    """Write the FMI Cross-Check layout of every FMU (SCRIPTS) under out_dir (a clone of the
    fmi-cross-check repository or any folder): out_dir/fmus/2.0/cs/PLATFORM/umpcosim/VERSION/MODEL/
    with MODEL.fmu, MODEL_in.csv, MODEL_ref.csv, MODEL_ref.opt and ReadMe.md. Each folder is
    checked with fmpy's validate_test_fmu before it replaces an earlier one of the same version
    (nothing else in out_dir is touched). Returns {model: folder}."""
    import fmpy
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
    out_dir = Path(out_dir)
    platform = fmpy.platform
    if platform not in ("darwin64", "linux32", "linux64", "win32", "win64"):
        raise BuildError(f"the FMI Cross-Check has no platform folder for this machine ({platform})")
    version = tool_version()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".umpcosim_cross_check_", dir=out_dir))
    except OSError as e:
        raise BuildError(f"cannot write the cross-check files into {out_dir}: {e.strerror or e}") from None
    try:
        made, rotor_loads = {}, None
        for model in CROSS_CHECK_ORDER:
            folder = cross_check_folder(staging, model, version, platform)
            folder.mkdir(parents=True)
            fmu = folder / f"{model}.fmu"
            shutil.copy2(fmu_paths[model], fmu)
            if fmu.stat().st_size > FMU_LIMIT:
                raise BuildError(f"{fmu_paths[model]} is larger than the cross-check's {FMU_LIMIT / 1e6:g} MB")
            in_csv = write_cross_check_csv(folder / f"{model}_in.csv", cross_check_inputs(model, rotor_loads))
            try:
                ref = cross_check_reference(fmu, in_csv, CROSS_CHECK_OUTPUTS[model])
            except Exception as e:  # noqa: BLE001 - fmpy's and the FMU's errors: one line
                raise BuildError(f"{model}: the cross-check reference run failed: {e}") from None
            write_cross_check_csv(folder / f"{model}_ref.csv", ref)
            if model == "Rotor":
                rotor_loads = {n: float(ref[n][0]) for n in ref.dtype.names[1:]}
            (folder / f"{model}_ref.opt").write_text(_opt_text())
            (folder / "ReadMe.md").write_text(_readme(model, version, platform, ref))
            for f in (in_csv, folder / f"{model}_ref.csv"):
                if f.stat().st_size > CSV_LIMIT:
                    raise BuildError(f"{f.name} is larger than the cross-check's {CSV_LIMIT / 1e6:g} MB")
            problems = validate_test_fmu(str(folder))
            if problems:
                raise BuildError(f"{model}: fmpy's cross-check validation: {problems[0]}")
            made[model] = folder
        result = {}
        for model in SCRIPTS:
            target = cross_check_folder(out_dir, model, version, platform)
            target.parent.mkdir(parents=True, exist_ok=True)
            if target.exists():       # an earlier layout of this version: out of the way, then replaced
                os.replace(target, staging / f"old_{model}")
            os.replace(made[model], target)
            result[model] = target
        return result
    except OSError as e:
        raise BuildError(f"cannot write the cross-check files into {out_dir}: {e.strerror or e}") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
