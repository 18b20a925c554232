"""Each mooring layout's lines against MoorDyn v2, driven by the same rigid-body motion of the platform.

The single-line check (tests/test_moordyn.py) prescribes the fairlead of one line; here the platform
is prescribed, and every line of the `bridle` and `spread` layouts (umpcosim/moorings.py) follows
its own attachment point:

* The start pose is the layout's equilibrium in the default case (umpcosim.equilibrium.find: the
  paper's platform and rotor at mean loads, current 0.514 m/s). About it the pose oscillates in
  surge X, sway Z and yaw, each a sine starting at t = 0 (periods 6 s, 20 s and 4 s); the bridle's
  line is the paper's (surge 0.2 m, sway 0.3 m, yaw 3 deg), the spread's the 8 mm nylon, 3.4 times
  stiffer axially (EA/L 2 990 N/m): surge and sway 0.1 m keep its downstream line, 78.7 N at rest,
  above 30 N (at 0.2 m it comes within 7 N of slack: a taut line is what is compared here).
* Each line's fairlead at every 0.05 s macro step is where the platform kernel's kinematics puts
  its attachment point (PlatformModel.kinematics of the pose, the layout's attachment points as the
  SSD variant sets them); between steps it moves linearly, in both codes (MoorDyn's
  Step(x, xd, t, dt) moves a coupled point that way; ours gets the same path through
  CableModel.advance).
* Ours: the cable kernel of every line (the Cable FMU's defaults, 20 segments), started from its
  static shape at the start pose (statics.static_shape, as `static_start` does), current included.
* MoorDyn: the MoorDyn v2 file umpcosim.moordyn_file.export_text writes for the lines (a Fixed
  anchor and a Coupled fairlead point per line, the current as its steady profile file), RK2.
  Its Init solves the statics without the current, so before t = 0 its fairleads are held at the
  start pose for PRE_ROLL s; then it too is at rest in the current (the forces of both at rest
  are compared below), and both start the motion from rest.
* dtM: the file's step for the bridle (0.52 ms: moordyn_file.moordyn_step, the seabed contact's
  bound for the paper's line); 0.5 ms for the nylon, whose file step is 0.038 ms (the same bound
  for its light node, which these lines, 1 m above the seabed, never meet): 13 times fewer steps,
  means, amplitudes and RMS within 0.003 N. The bound that matters for the nylon is that of its fast axial
  waves: a node of 0.0475 kg (CaAx 0.15 included) between segments of EA/l0 = 59 800 N/m has a
  highest axial frequency 2 sqrt(k/m) = 2 240 rad/s, damped at about 0.75 of critical; MoorDyn's
  explicit RK2 amplifies it by |1 + z + z^2/2| = 1.07 per step at 1 ms (omega dtM = 2.24), and
  at 1 ms MoorDyn stops with "error integrating" (line 2's nodes NaN) while held still; 0.7 ms
  runs, and 0.2 ms changes no mean, amplitude or RMS by more than 0.002 N.

Compared per line over t in [T_SETTLE, T_END] s after the motion's start, the fairlead tension
|F| (the same quantity and sign in both codes, test_moordyn.py): its oscillation amplitude (half
peak-to-peak) and its RMS about the mean within 3 % of MoorDyn's, the RMS of the difference within
3 % of MoorDyn's amplitude (the single-line check's bars), and the mean within 1 %; and the RMS of
the force vectors' difference (what the platform takes) within 3 % of that amplitude too.
"""
from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np
import pytest

moordyn = pytest.importorskip("moordyn")

from test_moordyn import quiet_fd  # noqa: E402
from umpcosim import equilibrium, moordyn_file, runner, ump  # noqa: E402
from umpcosim.parameters import parameter_values  # noqa: E402
from umpcosim.packed.physics.statics import static_shape  # noqa: E402

H = 0.05                        # macro step (s)
PRE_ROLL = 40.0                 # s MoorDyn holds its fairleads still before t = 0 (at rest by 10 s)
T_END, T_SETTLE = 70.0, 10.0    # s after the motion's start
PERIODS = {"x": 6.0, "z": 20.0, "yaw": 4.0}      # s: surge, sway, yaw
MOTION = {"bridle": {"x": 0.2, "z": 0.3, "yaw": math.radians(3.0)},     # m, m, rad
          "spread": {"x": 0.1, "z": 0.1, "yaw": math.radians(3.0)}}
NYLON_DTM = 0.0005              # s, MoorDyn's step for the spread's nylon (the docstring's axial waves)
POSE_INDEX = {"x": 0, "z": 2, "yaw": 4}           # in the platform state (x, y, z, roll, yaw, pitch, ...)


@dataclass
class Run:
    """One layout under the prescribed motion: per line the forces of both codes (steps, 3) at
    the step ends (times ts), and the forces at rest at t = 0 (ours: the static shape's)."""

    ts: np.ndarray
    ours: dict
    theirs: dict
    ours_at_rest: dict
    theirs_at_rest: dict
    fairleads0: dict
    equilibrium: object
    dtm: float


def layout_system(layout: str):
    """The layout's system at its equilibrium: (CoupledSystem, Equilibrium, lines)."""
    system, over, _grid = runner.plan(runner.DEFAULT_CASE, None, system_path=runner.system_folder(mooring=layout))
    lines = ump.mooring_lines(system)
    coupled, eq = equilibrium.find(parameter_values(system, over), lines=lines)
    return coupled, eq, lines


def prescribed_state(pose0: np.ndarray, layout: str, t: float) -> np.ndarray:
    """The platform state at t: the pose pose0 plus the layout's sines (velocities 0: only the
    positions the kinematics gives are used, the fairleads' velocity is that of the linear path)."""
    x = np.zeros(12)
    x[:6] = pose0
    for dof, amp in MOTION[layout].items():
        x[POSE_INDEX[dof]] += amp * math.sin(2.0 * math.pi * t / PERIODS[dof])
    return x


def fairlead_paths(coupled, pose0, layout: str, steps: int) -> dict:
    """{line: (steps + 1, 3)} the fairlead at every step boundary, from the platform kernel's kinematics."""
    insts = [inst for inst, _ in coupled.lines]
    out = {inst: np.empty((steps + 1, 3)) for inst in insts}
    for k in range(steps + 1):
        kin = coupled.platform.kinematics(prescribed_state(pose0, layout, k * H))
        for inst in insts:
            out[inst][k] = coupled.top(kin, inst)[0]
    return out


def run_ours(coupled, paths: dict, steps: int) -> tuple[dict, dict]:
    forces, at_rest = {}, {}
    for inst, _ in coupled.lines:
        m, path = coupled.cables[inst], paths[inst]
        r = static_shape(m, path[0])[0]
        v = np.zeros_like(r)
        at_rest[inst] = m.fairlead_force(path[0], np.zeros(3), r, v)[0]
        f, dt = np.empty((steps, 3)), None
        for k in range(steps):
            r, v, _, dt, f[k], *_ = m.advance(path[k], (path[k + 1] - path[k]) / H, r, v, H, None, dt)
        forces[inst] = f
    return forces, at_rest


def moordyn_text(coupled, fairleads0: dict, dtm: float | None) -> tuple[str, str | None, float]:
    """export_text's file of the lines at the start pose, its dtM replaced by dtm (None: kept)."""
    lines = [moordyn_file.ExportedLine(inst, coupled.p[inst], coupled.cables[inst], fairleads0[inst],
                                       np.array(coupled.cables[inst].anchor, dtype=float)) for inst, _ in coupled.lines]
    text, profile = moordyn_file.export_text(lines, "umpcosim layout under a prescribed platform motion")
    rows = text.splitlines()
    (i,) = [j for j, row in enumerate(rows) if row.split()[-1:] == ["dtM"]]
    if dtm is None:
        dtm = float(rows[i].split()[0])
    rows[i] = f"{dtm!r}  dtM"
    return "\n".join(rows) + "\n", profile, dtm


def run_moordyn(coupled, paths: dict, steps: int, dtm: float | None) -> tuple[dict, dict, float]:
    insts = [inst for inst, _ in coupled.lines]
    text, profile, dtm = moordyn_text(coupled, {i: paths[i][0] for i in insts}, dtm)
    forces = {inst: np.empty((steps, 3)) for inst in insts}

    def x_of(k):                        # every coupled point's position, MoorDyn's frame, in the file's order
        return [c for i in insts for c in moordyn_file.to_md(paths[i][k])]

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "lines.txt")
        with open(path, "w") as fh:
            fh.write(text)
        if profile is not None:
            with open(os.path.join(tmp, moordyn_file.CURRENT_FILE), "w") as fh:
                fh.write(profile)
        with quiet_fd():                 # MoorDyn prints its time to stdout at every step
            system = moordyn.Create(path)
            x0, still = x_of(0), [0.0] * (3 * len(insts))
            err = moordyn.Init(system, x0, still)
            assert err == 0, f"MoorDyn Init returned {err}"
            for k in range(round(PRE_ROLL / H)):
                f = moordyn.Step(system, x0, still, k * H, H)
            at_rest = {i: moordyn_file.from_md(f[3 * j:3 * j + 3]) for j, i in enumerate(insts)}
            for k in range(steps):
                t = PRE_ROLL + k * H
                xd = [(b - a) / H for a, b in zip(x_of(k), x_of(k + 1))]
                f = moordyn.Step(system, x_of(k), xd, t, H)
                for j, inst in enumerate(insts):
                    forces[inst][k] = moordyn_file.from_md(f[3 * j:3 * j + 3])
            moordyn.Close(system)
    return forces, at_rest, dtm


_RUNS: dict[str, Run] = {}


def layout_run(layout: str) -> Run:
    if layout not in _RUNS:
        coupled, eq, _lines = layout_system(layout)
        steps = round(T_END / H)
        paths = fairlead_paths(coupled, np.asarray(eq.pose, dtype=float), layout, steps)
        ours, ours_rest = run_ours(coupled, paths, steps)
        theirs, theirs_rest, dtm = run_moordyn(coupled, paths, steps, NYLON_DTM if layout == "spread" else None)
        _RUNS[layout] = Run(H * np.arange(1, steps + 1), ours, theirs, ours_rest, theirs_rest,
                            {i: p[0] for i, p in paths.items()}, eq, dtm)
    return _RUNS[layout]


def statistics(run: Run, inst: str) -> dict:
    """Over the comparison window: mean, amplitude (half peak-to-peak) and RMS about the mean of
    both codes' tension, the RMS of their difference and that of the force vectors' difference (N)."""
    sel = run.ts > T_SETTLE
    ours, theirs = (np.linalg.norm(f[inst][sel], axis=1) for f in (run.ours, run.theirs))
    vector = run.ours[inst][sel] - run.theirs[inst][sel]
    out = {"rms_difference": float(np.sqrt(np.mean((ours - theirs) ** 2))),
           "rms_vector_difference": float(np.sqrt(np.mean(np.sum(vector ** 2, axis=1))))}
    for who, t in (("ours", ours), ("moordyn", theirs)):
        out[who] = {"mean": float(t.mean()), "amplitude": float(0.5 * np.ptp(t)), "rms": float(t.std()),
                    "min": float(t.min())}
    return out


LINES = [("bridle", "cable"), ("bridle", "cable2"),
         ("spread", "cable"), ("spread", "cable2"), ("spread", "cable3"), ("spread", "cable4")]


@pytest.mark.parametrize("layout", ["bridle", pytest.param("spread", marks=pytest.mark.slow)])   # spread: 5 s, slow tier
def test_the_fairleads_follow_the_platform_and_both_start_at_rest(layout):
    """At t = 0 each fairlead is where the equilibrium puts it, and both codes' lines at rest there
    (ours from the static solve with the current, MoorDyn's after PRE_ROLL s held still in it)
    pull on it with the same force vector within 0.5 % (measured: at most 0.15 %)."""
    run = layout_run(layout)
    assert set(run.ours) == set(run.equilibrium.fairleads) == {inst for lay, inst in LINES if lay == layout}
    for inst, at in run.fairleads0.items():
        np.testing.assert_allclose(at, run.equilibrium.fairleads[inst], atol=1e-9)
        ours, theirs = run.ours_at_rest[inst], run.theirs_at_rest[inst]
        assert np.linalg.norm(ours) == pytest.approx(run.equilibrium.top_tensions[inst], rel=1e-6)
        assert np.linalg.norm(ours - theirs) <= 0.005 * np.linalg.norm(theirs), (layout, inst, ours, theirs)


@pytest.mark.parametrize("layout,inst", LINES)
def test_each_line_against_moordyn_under_the_same_platform_motion(layout, inst):
    run = layout_run(layout)
    s = statistics(run, inst)
    o, m = s["ours"], s["moordyn"]
    msg = (f"{layout}/{inst}: mean {o['mean']:.3f} vs MoorDyn {m['mean']:.3f} N, amplitude {o['amplitude']:.3f} vs "
           f"{m['amplitude']:.3f} N, RMS {o['rms']:.3f} vs {m['rms']:.3f} N, RMS difference "
           f"{s['rms_difference']:.3f} N, of the force vector {s['rms_vector_difference']:.3f} N "
           f"(MoorDyn dtM {run.dtm:g} s)")
    # the motion loads the line and leaves it taut: the comparison is of a real oscillation
    assert m["amplitude"] > 0.05 * m["mean"] and m["min"] > 0.25 * m["mean"], msg
    assert abs(o["amplitude"] - m["amplitude"]) <= 0.03 * m["amplitude"], msg
    assert abs(o["rms"] - m["rms"]) <= 0.03 * m["rms"], msg
    assert s["rms_difference"] <= 0.03 * m["amplitude"], msg
    # the vector too (what the platform takes): its direction as well as its size
    assert s["rms_vector_difference"] <= 0.03 * m["amplitude"], msg
    assert abs(o["mean"] - m["mean"]) <= 0.01 * m["mean"], msg


def table() -> list[str]:
    """The comparison of every line as the rows of docs/VALIDATION.md's table (markdown)."""
    rows = [("| layout / line | MoorDyn dtM (ms) | mean ours / MoorDyn (N) | amplitude ours / MoorDyn (N) | "
             "difference | RMS ours / MoorDyn (N) | difference | RMS of the difference (% of MoorDyn's amplitude) | "
             "of the force vector |"),
            "|---|---|---|---|---|---|---|---|---|"]
    for layout, inst in LINES:
        run = layout_run(layout)
        s = statistics(run, inst)
        o, m = s["ours"], s["moordyn"]
        rows.append(f"| {layout} / {inst} | {1e3 * run.dtm:g} | {o['mean']:.2f} / {m['mean']:.2f} | "
                    f"{o['amplitude']:.2f} / {m['amplitude']:.2f} | "
                    f"{100 * (o['amplitude'] / m['amplitude'] - 1):+.2f} % | "
                    f"{o['rms']:.2f} / {m['rms']:.2f} | {100 * (o['rms'] / m['rms'] - 1):+.2f} % | "
                    f"{s['rms_difference']:.3f} N ({100 * s['rms_difference'] / m['amplitude']:.2f} %) | "
                    f"{s['rms_vector_difference']:.3f} N ({100 * s['rms_vector_difference'] / m['amplitude']:.2f} %) |")
    for layout in ("bridle", "spread"):
        run = layout_run(layout)
        at_rest = ", ".join(f"{inst} {np.linalg.norm(run.ours_at_rest[inst]):.2f} / "
                            f"{np.linalg.norm(run.theirs_at_rest[inst]):.2f}" for inst in run.ours)
        rows.append(f"\nat rest, {layout}: ours / MoorDyn (N): {at_rest}")
    return rows


if __name__ == "__main__":
    print("\n".join(table()))
