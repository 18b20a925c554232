"""Every `umpcosim` command the README and docs/*.md show runs, and ends as they say.

Commands are taken from the code blocks (indented, or fenced as shell) and from inline code
(`umpcosim ...`) of README.md and docs/*.md (docs/fmus/ is generated and shows none; docs/cli.md
is the commands' help, checked by tests/test_cli_help.py):

* a synopsis (it has `[...]`, `...` or `a|b` choices): every option it names is an option of
  that command, and `umpcosim COMMAND --help` exits 0; a synopsis that lists all its options
  (no bare `[...]`) lists every option the command has;
* a bare `umpcosim COMMAND` in prose names the command: `--help` exits 0;
* any other command is run for real, in a folder of its own: its placeholders (CASE, DIR)
  replaced by a case and a temporary folder, an absolute `--out` moved into that folder,
  `--stop-time 0.5` added to what simulates, a sweep run here (`--workers 0`, no case plots).
  It must exit 0, as docs/errors.md says of a command that is done; the cluster example's
  `--scheduler tcp://HEAD:8786`, which no scheduler answers here, must exit 3 in one line, as
  docs/sweeps.md says ("Faults").

Not run here: `pip install`, `pytest`, `dask scheduler` / `dask worker`, and the scripts of
validation/ and benchmarks/ (tests/test_validation_scripts.py runs those).
"""
from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted(p for p in (ROOT / "docs").glob("*.md") if p.name != "cli.md")]
SHORT = "0.5"                                   # s of simulated time for a command shown with the SSD's 600 s
SIMULATING = ("run", "reference", "sweep")
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
INLINE = re.compile(r"(?<!`)`(umpcosim(?: [^`]*)?)`(?!`)")


def _block_lines(text: str) -> list[str]:
    """The lines of the code blocks: indented by 4 or more after a blank line (and on), or
    fenced as shell (or without a language)."""
    lines = []
    for m in FENCE.finditer(text):
        if m.group(1) in ("", "sh", "bash", "shell", "console"):
            lines += m.group(2).splitlines()
    prose = FENCE.sub("", text).splitlines()
    in_block = False
    for i, line in enumerate(prose):
        if line.startswith("    ") and line.strip() and (in_block or i == 0 or not prose[i - 1].strip()):
            in_block = True
            lines.append(line)
        elif line.strip():
            in_block = False
    return lines


def _commands(md: Path) -> list[tuple[str, str]]:
    """(command, how it is shown: "block" or "inline") of a page, continuation lines joined."""
    text = md.read_text(encoding="utf-8")
    found = []
    lines = _block_lines(text)
    for i, line in enumerate(lines):
        body = line.strip().removeprefix("$ ")
        if "umpcosim " not in f"{body} " or not re.search(r"(^|&& )umpcosim( |$)", body):
            continue
        command = body[body.index("umpcosim"):] if body.startswith("umpcosim") else body.split("&& ", 1)[1]
        indent = len(line) - len(line.lstrip())
        for more in lines[i + 1:]:               # a synopsis continued on lines indented further, starting with [
            if more.strip().startswith("[") and len(more) - len(more.lstrip()) > indent:
                command += " " + more.strip()
            else:
                break
        command = re.sub(r"\s+#.*$", "", command)                       # a shell comment
        command = re.sub(r"\s+\(on Dask: [^)]*\)$", "", command)        # the README's pointer
        found.append((command.strip(), "block"))
    found += [(" ".join(m.group(1).split()), "inline") for m in INLINE.finditer(text)
              if len(m.group(1).split()) > 1]                   # `umpcosim` alone names the package
    return found


COMMANDS = sorted({(c, how, md.relative_to(ROOT).as_posix()) for md in DOCS for c, how in _commands(md)})


def _is_synopsis(command: str) -> bool:
    return "[" in command or "..." in command or re.search(r"\w\|\w", command) is not None


def _subcommand(words: list[str]) -> str | None:
    return next((w for w in words[1:] if not w.startswith("-")), None)


def _options_of(sub: str) -> set[str]:
    from umpcosim.cli import parser
    ap = parser()
    choices = next(a for a in ap._actions if a.dest == "command").choices
    return {o for a in choices[sub]._actions for o in a.option_strings if o.startswith("--") and o != "--help"}


def _id(item):
    command, how, where = item
    return f"{where}:{command}"


def test_the_commands_are_found():
    """The collection itself: the README's run, its synopses, the sweeps page's examples."""
    shown = {c for c, _, _ in COMMANDS}
    assert "umpcosim run" in shown
    assert "umpcosim sweep --grid platform.net_buoyancy=1000,1200,1400 --out runs/sweep_net_buoyancy" in shown
    assert any(c.startswith("umpcosim reference [--case NAME]") and "--no-plots" in c for c in shown), shown
    assert "umpcosim run | head -1" in shown and "umpcosim modes --case literal_n1000_u0514" in shown
    assert len(COMMANDS) > 25


SYNOPSES = [item for item in COMMANDS if _is_synopsis(item[0]) or (item[1] == "inline" and
                                                                  len(item[0].split()) == 2)]
RUNS = [item for item in COMMANDS if item not in SYNOPSES and item[0] != "umpcosim --version"]


@pytest.mark.parametrize("item", SYNOPSES, ids=_id)
def test_a_synopsis_names_the_options_the_command_has(item, capsys):
    from umpcosim.cli import main
    command, _how, where = item
    words = command.split()
    sub = _subcommand(words)
    named = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", command))
    if sub in (None, "--version"):
        return
    has = _options_of(sub)
    assert named <= has, f"{where}: `{command}` names options umpcosim {sub} does not have: {sorted(named - has)}"
    if "[...]" not in command and len(words) > 2:           # a synopsis of every option
        assert has <= named, f"{where}: `{command}` omits options umpcosim {sub} has: {sorted(has - named)}"
    with pytest.raises(SystemExit) as e:
        main([sub, "--help"])
    assert e.value.code == 0
    capsys.readouterr()


def test_version_as_shown(capsys):
    from umpcosim.cli import main
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.startswith("umpcosim ")


def _slow(item) -> bool:
    """What takes more than a few seconds: builds, and waiting for a scheduler that is not there."""
    words = item[0].split()
    return _subcommand(words) == "build" or "--scheduler" in words


def _concrete(command: str, folder: Path) -> list[str]:
    """The shown command, runnable here (see the module docstring); argv after `umpcosim`."""
    words = shlex.split(command.split("|")[0])[1:]
    sub = _subcommand(["umpcosim", *words])
    out = []
    for i, w in enumerate(words):
        if w == "CASE":
            w = "paper_n1000_u0514"
        elif w == "DIR":
            w = str(folder / "dir")
        elif i > 0 and words[i - 1] == "--out" and os.path.isabs(w):
            w = str(folder / Path(w).name)
        out.append(w)
    if sub in SIMULATING and "--stop-time" not in out:
        out += ["--stop-time", SHORT]
    if sub == "sweep":
        out += ["--no-case-plots"] + ([] if "--scheduler" in out else ["--workers", "0"])
    return out


@pytest.mark.parametrize("item", [pytest.param(i, marks=pytest.mark.slow) if _slow(i) else i for i in RUNS], ids=_id)
def test_a_command_shown_runs_and_ends_as_documented(item, tmp_path):
    command, _how, where = item
    argv = _concrete(command, tmp_path)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    if _subcommand(["umpcosim", *argv]) == "build" and "--out" not in argv:
        env["UMPCOSIM_CACHE_DIR"] = str(tmp_path / "cache")     # `umpcosim build`: into a cache of its own
    line = shlex.join([sys.executable, "-m", "umpcosim.cli", *argv])
    if "|" in command:                                          # the pipe as shown
        line += " |" + command.split("|", 1)[1]
    res = subprocess.run(["bash", "-o", "pipefail", "-c", line], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=900)
    err = res.stderr.strip()
    assert "Traceback" not in err, f"{where}: {command}\n{err}"
    if "--scheduler" in argv:
        assert res.returncode == 3 and len(err.splitlines()) == 1 and "cannot reach a Dask scheduler" in err, \
            f"{where}: {command}: {res.returncode}\n{err}"
    else:
        assert res.returncode == 0, f"{where}: {command} (as {shlex.join(argv)}): exit {res.returncode}\n{err}"
