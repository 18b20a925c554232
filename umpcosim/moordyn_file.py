"""MoorDyn v2 input files: a run's mooring written for MoorDyn, and a MoorDyn file read as a layout.

`umpcosim export-moordyn` writes the lines of a case (every instance of Cable.fmu in the system
of `--mooring`, each with its own line type, anchor and fairlead) as a MoorDyn v2 input file, so
that MoorDyn can run the same lines driven by the same fairlead motion; `umpcosim import-moordyn`
reads a MoorDyn v2 file (MoorPy's reader) into a layout folder (SystemStructure.ssd and
parameters/*.ssv, written by ssp.write_layout as the repository's variants are) that `umpcosim run
--mooring DIR` runs, or, with `--name`, a file of one line into a case file (`NAME.ssv`) for the
default system. docs/mooring.md has the mapping.

Frames: ours has Y up and Z across; MoorDyn Z up. Both right-handed: (x, y, z)_ours ->
(x, -z, y)_MoorDyn. Depths: our seabed is at Y = -seabed_depth, MoorDyn's at z = -WtrDpth; both put
the still surface at 0.

What a file holds, in MoorDyn's terms:
* a line type per line, named as its instance (`Diam` the volume-equivalent diameter, `Mass/m` in
  air, `EA`, `BA/-zeta` read by its sign as ours, `EI` 0: no bending, `Cd`, `Ca`, `CdAx`, `CaAx`:
  MoorDyn's CdAx is on the circumference as our cd_tangential);
* per line a `Fixed` point (the anchor) and a `Coupled` point (the fairlead, where it is at the
  start: the platform's initial pose carries the body-frame attachment there);
* the options g, rho, WtrDpth, MoorDyn's kBot and cBot (ours are MoorDyn's defaults), dtM and
  tScheme (0.001 s RK2, the settings of the comparison in docs/VALIDATION.md section 2), and with
  a current the steady profile file MoorDyn-C reads beside the input file (`Currents 1`,
  current_profile.txt). All lines share one sea.

Import takes exactly that shape: up to interface.ATTACHMENTS lines, each from a Fixed point to a
Coupled (or Vessel) point, or to a point on one Coupled body, the platform, with zero initial
angles; the k-th line of the file becomes `cable`, `cable2`, ... on the platform's attachment group
k. What it cannot represent is refused by name, in one line (MoorDynFileError): rods, free
(connection) points, clump weights and floats, bodies other than the platform, a line between two
anchors or two fairleads, nonlinear stiffness tables, bending stiffness, more lines than the
platform takes, sections this model has no counterpart of (failure, control, external loads),
wave kinematics, a bathymetry file, a current that is not uniform along +X.
"""
from __future__ import annotations

import contextlib
import io
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import SimulationError
from .packed import interface
from .packed.physics.cable import SEABED_DAMPING, SEABED_STIFFNESS, CableModel

CABLE_MODEL = "Cable"
PLATFORM = "platform"
MAX_LINES = interface.ATTACHMENTS   # the attachment groups Platform.fmu has (fairlead_location, fairlead_location2, ...)
DTM, SCHEME = 0.001, "RK2"          # MoorDyn's step and scheme of the comparison (VALIDATION.md section 2)
# MoorDyn's default kBot and cBot, which our seabed contact uses
KBOT, CBOT = SEABED_STIFFNESS, SEABED_DAMPING
CURRENT_FILE = "current_profile.txt"
UNSUPPORTED_SECTIONS = ("FAILURE", "CONTROL", "EXTERNAL")      # EXTERNAL LOADS among them
# options MoorDyn has that change the physics in a way we cannot follow (Currents is read: a
# uniform profile along +X)
UNSUPPORTED_OPTIONS = {"wavekin": "wave kinematics", "seafloorfile": "a bathymetry file",
                       "seafloor": "a bathymetry file"}


class MoorDynFileError(SimulationError):
    """A MoorDyn file that cannot be read or holds what umpcosim cannot represent (usage error)."""

    exit_status = 2


def to_md(p) -> list[float]:
    """Our inertial frame (Y up) to MoorDyn's (Z up); no negative zeros."""
    return [float(p[0]) + 0.0, -float(p[2]) + 0.0, float(p[1]) + 0.0]


def from_md(p) -> np.ndarray:
    """MoorDyn's frame to ours; no negative zeros."""
    return np.array([float(p[0]) + 0.0, float(p[2]) + 0.0, -float(p[1]) + 0.0])


@dataclass(frozen=True)
class ExportedLine:
    instance: str
    cable: dict           # the cable's full parameters
    model: object         # its CableModel (the values a line type resolves to)
    fairlead: np.ndarray  # inertial, at t0
    anchor: np.ndarray


def lines_of(params: dict[str, dict], models: dict[str, str], rotor: str = "Rotor",
             lines=(("cable", 1),)) -> tuple[list[ExportedLine], dict]:
    """The lines of a system ({instance: model} models, full parameters by instance; lines: each
    Cable instance with the platform's attachment group it hangs from, umpcosim.ump.mooring_lines)
    and the platform's parameters, with each fairlead where the platform's initial pose puts it."""
    from .reference import CoupledSystem
    if not any(model == CABLE_MODEL for model in models.values()) or not lines:
        raise SimulationError("the system has no instance of Cable.fmu: nothing to export")
    system = CoupledSystem(params, rotor, lines)
    k = system.platform.kinematics(system.platform.initial)
    out = []
    for inst, _group in lines:
        p = dict(interface.parameters(interface.CABLE), **params.get(inst, {}))
        model = CableModel.from_parameters(p)
        out.append(ExportedLine(inst, p, model, np.array(system.top(k, inst)[0], dtype=float),
                                np.array(model.anchor, dtype=float)))
    return out, system.p[PLATFORM]


def _r(x: float) -> str:
    return repr(float(x))


def moordyn_step(lines: list[ExportedLine]) -> float:
    """MoorDyn's dtM for the lines: DTM, or less where a node on the seabed needs it. MoorDyn's explicit
    RK2 is stable on the seabed's damping cBot*d*l0 of a node of mass (m' + Ca rho pi d^2/4) l0 only
    for dtM < 2 m_eff / (cBot d); half of that, which for the paper's heavy thin line (8 mm, 1.2 kg/m)
    is 0.52 ms: at 1 ms MoorDyn's line turns to NaN within 0.1 s once it lies on the seabed."""
    step = DTM
    for line in lines:
        m = line.model
        m_eff = m.mu + m.ca_n * m.rho * 0.25 * math.pi * m.diameter ** 2
        step = min(step, m_eff / (CBOT * m.diameter))
    return float(f"{step:.3g}")


def export_text(lines: list[ExportedLine], title: str) -> tuple[str, str | None]:
    """The MoorDyn v2 input file of the lines, and the current profile file's text (None without a
    current). All lines must share the water (g, rho, seabed depth, current)."""
    first = lines[0].cable
    for line in lines[1:]:
        for k in ("gravity", "water_density", "seabed_depth", "current_speed"):
            if line.cable[k] != first[k]:
                raise SimulationError(f"{line.instance}.{k} = {line.cable[k]!r} differs from {lines[0].instance}.{k} = "
                                      f"{first[k]!r}: one MoorDyn file has one sea")
    types, points, rows = [], [], []
    for i, line in enumerate(lines, start=1):
        p = line.cable
        m = line.model
        types.append(f"{line.instance}  {_r(m.diameter)}  {_r(m.mu)}  {_r(m.ea)}  {_r(p['internal_damping'])}  0.0  "
                     f"{_r(m.cd_n)}  {_r(m.ca_n)}  {_r(m.cd_t)}  {_r(m.ca_t)}")
        a, f = to_md(line.anchor), to_md(line.fairlead)
        points.append(f"{2 * i - 1}  Fixed  {_r(a[0])}  {_r(a[1])}  {_r(a[2])}  0  0  0  0")
        points.append(f"{2 * i}  Coupled  {_r(f[0])}  {_r(f[1])}  {_r(f[2])}  0  0  0  0")
        rows.append(f"{i}  {line.instance}  {2 * i - 1}  {2 * i}  {_r(p['length'])}  {m.n}  -")
    current = float(first["current_speed"])
    options = [f"{_r(moordyn_step(lines))}  dtM", f"{SCHEME}  tScheme", f"{_r(first['gravity'])}  g",
               f"{_r(first['water_density'])}  rho", f"{_r(first['seabed_depth'])}  WtrDpth", f"{_r(KBOT)}  kBot",
               f"{_r(CBOT)}  cBot", "0  ICgenDynamic"]
    profile = None
    if current != 0.0:
        options.append("1  Currents")
        depth = float(first["seabed_depth"])
        profile = ("--------------------- MoorDyn steady currents File ----------------------------------\n"
                   f"umpcosim: a uniform current of {current!r} m/s along +X, surface to seabed\n"
                   "z (m), ux (m/s), uy (m/s), uz (m/s)\n"
                   f"{_r(-depth - 1.0)} {_r(current)} 0.0 0.0\n0.0 {_r(current)} 0.0 0.0\n")
    text = "\n".join([
        "--------------------- MoorDyn Input File ------------------------------------",
        f"{title} (written by umpcosim export-moordyn; frames: ours (x, y, z) is MoorDyn's (x, -z, y))",
        "---------------------- LINE TYPES ----------------------------------------------------------------------",
        "TypeName   Diam    Mass/m     EA     BA/-zeta    EI       Cd     Ca     CdAx    CaAx",
        "(name)     (m)     (kg/m)     (N)    (N-s/-)     (N-m^2)  (-)    (-)    (-)     (-)",
        *types,
        "---------------------- POINTS ---------------------------------------",
        "ID   Attachment  X       Y     Z      Mass   Volume  CdA    Ca",
        "(#)   (word/ID) (m)     (m)   (m)    (kg)   (m^3)   (m^2)  (-)",
        *points,
        "---------------------- LINES ----------------------------------------",
        "ID   LineType   AttachA  AttachB  UnstrLen  NumSegs  LineOutputs",
        "(#)   (name)     (ID)     (ID)      (m)       (-)      (-)",
        *rows,
        "---------------------- OPTIONS -----------------------------------------",
        *options,
        "------------------------- need this line --------------------------------------",
        ""])
    return text, profile


# ----------------------------------------------------------------------------------------------
# import

def _sections(text: str) -> list[str]:
    return [re.sub(r"[-\s]+", " ", line).strip().upper() for line in text.splitlines() if line.count("---") > 0]


def _section_rows(text: str, names: tuple[str, ...]) -> list[list[str]]:
    """The table rows (after the two header lines) of the first section whose heading holds one of names."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.count("---") and any(n in line.upper() for n in names):
            rows = []
            j = i + 1
            skip = 0 if "OPTIONS" in line.upper() else 2
            while j < len(lines) and lines[j].count("---") == 0:
                if skip:
                    skip -= 1
                elif lines[j].split():
                    rows.append(lines[j].split())
                j += 1
            return rows
    return []


def read_text(text: str, where: str, current_profile: str | None = None) -> dict:
    """The mooring of a MoorDyn v2 input file (and the text of the current profile beside it, if
    any) as {"lines": [...], "sea": {...}}; MoorDynFileError naming what is not representable."""
    for heading in _sections(text):
        for bad in UNSUPPORTED_SECTIONS:
            if bad in heading:
                raise MoorDynFileError(f"{where}: section {heading.title()!r}: umpcosim has no counterpart of it")
    if _section_rows(text, ("RODS", "ROD LIST", "ROD PROPERTIES")):
        raise MoorDynFileError(f"{where}: rods: umpcosim's lines have no rods")
    for row in _section_rows(text, ("LINE TYPES", "LINE DICTIONARY")):
        try:
            float(row[3].split("|")[0])
        except (IndexError, ValueError):
            raise MoorDynFileError(f"{where}: line type {row[0]}: EA {' '.join(row[3:4])!r} is not a number (a "
                                   "nonlinear tension-strain table?); umpcosim's EA is linear") from None
    options = {row[1].lower(): row[0] for row in _section_rows(text, ("OPTIONS",)) if len(row) >= 2}
    for key, what in UNSUPPORTED_OPTIONS.items():
        if key in options and options[key] not in ("0", "0.0"):
            raise MoorDynFileError(f"{where}: option {key} = {options[key]}: {what} (umpcosim's sea is still, with "
                                   "a uniform current)")
    system = _moorpy_load(text, where)
    bodies = system.bodyList
    coupled_bodies = [b for b in bodies if b.type == -1]
    if len(bodies) > len(coupled_bodies) or len(coupled_bodies) > 1:
        raise MoorDynFileError(f"{where}: {len(bodies)} bodies: umpcosim takes one, the platform, as a Coupled body")
    body = coupled_bodies[0] if coupled_bodies else None
    if body is not None and np.any(np.abs(np.asarray(body.r6[3:], dtype=float)) > 0.0):
        raise MoorDynFileError(f"{where}: body {body.number} has initial angles {np.degrees(body.r6[3:]).tolist()} "
                               "deg: give the platform's pose in umpcosim (platform.initial.*) and the body at zero angles")
    body_points = set(body.attachedP) if body is not None else set()
    kinds = {}
    for pt in system.pointList:
        if pt.number in body_points:
            kinds[pt.number] = "body"
        elif pt.type == 1:
            kinds[pt.number] = "fixed"
        elif pt.type == -1:
            kinds[pt.number] = "coupled"
        else:
            raise MoorDynFileError(f"{where}: point {pt.number} is free (a connection between lines): umpcosim's "
                                   "lines run from an anchor to the platform")
        if pt.number not in body_points and (pt.m != 0.0 or pt.v != 0.0):
            raise MoorDynFileError(f"{where}: point {pt.number} has a mass or volume (a clump weight or float): "
                                   "umpcosim's lines have none")
    if len(system.lineList) > MAX_LINES:
        raise MoorDynFileError(f"{where}: {len(system.lineList)} lines: Platform.fmu takes at most {MAX_LINES} (its "
                               "attachment groups)")
    if not system.lineList:
        raise MoorDynFileError(f"{where}: no lines")
    g = float(options.get("g", options.get("gravity", 9.81)))
    rho = float(options.get("rho", options.get("wtrdnsty", 1025.0)))
    depth = float(options.get("wtrdpth", options.get("wtrdepth", options.get("depth", "nan"))))
    if not math.isfinite(depth):
        raise MoorDynFileError(f"{where}: no water depth (option WtrDpth)")
    current = 0.0
    if options.get("currents", "0") not in ("0", "0.0"):
        current = _uniform_current(current_profile, where)
    lines = []
    for line in system.lineList:
        ends = line.attached
        kinds_ab = [kinds.get(e) for e in ends]
        if sorted(k != "fixed" for k in kinds_ab) != [False, True]:
            raise MoorDynFileError(f"{where}: line {line.number} joins {kinds_ab[0]} point {ends[0]} and "
                                   f"{kinds_ab[1]} point {ends[1]}: a line runs from a Fixed point to the platform")
        anchor_id, fair_id = (ends[0], ends[1]) if kinds_ab[0] == "fixed" else (ends[1], ends[0])
        lt = line.type
        if "Str" in lt:
            raise MoorDynFileError(f"{where}: line type {lt['name']}: a nonlinear tension-strain table; umpcosim's EA is linear")
        if float(lt.get("EI", 0.0)) != 0.0:
            raise MoorDynFileError(f"{where}: line type {lt['name']}: EI = {lt['EI']}: umpcosim's lines have no bending stiffness")
        if "BA" not in lt:
            raise MoorDynFileError(f"{where}: line type {lt['name']}: give all ten columns (BA, EI, Cd, Ca, CdAx, CaAx)")
        anchor_pt = system.pointList[anchor_id - 1]
        fair_pt = system.pointList[fair_id - 1]
        if kinds[fair_id] == "body":
            rel = body.rPointRel[body.attachedP.index(fair_id)]
            attachment = from_md(rel)
            fairlead = from_md(np.asarray(body.r6[:3], dtype=float)) + attachment
        else:
            attachment = None
            fairlead = from_md(fair_pt.r)
        d = float(lt["d_vol"])
        lines.append({
            "name": str(lt["name"]), "anchor": from_md(anchor_pt.r), "fairlead": fairlead, "attachment": attachment,
            "body": None if body is None else from_md(np.asarray(body.r6[:3], dtype=float)),
            "cable": {"length": float(line.L), "segments": int(line.nNodes - 1), "mass_per_length": float(lt["m"]),
                      "diameter": d, "youngs_modulus": modulus(float(lt["EA"]), d),
                      "internal_damping": float(lt["BA"]), "cd_normal": float(lt["Cd"]), "ca_normal": float(lt["Ca"]),
                      "cd_tangential": float(lt["CdAx"]), "ca_tangential": float(lt["CaAx"])}})
    return {"lines": lines, "sea": {"gravity": g, "water_density": rho, "seabed_depth": depth, "current_speed": current}}


def modulus(ea: float, d: float) -> float:
    """The Young's modulus E whose E * (pi d^2 / 4), as the Cable's kernel computes EA
    (CableModel.from_parameters), is ea exactly; of those near ea / (pi d^2 / 4), the one of fewest
    significant digits (an exported E comes back as declared: the division alone carries its last-bit
    error, and a catalogue line's E, itself a quotient, has a neighbour that gives the same EA)."""
    area = 0.25 * np.pi * d ** 2
    x = ea / area
    near, lo, hi = [x], x, x
    for _ in range(4):          # four floats either side
        lo, hi = float(np.nextafter(lo, -np.inf)), float(np.nextafter(hi, np.inf))
        near += [lo, hi]
    for digits in range(1, 18):
        for v in near:
            short = float(f"{v:.{digits}g}")
            if short * area == ea:
                return short
    return x


def _uniform_current(text: str | None, where: str) -> float:
    if text is None:
        raise MoorDynFileError(f"{where}: option Currents is set, and {CURRENT_FILE} is not beside it")
    rows = [r.replace(",", " ").split() for r in text.splitlines()[3:] if r.strip()]
    try:
        values = np.array([[float(x) for x in r[:4]] for r in rows])
    except ValueError:
        raise MoorDynFileError(f"{where}: {CURRENT_FILE}: rows of z, ux, uy, uz expected") from None
    if values.size == 0 or np.any(values[:, 2:] != 0.0) or np.ptp(values[:, 1]) != 0.0:
        raise MoorDynFileError(f"{where}: {CURRENT_FILE}: umpcosim's current is uniform and along +X "
                               "(one ux at every depth, uy = uz = 0)")
    return float(values[0, 1])


def _moorpy_load(text: str, where: str):
    try:
        import moorpy
    except ImportError:
        raise MoorDynFileError("import-moordyn reads MoorDyn files with MoorPy: pip install moorpy") from None
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "input.txt")
        Path(path).write_text(text)
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                system = moorpy.System(file=path)
        except StopIteration:
            raise MoorDynFileError(f"{where}: not a MoorDyn v2 input file MoorPy can read (it ends inside a "
                                   "section)") from None
        except (ValueError, KeyError, IndexError, TypeError, OSError) as e:
            raise MoorDynFileError(f"{where}: not a MoorDyn v2 input file MoorPy can read ({type(e).__name__}: {e})") from None
    return system


def read_file(path: str | Path) -> dict:
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise MoorDynFileError(f"{path}: cannot be read ({e.strerror if isinstance(e, OSError) else e})") from None
    profile = path.parent / CURRENT_FILE
    try:
        current = profile.read_text() if profile.is_file() else None
    except (OSError, UnicodeDecodeError) as e:
        raise MoorDynFileError(f"{profile}: cannot be read ({e.strerror if isinstance(e, OSError) else e})") from None
    return read_text(text, str(path), current)


def _sea_values(mooring: dict, model: str) -> dict[str, object]:
    """The sea's values (g, rho, seabed depth, current) that a model declares."""
    declared = interface.parameters(interface.COMPONENTS[model])
    return {k: v for k, v in mooring["sea"].items() if k in declared}


def _pose(mooring: dict, platform: dict) -> tuple[np.ndarray, object]:
    """The platform's initial position (the Coupled body's, if the lines hang from one) and rotation matrix."""
    from .packed.physics.frames import rotation_matrix
    bodies = [line["body"] for line in mooring["lines"] if line["attachment"] is not None]
    pos = np.array(bodies[0] if bodies else [platform[f"initial.{a}"] for a in "xyz"], dtype=float)
    return pos, np.asarray(rotation_matrix(platform["initial.roll"], platform["initial.yaw"], platform["initial.pitch"]))


def _attachment(line: dict, pos: np.ndarray, r) -> np.ndarray:
    """A line's attachment point in the body frame: a body's point as given, a Coupled point (the
    fairlead at the start) placed on the body by the platform's initial pose: R^T (p - CB)."""
    if line["attachment"] is not None:
        return np.asarray(line["attachment"], dtype=float)
    return r.T @ (np.asarray(line["fairlead"], dtype=float) - pos)


def case_values(mooring: dict, platform: dict, models: dict[str, str]) -> dict[str, object]:
    """A case's parameters (instance.variable: value) for the mooring of one line read by read_file,
    in a system of {instance: model} models whose platform has the parameters `platform` (its initial
    pose turns a Coupled fairlead into the body-frame attachment). The sea's values go to every
    instance that declares them."""
    (line,) = mooring["lines"]
    cables = [inst for inst, model in models.items() if model == CABLE_MODEL]
    if len(cables) != 1:
        raise SimulationError(f"the system has {len(cables)} instances of Cable.fmu; import-moordyn fills one")
    values = {f"{inst}.{k}": v for inst, model in models.items() for k, v in _sea_values(mooring, model).items()}
    for k, v in line["cable"].items():
        values[f"{cables[0]}.{k}"] = v
    for a, x in zip("xyz", line["anchor"]):
        values[f"{cables[0]}.anchor.{a}"] = float(x)
    pos, r = _pose(mooring, platform)
    if line["attachment"] is not None:
        for a, x in zip("xyz", pos):
            values[f"{PLATFORM}.initial.{a}"] = float(x)
    for a, x in zip("xyz", _attachment(line, pos, r)):
        values[f"{PLATFORM}.fairlead_location.{a}"] = float(x)
    return values


def layout_values(mooring: dict, rotor: str = "Rotor") -> tuple[list[tuple[str, int]], dict[str, dict[str, object]]]:
    """The lines and parameters of the layout folder of a mooring read by read_file: ((instance,
    group), ...), the k-th line of the file as `cable`, `cable2`, ... on the platform's attachment
    group k, and {instance: {name: value}} over the declared defaults: each line's properties,
    length, segments and anchor; the platform's attachment points, the top-node masses it carries
    (each line's, as moorings.parameters gives them) and, from a Coupled body, its initial position;
    the sea on every instance that declares it."""
    from .moorings import instance_name
    platform = dict(interface.parameters(interface.PLATFORM))
    pos, r = _pose(mooring, platform)
    lines = [(instance_name(k), k) for k in range(1, len(mooring["lines"]) + 1)]
    values: dict[str, dict[str, object]] = {
        PLATFORM: {**_sea_values(mooring, "Platform"),
                   **({f"initial.{a}": float(x) for a, x in zip("xyz", pos)}
                      if any(line["attachment"] is not None for line in mooring["lines"]) else {})},
        "rotor": _sea_values(mooring, rotor)}
    for (inst, group), line in zip(lines, mooring["lines"]):
        cable = {**_sea_values(mooring, CABLE_MODEL), **line["cable"],
                 **{f"anchor.{a}": float(x) for a, x in zip("xyz", line["anchor"])}}
        values[inst] = cable
        try:
            mass = CableModel.from_parameters({**interface.parameters(interface.CABLE), **cable}).top_node_mass
        except ValueError as e:          # the kernel refuses the line (an anchor below the seabed, ...)
            raise MoorDynFileError(f"line {group} ({inst}): {e}") from None
        loc = interface.attachment_name("fairlead_location", group)
        values[PLATFORM].update({f"{loc}.{a}": float(x) for a, x in zip("xyz", _attachment(line, pos, r))})
        values[PLATFORM][interface.attachment_name("top_node_mass", group)] = float(mass)
    return lines, values


# ----------------------------------------------------------------------------------------------
# the two commands

def _refuse_existing(path: Path, overwrite: bool, option: str) -> None:
    if path.is_dir():
        raise SimulationError(f"{option} {path}: is a folder, not a file")
    if path.exists() and not overwrite:
        raise SimulationError(f"{option} {path}: exists (--overwrite replaces it)")


def export(case: str, sets: list[str] | None, rotor: str, out: str | Path, overwrite: bool = False,
           mooring: str = "single") -> list[Path]:
    """`umpcosim export-moordyn`: the case's lines (of the mooring layout or layout folder
    `mooring`) as a MoorDyn v2 input file `out` (and current_profile.txt beside it for a current).
    Returns the files written."""
    from . import folders
    from .reference import model_name
    from .parameters import parameter_values
    from .runner import plan, system_folder
    from .ump import mooring_lines
    if not str(out).strip():
        raise SimulationError(f"--out {str(out)!r}: an empty file name")
    system, over, _grid = plan(case, sets, system_path=system_folder(rotor, mooring))
    params = parameter_values(system, over)
    models = {inst: model_name(comp) for inst, comp in system.components.items()}
    try:
        lines, _platform = lines_of(params, models, models.get("rotor", "Rotor"), mooring_lines(system))
    except ValueError as e:          # a kernel refused its parameters
        raise SimulationError(str(e)) from None
    title = f"umpcosim case {case}" + (f" with {' '.join(sets)}" if sets else "") + f", mooring {mooring}"
    text, profile = export_text(lines, title)
    out = Path(out)
    _refuse_existing(out, overwrite, "--out")
    if profile is not None:
        _refuse_existing(out.parent / CURRENT_FILE, overwrite, "the current profile")
    if out.parent.exists() and not out.parent.is_dir():
        raise SimulationError(f"--out {out}: {out.parent} is a file, not a folder")
    written = []
    try:
        out.parent.mkdir(parents=True, exist_ok=True)          # as `run --out` makes its folder
        folders.write_whole(out, text)
        written.append(out)
        if profile is not None:
            folders.write_whole(out.parent / CURRENT_FILE, profile)
            written.append(out.parent / CURRENT_FILE)
    except OSError as e:
        raise SimulationError(f"--out {out}: cannot write it ({e.strerror or e})") from None
    return written


def _note(lines: list[tuple[str, int]], where: str) -> str:
    mbl = interface.parameters(interface.CABLE)["breaking_load"]
    names = ", ".join(f"{inst}.breaking_load" for inst, _group in lines)
    return (f"MoorDyn's file gives no breaking load: {names} = {mbl:g} N (the paper's line); give each line's own "
            f"in {where}")


def import_moordyn(path: str | Path, out: str | Path, name: str | None = None,
                   overwrite: bool = False) -> tuple[str, str]:
    """`umpcosim import-moordyn`: the MoorDyn file `path` as the layout folder `out`
    (SystemStructure.ssd and parameters/<instance>.ssv, ssp.write_layout: up to
    interface.ATTACHMENTS lines with the paper's rotor) that `umpcosim run --mooring OUT` runs; with
    `name`, a file of one line as the case file OUT/NAME.ssv for the default system instead (`run
    --case OUT/NAME.ssv`). Returns what was written, with the command that runs it, and a note for
    the user: a MoorDyn file has no breaking load, so the lines keep the declared one."""
    from . import ssp
    mooring = read_file(path)
    if name is not None:
        return _import_case(path, mooring, out, name, overwrite)
    lines, values = layout_values(mooring)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SimulationError(f"--out {out}: is a file, not a folder")
    targets = [out / "SystemStructure.ssd", *[out / "parameters" / f"{inst}.ssv" for inst in values]]
    for target in targets:
        _refuse_existing(target, overwrite, "--out")
    what = (f"{ssp.DESCRIPTION}; mooring of {len(lines)} line{'s' if len(lines) > 1 else ''} imported from "
            f"{Path(path).name} by umpcosim import-moordyn")
    try:
        written = ssp.write_layout(out, lines, values, what=what)
        if overwrite:               # a layout of more lines written here before: its other lines' files
            stale = {p.name for p in (out / "parameters").glob("cable*.ssv")} - {p.name for p in written}
            for p in stale:
                (out / "parameters" / p).unlink()
    except OSError as e:
        raise SimulationError(f"--out {out}: cannot write the layout there ({e.strerror or e})") from None
    return (f"wrote {out}/SystemStructure.ssd and {out}/parameters/ ({len(lines)} line{'s' if len(lines) > 1 else ''}: "
            f"{', '.join(inst for inst, _ in lines)}); run it with: umpcosim run --mooring {out}",
            _note(lines, f"{out}/parameters/<line>.ssv or with --set"))


def _import_case(path, mooring: dict, out, name: str, overwrite: bool) -> tuple[str, str]:
    """The one line of a MoorDyn file as the case file OUT/NAME.ssv of the default system."""
    from . import folders, ssp
    from .reference import model_name
    from .runner import SSP_DIR
    if len(mooring["lines"]) != 1:
        raise MoorDynFileError(f"--name {name}: a case file holds one line for the default system, and {path} has "
                               f"{len(mooring['lines'])}: leave --name out to write the layout folder {out}")
    system = ssp.read_ssd(SSP_DIR)
    models = {inst: model_name(comp) for inst, comp in system.components.items()}
    platform = dict(interface.parameters(interface.COMPONENTS[models[PLATFORM]]),
                    **system.components[PLATFORM].parameters)
    values = case_values(mooring, platform, models)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise SimulationError(f"--name {name!r}: letters, digits, '_', '.' and '-' only")
    target = Path(out) / f"{name}.ssv"
    _refuse_existing(target, overwrite, "--out")
    tree = ssp.ssv_tree(values, name=name)
    import xml.etree.ElementTree as ET
    text = '<?xml version="1.0" encoding="UTF-8"?>\n' + \
        f"<!-- imported by umpcosim import-moordyn from {Path(path).name} -->\n" + ET.tostring(tree.getroot(), encoding="unicode") + "\n"
    try:
        Path(out).mkdir(parents=True, exist_ok=True)
        folders.write_whole(target, text)
    except OSError as e:
        raise SimulationError(f"--out {out}: cannot write {target.name} there ({e.strerror or e})") from None
    return f"wrote {target}; run it with: umpcosim run --case {target}", _note((("cable", 1),), "the case file")
