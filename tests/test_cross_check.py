"""The FMI Cross-Check layout (`python build_fmu.py --cross-check DIR`, umpcosim.build.cross_check):
fmpy's validator of a vendor repository finds no problem in it, and fmpy's cross-check simulates
each FMU on its _in.csv and reproduces its _ref.csv; a corrupted reference or input file fails."""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from umpcosim import build
from umpcosim.packed import interface

ROOT = Path(__file__).resolve().parent.parent
MODELS = tuple(build.SCRIPTS)
# fmpy 0.3.32's cross-check imports scipy.ndimage.filters, deprecated in SciPy 1.8
pytestmark = pytest.mark.filterwarnings("ignore:Please import:DeprecationWarning")


@pytest.fixture(scope="module")
def layout(built, tmp_path_factory):
    """(the repository folder, {model: its folder}) written from the session's FMUs."""
    out = tmp_path_factory.mktemp("cross_check")
    folders = build.cross_check(out, {m: built[m] for m in MODELS})
    return out, folders


def _simulate(results):
    """fmpy's cross-check simulation of one FMU (what `python -m fmpy.cross_check --simulate` passes
    to its cross_check): the inputs from the _in.csv, the .opt's step and stop time, the _ref.csv's
    outputs; each result is kept in results by model name."""
    import fmpy
    from fmpy.util import read_csv

    def simulate(options):
        signals = read_csv(options["input_filename"]) if "input_filename" in options else None
        result = fmpy.simulate_fmu(filename=options["fmu_filename"], validate=False,
                                   step_size=options["step_size"], stop_time=options["stop_time"],
                                   input=signals, output=options["output_variable_names"])
        results[options["model_name"]] = result
        return result
    return simulate


def _fmpy_cross_check(fmus_dir: Path, report: Path):
    """Run fmpy's cross-check over fmus_dir; returns ({model: [(label, text), ...]} of the report's
    cells (model description, opt, in, ref, documentation, simulation, result), {model: result})."""
    from fmpy.cross_check.cross_check import cross_check
    results = {}
    cross_check(fmus_dir=str(fmus_dir), report=str(report), result_dir=None, simulate=_simulate(results),
                tool_name="FMPy", tool_version="test", skip=lambda options: False, readme=None)
    cells = {}
    for row in report.read_text().split("<tr><td>")[1:]:
        root = row.split("</td>", 1)[0]
        cells[Path(root).name] = re.findall(r'<span class="label label-(\w+)"[^>]*>([^<]*)</span>', row)
    return cells, results


def _importer_result(repo: Path, model: str, result) -> Path:
    """results/2.0/cs/PLATFORM/FMPy/VERSION/umpcosim/VERSION/MODEL/ with MODEL_out.csv written as
    fmpy's cross-check writes it, and `passed`: the folder fmpy's validate_cross_check_result checks."""
    import fmpy
    folder = (repo / "results" / "2.0" / "cs" / fmpy.platform / "FMPy" / fmpy.__version__ / build.CROSS_CHECK_TOOL
              / build.tool_version() / model)
    folder.mkdir(parents=True)
    header = ",".join(f'"{n}"' for n in result.dtype.names)
    np.savetxt(folder / f"{model}_out.csv", result, delimiter=",", header=header, comments="", fmt="%g")
    (folder / "passed").write_text("")
    return folder


def test_the_layout_holds_what_the_rules_ask(layout):
    import fmpy
    from fmpy.util import read_csv, read_ref_opt_file
    out, folders = layout
    for model in MODELS:
        folder = folders[model]
        assert folder == (out / "fmus" / "2.0" / "cs" / fmpy.platform / "umpcosim" / build.tool_version() / model)
        assert sorted(p.name for p in folder.iterdir()) == sorted(
            [f"{model}.fmu", f"{model}_in.csv", f"{model}_ref.csv", f"{model}_ref.opt", "ReadMe.md"])
        assert (folder / f"{model}.fmu").stat().st_size < 10e6
        inputs = [v.name for v in interface.COMPONENTS[model] if v.causality == "input"]
        outputs = {v.name for v in interface.COMPONENTS[model] if v.causality == "output"}
        lines = (folder / f"{model}_in.csv").read_text().splitlines()
        assert lines[0] == ",".join(f'"{n}"' for n in ["time", *inputs])        # every input, quoted names
        ref = read_csv(folder / f"{model}_ref.csv")
        assert ref.dtype.names[0] == "time" and 1 <= len(ref.dtype.names) - 1 <= 10  # at most 10 variables
        assert set(ref.dtype.names[1:]) <= outputs
        opt = read_ref_opt_file(folder / f"{model}_ref.opt")
        assert ref["time"][0] == opt["StartTime"] == 0.0 and ref["time"][-1] == opt["StopTime"]
        assert opt["StepSize"] == build.CROSS_CHECK_STEP and 0 < opt["RelTol"] < 1
        assert np.all(np.isfinite(ref.view((float, len(ref.dtype.names)))))
        for f in folder.glob("*.csv"):
            assert f.stat().st_size < 1e6
            assert "-0.0," not in f.read_text() and "nan" not in f.read_text()
        readme = (folder / "ReadMe.md").read_text()
        for word in ("numba", "SciPy", "NumPy", "pythonfmu", "fmpy", *ref.dtype.names[1:], *inputs):
            assert word in readme, (model, word)
    # the runs mean something: the cable's tension follows its fairlead, the rotor's thrust ripples,
    # the platform moves under its loads, the turbine spins up
    cable = read_csv(folders["Cable"] / "Cable_ref.csv")
    settled = cable["top_tension"][cable["time"] >= 1.0]
    assert 200.0 < np.min(settled) < np.min(settled) + 30.0 < np.max(settled) < 300.0
    rotor = read_csv(folders["Rotor"] / "Rotor_ref.csv")
    assert np.ptp(rotor["thrust"]) > 0.2 * 181.0
    platform = read_csv(folders["Platform"] / "Platform_ref.csv")
    assert np.ptp(platform["x"]) > 0.1 and np.ptp(platform["roll"]) > 0.005
    turbine = read_csv(folders["Turbine"] / "Turbine_ref.csv")           # spun up from rest to its design point
    assert turbine["rotor_speed"][0] == 0.0 and abs(turbine["tip_speed_ratio"][-1] - 5.8) < 1e-6


def test_fmpy_validator_finds_no_problem(layout):
    from fmpy.cross_check.validate_vendor_repo import validate_repo, validate_test_fmu
    out, folders = layout
    for model in MODELS:
        assert validate_test_fmu(str(folders[model])) == [], model
    fmu_count, result_count, problems = validate_repo(str(out))
    assert (fmu_count, result_count, problems) == (len(MODELS), 0, [])


def test_fmpy_cross_check_reproduces_each_reference(layout, tmp_path):
    from fmpy.cross_check.validate_vendor_repo import validate_cross_check_result
    from fmpy.util import read_csv, read_ref_opt_file
    out, folders = layout
    cells, results = _fmpy_cross_check(out / "fmus", tmp_path / "report.html")
    assert sorted(cells) == sorted(MODELS)
    for model in MODELS:
        (xml, opt, inp, ref, doc, sim, res) = cells[model]
        assert (xml, opt, doc) == (("success", "valid"), ("success", "valid"), ("success", "available")), model
        assert inp[0] == "success" and ref[1].startswith("11 ")     # every input; time and 10 outputs
        assert sim[0] == "success", model
        assert res == ("success", "100 %"), model                  # no sample outside fmpy's band
        # the importer's side: MODEL_out.csv and `passed`, checked by fmpy's validator of results
        folder = _importer_result(tmp_path / "repo", model, results[model])
        shutil.copytree(folders[model], tmp_path / "repo" / folders[model].relative_to(out))
        assert validate_cross_check_result(str(folder)) == [], model
        # and closer than fmpy looks: the same numbers, within the .opt's RelTol
        reference = read_csv(folders[model] / f"{model}_ref.csv")
        rtol = read_ref_opt_file(folders[model] / f"{model}_ref.opt")["RelTol"]
        assert results[model].dtype.names == reference.dtype.names
        for name in reference.dtype.names:
            np.testing.assert_allclose(results[model][name], reference[name], rtol=rtol, atol=1e-9, err_msg=name)


def test_a_corrupted_reference_fails(layout, tmp_path):
    """The checks can fail: a reference whose top tension is 20 % off over the second half of the
    run is more than 10 % outside fmpy's band (its cross-check and its result validator say so)."""
    from fmpy.cross_check.validate_vendor_repo import validate_cross_check_result
    out, folders = layout
    repo = tmp_path / "repo"
    target = repo / folders["Cable"].relative_to(out)
    shutil.copytree(folders["Cable"], target)
    ref = target / "Cable_ref.csv"
    lines = ref.read_text().splitlines()
    column = lines[0].split(",").index('"top_tension"')
    for i in range(len(lines) // 2, len(lines)):
        cells = lines[i].split(",")
        cells[column] = repr(float(cells[column]) * 1.2)
        lines[i] = ",".join(cells)
    ref.write_text("\n".join(lines) + "\n")
    cells, results = _fmpy_cross_check(repo / "fmus", tmp_path / "report.html")
    assert cells["Cable"][-1][0] == "danger"                       # fmpy's result cell: failed
    folder = _importer_result(repo, "Cable", results["Cable"])
    problems = validate_cross_check_result(str(folder))
    assert len(problems) == 1 and "outside epsilon band" in problems[0] and "top_tension" in problems[0]


def test_the_validator_would_catch_a_wrong_file(layout, tmp_path):
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
    out, folders = layout
    target = tmp_path / folders["Rotor"].relative_to(out)
    shutil.copytree(folders["Rotor"], target)
    inp = target / "Rotor_in.csv"
    lines = inp.read_text().splitlines()
    inp.write_text("\n".join([lines[0] + ',"no_such_input"'] + [line + ",0.0" for line in lines[1:]]) + "\n")
    (target / "Rotor_ref.opt").write_text("StartTime, 0.0\nStopTime, 20.0\nStepSize, 0.05\n")
    problems = validate_test_fmu(str(target))
    assert len(problems) == 2
    assert "Missing element 'RelTol'" in problems[0] and "'no_such_input' does not exist" in problems[1]


def test_cli_refuses_a_file_as_the_folder(tmp_path, capsys):
    from umpcosim.cli import main
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("")
    assert main(["build", "--out", str(tmp_path / "b"), "--cross-check", str(not_a_folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"umpcosim: error: --cross-check {not_a_folder}: is a file, not a folder"
    assert not (tmp_path / "b").exists()                                         # nothing built
    with pytest.raises(SystemExit) as e:
        main(["build", "--ssp-only", "--cross-check", str(tmp_path / "x")])
    assert e.value.code == 2


def test_build_fmu_py_writes_the_layout(tmp_path):
    """`python build_fmu.py --out B --cross-check DIR` builds the FMUs and writes the layout of those."""
    from fmpy.cross_check.validate_vendor_repo import validate_repo
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), "--out", str(tmp_path / "b"),
                           "--cross-check", str(tmp_path / "xc")], capture_output=True, text=True, env=env,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    wrote = [line.split(" ", 1)[1] for line in done.stdout.splitlines() if line.startswith("wrote ")]
    assert [Path(w).name for w in wrote] == list(MODELS)
    for w in wrote:
        model = Path(w).name
        assert (Path(w) / f"{model}.fmu").read_bytes() == (tmp_path / "b" / "fmu" / f"{model}.fmu").read_bytes()
    assert validate_repo(str(tmp_path / "xc")) == (len(MODELS), 0, [])
