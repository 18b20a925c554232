"""Physics kernels of the moored-platform system: pure NumPy, no FMI.

`slave` (the pythonfmu adapter) is the only module that imports pythonfmu; it is not imported here.
"""
import importlib


def load(module: str):
    """Import a submodule of this package, whatever name the package was loaded under (FMUs pack it)."""
    return importlib.import_module(f"{__name__}.{module}")
