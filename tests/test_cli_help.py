"""docs/cli.md holds each command's `--help` as the program prints it: what a user reads of the
options (names, defaults, ranges, help text) is the program's, word for word.

After a change to the options, write the page again with `python3 tests/test_cli_help.py`.
Here it is built at a fixed width of 100 columns, the page's."""
from __future__ import annotations

import contextlib
import io
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "cli.md"
WIDTH = "100"
HEAD = """# Every command's options

What each command prints for `--help`, at a width of 100 columns (the README
and docs/outputs.md, docs/sweeps.md and docs/mooring.md tell what the commands are for; a
test checks that this page is the program's help word for word).
"""


def _help(argv: list[str]) -> str:
    """What `umpcosim ARGV --help` prints on stdout."""
    from umpcosim.cli import parser
    out = io.StringIO()
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = WIDTH
    try:
        with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
            parser().parse_args([*argv, "--help"])
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old
    return out.getvalue()


def _commands() -> list[str]:
    import argparse
    from umpcosim.cli import parser
    sub = next(a for a in parser()._actions if isinstance(a, argparse._SubParsersAction))
    return list(sub.choices)


def page() -> str:
    parts = [HEAD, "\n## umpcosim\n\n```text\n" + _help([]) + "```\n"]
    for command in _commands():
        parts.append(f"\n## umpcosim {command}\n\n```text\n" + _help([command]) + "```\n")
    return "".join(parts)


def test_the_page_is_each_commands_help_word_for_word():
    want = page()
    have = PAGE.read_text(encoding="utf-8")
    if have != want:
        import difflib
        diff = "".join(list(difflib.unified_diff(have.splitlines(True), want.splitlines(True), "docs/cli.md",
                                                 "the program's help"))[:60])
        raise AssertionError("docs/cli.md is not the program's help (python3 tests/test_cli_help.py writes "
                             "it again):\n" + diff)


def test_every_command_has_its_section_and_is_in_the_usage():
    """Each command has its section; the top-level usage names each (it named six of eight:
    its list was written out by hand before export-moordyn and import-moordyn came)."""
    have = PAGE.read_text(encoding="utf-8")
    usage = " ".join(_help([]).split("\n\n")[0].split())
    assert "{" + ",".join(_commands()) + "}" in usage, usage
    for command in _commands():
        assert f"\n## umpcosim {command}\n" in have, command
        assert f"usage: umpcosim {command} " in have, command


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    PAGE.write_text(page(), encoding="utf-8")
    print(f"wrote {PAGE}")
