"""How much slower each FMU steps where numba is missing: the figure of the warning the FMU then
logs (fmu_src/umpcosim_boot.py, docs/hosts.md).

    python benchmarks/bench_no_numba.py [--steps 40] [--repeat 3]

Each FMU runs alone through fmpy (its default parameters and start inputs) in a fresh process,
once as it is and once with numba refused at import (what a Python without numba gives); after
a warm-up of 10 steps (numba's cache loaded, the first compiled calls made), the time of the
next STEPS steps of 0.05 s. Printed: ms per step each way and their ratio, best of the repeats,
the runs interleaved.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

STEPPER = """
import sys, time
if sys.argv[3] == "without":
    sys.modules["numba"] = None          # as if numba were not installed
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path, steps = sys.argv[1], int(sys.argv[2])
md = read_model_description(path)
fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName="x")
fmu.instantiate()
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
t, h = 0.0, 0.05
for _ in range(10):
    fmu.doStep(t, h)
    t += h
start = time.perf_counter()
for _ in range(steps):
    fmu.doStep(t, h)
    t += h
print((time.perf_counter() - start) / steps)
fmu.terminate()
fmu.freeInstance()
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    from umpcosim import build
    with tempfile.TemporaryDirectory() as tmp:
        fmus = build.ensure_built(Path(tmp) / "build")
        script = Path(tmp) / "stepper.py"
        script.write_text(STEPPER)
        best: dict = {}
        for _ in range(args.repeat):
            for model in build.SCRIPTS:
                for mode in ("with", "without"):
                    out = subprocess.run([sys.executable, str(script), str(fmus / f"{model}.fmu"), str(args.steps), mode],
                                         capture_output=True, text=True, check=True).stdout
                    t = float(out.strip().splitlines()[-1])
                    best[model, mode] = min(best.get((model, mode), t), t)
    print(f"{'FMU':10s} {'numba ms/step':>14s} {'no numba ms/step':>17s} {'ratio':>8s}")
    for model in build.SCRIPTS:
        a, b = best[model, "with"], best[model, "without"]
        print(f"{model:10s} {1e3 * a:14.3f} {1e3 * b:17.3f} {b / a:8.0f}")


if __name__ == "__main__":
    main()
