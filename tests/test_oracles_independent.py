"""The oracles share no code with what they check.

tests/oracles.py and tests/cable_ros2_oracle.py are what the kernels are tested against; a bug
in a piece they took from the package would be in both and invisible. Each is parsed (not
imported) and fails here for any import of the umpcosim package, at any depth (`import
umpcosim...`, `from umpcosim... import ...`, `from . import ...`, an import inside a function,
`importlib.import_module("umpcosim...")`, `__import__("umpcosim...")`). No exemption: even the
declared defaults are not needed, a test hands the oracle its parameters.

The cable oracle reads a CableModel, so it is also held to the model's plain data (its dataclass
fields): any other attribute (a method or cached property such as segment_loads,
mass_coefficients, kernel_parameters, _kb) is the package's computation and fails here.
"""
import ast
import dataclasses
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ORACLES = ("oracles.py", "cable_ros2_oracle.py")


def package_imports(source: str) -> list[str]:
    """Every import of the umpcosim package in source, as 'line: text'."""
    found = []
    for node in ast.walk(ast.parse(source)):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = ["." * node.level + (node.module or "")]
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            func = node.func
            called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if called in ("import_module", "__import__") and isinstance(node.args[0].value, str):
                names = [node.args[0].value]
        for name in names:
            if name.split(".")[0] == "umpcosim" or name.startswith("."):
                found.append(f"{node.lineno}: {name}")
    return found


@pytest.mark.parametrize("name", ORACLES)
def test_oracle_imports_nothing_from_the_package(name):
    found = package_imports((TESTS / name).read_text())
    assert not found, f"tests/{name} imports from the package it checks: {found}"


def test_cable_oracle_reads_only_the_models_plain_data():
    from umpcosim.packed.physics.cable import CableModel
    fields = {f.name for f in dataclasses.fields(CableModel)}
    tree = ast.parse((TESTS / "cable_ros2_oracle.py").read_text())
    used = {(node.lineno, node.attr) for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "m"}
    assert used, "the oracle no longer reads its model as m: update this test"
    computed = sorted((line, attr) for line, attr in used if attr not in fields)
    assert not computed, f"tests/cable_ros2_oracle.py uses the package's computations of CableModel: {computed}"


@pytest.mark.parametrize("source", [
    "from umpcosim.packed.physics.frames import rotation_matrix",
    "import umpcosim.packed.physics.platform as pl",
    "import numpy, umpcosim",
    "def f():\n    from umpcosim.packed import cable\n",
    "from . import cable",
    "import importlib\nimportlib.import_module('umpcosim.packed.physics.cable')",
    "__import__('umpcosim')",
])
def test_the_check_sees_every_spelling_of_an_import(source):
    assert package_imports(source)


def test_the_check_lets_foreign_tools_through():
    assert not package_imports("import numpy as np\nfrom scipy.spatial.transform import Rotation\n"
                               "from scipy.linalg.lapack import dgbtrf\nimport umpcosim_extra\n")
