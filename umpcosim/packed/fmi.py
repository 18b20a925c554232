"""pythonfmu's Python side, as the slaves use it.

In a built FMU this is the copy of pythonfmu's Python modules packed with the kernels
(`_pythonfmu/` beside this file, under the package's name unique to the FMU and build): the
FMU then runs whatever pythonfmu, of whatever version, the importing process has imported, or
none. In the source tree (and while pythonfmu's builder imports the slave scripts) it is the
installed pythonfmu.
"""
from pathlib import Path

if (Path(__file__).resolve().parent / "_pythonfmu").is_dir():
    from ._pythonfmu import (Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Status,  # noqa: F401
                             Fmi2Variability, Integer, Real, String, __version__)
else:
    from pythonfmu import (Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability,  # noqa: F401
                           Integer, Real, String, __version__)
    from pythonfmu.enums import Fmi2Status  # noqa: F401
