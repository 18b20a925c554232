"""What a system asks of the co-simulation master (umpcosim.master) beyond its SSD: the
`Wiring` of a run. This package's is umpcosim.ump.wiring(system) (umpcosim.ump.WIRING for the
default system); another SSD runs with `Wiring()`."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Wiring:
    """What a system asks of the master beyond its SSD (this package's: umpcosim.ump.wiring).

    parameter_links: ((source instance, output), (destination instance, parameter)) pairs: the
    output's value is given to the parameter before initialisation ends, unless the user set it.
    mean_for_next: (next, mean) name suffixes: in Gauss-Seidel, a connection from `<x><next>.a`
    of a unit that steps before its destination is served from `<x><mean>.a` when that exists
    (the exact mean over the step just taken instead of a prediction of it).
    keep: the columns a run keeps in memory by default (empty: all of them).
    monitor: a factory of running statistics fed every recorded row (umpcosim.recording.Recorder),
    or None.
    unrecorded: the outputs ("instance.output") left out of the rows (an output nothing uses: the
    platform's unused attachment groups); none of them may be a coupling output."""

    parameter_links: tuple = ()
    mean_for_next: tuple | None = None
    keep: tuple = ()
    monitor: object = None
    unrecorded: tuple = ()
