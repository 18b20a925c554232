"""The lumped-mass cable kernel against MoorDyn v2 (the `moordyn` package, a test dependency).

The same line in both codes (docs/physics.md section 7, the paper's Table 1): L = 20 m, d = 8 mm, 1.2 kg/m,
EA = 390 MPa * pi d^2/4 = 19 604 N, Cd_n 1.2, Cd_t 0.01, Ca_n 1.0, Ca_t 0, BA = -0.8 (0.8 of
critical per segment in MoorDyn's convention), 20 segments, water 1025 kg/m3, g 9.81, no current,
seabed at 200 m (never touched). Anchor fixed at (0, -33.5, 0); the fairlead is prescribed, moving
linearly over each 0.05 s macro step (MoorDyn's Step(x, xd, t, dt) moves a coupled point the same
way), in surge (x) or heave (y) about a taut equilibrium (chord 20.40 m, mean tension 523 N) and a
nearly slack one (chord 19.60 m, mean tension 234 N).

MoorDyn settings: tScheme RK2, dtM = 0.001 s (MoorDyn reports CFL 0.02; RK4 at 0.0002 s changes
the force by < 0.1 % of its oscillation amplitude), EI = 0, coupled (Vessel) point at the fairlead.
Frames: ours has Y up, MoorDyn Z up; (x, y, z)_ours -> (x, -z, y)_MoorDyn. MoorDyn returns the force
of the lines on the coupled point (tension of the top segment plus the top node's own weight and
drag, without its inertia), the same quantity as CableModel.fairlead_force, with the same sign.

Start-up: MoorDyn's Init solves the static equilibrium (its stationary solver, ICgenDynamic = 0)
before t = 0; ours starts straight from the anchor to the fairlead at rest. The transient
(up to 240 N in the slack case) is gone after 20 s; the comparison uses t in [24, 60] s
(6 surge periods, 9 heave periods).

Tolerances: after the start-up, the mean of the fairlead tension within 1 % of
MoorDyn's, its oscillation amplitude (half peak-to-peak) within 3 % of MoorDyn's, and the RMS of the
tension difference within 3 % of MoorDyn's amplitude.
"""
from __future__ import annotations

import contextlib
import math
import os
import tempfile
import time

import numpy as np
import pytest

moordyn = pytest.importorskip("moordyn")

from umpcosim.packed import interface
from umpcosim.packed.physics import line_types  # noqa: E402
from umpcosim.packed.physics.cable import CableModel  # noqa: E402

H = 0.05                                   # macro step (s)
ANCHOR = np.array([0.0, -33.5, 0.0])
FAIRLEAD = {"taut": np.array([5.0, -13.72, 0.0]),    # chord 20.402 m, strain about 2 %
            "slack": np.array([5.0, -14.55, 0.0])}   # chord 19.599 m, a shallow catenary
MOTION = {"surge": (np.array([1.0, 0.0, 0.0]), 0.5, 6.0),   # direction, amplitude (m), period (s)
          "heave": (np.array([0.0, 1.0, 0.0]), 0.1, 4.0)}
T_END, T_SETTLE = 60.0, 24.0
MD_DTM, MD_SCHEME = 0.001, "RK2"


# ---------------------------------------------------------------------------------------------
# Harness (also used by benchmarks/bench_cable.py)
def ours_to_md(p) -> list[float]:
    """Our inertial frame (Y up) to MoorDyn's (Z up), right-handed: (x, y, z) -> (x, -z, y)."""
    return [float(p[0]), -float(p[2]), float(p[1])]


def md_to_ours(f) -> np.ndarray:
    return np.array([f[0], f[2], -f[1]])


# Our integrator runs on the Cable FMU's defaults (interface.CABLE: tolerance 0.01 N, internal
# steps of at most 0.05 s); OUR_TOLERANCE overrides the tolerance here (None: the default).
OUR_TOLERANCE = None


def cable_parameters(n: int = 20, **over) -> dict:
    p = dict(interface.parameters(interface.CABLE), segments=n, current_speed=0.0,
             **{f"anchor.{a}": float(ANCHOR[i]) for i, a in enumerate("xyz")})
    if OUR_TOLERANCE is not None:
        p["tolerance"] = OUR_TOLERANCE
    p.update(over)
    return p


def moordyn_input(path: str, fairlead, n: int = 20, dtm: float = MD_DTM, scheme: str = MD_SCHEME, **over) -> None:
    """MoorDyn v2 input file for the Table 1 line (or the line the parameters `over` give, a
    catalogue line_type among them: its properties as CableModel.from_parameters resolves them),
    anchor fixed, fairlead a coupled point."""
    p = line_types.resolve(cable_parameters(n, **over))
    d = p["diameter"]
    ea = p["youngs_modulus"] * math.pi * d * d / 4.0
    a, f = ours_to_md(ANCHOR), ours_to_md(fairlead)
    text = f"""--------------------- MoorDyn Input File ------------------------------------
umpcosim cable (docs/physics.md section 7) against MoorDyn
---------------------- LINE TYPES ----------------------------------------------------------------------
TypeName   Diam    Mass/m     EA     BA/-zeta    EI       Cd     Ca     CdAx    CaAx
(name)     (m)     (kg/m)     (N)    (N-s/-)     (N-m^2)  (-)    (-)    (-)     (-)
cable  {d!r}  {p['mass_per_length']!r}  {ea!r}  {p['internal_damping']!r}  0.0  {p['cd_normal']!r}  {p['ca_normal']!r}  {p['cd_tangential']!r}  {p['ca_tangential']!r}
---------------------- POINTS ---------------------------------------
ID   Attachment  X       Y     Z      Mass   Volume  CdA    Ca
(#)   (word/ID) (m)     (m)   (m)    (kg)   (m^3)   (m^2)  (-)
1     Fixed    {a[0]!r}  {a[1]!r}  {a[2]!r}  0  0  0  0
2     Coupled  {f[0]!r}  {f[1]!r}  {f[2]!r}  0  0  0  0
---------------------- LINES ----------------------------------------
ID   LineType   AttachA  AttachB  UnstrLen  NumSegs  LineOutputs
(#)   (name)     (ID)     (ID)      (m)       (-)      (-)
1     cable      1        2        {p['length']!r}   {n}   -
---------------------- OPTIONS -----------------------------------------
0        writeLog
{dtm!r}  dtM
{scheme} tScheme
{p['gravity']!r}  g
{p['water_density']!r}  rho
200.0    WtrDpth
0        ICgenDynamic
1        disableOutput
1        disableOutTime
------------------------- need this line --------------------------------------
"""
    with open(path, "w") as fh:
        fh.write(text)


@contextlib.contextmanager
def quiet_fd():
    """Silence MoorDyn's C++ console output (file descriptors 1 and 2)."""
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "w") as null:
        try:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for s in saved:
                os.close(s)


def prescribed(case: str, kind: str | None):
    """Fairlead position as a function of time: the case's equilibrium plus a sine (or none)."""
    x0 = FAIRLEAD[case]
    if kind is None:
        return lambda t: x0
    e, amp, period = MOTION[kind]
    w = 2.0 * math.pi / period
    return lambda t: x0 + amp * math.sin(w * t) * e


def run_ours(pos, t_end: float, n: int = 20, **over):
    """Our kernel under the prescribed fairlead. Returns (times, forces (k, 3), wall s, model, r,
    internal steps)."""
    m = CableModel.from_parameters(cable_parameters(n, **over))
    r = m.straight_line(pos(0.0))
    v = np.zeros_like(r)
    steps = int(round(t_end / H))
    forces = np.empty((steps, 3))
    dt, internal = None, 0
    t0 = time.perf_counter()
    for k in range(steps):
        a, b = pos(k * H), pos((k + 1) * H)
        r, v, _, dt, forces[k], count, *_ = m.advance(a, (b - a) / H, r, v, H, None, dt)   # force at the step end
        internal += count
    wall = time.perf_counter() - t0
    return H * np.arange(1, steps + 1), forces, wall, m, r, internal


def run_counted(case: str, kind: str, t_end: float, n: int = 20, smooth: bool = True, skip: float = 20.0, **over):
    """Ours under the prescribed fairlead, driven as the Cable FMU is in the co-simulation
    (smooth: the fairlead's position, velocity and acceleration at each step start, a C1 path)
    or as MoorDyn is (not smooth: the velocity (x(t+h) - x(t))/h held over each step, so it jumps
    at every step). Counted after `skip` s, past the start from a straight line.
    Returns (wall ms per simulated second, internal steps per macro step)."""
    x0 = FAIRLEAD[case]
    e, amp, period = MOTION[kind]
    w = 2.0 * math.pi / period
    pos = prescribed(case, kind)
    m = CableModel.from_parameters(cable_parameters(n, **over))
    r = m.straight_line(x0)
    v, dt = np.zeros_like(r), None
    steps, first = int(round(t_end / H)), int(round(skip / H))
    t0 = counted = 0
    for k in range(steps):
        if k == first:
            t0, counted = time.perf_counter(), 0
        t = k * H
        if smooth:
            r, v, _, dt, _, count, *_ = m.advance(pos(t), amp * w * math.cos(w * t) * e, r, v, H,
                                                  -amp * w * w * math.sin(w * t) * e, dt)
        else:
            r, v, _, dt, _, count, *_ = m.advance(pos(t), (pos(t + H) - pos(t)) / H, r, v, H, None, dt)
        counted += count
    return 1e3 * (time.perf_counter() - t0) / (t_end - skip), counted / (steps - first)


def run_moordyn(pos, t_end: float, n: int = 20, dtm: float = MD_DTM, scheme: str = MD_SCHEME, **over):
    """MoorDyn under the same prescribed fairlead (the line of moordyn_input's `over`). Returns
    (times, forces (k, 3) in our frame, wall s of the time loop, wall s of Init, node positions
    (n+1, 3) fairlead first, our frame)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "cable.txt")
        moordyn_input(path, pos(0.0), n, dtm, scheme, **over)
        with quiet_fd():
            system = moordyn.Create(path)
            t0 = time.perf_counter()
            err = moordyn.Init(system, ours_to_md(pos(0.0)), [0.0, 0.0, 0.0])
            t_init = time.perf_counter() - t0
        assert err == 0, f"MoorDyn Init returned {err}"
        steps = int(round(t_end / H))
        forces = np.empty((steps, 3))
        t0 = time.perf_counter()
        for k in range(steps):
            a, b = pos(k * H), pos((k + 1) * H)
            f = moordyn.Step(system, ours_to_md(a), ours_to_md((b - a) / H), k * H, H)
            forces[k] = md_to_ours(f)
        wall = time.perf_counter() - t0
        line = moordyn.GetLine(system, 1)
        nodes = np.array([md_to_ours(moordyn.GetLineNodePos(line, i)) for i in range(n, -1, -1)])
        with quiet_fd():
            moordyn.Close(system)
    return H * np.arange(1, steps + 1), forces, wall, t_init, nodes


def statistics(ts, tension, t_from=T_SETTLE):
    sel = ts > t_from
    return tension[sel].mean(), 0.5 * np.ptp(tension[sel])


# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", ["taut", "slack"])
def test_static_equilibrium_force_vector_and_sign(case):
    """Fairlead held still for 40 s: our line, started straight, and MoorDyn's, started from its
    static solve, agree on the force vector within 0.5 % (this also checks the frame map and the
    sign). MoorDyn's slack start is not exactly at rest either: its force swings 232.6-236.6 N in
    the first seconds and settles at 233.1 N, so both are compared at t = 40 s."""
    pos = prescribed(case, None)
    ts, f_ours, _, m, r, _ = run_ours(pos, 40.0)
    _, f_md, _, _, nodes = run_moordyn(pos, 40.0)
    ref = f_md[-1]
    assert ref[1] < 0.0 and ref[0] < 0.0          # the line pulls the fairlead down toward the anchor
    np.testing.assert_allclose(f_ours[-1], ref, atol=0.005 * np.linalg.norm(ref))
    # the static shape too: every node within 2 cm of MoorDyn's
    full = np.vstack([pos(40.0), r, ANCHOR])
    assert np.abs(full - nodes).max() < 0.02


@pytest.mark.slow                   # a long MoorDyn run, 6 s (the slow tier: docs/testing.md)
def test_a_catalogue_chain_at_rest_against_moordyn():
    """A catalogue line reaches MoorDyn as it reaches our kernel (both through line_types.resolve):
    MoorPy's 10 mm studless chain (2.0 kg/m, EA 8.5 MN, volume-equivalent diameter 18 mm, Cd
    1.333, Ca 1.0, Cd_ax 0.639, Ca_ax 0.5) in the slack case, held still for 40 s: the force
    vectors agree within 0.5 % and the nodes within 2 cm, as for the paper's line above. MoorDyn
    at dtM = 1e-4 s: its explicit RK2 needs a step well below 1/omega of the stiff segments
    (2 sqrt(EA/l0 / m_node) = 3 900 rad/s)."""
    chain = {"line_type": "chain", "nominal_diameter": 0.010}
    pos = prescribed("slack", None)
    _, f_ours, _, m, r, _ = run_ours(pos, 40.0, **chain)
    _, f_md, _, _, nodes = run_moordyn(pos, 40.0, dtm=1e-4, **chain)
    assert m.mu == pytest.approx(2.0, rel=1e-12) and m.ea > 8e6     # the chain, not the paper's line
    np.testing.assert_allclose(f_ours[-1], f_md[-1], atol=0.005 * np.linalg.norm(f_md[-1]))
    assert np.abs(np.vstack([pos(40.0), r, ANCHOR]) - nodes).max() < 0.02


@pytest.mark.parametrize("case,kind", [("taut", "surge"), ("taut", "heave"),
                                       ("slack", "surge"), ("slack", "heave")])
def test_prescribed_motion_against_moordyn(case, kind):
    pos = prescribed(case, kind)
    ts, f_ours, *_ = run_ours(pos, T_END)          # the FMU's defaults, on both lines
    _, f_md, *_ = run_moordyn(pos, T_END)
    t_ours, t_md = np.linalg.norm(f_ours, axis=1), np.linalg.norm(f_md, axis=1)
    mean_o, amp_o = statistics(ts, t_ours)
    mean_m, amp_m = statistics(ts, t_md)
    sel = ts > T_SETTLE
    rms = np.sqrt(np.mean((t_ours[sel] - t_md[sel]) ** 2))
    msg = (f"{case}/{kind}: mean {mean_o:.3f} vs MoorDyn {mean_m:.3f} N, amplitude {amp_o:.3f} vs "
           f"{amp_m:.3f} N, RMS difference {rms:.3f} N")
    assert abs(mean_o - mean_m) <= 0.01 * mean_m, msg
    assert abs(amp_o - amp_m) <= 0.03 * amp_m, msg
    assert rms <= 0.03 * amp_m, msg


def test_segment_convergence_and_linear_cost():
    """10, 20, 40, 80 segments at the 0.05 s macro step (taut case, surge): tension and shape
    converge toward the 80-segment line, and the work per simulated second grows no faster than
    linearly with the segment count: one internal step costs O(n) by construction
    (block-tridiagonal elimination), and the number of internal steps is set by the tolerance on
    an error measured on the whole line (not per segment), not by a stability limit. Counted, not
    timed (wall times are in benchmarks/bench_cable.py)."""
    pos = prescribed("taut", "surge")
    t_end = 42.0
    res = {}
    for n in (10, 20, 40, 80):
        ts, f, _, m, r, internal = run_ours(pos, t_end, n=n)
        mean, amp = statistics(ts, np.linalg.norm(f, axis=1))
        res[n] = dict(mean=mean, amp=amp, shape=m.shape(pos(t_end), r, interface.N_SHAPE), steps=internal)
    ref = res[80]
    d_mean = [abs(res[n]["mean"] - ref["mean"]) for n in (10, 20, 40)]
    d_amp = [abs(res[n]["amp"] - ref["amp"]) for n in (10, 20, 40)]
    d_shape = [np.abs(res[n]["shape"] - ref["shape"]).max() for n in (10, 20, 40)]
    assert d_mean[0] > d_mean[1] > d_mean[2] and d_shape[0] > d_shape[1] > d_shape[2], (d_mean, d_shape)
    assert d_mean[2] < 0.001 * ref["mean"] and d_amp[2] < 0.005 * ref["amp"], (d_mean, d_amp)
    assert d_shape[1] < 0.005 and d_shape[2] < 0.002, d_shape          # m
    # internal steps per macro step past the start: driven as in the co-simulation (position,
    # velocity and acceleration of the fairlead) they do not grow with n (measured 11.0 at 10
    # segments, 11.3 at 80, over 20-30 s); driven MoorDyn-style (the velocity jumps at every macro
    # step) the finer line resolves the kicks and they grow slowly (11.3 -> 15.4)
    fmu = {n: run_counted("taut", "surge", 30.0, n=n)[1] for n in (10, 80)}
    kicked = {n: run_counted("taut", "surge", 30.0, n=n, smooth=False)[1] for n in (10, 80)}
    assert min(fmu.values()) >= 1.0 and fmu[80] <= 1.1 * fmu[10], fmu
    assert kicked[80] <= 1.6 * kicked[10], kicked
    assert min(res[n]["steps"] for n in res) >= t_end / H, res     # at least one per macro step
