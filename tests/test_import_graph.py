"""The package's modules import one another without cycles.

The graph is read from the source (ast), not by importing it: every `import umpcosim...`,
`from umpcosim... import` and relative import, at module level or inside a function (a lazy
import is an edge like any other: it runs whenever the function does), plus the edge from a
module to each package it lives in (importing umpcosim.sweeps.grid runs
umpcosim/sweeps/__init__.py first). A module named by a string (importlib.import_module) is
not seen. The strongly connected components come from SciPy's csgraph; any with more than one
module, or a module importing itself, is a cycle.

The layers that result, each importing only from those before it: packed (what each FMU packs:
the physics kernels below the declarations, the adapter, the state format); errors, paths, ssp,
recording, design, wiring (what a system asks of the master), folders, fmu, plots; ump (this
package's Wiring); master (its default Wiring is ump's); parameters (cases and --set values),
estimate (a run's cost); reference, then equilibrium, then modes; build; runner (the run,
reference and modes commands with their files); sweep with sweeps/, moordyn_file; cli.
"""
from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

ROOT = Path(__file__).resolve().parent.parent


def module_names(package_dir: Path) -> dict[str, Path]:
    """{dotted name: file} of every module of the package rooted at package_dir."""
    names = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = list(path.relative_to(package_dir.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


def import_graph(package_dir: Path) -> dict[str, dict[str, int]]:
    """{module: {imported module of the package: the line of its first import}}."""
    modules = module_names(package_dir)
    top = package_dir.name

    def known(name: str) -> str | None:
        """The module `name` is, or the nearest package holding it (an imported attribute)."""
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        here = name.split(".") if is_package else name.split(".")[:-1]
        edges: dict[str, int] = {}
        parents = name.split(".")[:-1]
        for i in range(1, len(parents) + 1):
            edges.setdefault(".".join(parents[:i]), 0)
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [known(a.name) for a in node.names if a.name.split(".")[0] == top]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here[:len(here) - node.level + 1]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module or ""
                if source.split(".")[0] != top:
                    continue
                for a in node.names:            # `from pkg import mod` imports the module mod
                    full = f"{source}.{a.name}"
                    targets.append(full if full in modules else known(source))
            for target in targets:
                if target is not None:
                    edges.setdefault(target, node.lineno)
        graph[name] = edges
    return graph


def cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The import cycles: each strongly connected component of more than one module, and each
    module that imports itself, as sorted names."""
    names = sorted(graph)
    index = {n: i for i, n in enumerate(names)}
    rows = [index[a] for a in names for b in graph[a] if b in index]
    cols = [index[b] for a in names for b in graph[a] if b in index]
    matrix = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(names), len(names)))
    _n, labels = connected_components(matrix, directed=True, connection="strong")
    found = []
    for label in sorted(set(labels)):
        members = [names[i] for i in np.flatnonzero(labels == label)]
        if len(members) > 1 or members[0] in graph[members[0]]:
            found.append(members)
    return found


def describe(graph, cycle: list[str]) -> str:
    return "; ".join(f"{a} -> {b} (line {line})" for a in cycle for b, line in sorted(graph[a].items())
                     if b in cycle)


def test_no_import_cycles():
    graph = import_graph(ROOT / "umpcosim")
    found = cycles(graph)
    assert not found, "import cycles:\n" + "\n".join(f"  {' <-> '.join(c)}: {describe(graph, c)}" for c in found)


def test_the_graph_sees_imports_inside_functions_and_relative_ones():
    """The scan is not vacuous: edges the package has, each of another spelling."""
    graph = import_graph(ROOT / "umpcosim")
    assert "umpcosim.reference" in graph["umpcosim.runner"]        # inside run_reference
    assert "umpcosim.wiring" in graph["umpcosim.master"]           # from .wiring import Wiring
    assert "umpcosim.runner" in graph["umpcosim.sweeps.cases"]     # from ..runner import ... inside _run_into
    assert "umpcosim.sweeps" in graph["umpcosim.sweeps.grid"]      # its package
    assert len(graph) > 40


def test_a_cycle_through_a_lazy_import_is_found(tmp_path):
    """A package of four modules: a -> sub.b at the top, sub.b -> a inside a function (from ..
    import, in a subpackage), c -> a alone; d imports itself."""
    pkg = tmp_path / "umpcosim"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .sub import b\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text("def f():\n    from .. import a\n    return a\n")
    (pkg / "c.py").write_text("import umpcosim.a\n")
    (pkg / "d.py").write_text("from umpcosim.d import x\n")
    graph = import_graph(pkg)
    assert graph["umpcosim.sub.b"] == {"umpcosim": 0, "umpcosim.sub": 0, "umpcosim.a": 2}
    assert cycles(graph) == [["umpcosim.a", "umpcosim.sub.b"], ["umpcosim.d"]]


def test_what_each_fmu_packs_imports_nothing_of_the_package_beyond_it():
    """umpcosim.packed is packed into every FMU alone (umpcosim.build): it may not import the rest;
    and its physics kernels import of it only the declarations (interface), never the adapter."""
    graph = import_graph(ROOT / "umpcosim")
    outside = {a: sorted(b for b in edges if not b.startswith("umpcosim.packed") and b != "umpcosim")
               for a, edges in graph.items() if a.startswith("umpcosim.packed")}
    assert not {a: b for a, b in outside.items() if b}, outside
    kernels = {a: sorted(b for b in edges if b.startswith("umpcosim.packed.") and not b.startswith(
        ("umpcosim.packed.physics", "umpcosim.packed.interface", "umpcosim.packed.input_starts")))
        for a, edges in graph.items() if a.startswith("umpcosim.packed.physics")}
    assert not {a: b for a, b in kernels.items() if b}, kernels


def test_every_package_of_the_source_is_in_the_wheel():
    """pyproject.toml lists the packages setuptools puts in the wheel: a new subpackage left out
    of it imports from the checkout and fails only when installed (test_packaging.py, slow)."""
    import tomllib
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    packages = {name for name, path in module_names(ROOT / "umpcosim").items() if path.name == "__init__.py"}
    assert packages - listed == set()
