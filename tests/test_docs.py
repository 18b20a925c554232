"""The documentation stands alone: every link, path and section it cites is in the repository.

Checked on every Markdown file of the repository (README.md, docs/), on the FMUs' own
documentation page (documentation/index.html, generated from the kernel docstrings by
build_fmu.documentation) and, for paths and section citations, on the comments and docstrings
of the Python sources. No FMU is built: the pages are generated directly.
"""
from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from umpcosim.build import KERNEL  # noqa: E402

MODELS = tuple(KERNEL)
KERNELS = tuple(KERNEL.values())
README_MAX_BYTES = 10_240

# generated or local folders that are not part of the repository's documentation
SKIP_DIRS = {".git", "build", "runs", "out", ".venv", "venv", ".pytest_cache", "__pycache__",
             "node_modules", ".mypy_cache", ".ruff_cache"}
# the top-level folders of the repository: a path starting with one of them must exist
REPO_FOLDERS = ("docs", "umpcosim", "tests", "ssp", "benchmarks", "validation", "fmu_src")
# internal notes that are not part of the repository and must not be cited (written so that
# the names themselves do not appear in this file)
NOTE_NAMES = re.compile(r"(?<![\w/])(PHYSICS|DESIGN)\.md")

LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HTML_LINK = re.compile(r"""(?:href|src)\s*=\s*["']([^"']+)["']""")
FENCE = re.compile(r"^```.*?^```[ \t]*$", re.S | re.M)
INLINE_CODE = re.compile(r"`[^`\n]*`")
BACKTICKED_MD = re.compile(r"`([^`\s]+\.md)`")
REPO_PATH = re.compile(r"(?<![\w./-])((?:%s)/[\w./*-]*)" % "|".join(REPO_FOLDERS))
HEADING = re.compile(r"^(#{1,6})[ \t]+(.+?)[ \t]*#*[ \t]*$", re.M)
NUMBERED = re.compile(r"^(\d+(?:\.\d+)*)\.?(?:\s|$)")
# "physics.md §11.6", "VALIDATION.md §3", a bare "§12.7" (this page), "docs/physics.md section 7"
SECTION_MARK = re.compile(r"(?:(?P<file>[\w/.-]+\.md)\s+)?§\s?(?P<num>\d+(?:\.\d+)*)")
SECTION_WORD = re.compile(r"(?P<file>[\w/.-]+\.md)\s+(?:sections?\s+)?(?P<num>\d+(?:\.\d+)*)")


def _walk(suffixes: tuple[str, ...]) -> list[Path]:
    found = []
    for folder, dirs, files in os.walk(ROOT):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.endswith(".egg-info"))
        found += [Path(folder) / f for f in sorted(files) if f.endswith(suffixes)]
    return found


MARKDOWN = _walk((".md",))
SOURCES = _walk((".py", ".ssv", ".ssd", ".toml"))


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _prose(text: str) -> str:
    """Markdown without its fenced code blocks (where brackets are not links)."""
    return FENCE.sub("", text)


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)     # a link keeps its text
    text = re.sub(r"<[^>]+>", "", text).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(md: Path) -> set[str]:
    seen: dict[str, int] = {}
    anchors = set()
    for m in HEADING.finditer(_prose(md.read_text(encoding="utf-8"))):
        base = _slug(m.group(2))
        n = seen.get(base, 0)
        seen[base] = n + 1
        anchors.add(base if n == 0 else f"{base}-{n}")
    return anchors


def _section_numbers(md: Path) -> set[str]:
    numbers = set()
    for m in HEADING.finditer(_prose(md.read_text(encoding="utf-8"))):
        num = NUMBERED.match(m.group(2))
        if num:
            numbers.add(num.group(1))
    return numbers


def _is_external(target: str) -> bool:
    return re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target) is not None   # http:, https:, mailto:, ...


def _exists(path: str, base: Path) -> bool:
    """A repository path (relative to the root) or a glob of one exists."""
    path = path.rstrip(".,;:")
    for folder in (ROOT, base):
        if any(c in path for c in "*?["):
            if any(folder.glob(path)):
                return True
        elif (folder / path).exists():
            return True
    return False


def _resolve_md(name: str, base: Path) -> Path | None:
    for folder in (base, ROOT, ROOT / "docs"):
        candidate = (folder / name).resolve()
        if candidate.is_file():
            return candidate
    return None


def _fmu_pages(build_fmu, tmp_path) -> dict[str, str]:
    return {model: (build_fmu.documentation(model, tmp_path / model) / "index.html").read_text(encoding="utf-8")
            for model in MODELS}


def _kernel_docstrings() -> dict[str, str]:
    import importlib
    return {k: importlib.import_module(f"umpcosim.packed.physics.{k}").__doc__ or "" for k in KERNELS}


def _section_citations(text: str, here: Path) -> list[tuple[str, str, str]]:
    """(cited file, section, the citation as written) of every section citation in text.
    A bare "§N" cites the Markdown file it is written in."""
    cites = []
    for m in SECTION_MARK.finditer(text):
        if m.group("file") is None and here.suffix != ".md":
            continue
        cites.append((m.group("file") or "", m.group("num"), m.group(0)))
    for m in SECTION_WORD.finditer(text):
        cites.append((m.group("file"), m.group("num"), m.group(0)))
    return cites


def _broken_citations(text: str, here: Path) -> list[str]:
    broken = []
    for name, num, written in _section_citations(text, here):
        target = here if not name else _resolve_md(name, here.parent)
        if target is None:
            broken.append(f"{written!r}: no such file")
        elif num not in _section_numbers(target):
            broken.append(f"{written!r}: {_rel(target)} has no section {num}")
    return broken


# ----------------------------------------------------------------------------------------------
def test_the_markdown_files_are_found():
    names = {_rel(p) for p in MARKDOWN}
    assert {"README.md", "docs/physics.md", "docs/VALIDATION.md", "docs/fmus/Platform.md"} <= names, names


@pytest.mark.parametrize("md", MARKDOWN, ids=_rel)
def test_every_relative_link_resolves(md):
    """(a) inline and image links, and HTML href/src, to files or folders next to the page."""
    text = _prose(md.read_text(encoding="utf-8"))
    broken = []
    for target in LINK.findall(text) + HTML_LINK.findall(text):
        if _is_external(target) or target.startswith("#"):
            continue
        path = target.split("#", 1)[0]
        if not (md.parent / path).exists():
            broken.append(target)
    assert not broken, f"{_rel(md)}: links that do not resolve: {broken}"


@pytest.mark.parametrize("md", MARKDOWN, ids=_rel)
def test_every_link_anchor_exists(md):
    """A #fragment of a link to a Markdown page (or within this page) names one of its headings."""
    text = _prose(md.read_text(encoding="utf-8"))
    broken = []
    for target in LINK.findall(text):
        if _is_external(target) or "#" not in target:
            continue
        path, fragment = target.split("#", 1)
        page = md if not path else (md.parent / path)
        if page.suffix == ".md" and page.is_file() and fragment not in _anchors(page):
            broken.append(target)
    assert not broken, f"{_rel(md)}: anchors that name no heading: {broken}"


@pytest.mark.parametrize("md", MARKDOWN, ids=_rel)
def test_backticked_markdown_paths_exist(md):
    """(b) `docs/physics.md` and the like, relative to the repository root or to the page."""
    missing = [p for p in BACKTICKED_MD.findall(md.read_text(encoding="utf-8")) if not _exists(p, md.parent)]
    assert not missing, f"{_rel(md)}: quoted Markdown files that do not exist: {missing}"


@pytest.mark.parametrize("md", MARKDOWN, ids=_rel)
def test_repository_paths_named_in_markdown_exist(md):
    """docs/..., umpcosim/..., tests/..., ssp/... paths, quoted or not."""
    text = md.read_text(encoding="utf-8")
    missing = [p for p in REPO_PATH.findall(text) if not _exists(p, md.parent)]
    assert not missing, f"{_rel(md)}: repository paths that do not exist: {missing}"


def test_docs_paths_named_in_sources_exist():
    """Comments, docstrings and SSP comments that point into docs/ point at something there."""
    missing = []
    for src in SOURCES:
        for p in re.findall(r"(?<![\w./-])(docs/[\w./*-]*)", src.read_text(encoding="utf-8")):
            if not _exists(p, src.parent):
                missing.append(f"{_rel(src)}: {p}")
    assert not missing, f"paths into docs/ that do not exist: {missing}"


def test_section_citations_name_existing_sections():
    """"docs/physics.md §11.6", "VALIDATION.md §3", "docs/physics.md section 7": the page has
    a heading with that number (sections are numbered '## 11.' and '### 11.6')."""
    broken = []
    for path in MARKDOWN + SOURCES:
        broken += [f"{_rel(path)}: {b}" for b in _broken_citations(path.read_text(encoding="utf-8"), path)]
    assert not broken, "section citations that do not resolve:\n" + "\n".join(broken)


def test_no_internal_notes_are_cited():
    """(c) No Markdown file, kernel docstring (each FMU's documentation) or Python source names
    the project's internal notes, which are not in the repository."""
    this = Path(__file__).resolve()
    offenders = [_rel(p) for p in MARKDOWN + SOURCES
                 if p.resolve() != this and NOTE_NAMES.search(p.read_text(encoding="utf-8"))]
    offenders += [f"umpcosim/packed/physics/{k}.py docstring" for k, doc in _kernel_docstrings().items()
                  if NOTE_NAMES.search(doc)]
    assert not offenders, f"cite notes that are not in the repository: {offenders}"


def test_readme_is_short():
    """(d) The README is what a newcomer needs; the rest lives in docs/."""
    size = len((ROOT / "README.md").read_bytes())
    assert size <= README_MAX_BYTES, f"README.md is {size} bytes, more than {README_MAX_BYTES}: move detail to docs/"


def test_readme_keeps_the_two_commands():
    """The CI runs the README's test command verbatim (.ci/run)."""
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert "    python3 -m pip install -e . && umpcosim run" in lines
    assert '    python3 -m pip install -e ".[test]" && python3 -m pytest' in lines
    assert 'python3 -m pip install -e ".[test]" && python3 -m pytest' in (ROOT / ".ci" / "run").read_text()


def test_fmu_documentation_pages_resolve(build_fmu, tmp_path):
    """(e) Each FMU's documentation/index.html: its links resolve inside the page's folder, the
    repository paths and section citations it names exist, and it names no internal note."""
    problems = []
    for model, page in _fmu_pages(build_fmu, tmp_path).items():
        folder = tmp_path / model
        for target in HTML_LINK.findall(page):
            if not _is_external(target) and not target.startswith("#") and not (folder / target.split("#")[0]).exists():
                problems.append(f"{model}: link {target}")
        problems += [f"{model}: path {p}" for p in REPO_PATH.findall(page) if not _exists(p, ROOT)]
        problems += [f"{model}: {b}" for b in _broken_citations(page, ROOT / "build_fmu.py")]
        if NOTE_NAMES.search(page):
            problems.append(f"{model}: names an internal note")
        if "docs/physics.md" not in page:
            problems.append(f"{model}: does not point at docs/physics.md")
    assert not problems, problems


def test_errors_md_lists_every_exit_status_the_program_gives():
    """docs/errors.md's table of exit statuses holds each one a command can end with: the run's
    errors (umpcosim.errors), the sweep's (SweepStopped, SweepInterrupted), 0 and argparse's 2."""
    from umpcosim import errors
    from umpcosim.sweep import SweepInterrupted, SweepStopped
    given = {0, 2, SweepStopped.code, SweepInterrupted.code}
    given |= {c.exit_status for c in vars(errors).values() if isinstance(c, type) and issubclass(c, errors.SimulationError)}
    text = (ROOT / "docs" / "errors.md").read_text(encoding="utf-8")
    table = text.split("| status | meaning |", 1)[1].split("\n\n", 1)[0]
    listed = {int(m) for m in re.findall(r"^\| (\d+) \|", table, re.M)}
    assert listed == given, f"errors.md lists exit statuses {sorted(listed)}; the program gives {sorted(given)}"


def test_errors_md_says_where_the_internal_error_traceback_goes(tmp_path, monkeypatch, capsys):
    """The traceback of an internal error goes to $UMPCOSIM_CACHE_DIR/last_error.txt, or to the
    system's temporary folder when that cannot be written; the line names the file; errors.md
    says both."""
    import tempfile

    from umpcosim.cli import _internal_error
    monkeypatch.setenv("UMPCOSIM_CACHE_DIR", str(tmp_path / "cache"))
    assert _internal_error(RuntimeError("boom")) == 1
    line = capsys.readouterr().err.strip()
    assert str(tmp_path / "cache" / "last_error.txt") in line and "boom" in (tmp_path / "cache" / "last_error.txt").read_text()
    (tmp_path / "a_file").write_text("")
    monkeypatch.setenv("UMPCOSIM_CACHE_DIR", str(tmp_path / "a_file"))   # a cache that cannot be made
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    assert _internal_error(RuntimeError("bang")) == 1
    line = capsys.readouterr().err.strip()
    assert str(tmp_path / "tmp" / "last_error.txt") in line and len(line.splitlines()) == 1
    text = " ".join((ROOT / "docs" / "errors.md").read_text(encoding="utf-8").split())
    said = text.split("internal error", 1)[1][:600]
    assert "`$UMPCOSIM_CACHE_DIR`" in said and "temporary folder" in said and "last_error.txt" in said, said
