"""What each FMU packs: a copy of this package is an FMU's `resources/umpcosim_packed/`, loaded
there under a name unique to the FMU and its build (fmu_src/umpcosim_boot.py).

* `physics/`: the kernels of the moored-platform system (the platform, the cable and its static
  shape, the rotor, the turbine, the line types), pure NumPy and numba, no FMI;
* `interface`: the one declaration of every FMU variable (names, causality, units, defaults,
  ranges), and `input_starts`, the inputs' start values generated from it;
* `slave` and `fmi`: the pythonfmu adapter that makes an FMU of a kernel (`slave` is the only
  module that imports pythonfmu, through `fmi`; neither is imported here);
* `datafile`: the file format of a serialised FMU state and of a run's checkpoint.
"""
import importlib


def load(module: str):
    """Import a submodule of this package (`interface`, `physics.cable`, ...), whatever name the
    package was loaded under (FMUs pack it)."""
    return importlib.import_module(f"{__name__}.{module}")
