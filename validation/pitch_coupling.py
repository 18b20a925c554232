"""Why the model pitches 0.2-0.35 deg where the paper reports 0.0075 deg: the m*r_g terms.

    python validation/pitch_coupling.py [--case NAME] [--set I.V=X ...] [--stop-time 400]
        [--out runs/pitch_coupling]

The thrust ripple acts along the shaft at the hub, on the axis at the height of the centre of
buoyancy (CB), 1.5 m above the centre of gravity (CG). About the CB it has no moment; it pitches
the body only through the coupling blocks m*S(r_g) of the rigid-body mass matrix (docs/physics.md
2.2): a surge acceleration of the CB needs a moment about it, because the mass sits 1.5 m below.
This script runs the single-process reference (umpcosim.reference, the FMUs' kernels as one ODE)
from the equilibrium twice: as the model is, and with those two 3x3 blocks set to zero (the
inertia about the CB, the weight's restoring moment and everything else kept). It fits the pitch
at the ripple frequency over the second half of the run (least squares on 1, sin, cos: the forced
part), and compares both with a two-degree-of-freedom surge-pitch estimate written out here from
the same parameters. Prints, and writes to OUT/pitch_coupling.md, the table docs/VALIDATION.md
shows. This is a finding about the paper, not an option of the model: the blocks are physics.
"""
import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np

from umpcosim import ssp
from umpcosim.recording import TimeGrid
from umpcosim.reference import CoupledSystem, integrate
from umpcosim.runner import DEFAULT_CASE, SSP_DIR, overrides, parameter_values, start_sets

PAPER_PITCH_AMPLITUDE_DEG = 0.0075     # half of the paper's "pitch peak to peak <= 0.015 deg"


def decoupled(system: CoupledSystem) -> CoupledSystem:
    """The same system with the m*S(r_g) blocks of M_RB (and so of C_RB) set to zero."""
    p = system.platform
    m_body = p.m_body.copy()
    m_body[:3, 3:] = 0.0
    m_body[3:, :3] = 0.0
    system.platform = dataclasses.replace(p, m_body=m_body, m_inv=np.linalg.inv(m_body + p.m_added))
    return system


def forced_amplitude(t, x, f):
    """Amplitude of the best fit a + b sin(2 pi f t) + c cos(2 pi f t) to x(t)."""
    w = 2.0 * math.pi * f
    basis = np.column_stack((np.ones_like(t), np.sin(w * t), np.cos(w * t)))
    coef = np.linalg.lstsq(basis, x, rcond=None)[0]
    return float(math.hypot(coef[1], coef[2]))


def two_dof_estimate(params: dict, coupled: bool = True) -> float:
    """Pitch amplitude (rad) of surge x and pitch theta about the CB under the ripple force at the CB:
    [[m + l11, m*|y_g|], [m*|y_g|, I_zz,CB + l66]] (x, theta)'' + diag(k_x, G*|y_g|) (x, theta) = (F, 0),
    with k_x the line's horizontal stiffness N/L (net buoyancy over the line's length)."""
    pl, ro, ca = params["platform"], params["rotor"], params["cable"]
    g = pl["gravity"]
    m = pl["water_density"] * pl["displaced_volume"] - pl["net_buoyancy"] / g
    arm = abs(pl["cg.y"])
    inertia_cb = pl["inertia.zz"] + m * arm ** 2 + pl["added_mass.l44"]
    ratio = pl["current_speed"] / ro["reference_speed"]
    force = ro["thrust_ripple"] * ro["mean_thrust"] * ratio * abs(ratio)
    w = 2.0 * math.pi * ro["ripple_frequency"] * ratio
    mass = np.array([[m + pl["added_mass.l11"], m * arm if coupled else 0.0],
                     [m * arm if coupled else 0.0, inertia_cb]])
    stiff = np.diag([pl["net_buoyancy"] / ca["length"], m * g * arm])
    x = np.linalg.solve(stiff - w ** 2 * mass, [force, 0.0])
    return abs(float(x[1])) if coupled else 0.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default=DEFAULT_CASE)
    ap.add_argument("--set", action="append", default=[], metavar="INSTANCE.VARIABLE=VALUE")
    ap.add_argument("--stop-time", type=float, default=400.0)
    ap.add_argument("--out", default="runs/pitch_coupling")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    system = ssp.read_ssd(SSP_DIR)
    sets = start_sets("equilibrium", args.case, args.set)
    params = parameter_values(system, overrides(system, args.case, sets))
    rows = []
    for label, make in (("the model (M_RB as in docs/physics.md 2.2)", lambda: CoupledSystem(params)),
                        ("without the m*S(r_g) blocks", lambda: decoupled(CoupledSystem(params)))):
        coupled = make()
        r = integrate(coupled, TimeGrid.make(0.0, args.stop_time, 0.05), keep=["platform.pitch"], progress=False)
        t = r["time"]
        pitch = r["data"][:, r["columns"].index("platform.pitch")]
        late = t >= t[-1] / 2.0
        ro = coupled.p["rotor"]
        f = ro["ripple_frequency"] * coupled.p["platform"]["current_speed"] / ro["reference_speed"]
        half_pp = 0.5 * float(pitch[late].max() - pitch[late].min())
        rows.append((label, math.degrees(forced_amplitude(t[late], pitch[late], f)), math.degrees(half_pp)))
    est = (math.degrees(two_dof_estimate(params)), 0.0)
    lines = [f"Pitch from the equilibrium, {args.case}, second half of {args.stop_time:g} s "
             f"(paper: {PAPER_PITCH_AMPLITUDE_DEG} deg)", "",
             "| M_RB | forced pitch amplitude at the ripple (deg) | half peak to peak (deg) | surge-pitch estimate (deg) |",
             "|---|---|---|---|"]
    for (label, forced, hpp), e in zip(rows, est):
        lines.append(f"| {label} | {forced:.4f} | {hpp:.4f} | {e:.4f} |")
    text = "\n".join(lines) + "\n"
    (out / "pitch_coupling.md").write_text(text)
    print(text, end="")
    return rows


if __name__ == "__main__":
    main()
