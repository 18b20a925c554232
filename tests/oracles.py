"""Independent formulas the kernels are tested against (not used by the kernels).

Nothing here comes from the package (tests/test_oracles_independent.py fails if this file
imports from umpcosim): each piece is written again from docs/physics.md, or is SciPy's.
"""
import math

import numpy as np


def euler_rate_matrix(roll: float, pitch: float) -> np.ndarray:
    """C2 with [roll_dot, yaw_dot, pitch_dot] = C2 @ omega_body (eq. 1); singular at pitch = +-90 deg."""
    cf, sf = math.cos(roll), math.sin(roll)
    ct, tt = math.cos(pitch), math.tan(pitch)
    return np.array([
        [1.0, -tt * cf, tt * sf],
        [0.0, cf / ct, -sf / ct],
        [0.0, sf, cf],
    ])


def rotated(axis, omega, h: float) -> np.ndarray:
    """axis turned by the constant angular velocity omega (rad/s) for h (s): SciPy's rotation
    of the rotation vector omega h."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_rotvec(np.asarray(omega, dtype=float) * h).apply(np.asarray(axis, dtype=float))


def group_names(p: dict) -> list[tuple[str, str]]:
    """(attachment point, top-node mass) parameter names of every mooring group that p holds,
    group 1 first: `fairlead_location`, `top_node_mass`, then the same with 2, 3, ... appended
    (docs/fmus/Platform.md), as far as p has them."""
    groups, k = [("fairlead_location", "top_node_mass")], 2
    while f"top_node_mass{k}" in p:
        groups.append((f"fairlead_location{k}", f"top_node_mass{k}"))
        k += 1
    return groups


def attachment_points(p: dict) -> list[np.ndarray]:
    """Every group's attachment point (m, body frame) of Platform parameters p, group 1 first."""
    return [np.array([p[f"{loc}.{a}"] for a in "xyz"], dtype=float) for loc, _ in group_names(p)]


def top_node_masses(p: dict) -> list[float]:
    return [float(p[mass]) for _, mass in group_names(p)]


def newton_euler_at_rest_residual(p: dict, accel: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """What is left of the body-frame load tau (6,: force, moment about the CB) after the forces
    that the body-frame accelerations accel (6,) of a platform at rest need, written from
    docs/physics.md 2.2 without its matrices, for Platform parameters p: the hull's mass
    (rho V - N/g) at the CG with the inertia about the CG, the cable's top-node mass at the
    fairlead (each mooring group's at its point) and the diagonal added mass (l11 = l33,
    l44 = l66). At rest no Coriolis term acts."""
    dv, dw = np.asarray(accel[:3], dtype=float), np.asarray(accel[3:], dtype=float)
    mass = p["water_density"] * p["displaced_volume"] - p["net_buoyancy"] / p["gravity"]
    r_g = np.array([p[f"cg.{a}"] for a in "xyz"])
    inertia = np.array([p[f"inertia.{a}{a}"] for a in "xyz"])
    l11, l22, l44, l55 = (p[f"added_mass.{k}"] for k in ("l11", "l22", "l44", "l55"))
    a_g = dv + np.cross(dw, r_g)                                          # acceleration of the CG
    force = mass * a_g + np.array([l11, l22, l11]) * dv
    moment = inertia * dw + mass * np.cross(r_g, a_g) + np.array([l44, l55, l44]) * dw
    for r_c, m_c in zip(attachment_points(p), top_node_masses(p)):
        a_c = dv + np.cross(dw, r_c)                                      # acceleration of the fairlead
        force = force + m_c * a_c
        moment = moment + m_c * np.cross(r_c, a_c)
    return np.asarray(tau, dtype=float) - np.concatenate([force, moment])



def skew(a) -> np.ndarray:
    """S(a) with S(a) @ b == a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rotation(roll: float, yaw: float, pitch: float) -> np.ndarray:
    """Body-to-inertial R (docs/physics.md 1): yaw about Y, then pitch about the new z', then roll
    about the new x'': SciPy's intrinsic Euler sequence "YZX"."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_euler("YZX", [yaw, pitch, roll]).as_matrix()


def hull_strip_centres(length: float, n: int = 20) -> np.ndarray:
    """docs/physics.md 5.3: n = 20 strips of width L/n, centres from -L/2 to L/2 (CB at mid-length)."""
    dy = length / n
    return np.array([-0.5 * length + dy * (j + 0.5) for j in range(n)])


def m2c(M, nu):
    """Fossen's Coriolis-centripetal matrix of a symmetric 6x6 mass matrix."""
    M11, M12, M21, M22 = M[:3, :3], M[:3, 3:], M[3:, :3], M[3:, 3:]
    a1 = M11 @ nu[:3] + M12 @ nu[3:]
    a2 = M21 @ nu[:3] + M22 @ nu[3:]
    Z = np.zeros((3, 3))
    return np.block([[Z, -skew(a1)], [-skew(a1), -skew(a2)]])


def platform_mass_matrices(p: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M_RB (the hull's mass at the CG, its inertia about the CG), M_1* (every mooring group's
    top-node mass, a point mass at its attachment point) and the diagonal M_A of Platform
    parameters p, about the CB in the body frame (docs/physics.md 2.2, eq. 14)."""
    m = p["water_density"] * p["displaced_volume"] - p["net_buoyancy"] / p["gravity"]
    rg = np.array([p[f"cg.{a}"] for a in "xyz"])
    Icg = np.diag([p["inertia.xx"], p["inertia.yy"], p["inertia.zz"]])
    S = skew(rg)
    Mrb = np.block([[m * np.eye(3), -m * S], [m * S, Icg - m * S @ S]])
    M1 = np.zeros((6, 6))
    for rc, m1 in zip(attachment_points(p), top_node_masses(p)):
        Sc = skew(rc)
        M1 += np.block([[m1 * np.eye(3), -m1 * Sc], [m1 * Sc, -m1 * Sc @ Sc]])
    l11, l22, l44, l55 = (p[f"added_mass.{k}"] for k in ("l11", "l22", "l44", "l55"))
    Ma = np.diag([l11, l22, l11, l44, l55, l44])
    return Mrb, M1, Ma


def platform_derivative(p: dict, state, loads) -> np.ndarray:
    """d(state)/dt of the platform (12: position, Euler angles, body v, w) under the inertial
    loads (cable force at the fairlead, rotor force at the hub, rotor moment, then the cable
    force of each further mooring group: 9 + 3 per further group, or 9 alone for forces of 0
    there), assembled from full 6x6 matrices (docs/physics.md 2-5, 8): rigid body + top-node
    masses + diagonal added mass, Fossen's m2c for both, the strip model strip by strip, axial
    drag, spin damping, weight and buoyancy, the cables' forces and moments r_k x f_k, and the
    current's term, for Platform parameters p."""
    rho, g, N = p["water_density"], p["gravity"], p["net_buoyancy"]
    m = rho * p["displaced_volume"] - N / g
    G = m * g
    rg = np.array([p[f"cg.{a}"] for a in "xyz"])
    rr = np.array([p[f"rotor_location.{a}"] for a in "xyz"])
    points = attachment_points(p)
    loads = np.asarray(loads, dtype=float)
    cable = [loads[0:3]] + [loads[9 + 3 * i:12 + 3 * i] if len(loads) > 9 else np.zeros(3)
                            for i in range(len(points) - 1)]
    Mrb, M1, Ma = platform_mass_matrices(p)
    R = rotation(*state[3:6])
    nu = np.asarray(state[6:], dtype=float)
    vc = R.T @ np.array([p["current_speed"], 0, 0])
    nu_r = nu - np.concatenate((vc, np.zeros(3)))
    L, D = p["length"], p["diameter"]
    strips = hull_strip_centres(L)
    F = np.zeros(6)
    for y in strips:
        rj = np.array([0.0, y, 0.0])
        u = vc - (nu[:3] + np.cross(nu[3:], rj))
        un = u - u[1] * np.array([0, 1.0, 0])
        dF = 0.5 * rho * p["cd_normal"] * D * (L / len(strips)) * np.linalg.norm(un) * un
        F[:3] += dF
        F[3:] += np.cross(rj, dF)
    ua = vc[1] - nu[1]
    F[1] += 0.5 * rho * np.pi * D**2 / 4 * p["cd_axial"] * abs(ua) * ua
    F[4] -= p["spin_damping"] * nu[4]
    F[:3] += R.T @ np.array([0, N, 0])
    F[3:] += np.cross(rg, R.T @ np.array([0, -G, 0]))
    fr, mr = R.T @ loads[3:6], R.T @ loads[6:9]
    F[:3] += fr
    F[3:] += np.cross(rr, fr) + mr
    for rc, f in zip(points, cable):
        fc = R.T @ f
        F[:3] += fc
        F[3:] += np.cross(rc, fc)
    F -= Ma @ np.concatenate((np.cross(nu[3:], vc), np.zeros(3)))
    rhs = -m2c(Mrb + M1, nu) @ nu - m2c(Ma, nu_r) @ nu_r + F
    out = np.empty(12)
    out[:3] = R @ nu[:3]
    out[3:6] = euler_rate_matrix(state[3], state[5]) @ nu[3:]
    out[6:] = np.linalg.solve(Mrb + Ma + M1, rhs)
    return out



def rainflow_astm(series) -> list[tuple[float, float]]:
    """(range, count) of every cycle of a series by rainflow counting as ASTM E1049-85 5.4.4
    writes it, from the series itself: its peaks and valleys first (the first and last points
    kept, repeated values and points on a slope dropped), then, point by point, X (the latest
    range) against Y (the one before it): X < Y, read the next point; X >= Y and Y holds the
    starting point S, Y is half a cycle, its first point goes and S moves to its second; X >= Y
    otherwise, Y is a cycle and its two points go. At the end each range left is half a cycle."""
    peaks: list[float] = []
    for v in (float(v) for v in series):
        if peaks and v == peaks[-1]:
            continue
        if len(peaks) >= 2 and (peaks[-1] - peaks[-2]) * (v - peaks[-1]) > 0:
            peaks[-1] = v                       # still rising (or falling): a point on a slope
        else:
            peaks.append(v)
    out: list[tuple[float, float]] = []
    points: list[float] = []                    # points[0] is S
    for v in peaks:
        points.append(v)
        while len(points) >= 3:
            x, y = abs(points[-1] - points[-2]), abs(points[-2] - points[-3])
            if x < y:
                break
            if len(points) == 3:                # Y = points[0:2] holds S
                out.append((y, 0.5))
                del points[0]
            else:
                out.append((y, 1.0))
                del points[-3:-1]
    out.extend((abs(b - a), 0.5) for a, b in zip(points, points[1:]))
    return out
