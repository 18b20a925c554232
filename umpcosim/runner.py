"""Cases, parameter overrides and one complete run with its files (results, summary, plots)."""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from . import ssp
from .master import Simulation, SimulationError, load_system

ROOT = Path(__file__).resolve().parent.parent
SSP_DIR = ROOT / "ssp"
CASES_DIR = SSP_DIR / "cases"
DEFAULT_CASE = "paper_n1000_u0514"


def case_names() -> list[str]:
    return sorted(p.stem for p in CASES_DIR.glob("*.ssv"))


def parse_value(text: str):
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def parse_sets(items: list[str]) -> dict[str, object]:
    """`instance.variable=value` strings to a dict; a name without an instance applies to all."""
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise SimulationError(f"--set {item!r}: expected instance.variable=value")
        out[name.strip()] = parse_value(value.strip())
    return out


def distribute(system: ssp.System, flat: dict[str, object], origin: str) -> dict[str, dict]:
    """{name: value} -> {instance: {variable: value}}; unknown names are errors listing the valid ones."""
    out: dict[str, dict] = {}
    for name, value in flat.items():
        head, _, rest = name.partition(".")
        if head in system.components and rest:
            out.setdefault(head, {})[rest] = value
            continue
        targets = [c for c, comp in system.components.items()
                   if comp.connectors.get(name, ("",))[0] == "parameter"]
        if not targets:
            valid = sorted({f"{c}.{n}" for c, comp in system.components.items()
                            for n, (kind, *_r) in comp.connectors.items() if kind == "parameter"})
            raise SimulationError(f"{origin}: unknown parameter {name!r}; valid names are "
                                  f"{', '.join(valid)} (or a bare name shared by several FMUs)")
        for c in targets:
            out.setdefault(c, {})[name] = value
    return out


def case_parameters(case: str) -> dict[str, object]:
    path = CASES_DIR / f"{case}.ssv"
    if not path.exists():
        raise SimulationError(f"unknown case {case!r}; cases are: {', '.join(case_names())}")
    return ssp.read_ssv(path)


def ensure_built(quiet: bool = True) -> Path:
    """Build the FMUs if they are missing or older than their sources; return the FMU folder."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("umpcosim_build_fmu", ROOT / "build_fmu.py")
    build_fmu = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build_fmu)
    if build_fmu.is_stale(ROOT / "build"):
        if not quiet:
            print("building the FMUs (python build_fmu.py) ...")
        build_fmu.build(ROOT / "build", quiet=True)
    return ROOT / "build" / "fmu"


def summarise(result: dict, window: float = 100.0) -> dict:
    """Final value, mean and half peak-to-peak over the last `window` s of the kept columns."""
    t = result.get("window_time", result["time"])
    data = result.get("window_data", result["data"])
    mask = t >= t[-1] - window - 1e-9
    final, mean, amp = {}, {}, {}
    for j, name in enumerate(result["columns"]):
        col = data[:, j]
        final[name] = float(col[-1])
        mean[name] = float(np.mean(col[mask]))
        amp[name] = float(0.5 * (np.max(col[mask]) - np.min(col[mask])))
    return {"final": final, "mean_last_100s": mean, "amplitude_last_100s": amp}


def overrides(system: ssp.System, case: str, sets: list[str] | None) -> dict[str, dict]:
    """{instance: {variable: value}} of a named case plus --set items, names checked."""
    params = distribute(system, case_parameters(case), f"case {case}")
    for inst, values in distribute(system, parse_sets(sets), "--set").items():
        params.setdefault(inst, {}).update(values)
    return params


def write_run(out: Path, case: str, result: dict, parameters: dict[str, dict], wall: float, step: float,
              algorithm: str, plots: bool = True) -> dict:
    """summary.json (and the plots) of a finished run; returns the summary."""
    summary = {
        "case": case,
        "stop_time": float(result["time"][-1]),
        "step_size": float(step),
        "algorithm": algorithm,
        "wall_time_s": wall,
        **summarise(result),
        "parameters": {f"{i}.{k}": v for i, values in parameters.items() for k, v in sorted(values.items())},
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if plots:
        from .plots import plot_cable_shape, plot_trajectory
        plot_trajectory([(case, result["time"], result["data"], result["columns"])], out / "trajectory.png")
        plot_cable_shape([(case, result["last"])], out / "cable_shape.png")
    summary["out"] = str(out)
    return summary


def run_case(case: str = DEFAULT_CASE, sets: list[str] | None = None, stop_time: float | None = None,
             step: float | None = None, algorithm: str = "gauss-seidel", out: str | Path | None = None,
             output_interval: float | None = None, plots: bool = True, progress: bool | None = None,
             system_path: str | Path | None = None, checkpoint_every: float | None = None) -> dict:
    """Run a named case with overrides; write results.csv, summary.json and the plots into out.

    With checkpoint_every (s), out/checkpoint.ump is kept up to date and out/run.json records
    the run's settings, so that resume(out) can continue a killed run."""
    fmu_dir = ensure_built()
    out = Path(out or ROOT / "runs" / case)
    out.mkdir(parents=True, exist_ok=True)
    settings = {"case": case, "sets": list(sets or []), "stop_time": stop_time, "step": step,
                "algorithm": algorithm, "output_interval": output_interval,
                "system_path": str(system_path) if system_path else None, "checkpoint_every": checkpoint_every}
    if checkpoint_every:
        (out / "run.json").write_text(json.dumps(settings, indent=2))
    return _run(out, settings, fmu_dir, plots, progress, resume=None)


def resume(out: str | Path, plots: bool = True, progress: bool | None = None) -> dict:
    """Continue a run killed after its last checkpoint (`umpcosim run --resume DIR`)."""
    out = Path(out)
    try:
        settings = json.loads((out / "run.json").read_text())
    except (OSError, ValueError) as e:
        raise SimulationError(f"{out}: not a checkpointed run folder (run.json: {e})") from None
    if not (out / "checkpoint.ump").exists():
        raise SimulationError(f"{out}: no checkpoint.ump to resume from")
    return _run(out, settings, ensure_built(), plots, progress, resume=out / "checkpoint.ump")


def _run(out: Path, st: dict, fmu_dir: Path, plots: bool, progress, resume) -> dict:
    system = load_system(st["system_path"] or SSP_DIR, fmu_dir=fmu_dir)
    sim = Simulation(system, overrides(system, st["case"], st["sets"]))
    wall = time.perf_counter()
    result = sim.run(stop_time=st["stop_time"], step_size=st["step"], algorithm=st["algorithm"],
                     results_csv=out / "results.csv", output_interval=st["output_interval"], progress=progress,
                     checkpoint=out / "checkpoint.ump" if st["checkpoint_every"] else None,
                     checkpoint_every=st["checkpoint_every"], resume=resume)
    wall = time.perf_counter() - wall
    return write_run(out, st["case"], result, sim.parameters, wall, st["step"] or system.step_size or ssp.STEP_SIZE,
                     st["algorithm"], plots)
