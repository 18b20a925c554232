"""The coupling error of every mooring layout over 600 s: the co-simulation (our master, 0.05 s)
against the single-process reference (umpcosim.reference: the platform, every line and the rotor
as one ODE, Radau at rtol 1e-8), the largest difference over the whole run, every step compared.

The bar (as for the single line, docs/VALIDATION.md): Gauss-Seidel within 1 cm in X, Y, Z and
0.02 deg in roll, pitch and yaw. Jacobi (libcosim's and Ecos's algorithm) meets it on the bridle;
on the spread it misses it in yaw at 0.05 s (0.026 deg, 5.85 s into the start, where the four
lines snap taut) and meets it at 0.025 s (0.006 deg): an error of second order in the macro step,
as Gauss-Seidel's, with a larger constant (an expected failure below, strict).

The bridle runs the whole 600 s (about a minute for the reference and both runs). The spread's
reference over 600 s takes 52 minutes of CPU (Radau takes steps of a few ms all along
with the nylon lines, against about 0.04 s on the bridle), far beyond the slow tier's budget, so
the test holds it to the bar over its first SPREAD_STOP s, which hold the start (every line
snapping taut from straight and unstretched): every largest difference over 600 s falls in them,
the 30 s give the same figures to the digits shown. See
docs/VALIDATION.md ("Several lines: the coupling error and other hosts").
"""
import functools

import numpy as np
import pytest

from umpcosim import runner, ssp
from umpcosim.parameters import overrides, parameter_values
from umpcosim.recording import TimeGrid
from umpcosim.reference import CoupledSystem, integrate
from umpcosim.ump import mooring_lines

pytestmark = pytest.mark.slow

STOP, STEP = 600.0, 0.05
SPREAD_STOP = 30.0
CASE = "paper_n1000_u0514"
POSITIONS = ["platform.x", "platform.y", "platform.z"]
ANGLES = ["platform.roll", "platform.pitch", "platform.yaw"]
CM, DEG = 0.01, 0.02                  # m, deg


@functools.lru_cache(maxsize=None)
def reference(layout: str, stop: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    system = ssp.read_ssd(runner.system_folder(mooring=layout))
    params = parameter_values(system, overrides(system, CASE, None))
    r = integrate(CoupledSystem(params, lines=mooring_lines(system)), TimeGrid.make(0.0, stop, STEP), rtol=1e-8,
                  atol=1e-9, keep=POSITIONS + ANGLES, progress=False)
    return r["time"], {c: r["data"][:, j] for j, c in enumerate(r["columns"])}


JACOBI_SPREAD = "Jacobi's yaw on the spread: 0.026 deg at 0.05 s, in the start's transient (module docstring)"
CASES = [("bridle", STOP, "gauss-seidel", STEP), ("bridle", STOP, "jacobi", STEP),
         ("spread", SPREAD_STOP, "gauss-seidel", STEP),
         pytest.param("spread", SPREAD_STOP, "jacobi", STEP, marks=pytest.mark.xfail(strict=True, reason=JACOBI_SPREAD)),
         ("spread", SPREAD_STOP, "jacobi", STEP / 2)]


@pytest.mark.parametrize("layout, stop, algorithm, step", CASES)
def test_layout_cosimulation_tracks_the_reference(tmp_path, layout, stop, algorithm, step):
    runner.run_case(CASE, stop_time=stop, step=step, algorithm=algorithm, out=tmp_path, plots=False, progress=False,
                    system_path=runner.system_folder(mooring=layout))
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    data = np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1)
    t_ref, ref = reference(layout, stop)
    every = int(round(STEP / step))                                       # the reference's rows: every 0.05 s
    data = data[::every]
    np.testing.assert_allclose(data[:, 0], t_ref, rtol=0, atol=1e-9)        # both to the end
    # not trivial: the platform is carried tens of centimetres downstream
    assert abs(ref["platform.x"][-1] - ref["platform.x"][0]) > 0.1
    errors = {c: float(np.abs(data[:, header.index(c)] - ref[c]).max()) for c in POSITIONS + ANGLES}
    for c in POSITIONS:
        assert errors[c] < CM, f"{layout} {algorithm}: |co-simulation - reference| in {c} {100 * errors[c]:.3f} cm"
    for c in ANGLES:
        assert np.degrees(errors[c]) < DEG, \
            f"{layout} {algorithm}: |co-simulation - reference| in {c} {np.degrees(errors[c]):.4f} deg"
