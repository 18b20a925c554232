"""A small mutation run: plausible bugs put into the code one at a time, the test suite run after
each; a bug the suite does not notice (a survivor) is a test that is missing.

    python benchmarks/mutation.py [--only N ...] [--marker "not slow"] [--first FILE ...] [--list]

Each mutation is an exact text replacement in one file of a private copy of this checkout (the
checkout itself is never touched); the suite (`python -m pytest -x -m MARKER` in that copy) is
run after each, and the mutation is killed when it fails. Mutations of the kernels change the
FMUs' build id, so each such run rebuilds the FMUs and numba compiles their loops again (about
a minute each). The test files run tier by tier (tests/conftest.py's TIERS: unit, fmu, then
system), the cheapest first, so that a killed mutation is found sooner; `--first` runs the named
files before all others. The whole suite runs all the same: a survivor has passed every test.
Prints one line per mutation and the score.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# (file, text, replacement, what the bug is)
MUTATIONS = [
    ("umpcosim/parameters.py", "        params.setdefault(inst, {}).update(values)\n    return linked(system, params)",
     "        for k, v in values.items():\n            params.setdefault(inst, {}).setdefault(k, v)\n"
     "    return linked(system, params)",
     "--set loses to a value the case sets"),
    ("umpcosim/packed/interface.py", "0.514, minimum=0.0, maximum=10.0, positive=True),",
     "0.514, minimum=0.0, maximum=10.0, positive=False),", "reference_speed range includes 0"),
    ("umpcosim/packed/physics/platform.py", "b0, b1, b2 = t1[0] + d[6] + t2[0], t1[1] + d[7] + t2[1], t1[2] + d[8] + t2[2]",
     "b0, b1, b2 = d[6] + t2[0], d[7] + t2[1], d[8] + t2[2]", "fairlead acceleration without w x (v + w x r)"),
    ("umpcosim/packed/physics/platform.py", "fr[i] + nb * up[i] - ma[i] * wc[i]", "fr[i] - nb * up[i] - ma[i] * wc[i]",
     "net buoyancy pushes down"),
    ("umpcosim/packed/physics/platform.py", "    mz = -c * (cx * s1 + w[2] * s2)", "    mz = c * (cx * s1 + w[2] * s2)",
     "hull drag moment about z with the wrong sign"),
    ("umpcosim/packed/physics/cable_ros2.py", "    out[1] = ten * ty + kn * ny + kt * ty - 0.5 * p[P_WL]",
     "    out[1] = ten * ty + kn * ny + kt * ty", "top-node force without its share of the wet weight"),
    ("umpcosim/packed/physics/cable_ros2.py", "            f[i, 1] += p[P_KB] * depth - p[P_CB] * vv[i, 1]",
     "            f[i, 1] += p[P_KB] * depth + p[P_CB] * vv[i, 1]", "seabed damping that pushes along the motion"),
    ("umpcosim/packed/physics/rotor.py", "    tau = travel / k[K_UREF]",
     "    tau = travel",
     "ripple phase not scaled by the reference speed"),
    ("umpcosim/packed/physics/rotor.py", "    scale = ratio * abs(ratio)", "    scale = ratio", "loads scale with U, not U^2"),
    ("umpcosim/master.py", "                if gauss_seidel:\n                    self._refresh_feedthrough()",
     "                if False:\n                    self._refresh_feedthrough()", "recorded rows not settled in Gauss-Seidel"),
    ("umpcosim/master.py", "        if self.wiring.mean_for_next is None:\n            return c",
     "        if True:\n            return c", "Gauss-Seidel takes the predicted means"),
    ("umpcosim/recording.py", "        return k % self.every == 0 or k == self.n_steps",
     "        return k % self.every == 0", "the stop time missing from the rows"),
    ("umpcosim/recording.py", "                self._fh.truncate(self._good_bytes)", "                pass",
     "a failed write leaves half a row"),
    ("umpcosim/parameters.py", '"no": False, "off": False}', '"no": True, "off": False}', "'no' read as true"),
    ("umpcosim/packed/slave.py", "        if not self._finite_inputs():", "        if False:",
     "a NaN input is stepped"),
    ("umpcosim/packed/datafile.py", "    if hashlib.sha256(", "    if False and hashlib.sha256(",
     "checksum not checked"),
    ("umpcosim/errors.py", "class StepFailure(SimulationError):\n    exit_status = 1",
     "class StepFailure(SimulationError):\n    exit_status = 2", "a failed run reported as a usage error"),
    ("umpcosim/interrupt.py", "    if not _state[\"defer\"]:\n        raise KeyboardInterrupt",
     "    if True:\n        raise KeyboardInterrupt", "Ctrl-C raised inside the FMUs"),
    ("umpcosim/runner.py", "    if ours and not overwrite:", "    if False:", "another run's folder overwritten unasked"),
    ("umpcosim/packed/physics/cable.py", "            raise CableDivergence(f\"cable strain {strain:.3g} exceeds {EPS_MAX:g}\")",
     "            pass", "an over-stretched line goes on"),
    ("umpcosim/packed/physics/platform.py", "    out[4] = (cf * w1 - sf * w2) / ct", "    out[4] = (cf * w1 + sf * w2) / ct",
     "yaw rate with the wrong sign of its roll term"),
    ("umpcosim/packed/physics/platform.py", "    held[0], held[1], held[2] = _mtv(r, loads[3], loads[4], loads[5])\n",
     "    held[0], held[1], held[2] = math.nan, 0.0, 0.0\n",
     "the rotor's force and moment held in the inertial frame over the platform's step, not with the shaft"),
    ("umpcosim/packed/physics/rotor.py", "    out[7], out[8], out[9] = fn * e0, fn * e1, fn * e2\n",
     "    out[7], out[8], out[9] = fn * d0, fn * d1, fn * d2\n",
     "the predicted thrust along the axis of the step's start, not the turned one"),
    ("umpcosim/packed/physics/rotor.py", "step_kernel(k, table, travel, u[0:3], u[3:6], h, w, w - w_prev, u[3:6] - v_prev, out[:14])",
     "step_kernel(k, table, travel, u[0:3], u[3:6], h, w, w - w, u[3:6] - v_prev, out[:14])",
     "the shaft's predicted turning without the angular acceleration"),
    ("umpcosim/packed/physics/rotor.py", "step_kernel(k, table, travel, u[0:3], u[3:6], h, w, w - w_prev, u[3:6] - v_prev, out[:14])",
     "step_kernel(k, table, travel, u[0:3], u[3:6], h, w, w - w_prev, u[3:6] - u[3:6], out[:14])",
     "with relative inflow, the inflow ahead at the hub velocity held"),
    # -- (1) a piece the reference (and any oracle that took it) shares with what it checks
    ("umpcosim/packed/physics/cable.py", "return 0.5 * self.l0 * (self.mu + self.rho * self.area * self.ca_n)",
     "return 0.5 * self.l0 * (self.mu + self.rho * self.area * self.ca_t)",
     "the top node's added mass with the tangential coefficient (master and reference both carry it)"),
    ("umpcosim/packed/physics/platform.py", 'point_mass_matrix(m_k, r_k)',
     'point_mass_matrix(m_k, r_g)',
     "the cable's top node carried at the CG, not at the fairlead (FMU and reference share the matrix)"),
    # -- (2) a term that vanishes at a parameter's default
    ("umpcosim/packed/physics/rotor.py", "math.sin(phase + k[K_PHQ])", "math.sin(phase)",
     "the torque ripple's phase ignored (no effect at ripple_phase = 0)"),
    ("umpcosim/packed/physics/rotor.py", "    out[8] = torque * speed0 * u / k[K_UREF]", "    out[8] = torque * speed0",
     "the power without the rotor speed's inflow factor (no effect at U = U0)"),
    ("umpcosim/packed/physics/rotor.py", "    scale = ratio * abs(ratio)", "    scale = ratio * ratio",
     "the loads' inflow scale even in the inflow (a flow from behind still pushes downstream)"),
    ("umpcosim/packed/physics/cable.py", "return SEABED_STIFFNESS * self.diameter * self.l0",
     "return SEABED_STIFFNESS * self.diameter", "the seabed stiffness per node without the segment length (1 m by default)"),
    ("umpcosim/packed/physics/cable.py", "np.array([self.ea / self.l0, self.ba / self.l0,",
     "np.array([self.ea, self.ba / self.l0,", "the segment stiffness EA, not EA / l0 (l0 = 1 m by default)"),
    ("umpcosim/packed/physics/platform.py", "cd_axial * abs(ua) * ua", "cd_axial * ua * ua",
     "the hull's axial drag even in the axial flow (never driven negative by default)"),
    # -- (4) generated files by their meaning
    ("umpcosim/build.py", '            sv.set("initial", "exact")', '            sv.set("initial", "approx")',
     "parameters declared initial=approx in the model description"),
    ("umpcosim/build.py", "index[name] for name in feedthrough.get(v.name, ())", "index[name] for name in ()",
     "outputs declared without their direct dependencies on inputs"),
    ("umpcosim/ssp.py", '    return t in ("true", "1")', '    return t == "true"', "an SSV's xs:boolean 1 read as false"),
    ("umpcosim/ssp.py", "    if isinstance(value, float):\n        return repr(value)",
     "    if isinstance(value, float):\n        return f\"{value:g}\"",
     "the SSD and SSV written with six significant digits"),
    # -- (3) what the user reads against its source
    ("umpcosim/runner.py", "    mask = t >= t[-1] - window - 1e-9", "    mask = t > t[-1] - window",
     "the summary window without its first row (the row at exactly t_end - 100 s)"),
    ("umpcosim/recording.py", "math.ceil(WINDOW / (grid.every * grid.h)) + 1)", "math.ceil(WINDOW / (grid.every * grid.h)))",
     "the kept window one row short of 100 s"),
    ("umpcosim/runner.py", 'if t[-1] - start >= window - 1e-9 else "whole run"',
     'if t[-1] - t[mask][0] >= window - 1e-9 else "whole run"',
     "the window's name from its span: a run of 150 s with rows every 0.7 s said to be summarised whole"),
    ("umpcosim/cli.py", "yaw mean {_angle_text(m['platform.yaw'])}", "yaw mean {_angle_text(f['platform.yaw'])}",
     "the printed yaw mean is the final yaw"),
    ("umpcosim/plots.py", '("platform.pitch", "pitch (deg)", 180 / np.pi)', '("platform.pitch", "pitch (deg)", 1.0)',
     "the trajectory's pitch drawn in radians on a degree axis"),
    ("umpcosim/runner.py", 'plot_trajectory([(case, result["time"], result["data"], result["columns"])], tmp)',
     'plot_trajectory([(case, result["window_time"], result["window_data"], result["columns"])], tmp)',
     "the trajectory drawn over the last 100 s only"),
    ("umpcosim/recording.py", '        self.kept[:len(saved["kept"])] = saved["kept"]\n        self.kept_t[:len(saved["kept_t"])] = saved["kept_t"]\n',
     "", "a resumed run's trajectory without the rows before the checkpoint"),
    ("umpcosim/cli.py", "final X {r['final.platform.x']:7.3f} m", "final X {r['mean.platform.x']:7.3f} m",
     "the sweep prints the mean X as the final X"),
    ("umpcosim/modes.py", "natural = f\"{m['natural_period_s']:.3f}\"", "natural = f\"{m['period_s']:.3f}\"",
     "modes prints the damped period as the natural period"),
    ("umpcosim/parameters.py", "            values.get(inst, {}).pop(name, None)\n", "            pass\n",
     "the reference and modes carry the SSD's top_node_mass of the default line, the master the cable's"),
    ("umpcosim/plots.py", "np.concatenate((base + lo, base + hi, np.arange(m, n)))",
     "np.concatenate((base + lo, np.arange(m, n)))", "a long trajectory drawn through its buckets' minima: peaks lost"),
]


def tier_order(work: Path, first: list[str]) -> list[str]:
    """The test files of the copy: `first`, then by tier (unit, fmu, system: TIERS in
    tests/conftest.py, read as the literal it is), then any other, each group by name."""
    import ast
    tree = ast.parse((work / "tests" / "conftest.py").read_text())
    tiers = next(ast.literal_eval(node.value) for node in tree.body if isinstance(node, ast.Assign)
                 and any(isinstance(t, ast.Name) and t.id == "TIERS" for t in node.targets))
    rank = {name: k for k, tier in enumerate(("unit", "fmu", "system")) for name in tiers.get(tier, ())}
    files = sorted(f.name for f in (work / "tests").glob("test_*.py"))
    rest = sorted((f for f in files if f"tests/{f}" not in first), key=lambda f: (rank.get(f, 3), f))
    return [*first, *(f"tests/{f}" for f in rest)]


def copy_checkout(dest: Path) -> Path:
    ignore = shutil.ignore_patterns(".git", "build", "runs", "mutants", ".venv", "__pycache__", "*.egg-info", ".pytest_cache")
    shutil.copytree(ROOT, dest, ignore=ignore)
    return dest


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", type=int, nargs="*", help="numbers of the mutations to run (default all)")
    ap.add_argument("--marker", default="not slow", help="pytest -m expression (default: the default selection)")
    ap.add_argument("--first", nargs="*", default=[], metavar="FILE",
                    help="test files to run before the rest of the suite (e.g. tests/test_printed.py)")
    ap.add_argument("--list", action="store_true")
    args = ap.parse_args()
    chosen = [(i, m) for i, m in enumerate(MUTATIONS, 1) if not args.only or i in args.only]
    if args.list:
        for i, (f, _a, _b, what) in chosen:
            print(f"{i:2d}  {f}: {what}")
        return
    killed = 0
    with tempfile.TemporaryDirectory(prefix="umpcosim_mutation_") as tmp:
        work = copy_checkout(Path(tmp) / "repo")
        env = dict(os.environ, PYTHONPATH=str(work), UMPCOSIM_CACHE_DIR=str(Path(tmp) / "cache"))
        for i, (rel, old, new, what) in chosen:
            path = work / rel
            text = path.read_text()
            if text.count(old) != 1:
                print(f"{i:2d}  SKIPPED   {rel}: the text to mutate is not there once ({what})")
                continue
            path.write_text(text.replace(old, new))
            t = time.perf_counter()
            order = tier_order(work, args.first)
            res = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m",
                                  args.marker, *order], cwd=work, env=env, capture_output=True, text=True)
            path.write_text(text)
            dead = res.returncode != 0
            killed += dead
            last = next((line for line in reversed(res.stdout.splitlines()) if "FAILED" in line or "Error" in line), "")
            print(f"{i:2d}  {'killed  ' if dead else 'SURVIVED'}  {time.perf_counter() - t:5.0f} s  {what}"
                  f"{'  (' + last.strip()[:90] + ')' if dead and last else ''}", flush=True)
    print(f"score: {killed} of {len(chosen)} killed")


if __name__ == "__main__":
    main()
