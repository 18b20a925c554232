"""Where umpcosim finds its data and builds its FMUs, installed or in a checkout.

In a source checkout the system description and the FMU scripts are the repository's top-level
`ssp/` and `fmu_src/`; in an installed wheel they are package data (`umpcosim/data/ssp`,
`umpcosim/data/fmu_src`, mapped from the same folders by pyproject.toml). Everything else a run
makes goes where the user says, or under the current folder (`runs/CASE`); the FMUs are built
into a user cache folder, never into site-packages or the current folder unasked:

    $UMPCOSIM_CACHE_DIR, else $XDG_CACHE_HOME/umpcosim, else ~/.cache/umpcosim

(`fmu/<build id>/` below it holds the FMUs and the SSP of one version of the sources; numba's
compiled cable loop sits in `numba/` beside it.)
"""
from __future__ import annotations

import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
_CHECKOUT = PACKAGE.parent if (PACKAGE.parent / "pyproject.toml").is_file() else None


def _data(name: str) -> Path:
    packaged = PACKAGE / "data" / name
    if packaged.is_dir():
        return packaged
    if _CHECKOUT is not None and (_CHECKOUT / name).is_dir():
        return _CHECKOUT / name
    raise FileNotFoundError(f"umpcosim's {name}/ folder is missing from {PACKAGE} (a broken installation: "
                            "reinstall the package)")


def checkout() -> Path | None:
    """The source checkout this package runs from, or None when it is installed."""
    return _CHECKOUT if _CHECKOUT is not None and not (PACKAGE / "data").is_dir() else None


SSP_DIR = _data("ssp")
FMU_SRC_DIR = _data("fmu_src")
CASES_DIR = SSP_DIR / "cases"


def cache_dir() -> Path:
    """The user cache folder of umpcosim (not created here)."""
    env = os.environ.get("UMPCOSIM_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "umpcosim"
