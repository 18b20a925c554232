"""Each FMU runs alone with `fmpy simulate` on its default experiment, with sensible outputs.

fmpy unloads an FMU's shared library after the run; a pythonfmu library unloaded while its host
interpreter lives on can corrupt the heap at exit ("corrupted double-linked list"; upstream:
NTNU-IHB/PythonFMU issue 228). It was seen here about once in twenty runs. The command line is
run with fmpy's library unloading switched off, the workaround fmpy's maintainer gives
(CATIA-Systems/FMPy issue 147); our own master never unloads the libraries. Even loaded, the
library's own destructor reads freed memory at process exit (valgrind; umpcosim.fmu.exit_process),
so the command ends with os._exit once fmpy's main has returned and the output is written."""
import subprocess
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.fmu


def simulate(fmu, tmp_path):
    out = tmp_path / f"{fmu.stem}.csv"
    code = ("import sys, fmpy.fmi1; fmpy.fmi1._FMU.freeLibrary = lambda self: None; "
            "from fmpy.cli import main; sys.argv[0] = 'fmpy'; main(); "
            "sys.stdout.flush(); sys.stderr.flush(); import os; os._exit(0)")
    proc = subprocess.run([sys.executable, "-c", code, "simulate", str(fmu), "--output-file", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    data = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert all(np.isfinite(data[n]).all() for n in data.dtype.names)
    return data


def test_platform_alone_rises_at_its_net_buoyancy(built, tmp_path):
    """No input set: the loads are their start values, the default system's at t0 (the line's
    pull of 5.6 N, the rotor's thrust and torque), held."""
    d = simulate(built["Platform"], tmp_path)
    assert d["time"][-1] == pytest.approx(20.0)
    assert d["y"][-1] > -13.5 + 10.0            # no line holds it: it floats up (axial drag limits the speed)
    assert d["x"][-1] > 1.0                     # the rotor's thrust pushes it downstream


def test_cable_alone_hangs_from_its_fairlead(built, tmp_path):
    d = simulate(built["Cable"], tmp_path)
    assert d["time"][-1] == pytest.approx(100.0)
    assert d["fairlead_force.y"][-1] < -100.0    # the line pulls the fairlead down
    assert d["fairlead_force.x"][-1] > 0.0       # the current bows it downstream
    assert d["shape[20].y"][-1] == pytest.approx(-33.5)


def test_rotor_alone_gives_its_mean_thrust(built, tmp_path):
    d = simulate(built["Rotor"], tmp_path)
    assert d["thrust"].mean() == pytest.approx(181.0, rel=0.02)
    assert d["power"].mean() > 0.0
