"""The errors a run ends with, each with the exit status the command line gives it.

* SimulationError (2): refused before the run: a bad option, name or value, a parameter the
  FMU refused at initialisation, a folder that cannot be used.
* StepFailure (1): the physics could not finish (an FMU refused a step); the message names the
  instance, the time and the FMU's reason.
* OutputError (1): a result file could not be written (a full disk); the message names the
  file, the cause and how far the file goes.
* Interrupted (130; 143 for SIGTERM, 129 for SIGHUP: umpcosim.interrupt): Ctrl-C or another
  stopping signal; the run stopped between two steps.

A run that ends with one of the last three carries what it recorded until then in `.result`
(a umpcosim.recording.Result) and the time it stopped at in `.time`; a run's error carries what
the FMUs warned about until then in `.warnings` (the command line prints them before the error).
"""
from __future__ import annotations


class SimulationError(RuntimeError):
    """A run that cannot go on; the message names what is wrong (and where, and when)."""

    exit_status = 2
    result = None       # umpcosim.recording.Result of what was recorded until then
    time: float | None = None
    out = None          # the run's folder, once it has one
    warnings = None     # what the FMUs warned about until then (Simulation.fmu_warnings), once it ran


class StepFailure(SimulationError):
    exit_status = 1


class OutputError(SimulationError):
    exit_status = 1
    errno: int | None = None        # of the OSError behind it (ENOSPC, EFBIG, ...)
    filename: str | None = None     # the file that could not be written


class Interrupted(SimulationError):
    exit_status = 130
