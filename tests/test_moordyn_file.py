"""MoorDyn v2 input files (umpcosim/moordyn_file.py, docs/mooring.md): a case and each mooring
layout exported, read by MoorDyn's own reader and statics, imported back (a layout folder, or a
case file of one line) and run to the same results; every shape the import cannot represent
refused by name."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from umpcosim import moordyn_file as mf
from umpcosim import moorings, parameters, runner, ssp, ump
from umpcosim.packed import interface
from umpcosim.packed.physics.cable import CableModel
from umpcosim.packed.physics.statics import static_shape

moordyn = pytest.importorskip("moordyn")
pytest.importorskip("moorpy")
from test_moordyn import quiet_fd  # noqa: E402 (MoorDyn's console output silenced)

ROOT = Path(__file__).resolve().parent.parent


def cli(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-c", "import sys; from umpcosim.cli import entry; entry(sys.argv[1:])",
                           *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def moordyn_force_at_rest(path: Path, fairlead_md, settle: float) -> np.ndarray:
    """MoorDyn's force of the lines on the coupled point, held still for `settle` s after MoorDyn's
    own static initialisation (which leaves the current out: the time lets the current's drag
    bend the line), in our frame."""
    with quiet_fd():
        system = moordyn.Create(str(path))
        assert system is not None
        err = moordyn.Init(system, list(fairlead_md), [0.0, 0.0, 0.0])
        t, force = 0.0, None
        for _ in range(max(1, int(round(settle / 0.5)))):
            force = moordyn.Step(system, list(fairlead_md), [0.0, 0.0, 0.0], t, 0.5)
            t += 0.5
        moordyn.Close(system)
    assert err == 0
    return mf.from_md(force)


def exported(tmp_path, *args) -> Path:
    out = tmp_path / "lines.dat"
    done = cli("export-moordyn", *args, "--out", str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[0] == f"wrote {out}"
    return out


@pytest.mark.parametrize("args", [[], ["--case", "literal_n1000_u0514", "--set", "current_speed=0"],
                                  ["--set", "cable.segments=40", "--set", "current_speed=0"]])
def test_moordyn_reads_every_exported_file_and_its_statics_agree_with_ours(tmp_path, args):
    """MoorDyn's reader accepts the file; its static line (its own initial-condition solve, the
    current included from current_profile.txt) pulls on the fairlead as our static line does."""
    path = exported(tmp_path, *args)
    text = path.read_text()
    fair_row = next(r for r in text.splitlines() if " Coupled " in r).split()
    fair_md = [float(x) for x in fair_row[2:5]]
    current = "current_speed=0" not in args
    assert (tmp_path / mf.CURRENT_FILE).is_file() == current
    ours_params = dict(interface.parameters(interface.CABLE))
    for a in args:
        if "=" in a:
            k, v = a.split("=")
            ours_params[k.split(".")[-1]] = float(v) if k != "cable.segments" else int(v)
    if "literal_n1000_u0514" in args:
        ours_params["anchor.x"] = 0.25
    model = CableModel.from_parameters(ours_params)
    top = mf.from_md(fair_md)
    r = static_shape(model, top)[0]
    ours = model.fairlead_force(top, np.zeros(3), r, np.zeros_like(r))[0]
    theirs = moordyn_force_at_rest(path, fair_md, 40.0 if current else 0.5)
    tension = np.linalg.norm(ours)
    assert np.linalg.norm(theirs - ours) < 0.01 * tension, (ours, theirs)
    if current:
        assert theirs[0] > 0.5 * ours[0] > 0.0          # the current's drag pulls the fairlead downstream


@pytest.mark.parametrize("case", ["paper_n1000_u0514",                  # 5 s each: the literal case in the slow tier
                                  pytest.param("literal_n1000_u0514", marks=pytest.mark.slow)])
def test_an_exported_case_imported_back_as_a_case_file_runs_bit_for_bit_as_the_case(tmp_path, case):
    path = exported(tmp_path, "--case", case)
    done = cli("import-moordyn", str(path), "--out", "imported", "--name", "lines", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    ssv = tmp_path / "imported" / "lines.ssv"
    assert done.stdout.strip() == "wrote imported/lines.ssv; run it with: umpcosim run --case imported/lines.ssv"
    assert done.stderr.strip() == ("umpcosim: note: MoorDyn's file gives no breaking load: cable.breaking_load = "
                                   "3920.7 N (the paper's line); give each line's own in the case file")
    for label, which in (("a", case), ("b", str(ssv))):
        run = cli("run", "--case", which, "--stop-time", "5", "--out", label, "--no-plots", cwd=tmp_path)
        assert run.returncode == 0, run.stderr
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()


def _rows(text: str, word: str) -> list[list[str]]:
    return [r.split() for r in text.splitlines() if f" {word} " in r]


@pytest.mark.parametrize("layout", list(moorings.LAYOUTS))
def test_each_layout_exported_is_read_by_moordyn_and_imported_back_runs_bit_for_bit_as_the_layout(tmp_path, layout):
    """Every line with its own line type, anchor and fairlead; MoorDyn's reader takes the file (one
    coupled point per line); the folder import-moordyn writes runs as the layout itself."""
    path = tmp_path / "lines.dat"
    mf.export("paper_n1000_u0514", None, "paper", path, mooring=layout)
    text = path.read_text()
    lines = moorings.LAYOUTS[layout]
    fixed, coupled = _rows(text, "Fixed"), _rows(text, "Coupled")
    assert len(fixed) == len(coupled) == len(lines)
    for line, a, f in zip(lines, fixed, coupled):
        assert mf.from_md([float(x) for x in a[2:5]]).tolist() == list(line.anchor)
        assert mf.from_md([float(x) for x in f[2:5]]).tolist() == list(moorings.initial_fairlead(line))
    types = [r.split() for r in text.splitlines() if r.split()[:1] in ([line.instance] for line in lines)]
    assert [t[0] for t in types] == [line.instance for line in lines]
    with quiet_fd():                # MoorDyn's reader (its initialisation: the statics test below)
        system = moordyn.Create(str(path))
        assert system is not None
        assert (moordyn.GetNumberLines(system), moordyn.GetNumberPoints(system)) == (len(lines), 2 * len(lines))
        moordyn.Close(system)
    folder = tmp_path / "imported"
    done, _note = mf.import_moordyn(path, folder)
    assert done.endswith(f"run it with: umpcosim run --mooring {folder}")
    assert [inst for inst, _g in ump.mooring_lines(ssp.read_ssd(folder))] == [line.instance for line in lines]
    again = tmp_path / "again" / "lines.dat"      # the folder exported: the same file but for its title
    again.parent.mkdir()
    mf.export("paper_n1000_u0514", None, "paper", again, mooring=str(folder))
    assert again.read_text().replace(f"mooring {folder}", f"mooring {layout}") == text
    for label, system_path in (("a", runner.system_folder("paper", layout)), ("b", folder)):
        runner.run_case("paper_n1000_u0514", stop_time=5.0, out=tmp_path / label, plots=False, progress=False,
                        system_path=system_path)
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()


# the spread's initialisation takes MoorDyn 30 s: its initial-condition solve steps at dtM (38 us for
# the light nylon on the seabed, moordyn_step) until it settles
@pytest.mark.parametrize("layout", ["bridle", pytest.param("spread", marks=pytest.mark.slow)])
def test_moordyn_statics_of_each_exported_layout_pull_on_each_fairlead_as_ours(tmp_path, layout):
    """MoorDyn's own initial condition of the file, held still 0.5 s: the force on each coupled point
    is our static line's on its fairlead within 1 % of the line's tension (still water)."""
    path = tmp_path / "lines.dat"
    mf.export("paper_n1000_u0514", ["current_speed=0"], "paper", path, mooring=layout)
    coupled = [[float(x) for x in f[2:5]] for f in _rows(path.read_text(), "Coupled")]
    with quiet_fd():
        system = moordyn.Create(str(path))
        points = [v for f in coupled for v in f]
        assert moordyn.Init(system, points, [0.0] * len(points)) == 0
        force = moordyn.Step(system, points, [0.0] * len(points), 0.0, 0.5)
        moordyn.Close(system)
    params = parameters.parameter_values(ssp.read_ssd(runner.system_folder("paper", layout)), {})
    for k, (line, fair) in enumerate(zip(moorings.LAYOUTS[layout], coupled)):
        model = CableModel.from_parameters({**params[line.instance], "current_speed": 0.0})
        top = mf.from_md(fair)
        r = static_shape(model, top)[0]
        ours = model.fairlead_force(top, np.zeros(3), r, np.zeros_like(r))[0]
        theirs = mf.from_md(force[3 * k:3 * k + 3])
        assert np.linalg.norm(theirs - ours) < 0.01 * np.linalg.norm(ours), (line.instance, ours, theirs)


def test_a_fairlead_on_a_coupled_body_gives_the_platform_its_pose_and_the_attachment(tmp_path):
    path = exported(tmp_path, "--case", "literal_n1000_u0514")
    text = path.read_text()
    fair = next(r for r in text.splitlines() if " Coupled " in r)
    body = ("----------------------- BODIES ------------------------------------------------------\n"
            "ID   Attachment  X0  Y0  Z0  r0  p0  y0  Mass  CG*  I*  Volume  CdA*  Ca*\n"
            "(#)  (-)  (m)  (m)  (m)  (deg)  (deg)  (deg)  (kg)  (m)  (kg-m^2)  (m^3)  (m^2)  (-)\n"
            "1  Coupled  1.5  2.0  -12.0  0  0  0  0  0  0  0  0  0\n")
    text = text.replace("---------------------- POINTS", body + "---------------------- POINTS")
    text = text.replace(fair, "2  Body1  0.25  -0.1  0.3  0  0  0  0")
    path.write_text(text)
    values = mf.case_values(mf.read_file(path), dict(interface.parameters(interface.PLATFORM)),
                            {"platform": "Platform", "cable": "Cable", "rotor": "Rotor"})
    got = [values[f"platform.initial.{a}"] for a in "xyz"] + [values[f"platform.fairlead_location.{a}"] for a in "xyz"]
    # MoorDyn (x, y, z) -> ours (x, z, -y)
    assert got == [1.5, -12.0, -2.0, 0.25, 0.3, 0.1]


def test_lines_on_a_coupled_body_and_on_a_coupled_point_are_placed_by_the_body(tmp_path):
    """A bridle whose first line hangs from Body1 and whose second from a Coupled point: the body
    gives the platform's initial position, the Coupled point's attachment is taken from it."""
    path = tmp_path / "lines.dat"
    mf.export("paper_n1000_u0514", ["current_speed=0"], "paper", path, mooring="bridle")
    text = path.read_text()
    body = ("----------------------- BODIES ------------------------------------------------------\n"
            "ID   Attachment  X0  Y0  Z0  r0  p0  y0  Mass  CG*  I*  Volume  CdA*  Ca*\n"
            "(#)  (-)  (m)  (m)  (m)  (deg)  (deg)  (deg)  (kg)  (m)  (kg-m^2)  (m^3)  (m^2)  (-)\n"
            "1  Coupled  1.0  2.0  -12.0  0  0  0  0  0  0  0  0  0\n")
    first = next(r for r in text.splitlines() if " Coupled " in r)
    second = [r for r in text.splitlines() if " Coupled " in r][1]
    text = text.replace("---------------------- POINTS", body + "---------------------- POINTS")
    text = text.replace(first, "2  Body1  -0.25  0.0  0.0  0  0  0  0")
    text = text.replace(second, "4  Coupled  1.5  2.0  -12.0  0  0  0  0")
    path.write_text(text)
    lines, values = mf.layout_values(mf.read_file(path))
    assert lines == [("cable", 1), ("cable2", 2)]
    platform = values["platform"]
    assert [platform[f"initial.{a}"] for a in "xyz"] == [1.0, -12.0, -2.0]
    assert [platform[f"fairlead_location.{a}"] for a in "xyz"] == [-0.25, 0.0, 0.0]
    assert [platform[f"fairlead_location2.{a}"] for a in "xyz"] == [0.5, 0.0, 0.0]
    assert [values["cable2"][f"anchor.{a}"] for a in "xyz"] == [10.25, -33.5, 0.0]


def test_a_coupled_fairlead_is_placed_on_the_body_by_the_platform_initial_pose():
    """A Coupled point is where the fairlead is at t0: R^T (p - CB) in the body frame."""
    from umpcosim.packed.physics.frames import rotation_matrix
    platform = dict(interface.parameters(interface.PLATFORM))
    platform.update({"initial.x": 1.0, "initial.y": -13.0, "initial.z": 0.5, "initial.roll": 0.1,
                     "initial.yaw": -0.2, "initial.pitch": 0.05})
    attachment = np.array([0.3, -0.5, 0.2])
    r = rotation_matrix(0.1, -0.2, 0.05)
    fairlead = np.array([1.0, -13.0, 0.5]) + r @ attachment
    mooring = {"lines": [{"cable": {}, "anchor": np.zeros(3), "fairlead": fairlead, "attachment": None, "body": None}],
               "sea": {}}
    values = mf.case_values(mooring, platform, {"platform": "Platform", "cable": "Cable"})
    got = np.array([values[f"platform.fairlead_location.{a}"] for a in "xyz"])
    assert np.allclose(got, attachment, atol=1e-14)


def _edit(text: str, kind: str) -> str:
    lines = text.splitlines()
    types_at = next(i for i, r in enumerate(lines) if r.startswith("cable "))
    fixed_at = next(i for i, r in enumerate(lines) if " Fixed " in r)
    line_at = next(i for i, r in enumerate(lines) if r.startswith("1  cable "))
    opts_at = next(i for i, r in enumerate(lines) if "OPTIONS" in r)
    if kind == "rod":
        rods = ["---------------------- ROD TYPES -----", "TypeName Diam Mass/m Cd Ca CdEnd CaEnd", "(-) (m) (kg/m) (-) (-) (-) (-)",
                "rt 0.1 10 1 1 1 1", "---------------------- RODS -----", "ID RodType Attachment Xa Ya Za Xb Yb Zb NumSegs RodOutputs",
                "(#) (name) (word) (m) (m) (m) (m) (m) (m) (-) (-)", "1 rt Free 0 0 -5 0 0 -6 2 -"]
        return "\n".join(lines[:opts_at] + rods + lines[opts_at:])
    if kind == "free":
        lines[fixed_at] = lines[fixed_at].replace(" Fixed ", " Free ")
    elif kind == "five lines":
        for k in range(5, 1, -1):
            lines.insert(line_at + 1, lines[line_at].replace("1  cable ", f"{k}  cable ", 1))
    elif kind == "two bodies":
        body = ["----------------------- BODIES -----", "ID Attachment X0 Y0 Z0 r0 p0 y0 Mass CG* I* Volume CdA* Ca*",
                "(#) (-) (m) (m) (m) (deg) (deg) (deg) (kg) (m) (kg-m^2) (m^3) (m^2) (-)",
                "1 Coupled 0 0 -13.5 0 0 0 0 0 0 0 0 0", "2 Coupled 5 0 -13.5 0 0 0 0 0 0 0 0 0"]
        points_at = next(i for i, r in enumerate(lines) if "POINTS" in r)
        lines[points_at:points_at] = body
    elif kind == "below the seabed":
        parts = lines[fixed_at].split()
        parts[4] = "-40.0"
        lines[fixed_at] = "  ".join(parts)
    elif kind == "two anchors":
        coupled = next(i for i, r in enumerate(lines) if " Coupled " in r)
        lines[coupled] = lines[coupled].replace(" Coupled ", " Fixed ")
    elif kind == "EI":
        parts = lines[types_at].split()
        parts[5] = "100.0"
        lines[types_at] = "  ".join(parts)
    elif kind == "nonlinear":
        parts = lines[types_at].split()
        parts[3] = '"tension.txt"'
        lines[types_at] = "  ".join(parts)
    elif kind == "clump":
        parts = lines[fixed_at + 1].split()
        parts[5] = "50"
        lines[fixed_at + 1] = "  ".join(parts)
    elif kind == "failure":
        lines.insert(opts_at, "---------------------- FAILURE ------------------------\nFailureID Point Line# FailTime FailTen\n(#) (#) (#) (s) (N)\n1 2 1 10 0")
    elif kind == "waves":
        lines.insert(opts_at + 1, "1  WaveKin")
    elif kind == "garbage":
        return "this is not a MoorDyn file\n--- LINES ---\n1 2\n"
    elif kind == "empty":
        return "a header only\n"
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("kind, words", [
    ("rod", "rods"), ("free", "point 1 is free"), ("five lines", "5 lines: Platform.fmu takes at most 4 (its attachment groups)"),
    ("two bodies", "2 bodies: umpcosim takes one, the platform"),
    ("below the seabed", "line 1 (cable): anchor.y = -40 m is below the seabed (seabed_depth = 33.5 m"),
    ("two anchors", "a line runs from a Fixed point to the platform"), ("EI", "no bending stiffness"),
    ("nonlinear", "nonlinear tension-strain table?); umpcosim's EA is linear"), ("clump", "clump weight or float"),
    ("failure", "section 'Failure'"), ("waves", "option wavekin = 1: wave kinematics"),
    ("garbage", "not a MoorDyn v2 input file MoorPy can read (it ends inside a section)"), ("empty", "no lines"),
])
def test_what_the_import_cannot_represent_is_refused_by_name_in_one_line(tmp_path, kind, words):
    path = exported(tmp_path, "--set", "current_speed=0")
    path.write_text(_edit(path.read_text(), kind))
    done = cli("import-moordyn", str(path), "--out", "imported", cwd=tmp_path)
    assert done.returncode == 2
    assert len(done.stderr.splitlines()) == 1 and words in done.stderr, done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "imported").exists()


def test_a_current_needs_its_profile_and_it_must_be_uniform_along_x(tmp_path):
    path = exported(tmp_path)
    profile = tmp_path / mf.CURRENT_FILE
    text = profile.read_text()
    values = mf.read_file(path)["sea"]
    assert values["current_speed"] == 0.514
    profile.write_text(text.replace("0.0 0.514 0.0 0.0", "0.0 0.6 0.0 0.0"))
    with pytest.raises(mf.MoorDynFileError, match="uniform and along"):
        mf.read_file(path)
    profile.unlink()
    with pytest.raises(mf.MoorDynFileError, match="current_profile.txt is not beside it"):
        mf.read_file(path)


@pytest.mark.slow                   # commands in processes of their own, 10 s (the slow tier: docs/testing.md)
def test_the_commands_refuse_what_would_be_overwritten_or_misnamed(tmp_path):
    path = exported(tmp_path)
    again = cli("export-moordyn", "--out", str(path), cwd=tmp_path)
    assert again.returncode == 2 and "exists (--overwrite replaces it)" in again.stderr
    assert cli("export-moordyn", "--out", str(path), "--overwrite", cwd=tmp_path).returncode == 0
    bad = cli("import-moordyn", str(path), "--out", "x", "--name", "a/b", cwd=tmp_path)
    assert bad.returncode == 2 and "--name 'a/b'" in bad.stderr
    missing = cli("import-moordyn", "nowhere.dat", "--out", "x", cwd=tmp_path)
    assert missing.returncode == 2 and missing.stderr.strip() == "umpcosim: error: nowhere.dat: cannot be read (No such file or directory)"
    assert cli("import-moordyn", str(path), "--out", "x", cwd=tmp_path).returncode == 0
    twice = cli("import-moordyn", str(path), "--out", "x", cwd=tmp_path)
    assert twice.returncode == 2 and "--out x/SystemStructure.ssd: exists (--overwrite replaces it)" in twice.stderr
    assert cli("import-moordyn", str(path), "--out", "y", "--name", "lines", cwd=tmp_path).returncode == 0
    twice = cli("import-moordyn", str(path), "--out", "y", "--name", "lines", cwd=tmp_path)
    assert twice.returncode == 2 and "y/lines.ssv: exists" in twice.stderr


def test_export_makes_the_folders_of_its_file_as_run_does_and_refuses_a_file_in_the_way(tmp_path):
    """--out a/b/lines.dat with a/b missing: the folders are made (as `run --out` makes its own),
    the current profile written beside the file; a parent that is a file is refused by name, and
    nothing is written."""
    out = tmp_path / "a" / "b" / "lines.dat"
    written = mf.export("paper_n1000_u0514", None, "paper", out)
    assert written == [out, out.parent / mf.CURRENT_FILE] and all(p.stat().st_size > 0 for p in written)
    assert mf.read_file(out)                      # what was written reads back as a MoorDyn file
    (tmp_path / "f").write_text("")
    with pytest.raises(mf.SimulationError) as e:
        mf.export("paper_n1000_u0514", None, "paper", tmp_path / "f" / "lines.dat")
    assert str(e.value) == f"--out {tmp_path / 'f' / 'lines.dat'}: {tmp_path / 'f'} is a file, not a folder"
    assert (tmp_path / "f").read_text() == ""


def test_a_layout_imported_over_one_of_more_lines_leaves_no_line_of_it_behind(tmp_path):
    """--overwrite of a folder that held the spread with the bridle: cable3.ssv and cable4.ssv go;
    a case file of one line (--name) is refused for a file of several, saying what to do instead."""
    spread, bridle = tmp_path / "spread.dat", tmp_path / "bridle.dat"
    mf.export("paper_n1000_u0514", ["current_speed=0"], "paper", spread, mooring="spread")
    mf.export("paper_n1000_u0514", ["current_speed=0"], "paper", bridle, mooring="bridle")
    mf.import_moordyn(spread, tmp_path / "x")
    with pytest.raises(mf.SimulationError, match="exists"):
        mf.import_moordyn(bridle, tmp_path / "x")
    mf.import_moordyn(bridle, tmp_path / "x", overwrite=True)
    old_case = tmp_path / "x" / "bridle.ssv"        # where import-moordyn wrote a case before the layouts
    with pytest.raises(mf.SimulationError, match=f"holds a system .* run it with --mooring {tmp_path / 'x'}$"):
        parameters.resolve_case(str(old_case))
    assert sorted(p.name for p in (tmp_path / "x" / "parameters").iterdir()) == [
        "cable.ssv", "cable2.ssv", "platform.ssv", "rotor.ssv"]
    with pytest.raises(mf.MoorDynFileError) as e:
        mf.import_moordyn(bridle, tmp_path / "y", name="bridle")
    assert str(e.value) == (f"--name bridle: a case file holds one line for the default system, and {bridle} has 2: "
                            f"leave --name out to write the layout folder {tmp_path / 'y'}")
    assert not (tmp_path / "y").exists()


def test_a_catalogue_line_is_exported_with_the_properties_it_resolves_to(tmp_path):
    """cable.line_type: the file carries the catalogue's mass, volume-equivalent diameter, EA and
    coefficients (umpcosim/packed/physics/line_types.py), which MoorPy reads back as its own line type."""
    from moorpy import helpers
    path = exported(tmp_path, "--set", "cable.line_type=polyester", "--set", "cable.nominal_diameter=0.024",
                    "--set", "current_speed=0")
    row = next(r for r in path.read_text().splitlines() if r.startswith("cable ")).split()
    theirs = helpers.getLineProps(24.0, "polyester", source="default")
    got = dict(zip(("d", "m", "EA", "BA", "EI", "Cd", "Ca", "CdAx", "CaAx"), map(float, row[1:])))
    assert got["d"] == pytest.approx(theirs["d_vol"], rel=1e-12)
    assert got["m"] == pytest.approx(theirs["m"], rel=1e-12)
    assert got["EA"] == pytest.approx(theirs["EA"], rel=1e-12)
    assert (got["Cd"], got["Ca"]) == (pytest.approx(theirs["Cd"]), pytest.approx(theirs["Ca"]))
    back = mf.read_file(path)["lines"][0]["cable"]
    assert back["mass_per_length"] == got["m"] and back["diameter"] == got["d"]
