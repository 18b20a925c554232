"""mutmut's surviving mutants run again against chosen test files (docs/testing.md, "A maintained
mutation tool"): for tests written after a mutmut run, or outside its selection.

    cd mutants && python ../benchmarks/mutmut_survivors.py [--module M ...] [--only NAME ...] -- TEST ...

A new mutmut run starts every mutant again once a selected test file changed (its results are
reset), so the tests written for the survivors of a long run are checked here instead: each
survivor (exit code 0 in mutants/umpcosim/M.py.meta) is run against the TESTs (files or node
ids, copied into mutants/tests/ first) in a child forked from one process that has imported
pytest and the mutated modules, as mutmut's own runner does; -x, so a kill stops at its first
failure. Prints one line per mutant ("killed" with the first failing test, or "survived") and
the count. The mutants are those of mutants/, so run it before mutmut generates them again.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path


def survivors(modules: list[str]) -> list[str]:
    names = []
    for module in modules:
        meta = Path("umpcosim") / f"{module.replace('.', '/')}.py.meta"
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        names += [name for name, code in codes.items() if code == 0]
    return names


def run(name: str, tests: list[str]) -> tuple[str, str]:
    """(verdict, first failing test) of one mutant, in a forked child."""
    import pytest
    from mutmut.mutation.trampoline import set_mutant_under_test
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:                                     # the child: the mutant on, pytest quiet, then _exit
        try:
            os.close(r)
            set_mutant_under_test(name)

            class First:
                failed = ""

                def pytest_runtest_logreport(self, report):
                    if report.failed and not self.failed:
                        self.failed = report.nodeid

            first = First()
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, 1)
            os.dup2(null, 2)
            code = pytest.main(["-x", "-q", "-p", "no:cacheprovider", "-p", "no:randomly", "-o",
                                "tmp_path_retention_policy=none", *tests], plugins=[first])
            os.write(w, json.dumps([int(code), first.failed]).encode())
        finally:
            os._exit(0)
    os.close(w)
    with os.fdopen(r) as f:
        text = f.read()
    os.waitpid(pid, 0)
    if not text:
        return "crashed", ""
    code, failed = json.loads(text)
    return ("killed", failed) if code in (1, 3) else ("survived", "") if code == 0 else (f"exit {code}", "")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--module", action="append", default=[], help="e.g. cli, runner, sweeps.cases: its survivors")
    ap.add_argument("--only", action="append", default=[], help="a mutant's name (umpcosim.cli.x_main__mutmut_3)")
    ap.add_argument("tests", nargs="+", help="test files or node ids, relative to mutants/")
    args = ap.parse_args()
    if not Path("mutmut-stats.json").exists():
        ap.error("run it in mutmut's mutants/ folder")
    sys.path.insert(0, os.getcwd())
    import pytest  # noqa: F401 - imported once, before the children fork
    names = args.only + survivors(args.module)
    verdicts = {}
    for name in names:
        verdict, failed = run(name, args.tests)
        verdicts[name] = verdict
        print(f"{name} {verdict} {failed}".rstrip(), flush=True)
    killed = sum(v == "killed" for v in verdicts.values())
    print(f"{killed} of {len(names)} killed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
