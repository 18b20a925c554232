"""`umpcosim modes`: natural periods and damping ratios of the moored system about its
equilibrium (docs/physics.md section 9.4).

The coupled system's right-hand side (umpcosim.reference.CoupledSystem.rhs, the kernels the
FMUs pack) at mean rotor loads is linearised about the equilibrium (umpcosim.equilibrium) in the
platform's 12 states and the cable's free-node positions and velocities (the rotor's travel is
left out: without ripple the loads do not depend on it). The Jacobian is taken by central
differences (steps 1e-6 of each state's scale); its eigenvalues lambda give

    damped frequency  f_d = Im(lambda) / 2 pi,   period 2 pi / Im(lambda),
    natural period    2 pi / |lambda|,           damping ratio  zeta = -Re(lambda) / |lambda|

(a real eigenvalue is a non-oscillating mode, with the time constant -1/lambda; an eigenvalue
of zero, to rounding, a neutral one, such as the heading about the long axis when nothing
restores it, labelled by its displacement instead of its motion). Each mode is
labelled by the share of its kinetic energy, |velocity|^2 times the diagonal mass (platform:
M_RB + M_A + M_1* in the body frame; cable nodes: mass plus normal added mass), held by each
platform degree of freedom: surge X, heave Y, sway Z, roll, spin about the long axis (yaw),
pitch. A mode with more than half its energy in the platform is a platform mode; the others
are the cable's own modes, of which the lowest are reported.
"""
from __future__ import annotations

import math

import numpy as np

from . import equilibrium

DOFS = ("surge X", "heave Y", "sway Z", "roll", "spin", "pitch")
CABLE_MODES = 4          # the cable's own lowest modes reported
STEP = 1e-6              # relative finite-difference step
NEUTRAL = 1e-9           # |eigenvalue| below this fraction of the largest: a neutral mode (eigenvalue 0)


def jacobian(system, y0: np.ndarray) -> np.ndarray:
    """d(rhs)/dz at y0 over z = the state without the rotor travel (central differences)."""
    n = len(y0) - 1
    scale = np.ones(n)
    positions = np.concatenate([np.arange(3), *(np.arange(n)[pos] for pos, _vel in system.slices.values())])
    scale[positions] = np.maximum(1.0, np.abs(y0[positions]))
    jac = np.empty((n, n))
    for j in range(n):
        h = STEP * scale[j]
        yp, ym = y0.copy(), y0.copy()
        yp[j] += h
        ym[j] -= h
        jac[:, j] = (system.rhs(0.0, yp)[:n] - system.rhs(0.0, ym)[:n]) / (2.0 * h)
    return jac


def free_decay(system, y0: np.ndarray, times: np.ndarray, rtol: float = 1e-8) -> np.ndarray:
    """The coupled system's response from y0 at the given times (states without the rotor travel,
    rows = states): Radau as `umpcosim reference`, on the state without the travel (at mean loads
    nothing depends on it, and a Jacobian column of zeros makes scipy's difference steps grow
    without bound)."""
    from scipy.integrate import solve_ivp
    n = len(y0) - 1
    sol = solve_ivp(lambda t, z: system.rhs(t, np.append(z, 0.0))[:n], (times[0], times[-1]), y0[:n],
                    method="Radau", t_eval=times, rtol=rtol, atol=1e-9, jac_sparsity=system.sparsity()[:n, :n])
    if not sol.success:
        raise RuntimeError(f"free decay integration failed: {sol.message}")
    return sol.y


def measured_period(t: np.ndarray, d: np.ndarray) -> float:
    """Twice the mean spacing of the zero crossings of d (linearly interpolated), s; NaN if fewer
    than two."""
    i = np.where(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0]
    crossings = t[i] - d[i] * (t[i + 1] - t[i]) / (d[i + 1] - d[i])
    return 2.0 * float(np.mean(np.diff(crossings))) if len(crossings) > 1 else math.nan


def _energy_shares(system, vec: np.ndarray, moving: bool = True) -> tuple[np.ndarray, float, np.ndarray]:
    """Kinetic-energy shares of a (complex) eigenvector: platform DOFs (6,), cable total, and the
    cable's by inertial axis (3,). For a mode that does not move (`moving` False: a zero
    eigenvalue, whose velocities vanish) the same mass-weighted shares of its displacement."""
    mass = np.diag(system.platform.m_body + system.platform.m_added)
    platform = mass * np.abs(vec[6:12] if moving else vec[0:6]) ** 2
    nodes = np.zeros(3)
    for inst, (pos, vel) in system.slices.items():
        alpha, _ = system.cables[inst].mass_coefficients
        part = vec[vel] if moving else vec[pos]
        nodes += (alpha * np.abs(part.reshape(-1, 3)) ** 2).sum(axis=0)
    total = platform.sum() + nodes.sum()
    return platform / total, float(nodes.sum() / total), nodes / total


def _label(shares: np.ndarray) -> str:
    order = np.argsort(shares)[::-1]
    label = DOFS[order[0]]
    second = order[1]
    if shares[second] >= 0.1 * shares.sum():
        label += f" (+ {DOFS[second]} {100 * shares[second] / shares.sum():.0f} %)"
    return label


def analyse(params: dict[str, dict], lines=(("cable", 1),)) -> dict:
    """The equilibrium and the modes of a parameter set ({instance: {name: value}}) with these
    mooring lines (umpcosim.ump.mooring_lines)."""
    system, eq = equilibrium.find(params, "umpcosim modes", lines=lines)
    lam, vecs = np.linalg.eig(jacobian(system, eq.state))
    platform, cable = [], []
    largest = np.abs(lam).max()
    for k in np.argsort(np.abs(lam)):
        value = lam[k]
        if value.imag < -1e-12 * abs(value):          # one of each complex-conjugate pair
            continue
        magnitude = abs(value)
        neutral = magnitude <= NEUTRAL * largest
        shares, cable_share, axes = _energy_shares(system, vecs[:, k], moving=not neutral)
        oscillating = value.imag > 1e-12 * magnitude
        mode = {
            "eigenvalue": [float(value.real), float(value.imag)],
            "period_s": 2 * math.pi / value.imag if oscillating else None,
            "frequency_Hz": value.imag / (2 * math.pi) if oscillating else 0.0,
            "natural_period_s": 2 * math.pi / magnitude if not neutral else None,
            "damping_ratio": float(-value.real / magnitude) if not neutral else 0.0,
            "time_constant_s": None if oscillating or neutral or value.real == 0 else float(-1.0 / value.real),
            "neutral": bool(neutral),
            "platform_share": float(1.0 - cable_share),
            "shares": dict(zip(DOFS, map(float, shares))),
        }
        if cable_share < 0.5:
            mode["label"] = _label(shares)
            mode["dof"] = DOFS[int(np.argmax(shares))]
            turning = np.abs(vecs[3:6, k] if neutral else vecs[9:12, k])   # roll, spin, pitch (rates)
            if not oscillating and turning.max() > 0 and int(np.argmax(turning)) == 1:
                # a heading mode: the spin carries little mass, the sway its thrust drags along much
                mode["label"] = "spin" if mode["dof"] == "spin" else f"spin (with {mode['dof']})"
                mode["dof"] = "spin"
            platform.append(mode)
        else:
            mode["label"] = f"cable ({'XYZ'[int(np.argmax(axes))]})"
            cable.append(mode)
    rotor = system.rotor
    ripple = rotor.frequency * rotor.current / rotor.u_ref
    return {"equilibrium": eq.as_dict(), "ripple_frequency_Hz": float(ripple),
            "stable": bool(np.all(lam.real < NEUTRAL * largest)),
            "platform_modes": platform, "cable_modes": cable[:CABLE_MODES], "system": system, "eq": eq}


def table(result: dict) -> list[str]:
    """The modes as text lines."""
    def row(m):
        if m["neutral"]:
            when = f"{'-':>9}  {'-':>9}"
            note = "  neutral: eigenvalue 0, no restoring force (any displacement along it stays)"
        elif m["period_s"] is None:
            tc = m["time_constant_s"]
            when = f"{'-':>9}  {'-':>9}"
            note = f"  not oscillating: {'decays' if tc > 0 else 'GROWS'}, time constant {abs(tc):.3g} s"
        else:
            when, note = f"{m['period_s']:9.3f}  {m['frequency_Hz']:9.4f}", ""
        # a mode that does not oscillate has no period to show, natural or damped (modes.json keeps
        # 2 pi / |eigenvalue| for it all the same)
        oscillates = m["period_s"] is not None
        natural = f"{m['natural_period_s']:.3f}" if oscillates and m["natural_period_s"] is not None else "-"
        return f"  {m['label']:<28} {when}  {natural:>9}  {m['damping_ratio']:8.4f}{note}"
    eq = result["equilibrium"]
    p = eq["pose"]
    lines = [f"equilibrium: X = {p['x']:.4f} m, Y = {p['y']:.4f} m, Z = {p['z'] * 1e3:.2f} mm, roll "
             f"{math.degrees(p['roll']):.3f} deg, spin (yaw) {math.degrees(p['yaw']):.3f} deg, pitch "
             f"{math.degrees(p['pitch']):.3f} deg; top tension "
             + (f"{eq['top_tension_N']:.1f} N" if len(eq["lines"]) == 1 else
                ", ".join(f"{inst} {line['top_tension_N']:.1f} N" for inst, line in eq["lines"].items())),
             f"  (residual {eq['platform_residual']:.1e} N on the platform, {eq['cable_residual_N']:.1e} N on a cable node)",
             f"  stiffness, the lines static: surge {eq['stiffness']['surge_N_m']:.4g} N/m, heave "
             f"{eq['stiffness']['heave_N_m']:.4g} N/m, sway {eq['stiffness']['sway_N_m']:.4g} N/m, roll "
             f"{eq['stiffness']['roll_N_m_rad']:.4g} N.m/rad, spin (yaw) {eq['stiffness']['yaw_N_m_rad']:.4g} N.m/rad, "
             f"pitch {eq['stiffness']['pitch_N_m_rad']:.4g} N.m/rad",
             f"{'  mode':<30} {'period s':>9}  {'freq. Hz':>9}  {'natural s':>9}  {'damping':>8}"]
    lines += [row(m) for m in result["platform_modes"]]
    lines.append("  the cable's own lowest modes:")
    lines += [row(m) for m in result["cable_modes"]]
    lines.append(f"rotor ripple: {result['ripple_frequency_Hz']:.4f} Hz (period {1 / result['ripple_frequency_Hz']:.3f} s)"
                 if result["ripple_frequency_Hz"] > 0 else "rotor ripple: none")
    if not result["stable"]:
        lines.append("warning: an eigenvalue has a positive real part: the equilibrium is unstable")
    return lines
