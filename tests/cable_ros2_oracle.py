"""The cable's ROS2 step in NumPy and SciPy: the oracle the compiled step (umpcosim/packed/physics/cable_ros2.py)
is tested against (tests/test_cable_kernel.py); not used by the package.

Nothing here comes from the package (tests/test_oracles_independent.py fails if it imports
from umpcosim): it reads only the plain data of a CableModel (its fields: n, l0, ea, ba, mu,
diameter, rho, g, current, the drag and added-mass coefficients, anchor, seabed_depth), and
writes again from docs/physics.md section 7 the force law and its Jacobian blocks
(segment_loads, in vector form), MoorDyn's seabed contact (its published kBot and cBot), the
lumped masses and added-mass coefficients of the nodes, the node tangents and mass matrix, the W
matrix assembled in LAPACK's banded storage and factored by dgbtrf/dgbtrs (instead of the
compiled block-tridiagonal elimination), the stage right-hand sides, the impulse and the error
estimate.

One ROS2 step of length h (Verwer et al. 1999), the top node on r_top0 + v_top tau + a_top tau^2/2:
with y = (r, v), f(y) = (v, M^-1 F) and W = I - gamma h J, each stage solves
    a - gamma h b = p,   (M - gamma h dF/dv - (gamma h)^2 dF/dr) b = M q + gamma h dF/dr p
plus the top node's own stage increments through segment 0 (the top node is a state with
d(r_top)/dt = v_top, d(v_top)/dt = a_top, integrated exactly); M frozen at the step start.
The impulse I is one more state, I' = F_top(y), integrated by the same two stages:
    k_i = F_top(stage i) [- 2 k_1 for i = 2] + gamma h dF_top/dy (stage increments i).
"""
import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from scipy.linalg.lapack import dgbtrf, dgbtrs

GAMMA = 1.0 + 1.0 / np.sqrt(2.0)
K_BOT = 3.0e6    # Pa/m: MoorDyn's default seabed stiffness (kBot)
C_BOT = 3.0e5    # Pa.s/m: MoorDyn's default seabed damping (cBot)


class OracleDivergence(RuntimeError):
    """The oracle's step met a singular matrix, a non-finite state or two coincident nodes."""


class Loads(NamedTuple):
    force: np.ndarray      # net force on every node (k+1, 3) (N), seabed contact on the inner nodes
    tangent: np.ndarray    # unit tangent of every segment (k, 3), upper node to lower
    tension: np.ndarray    # (k,) (N)
    K: np.ndarray | None   # d(f_j)/d(r_j+1 - r_j) (k, 3, 3), f_j segment j's tension force on node j
    C: np.ndarray | None   # d(f_j)/d(v_j+1 - v_j) (k, 3, 3)
    D: np.ndarray | None   # d(share_j)/d(v_j) = d(share_j)/d(v_j+1) (k, 3, 3), share_j the drag share


def area(m):
    return 0.25 * math.pi * m.diameter ** 2


def seabed_coefficients(m):
    """(stiffness N/m, damping N.s/m) of one node's contact: kBot d l0, cBot d l0 (MoorDyn)."""
    return K_BOT * m.diameter * m.l0, C_BOT * m.diameter * m.l0


def segment_loads(m, rr, vv, jacobian=False):
    """docs/physics.md 7: on segment j (nodes j, j+1), l its length, t its unit tangent,
        T = EA/l0 max(l - l0, 0) + BA/l0 t.(v_j+1 - v_j)           (on node j: +T t; on j+1: -T t)
        drag = 1/2 rho d Cd_n l |u_n| u_n + 1/2 rho pi d Cd_t l |u_t| u_t t,
               u = current - (v_j + v_j+1)/2, u_t = u.t, u_n = u - u_t t; half to each end node
        wet weight (mu - rho A) g l0 along -y, half to each end node,
    and on a free node below the seabed (depth = -seabed_depth - y > 0) the upward
    kBot d l0 depth - cBot d l0 v_y. With jacobian the blocks the ROS2 step's W uses:
        K = EA/l0 t t^T + T/l (I - t t^T)   (EA/l0 in slack segments too)
        C = BA/l0 t t^T
        D = -1/4 (c_n l (|u_n| (I - t t^T) + u_n u_n^T / |u_n|) + 2 c_t l |u_t| t t^T),
    c_n = 1/2 rho d Cd_n, c_t = 1/2 rho pi d Cd_t (d(drag)/du of each part, a quarter of it on
    each end node's velocity); the drag's dependence on positions is left out."""
    rr, vv = np.asarray(rr, dtype=float), np.asarray(vv, dtype=float)
    d = rr[1:] - rr[:-1]
    ln = np.sqrt(np.einsum("ij,ij->i", d, d))
    if not (ln > 1e-9 * m.l0).all():
        raise OracleDivergence("two cable nodes coincide")
    t = d / ln[:, None]
    rate = np.einsum("ij,ij->i", t, vv[1:] - vv[:-1])
    tension = m.ea / m.l0 * np.maximum(ln - m.l0, 0.0) + m.ba / m.l0 * rate
    u = np.asarray(m.current, dtype=float) - 0.5 * (vv[1:] + vv[:-1])
    ut = np.einsum("ij,ij->i", u, t)
    un_vec = u - ut[:, None] * t
    un = np.sqrt(np.einsum("ij,ij->i", un_vec, un_vec))
    c_n = 0.5 * m.rho * m.diameter * m.cd_n
    c_t = 0.5 * m.rho * math.pi * m.diameter * m.cd_t
    drag = (c_n * ln * un)[:, None] * un_vec + (c_t * ln * np.abs(ut) * ut)[:, None] * t
    weight = np.array([0.0, -(m.mu - m.rho * area(m)) * m.g * m.l0, 0.0])
    share = 0.5 * drag + 0.5 * weight
    f = np.zeros((rr.shape[0], 3))
    f[:-1] += tension[:, None] * t + share
    f[1:] += -tension[:, None] * t + share
    kb, cb = seabed_coefficients(m)
    depth = -m.seabed_depth - rr[1:-1, 1]
    below = depth > 0.0
    f[1:-1, 1] += np.where(below, kb * depth - cb * vv[1:-1, 1], 0.0)
    if not jacobian:
        return Loads(f, t, tension, None, None, None)
    tt = t[:, :, None] * t[:, None, :]
    eye = np.eye(3)
    K = m.ea / m.l0 * tt + (tension / ln)[:, None, None] * (eye - tt)
    C = m.ba / m.l0 * tt
    inv = np.where(un > 1e-12, 1.0 / np.where(un > 1e-12, un, 1.0), 1.0)
    nn = un_vec[:, :, None] * un_vec[:, None, :]
    dn = (c_n * ln)[:, None, None] * (un[:, None, None] * (eye - tt) + nn * inv[:, None, None])
    D = -0.25 * (dn + (2.0 * c_t * ln * np.abs(ut))[:, None, None] * tt)
    return Loads(f, t, tension, K, C, D)


def mass_coefficients(m):
    """(alpha, beta) of a free node's mass matrix M = alpha I + beta t t^T (kg), t its unit mean
    tangent: its own mass mu l0 (half of each neighbour segment) plus the added mass
    rho A l0 (Ca_n (I - t t^T) + Ca_t t t^T)."""
    added = m.rho * area(m) * m.l0
    return m.mu * m.l0 + m.ca_n * added, (m.ca_t - m.ca_n) * added


def full(m, r_top, v_top, r, v):
    """The full node arrays (n+1, 3): top node, free nodes, anchor (at rest)."""
    rr = np.vstack((r_top, r, m.anchor))
    vv = np.vstack((v_top, v, np.zeros(3)))
    return rr, vv


def node_tangents(t):
    """Unit mean tangents (n-1, 3) of the free nodes from the segment tangents t (n, 3)."""
    tm = t[:-1] + t[1:]
    norm = np.sqrt(np.einsum("ij,ij->i", tm, tm))
    folded = norm < 1e-6                      # the line folds back on itself at this node
    if folded.any():
        tm[folded], norm[folded] = t[1:][folded], 1.0
    return tm / norm[:, None]


def mass_blocks(m, tm):
    """3x3 mass + added-mass matrices (n-1, 3, 3) of the free nodes (kg) from node tangents tm."""
    alpha, beta = mass_coefficients(m)
    return alpha * np.eye(3) + beta * tm[:, :, None] * tm[:, None, :]


def mass_times(m, tm, x):
    """M x per node (n-1, 3)."""
    alpha, beta = mass_coefficients(m)
    return alpha * x + beta * np.einsum("ij,ij->i", tm, x)[:, None] * tm


def mass_solve(m, tm, f):
    """M^-1 f per node (n-1, 3), by NumPy's dense solve of each 3x3 block."""
    return np.linalg.solve(mass_blocks(m, tm), f[:, :, None])[:, :, 0]


def contact(m, r):
    """Seabed contact stiffness -dF_y/dy (N/m) of each free node (0 where not touching)."""
    return np.where(-m.seabed_depth - r[:, 1] > 0.0, seabed_coefficients(m)[0], 0.0)


@lru_cache(maxsize=8)
def band_index(nf):
    """Row and column indices in banded storage of the diagonal, upper and lower 3x3 blocks."""
    a, b = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")
    k = np.arange(nf)[:, None, None]
    ku = np.arange(nf - 1)[:, None, None]
    i_d, j_d = 3 * k + a, 3 * k + b
    i_u, j_u = 3 * ku + a, 3 * (ku + 1) + b
    i_l, j_l = 3 * (ku + 1) + a, 3 * ku + b
    i = np.concatenate([x.reshape(-1) for x in (i_d, i_u, i_l)])
    j = np.concatenate([x.reshape(-1) for x in (j_d, j_u, j_l)])
    return 10 + i - j, j


def banded_w(m, M, K, C, D, hg, kb=None):
    """Banded storage (LAPACK gbtrf, 5 sub- and 5 super-diagonals) of
    M - hg*dF/dv - hg^2*dF/dr over the free nodes, from the segment blocks K, C, D.

    dF_i/dr_i = -(K_i-1 + K_i), dF_i/dr_i+1 = K_i; dF_i/dv_i = -(C_i-1 + C_i) + D_i-1 + D_i,
    dF_i/dv_i+1 = C_i + D_i (full node and segment indices; all blocks symmetric).
    """
    a = (hg * hg) * K + hg * C
    g = a - hg * D
    diag = M + g[:-1] + g[1:]
    if kb is not None:                       # seabed contact: vertical stiffness and damping
        k_node, c_node = seabed_coefficients(m)
        diag[:, 1, 1] += (hg * hg + hg * c_node / k_node) * kb
    off = -(a[1:-1] + hg * D[1:-1])
    rows, cols = band_index(m.n - 1)
    ab = np.zeros((16, 3 * (m.n - 1)))   # LAPACK gbtrf layout: 5 extra rows for the fill-in
    ab[rows, cols] = np.concatenate((diag.reshape(-1), off.reshape(-1), off.transpose(0, 2, 1).reshape(-1)))
    return ab


def k_times(K, p, p_top):
    """dF/dr applied to free-node displacements p (n-1, 3) with the top node displaced by p_top."""
    whole = np.zeros((p.shape[0] + 2, 3))
    whole[0], whole[1:-1] = p_top, p
    kd = np.einsum("nij,nj->ni", K, whole[1:] - whole[:-1])   # per segment, on its upper node
    return kd[1:] - kd[:-1]


def step(m, r_top0, v_top, r, v, h, a_top=None):
    """One ROS2 step of the CableModel m: (new r, new v, impulse of the top-node force (N s),
    error estimate as a force on the line (N)), as cable_ros2.step computes them."""
    nf = m.n - 1
    hg = GAMMA * h
    a_top = np.zeros(3) if a_top is None else a_top
    s1 = segment_loads(m, *full(m, r_top0, v_top, r, v), jacobian=True)
    f, K, C, D = s1.force, s1.K, s1.C, s1.D
    tm = node_tangents(s1.tangent)
    kb = contact(m, r)
    kb = kb if kb.any() else None
    lu, piv, info = dgbtrf(banded_w(m, mass_blocks(m, tm), K, C, D, hg, kb), 5, 5)
    if info != 0:
        raise OracleDivergence("singular implicit-step matrix")

    def solve(p_r, mq, top_dr):
        kp = k_times(K, p_r, top_dr)   # node 1 follows the moving top node through segment 0
        if kb is not None:
            kp[:, 1] -= kb * p_r[:, 1]
        b, _ = dgbtrs(lu, 5, 5, (mq + hg * kp).reshape(-1), piv)
        b = b.reshape(nf, 3)
        return p_r + hg * b, b

    top1 = v_top + hg * a_top                              # stage-1 increment of the top position
    a1, b1 = solve(v, f[1:-1], top1)                       # stage 1: f(y_n)
    r2, v2 = r + h * a1, v + h * b1                        # stage 2: f(y_n + h k1) - 2 k1
    s2 = segment_loads(m, *full(m, r_top0 + h * top1, v_top + h * a_top, r2, v2))
    f2 = s2.force
    acc2 = mass_solve(m, node_tangents(s2.tangent), f2[1:-1])
    top2 = -v_top + (h - 3.0 * hg) * a_top
    a2, b2 = solve(v2 - 2.0 * a1, mass_times(m, tm, acc2 - 2.0 * b1), top2)
    r_new = r + h * (1.5 * a1 + 0.5 * a2)
    v_new = v + h * (1.5 * b1 + 0.5 * b2)
    if not math.isfinite(r_new.sum() + v_new.sum()):
        raise OracleDivergence("non-finite cable state")

    def top_rate(stage_force, a, b, dr_top, dv_top):     # F_top + gamma h dF_top/dy k
        return stage_force + hg * (K[0] @ (a[0] - dr_top) + C[0] @ (b[0] - dv_top) + D[0] @ (b[0] + dv_top))

    i1 = top_rate(f[0], a1, b1, top1, a_top)
    i2 = top_rate(f2[0] - 2.0 * i1, a2, b2, top2, -a_top)
    impulse = h * (1.5 * i1 + 0.5 * i2)
    # embedded first-order solution y + h k1 (linearly implicit Euler): the state error is
    # ~ h (k1 + k2)/2, as a force on the line: the largest over the free nodes of the position
    # error times EA/L plus the velocity error times BA/L, L = n l0
    er, ev = a1 + a2, b1 + b2
    force = (np.linalg.norm(er, axis=1) * (m.ea / m.l0) + np.linalg.norm(ev, axis=1) * (m.ba / m.l0)) / m.n
    return r_new, v_new, impulse, 0.5 * h * force.max()
