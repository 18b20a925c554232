"""Build the FMUs and the SSP archives from a checkout:

    python build_fmu.py [--out build] [--ssp-only]

writes build/fmu/Platform.fmu, Cable.fmu, Rotor.fmu, Turbine.fmu, build/UMPSystem.ssp and
build/variants/turbine.ssp (the turbine variant of the system). The same as
`umpcosim build --out build`; the build code is `umpcosim/build.py`, so that an installed
package builds its FMUs too (`umpcosim build` without --out builds into the user cache).
`--ssp-only` regenerates ssp/SystemStructure.ssd, ssp/parameters/*.ssv, ssp/variants/ and docs/fmus/*.md from
the variable declarations (umpcosim/packed/interface.py).
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))

from umpcosim.cli import entry  # noqa: E402

if __name__ == "__main__":
    args = sys.argv[1:]
    if not any(a == "--out" or a.startswith("--out=") for a in args):
        args = ["--out", str(ROOT / "build"), *args]
    entry(["build", *args])
