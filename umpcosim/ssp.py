"""The SSP system description: written from the variable declarations, read back by the master.

`ssp/SystemStructure.ssd` (components, connectors with units, connections, parameter
bindings, DefaultExperiment with the step size libcosim reads) and the default parameter
files `ssp/parameters/<instance>.ssv` are generated here (`python build_fmu.py --ssp-only`),
and so is each variant of the system, `ssp/variants/<variant>/`: another mooring layout
(umpcosim.moorings: `bridle`, `spread`, each line an instance of Cable.fmu on its own attachment
group of the platform) and/or the physical Turbine.fmu as the rotor (`turbine`, `bridle-turbine`,
...); a test checks that the committed files match. `write_layout` writes any set of lines on
the platform's groups as such a folder, the variants as well as a layout `umpcosim import-moordyn`
reads from a MoorDyn file. Named cases are SSV files in `ssp/cases/`
whose parameter names are `instance.variable`, or a bare `variable` that sets it on every
component that has it.
"""
from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from . import moorings
from .packed import interface

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "osp": "https://opensimulationplatform.com/SSP/1.0",
}
for _p, _u in NS.items():
    ET.register_namespace(_p, _u)

ROTOR_MODELS = {"paper": "Rotor", "turbine": "Turbine"}    # `--rotor`: the rotor instance's FMU
DEFAULT_ROTOR = "paper"


def variant_name(mooring: str = moorings.DEFAULT_LAYOUT, rotor: str = DEFAULT_ROTOR) -> str | None:
    """The variant folder's name of a mooring layout and a rotor (None: the default system), the
    choices that are not the default joined by '-': `turbine`, `bridle`, `spread-turbine`, ..."""
    parts = [v for v, default in ((mooring, moorings.DEFAULT_LAYOUT), (rotor, DEFAULT_ROTOR)) if v != default]
    return "-".join(parts) or None


# variants of the system: {name: (mooring layout, rotor)} for every choice but the default's
VARIANTS = {variant_name(m, r): (m, r) for m in moorings.LAYOUTS for r in ROTOR_MODELS
            if variant_name(m, r) is not None}


def _choice(variant: str | None) -> tuple[str, str]:
    return VARIANTS[variant] if variant else (moorings.DEFAULT_LAYOUT, DEFAULT_ROTOR)


def instances(variant: str | None = None) -> dict[str, str]:
    """{instance: model} of the system, or of one of its VARIANTS, in Gauss-Seidel order: the
    lines, the rotor, the platform."""
    mooring, rotor = _choice(variant)
    return {**{line.instance: "Cable" for line in moorings.LAYOUTS[mooring]}, "rotor": ROTOR_MODELS[rotor],
            "platform": "Platform"}


START_TIME, STOP_TIME, STEP_SIZE = 0.0, 600.0, 0.05
# the one name of every component's ParameterSet: an importer that applies the sets of one name
# (Ecos: init(parameter_set="initialValues")) and one that applies each component's (libcosim,
# our master) both run the system as its files say
PARAMETER_SET = "initialValues"


# The text forms of the SSP's value types (XML Schema 1.0, part 2: xs:double, xs:int,
# xs:boolean), the one reading of a number or Boolean given as text: an SSV attribute, a --set or
# --grid value, a time option. ASCII digits only (no digit separators, no other scripts' digits);
# the whitespace XML collapses (space, tab, CR, LF) may surround it.
_XS_DOUBLE = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|-?INF|NaN")
_XS_INT = re.compile(r"[+-]?[0-9]+")
XS_INT_RANGE = (-2**31, 2**31 - 1)
_XML_SPACE = " \t\r\n"


def xs_double(text: str) -> float:
    """The value of an xs:double's text (ValueError if it is not one; INF, -INF, NaN allowed, +INF not:
    XML Schema 1.0, which the SSP 1.0 schemas use, has it only from 1.1 on)."""
    t = text.strip(_XML_SPACE) if isinstance(text, str) else None
    if t is None or not _XS_DOUBLE.fullmatch(t):
        raise ValueError(f"{text!r} is not an xs:double")
    return float(t)


def xs_int(text: str) -> int:
    """The value of an xs:int's text: ASCII digits with an optional sign, within 32 bits (ValueError)."""
    t = text.strip(_XML_SPACE) if isinstance(text, str) else None
    if t is None or not _XS_INT.fullmatch(t):
        raise ValueError(f"{text!r} is not an xs:int")
    value = int(t)
    if not XS_INT_RANGE[0] <= value <= XS_INT_RANGE[1]:
        raise ValueError(f"{text!r} is outside xs:int's range")
    return value


def xs_boolean(text: str) -> bool:
    """The value of an xs:boolean's text: true, false, 1 or 0 (ValueError)."""
    t = text.strip(_XML_SPACE) if isinstance(text, str) else None
    if t not in ("true", "false", "1", "0"):
        raise ValueError(f"{text!r} is not an xs:boolean")
    return t in ("true", "1")


def _vec(src, dst):
    return [(f"{src}.{a}", f"{dst}.{a}") for a in "xyz"]


# The platform takes the loads' means over its coming step as the force sources predict them
# (`*_next`), which is right for an importer that steps all FMUs from the same instant (Jacobi,
# libcosim). Our Gauss-Seidel master steps the sources first and gives the platform their exact
# means over that very step (`*_mean`) instead (umpcosim.ump, Wiring.mean_for_next; docs/VALIDATION.md).
def line_connections(instance: str, group: int) -> list[tuple[str, str, str, str]]:
    """The connections of a line (a Cable instance) on the platform's attachment group `group`."""
    at = lambda base: interface.attachment_name(base, group)   # noqa: E731
    return [*[("platform", s, instance, d) for s, d in _vec(at("fairlead"), "fairlead")],
            *[("platform", s, instance, d) for s, d in _vec(at("fairlead_velocity"), "fairlead_velocity")],
            *[("platform", s, instance, d) for s, d in _vec(at("fairlead_acceleration"), "fairlead_acceleration")],
            *[(instance, s, "platform", d) for s, d in _vec("fairlead_force_next", at("cable_force"))]]


ROTOR_CONNECTIONS = [
    *[("rotor", s, "platform", d) for s, d in _vec("force_next", "rotor_force")],
    *[("rotor", s, "platform", d) for s, d in _vec("moment_next", "rotor_moment")],
    *[("platform", s, "rotor", d) for s, d in _vec("shaft_axis", "shaft_axis")],
    *[("platform", s, "rotor", d) for s, d in _vec("hub_velocity", "hub_velocity")],
    *[("platform", s, "rotor", d) for s, d in _vec("angular_velocity_inertial", "angular_velocity")],
]


def connections(variant: str | None = None) -> list[tuple[str, str, str, str]]:
    """(start instance, connector, end instance, connector) of the system or a variant."""
    lines = moorings.LAYOUTS[_choice(variant)[0]]
    return [c for line in lines for c in line_connections(line.instance, line.group)] + ROTOR_CONNECTIONS


INSTANCES = instances()
CONNECTIONS = connections()


class SSPError(ValueError):
    """A system description or parameter file that cannot be used, with its place in the file."""


def q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _units_element(parent_tag: str, units: set[str]) -> ET.Element:
    el = ET.Element(q("ssd", "Units")) if parent_tag == "ssd" else ET.Element(q("ssv", "Units"))
    for name in sorted(units):
        unit = ET.SubElement(el, q("ssc", "Unit"), name=name)
        ET.SubElement(unit, q("ssc", "BaseUnit"), {k: str(v) for k, v in interface.UNITS[name].items()})
    return el


def _typed(parent, prefix, var: interface.Var, value=None):
    attrs = {}
    if value is not None:
        attrs["value"] = _fmt(value)
    if var.type == "Real" and prefix == "ssc" and var.unit:
        attrs["unit"] = var.unit
    if var.type == "Real" and prefix == "ssv" and var.unit:
        attrs["unit"] = var.unit
    return ET.SubElement(parent, q(prefix, var.type), attrs)


def ssv_tree(values: dict[str, object], variables: dict[str, interface.Var] | None = None,
             name: str = "parameters") -> ET.ElementTree:
    """An SSV parameter set; units and types come from the declarations where the name is known."""
    root = ET.Element(q("ssv", "ParameterSet"), version="1.0", name=name)
    params = ET.SubElement(root, q("ssv", "Parameters"))
    units = set()
    for key, value in values.items():
        var = (variables or {}).get(key)
        p = ET.SubElement(params, q("ssv", "Parameter"), name=key)
        if var is None:
            kind = ("Boolean" if isinstance(value, bool) else "Integer" if isinstance(value, int)
                    else "String" if isinstance(value, str) else "Real")
            ET.SubElement(p, q("ssv", kind), value=_fmt(value))
        else:
            _typed(p, "ssv", var, value)
            if var.type == "Real" and var.unit:
                units.add(var.unit)
    if units:
        root.append(_units_element("ssv", units))
    ET.indent(root)
    return ET.ElementTree(root)


DESCRIPTION = "Underwater moored platform with a current turbine (Tian, Mao & Song 2018)"


def description(variant: str | None = None) -> str:
    """The SSD's description of the system or a variant."""
    if not variant:
        return DESCRIPTION
    return f"{DESCRIPTION}; variant {variant}: mooring {VARIANTS[variant][0]}, rotor {instances(variant)['rotor']}.fmu"


def layout_tree(components: dict[str, str], wires: list[tuple[str, str, str, str]], what: str) -> ET.ElementTree:
    """An SSD of {instance: model} components (each bound to parameters/<instance>.ssv) and connections."""
    root = ET.Element(q("ssd", "SystemStructureDescription"), version="1.0", name="UMPSystem")
    system = ET.SubElement(root, q("ssd", "System"), name="UMPSystem", description=what)
    elements = ET.SubElement(system, q("ssd", "Elements"))
    units = set()
    for instance, model in components.items():
        comp = ET.SubElement(elements, q("ssd", "Component"), name=instance,
                             type="application/x-fmu-sharedlibrary", source=f"resources/{model}.fmu")
        conns = ET.SubElement(comp, q("ssd", "Connectors"))
        for var in interface.COMPONENTS[model]:
            c = ET.SubElement(conns, q("ssd", "Connector"), name=var.name, kind=var.causality)
            _typed(c, "ssc", var)
            if var.type == "Real" and var.unit:
                units.add(var.unit)
        bindings = ET.SubElement(comp, q("ssd", "ParameterBindings"))
        ET.SubElement(bindings, q("ssd", "ParameterBinding"), source=f"resources/parameters/{instance}.ssv")
    connected = ET.SubElement(system, q("ssd", "Connections"))
    for a, ac, b, bc in wires:
        ET.SubElement(connected, q("ssd", "Connection"), startElement=a, startConnector=ac,
                      endElement=b, endConnector=bc)
    root.append(_units_element("ssd", units))
    exp = ET.SubElement(root, q("ssd", "DefaultExperiment"), startTime=_fmt(START_TIME), stopTime=_fmt(STOP_TIME))
    ann = ET.SubElement(ET.SubElement(exp, q("ssd", "Annotations")), q("ssc", "Annotation"),
                        type="com.opensimulationplatform")
    algo = ET.SubElement(ann, q("osp", "Algorithm"))
    ET.SubElement(algo, q("osp", "FixedStepAlgorithm"), baseStepSize=_fmt(STEP_SIZE))
    ET.indent(root)
    return ET.ElementTree(root)


def write_layout(folder: Path, lines, values: dict[str, dict[str, object]], rotor: str = DEFAULT_ROTOR,
                 what: str = DESCRIPTION) -> list[Path]:
    """Write the system of mooring lines `lines` ((Cable instance, the platform's attachment group),
    ...; in Gauss-Seidel order) with the `rotor` into folder: SystemStructure.ssd and
    parameters/<instance>.ssv, each instance's declared defaults under `values` ({instance: {name:
    value}}). The repository's variants and an imported MoorDyn layout are both written here."""
    folder = Path(folder)
    components = {**{inst: "Cable" for inst, _group in lines}, "rotor": ROTOR_MODELS[rotor], "platform": "Platform"}
    tree = layout_tree(components, [c for inst, group in lines for c in line_connections(inst, group)]
                       + ROTOR_CONNECTIONS, what)
    (folder / "parameters").mkdir(parents=True, exist_ok=True)
    written = [folder / "SystemStructure.ssd"]
    tree.write(written[0], encoding="UTF-8", xml_declaration=True)
    for instance, model in components.items():
        variables = interface.by_name(interface.COMPONENTS[model])
        path = folder / "parameters" / f"{instance}.ssv"
        ssv_tree({**interface.parameters(interface.COMPONENTS[model]), **values.get(instance, {})}, variables,
                 name=PARAMETER_SET).write(path, encoding="UTF-8", xml_declaration=True)
        written.append(path)
    return written


def write_ssp_sources(folder: Path, variant: str | None = None) -> list[Path]:
    """Write SystemStructure.ssd and parameters/<instance>.ssv into folder, and each variant's
    into folder/variants/<variant>/; return the paths."""
    mooring, rotor = _choice(variant)
    lines = [(line.instance, line.group) for line in moorings.LAYOUTS[mooring]]
    written = write_layout(folder, lines, moorings.parameters(mooring), rotor, description(variant))
    if variant is None:
        for name in VARIANTS:
            written += write_ssp_sources(Path(folder) / "variants" / name, name)
    return written


# ------------------------------------------------------------------------------------------------
# Reading
@dataclass
class Component:
    name: str
    source: str
    connectors: dict[str, tuple[str, str, str]]  # name -> (kind, type, unit)
    parameters: dict[str, object] = field(default_factory=dict)


@dataclass
class Connection:
    start: tuple[str, str]
    end: tuple[str, str]
    factor: float = 1.0
    offset: float = 0.0


@dataclass
class System:
    path: Path
    components: dict[str, Component]
    connections: list[Connection]
    start_time: float = START_TIME
    stop_time: float = STOP_TIME
    step_size: float | None = None


def _where(path, el) -> str:
    return f"{path}: <{el.tag.split('}')[-1]} {' '.join(f'{k}={v!r}' for k, v in el.attrib.items())}>"


def _value(el: ET.Element, path) -> object:
    """The typed value of an ssv:Real/Integer/Boolean/String element."""
    tag = el.tag.split("}")[-1]
    raw = el.get("value")
    if raw is None:
        raise SSPError(f"{_where(path, el)}: missing value")
    try:
        if tag == "Real":
            return xs_double(raw)
        if tag == "Integer":
            return xs_int(raw)
        if tag == "Boolean":
            return xs_boolean(raw)
        if tag == "String":
            return raw
    except ValueError:
        raise SSPError(f"{_where(path, el)}: {raw!r} is not a {tag}") from None
    raise SSPError(f"{_where(path, el)}: unsupported parameter type {tag}")


def read_ssv(path: str | Path) -> dict[str, object]:
    """Parameter name -> value from an SSV file."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise SSPError(f"{path}: cannot read parameter set: {e}") from None
    return _parameter_values(root, path)


_SSV_TYPED = {q("ssv", kind) for kind in ("Real", "Integer", "Boolean", "String")}


def _parameter_values(parent: ET.Element, path) -> dict[str, object]:
    """Name -> value of the ssv:Parameter elements under parent (an SSV file's root or an SSD's
    inline ssd:ParameterValues): each has a name and one typed value in the SSV namespace."""
    out = {}
    for p in parent.iter(q("ssv", "Parameter")):
        name = p.get("name")
        typed = [c for c in p if c.tag in _SSV_TYPED]
        if not name or len(typed) != 1:
            raise SSPError(f"{_where(path, p)}: a parameter needs a name and one typed value")
        out[name] = _value(typed[0], path)
    return out


def read_ssd(path: str | Path) -> System:
    """Read an SSD (a file, or a folder holding SystemStructure.ssd) with its parameter bindings.

    Binding sources are resolved relative to the SSD's folder; a `resources/` prefix that does
    not exist there is also looked up without it (the repository's `ssp/` folder holds
    `parameters/` beside the SSD, the packed .ssp holds `resources/parameters/`).
    """
    path = Path(path)
    if path.is_dir():
        path = path / "SystemStructure.ssd"
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise SSPError(f"{path}: cannot read system structure: {e}") from None
    system = root.find(q("ssd", "System"))
    if system is None:
        raise SSPError(f"{path}: no <ssd:System>")
    comps: dict[str, Component] = {}
    elements = system.find(q("ssd", "Elements"))
    for el in (elements if elements is not None else []):
        if el.tag != q("ssd", "Component"):
            continue
        name = el.get("name")
        connectors = {}
        for c in el.iter(q("ssd", "Connector")):
            typed = [t for t in c if t.tag.split("}")[-1] in ("Real", "Integer", "Boolean", "String")]
            kind_type = typed[0].tag.split("}")[-1] if typed else "Real"
            unit = typed[0].get("unit", "") if typed else ""
            connectors[c.get("name")] = (c.get("kind"), kind_type, unit)
        comp = Component(name=name, source=el.get("source", ""), connectors=connectors)
        for b in el.iter(q("ssd", "ParameterBinding")):
            src = b.get("source")
            if src is None:
                inline = b.find(q("ssd", "ParameterValues"))
                values = _parameter_values(inline, path) if inline is not None else {}
            else:
                values = read_ssv(resolve(path.parent, src))
            prefix = b.get("prefix", "")
            for key, value in values.items():
                key = key[len(prefix):] if prefix and key.startswith(prefix) else key
                if connectors and key not in connectors:
                    raise SSPError(f"{_where(path, b)}: parameter {key!r} is not a connector of component {name!r}")
                comp.parameters[key] = value
        comps[name] = comp
    connections = []
    cons = system.find(q("ssd", "Connections"))
    for c in (cons if cons is not None else []):
        a, ac, b, bc = (c.get(k) for k in ("startElement", "startConnector", "endElement", "endConnector"))
        for comp_name, conn in ((a, ac), (b, bc)):
            if comp_name not in comps:
                raise SSPError(f"{_where(path, c)}: unknown component {comp_name!r}")
            if comps[comp_name].connectors and conn not in comps[comp_name].connectors:
                raise SSPError(f"{_where(path, c)}: component {comp_name!r} has no connector {conn!r}")
        (ka, ta, ua), (kb, tb, ub) = (comps[a].connectors.get(ac, ("", "", "")),
                                      comps[b].connectors.get(bc, ("", "", "")))
        if ta and tb and ta != tb:
            raise SSPError(f"{_where(path, c)}: type mismatch, {a}.{ac} is {ta} but {b}.{bc} is {tb}")
        if ka in ("input", "parameter") or kb == "output":
            raise SSPError(f"{_where(path, c)}: a connection runs from an output ({a}.{ac} is {ka}) "
                           f"to an input ({b}.{bc} is {kb})")
        if ua and ub and ua != ub:
            raise SSPError(f"{_where(path, c)}: unit mismatch, {a}.{ac} is in {ua} but {b}.{bc} in {ub}")
        conn = Connection((a, ac), (b, bc))
        lin = c.find(q("ssc", "LinearTransformation"))
        if lin is not None:
            conn.factor = float(lin.get("factor", 1.0))
            conn.offset = float(lin.get("offset", 0.0))
        connections.append(conn)
    out = System(path=path, components=comps, connections=connections)
    exp = root.find(q("ssd", "DefaultExperiment"))
    if exp is not None:
        out.start_time = float(exp.get("startTime", START_TIME))
        out.stop_time = float(exp.get("stopTime", STOP_TIME))
        fixed = exp.find(f".//{q('osp', 'FixedStepAlgorithm')}")
        if fixed is not None:
            out.step_size = float(fixed.get("baseStepSize"))
    if out.step_size is not None and not (math.isfinite(out.step_size) and out.step_size > 0):
        raise SSPError(f"{path}: step size {out.step_size!r} must be positive")
    return out


def resolve(folder: Path, source: str) -> Path:
    p = folder / source
    if not p.exists() and source.startswith("resources/"):
        alt = folder / source[len("resources/"):]
        if alt.exists():
            return alt
    return p


def units_of(system: System) -> dict[str, str]:
    """instance.variable -> unit of every output of the system (from the SSD's connectors)."""
    return {f"{c}.{n}": unit for c, comp in system.components.items()
            for n, (kind, _t, unit) in comp.connectors.items() if kind == "output"}
