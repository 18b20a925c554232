"""The cable's force law and its adaptive ROS2 integration, compiled with numba (the hot loop of Cable.fmu).

`_segment` is the line's one statement of the segment force law (tension, drag, and with the
wet weight the loads on both end nodes; cable.py's docstring gives it); `_segments` sums it over
the line with the seabed contact and gives the Jacobian blocks, `_end_force` the force on the
top node. Besides the ROS2 loop, `loads` (CableModel.segment_loads, node_forces: the static shape)
and `acceleration` (CableModel.acceleration: the reference's ODE) are its entry points for NumPy
callers, and `end_loads` gives the outputs.

The ROS2 step (`step`, `_step`): two linearly implicit stages with W = M - gamma h dF/dv -
(gamma h)^2 dF/dr, factored by block-tridiagonal (3x3) Gaussian elimination, and the whole
internal-step loop of CableModel.advance (error control, impulse, end force) in one call
(`advance`), so that a macro step costs one Python call rather than about a hundred NumPy calls
per internal step. The tests hold `step` equal, to rounding, to an independent NumPy/SciPy
formulation with a banded LU (tests/cable_ros2_oracle.py, which states the stages).

Without numba the same functions run as plain Python (correct, about 100x slower).
Status codes returned by `advance` (the caller raises): 0 ok, 1 two nodes coincide,
2 singular implicit-step matrix, 3 non-finite state, 4 too many internal steps.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit

GAMMA = 1.0 + 1.0 / math.sqrt(2.0)
OK, COINCIDENT, SINGULAR, NON_FINITE, TOO_MANY_STEPS = 0, 1, 2, 3, 4
MESSAGES = {COINCIDENT: "two cable nodes coincide", SINGULAR: "singular implicit-step matrix",
            NON_FINITE: "non-finite cable state"}

# p: the line's constants, packed in this order by CableModel.kernel_parameters
# (ea/l0, ba/l0, l0, 1/2 rho d Cd_n, 1/2 rho pi d Cd_t, wet weight * l0, current x y z, alpha, beta,
#  seabed stiffness per node, seabed damping per node, seabed depth, tolerance, max step)
P_EA, P_BA, P_L0, P_CN, P_CT, P_WL, P_UX, P_UY, P_UZ, P_ALPHA, P_BETA, P_KB, P_CB, P_DEPTH, P_TOL, P_MAXDT = range(16)


@njit(cache=True)
def _segment(rr, vv, j, p):
    """The force law of segment j, from node j to node j+1 of rr, vv (the line's one statement of
    it: the ROS2 step, the end forces, node_forces and acceleration all use it).

    Returns (ok, length, tx, ty, tz, tension, nx, ny, nz, |u_n|, u_t, kn, kt): ok False if the
    two nodes coincide; t the unit tangent; tension EA/l0 max(l - l0, 0) + BA/l0 t.(v_j+1 - v_j);
    u = current - mean node velocity, u_n its part normal to t (components n), u_t its tangential
    part; the drag share on each end node is kn u_n + kt t (kn = 1/2 * 1/2 rho d Cd_n l |u_n|,
    kt = 1/2 * 1/2 rho pi d Cd_t l |u_t| u_t), to which the half wet weight -wl/2 along y adds."""
    l0 = p[P_L0]
    dx = rr[j + 1, 0] - rr[j, 0]
    dy = rr[j + 1, 1] - rr[j, 1]
    dz = rr[j + 1, 2] - rr[j, 2]
    ln = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not ln > 1e-9 * l0:
        return False, ln, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    tx, ty, tz = dx / ln, dy / ln, dz / ln
    rate = (tx * (vv[j + 1, 0] - vv[j, 0]) + ty * (vv[j + 1, 1] - vv[j, 1])
            + tz * (vv[j + 1, 2] - vv[j, 2]))
    ten = p[P_EA] * max(ln - l0, 0.0) + p[P_BA] * rate
    ux = p[P_UX] - 0.5 * (vv[j + 1, 0] + vv[j, 0])
    uy = p[P_UY] - 0.5 * (vv[j + 1, 1] + vv[j, 1])
    uz = p[P_UZ] - 0.5 * (vv[j + 1, 2] + vv[j, 2])
    ut = ux * tx + uy * ty + uz * tz
    nx, ny, nz = ux - ut * tx, uy - ut * ty, uz - ut * tz
    un = math.sqrt(nx * nx + ny * ny + nz * nz)
    cn = p[P_CN] * ln
    ct = p[P_CT] * ln
    kn = 0.5 * cn * un
    kt = 0.5 * ct * abs(ut) * ut
    return True, ln, tx, ty, tz, ten, nx, ny, nz, un, ut, kn, kt


@njit(cache=True)
def _segments(rr, vv, p, jac, t, tension, length, f, K, C, D):
    """Segment loads of the full node arrays rr, vv (n+1, 3) by _segment: tangents t, tension and
    length per segment, net node forces f (n+1, 3) with MoorDyn's seabed contact on the free
    nodes, and with jac the 3x3 blocks K_j = d(f_j)/d(r_j+1 - r_j), C_j = d(f_j)/d(v_j+1 - v_j)
    (f_j the tension force of segment j on node j) and D_j = d(share_j)/d(v_j) = d(share_j)/d(v_j+1)
    (share_j its drag share on each end node). Returns a status code."""
    n = rr.shape[0] - 1
    f[:, :] = 0.0
    for j in range(n):
        ok, ln, tx, ty, tz, ten, nx, ny, nz, un, ut, kn, kt = _segment(rr, vv, j, p)
        if not ok:
            return COINCIDENT
        sx = kn * nx + kt * tx
        sy = kn * ny + kt * ty - 0.5 * p[P_WL]
        sz = kn * nz + kt * tz
        fx, fy, fz = ten * tx, ten * ty, ten * tz
        f[j, 0] += fx + sx
        f[j, 1] += fy + sy
        f[j, 2] += fz + sz
        f[j + 1, 0] += -fx + sx
        f[j + 1, 1] += -fy + sy
        f[j + 1, 2] += -fz + sz
        t[j, 0], t[j, 1], t[j, 2] = tx, ty, tz
        tension[j] = ten
        length[j] = ln
        if jac:
            # W-matrix stiffness: EA/l0 in slack segments too. A segment slack at the step start
            # but taut in stage 2 would otherwise be integrated explicitly (h*omega ~ 13) and can
            # lock into a spurious compressed state; ROS2 stays second order for any W.
            # The drag's blocks: share = drag/2 with u = current - (v_j + v_j+1)/2, so
            # d share / d v_end = -d(drag)/du / 4; its dependence on positions is left out.
            tt = (tx, ty, tz)
            nn = (nx, ny, nz)
            geo = ten / ln
            inv = 1.0 / un if un > 1e-12 else 1.0
            cn = p[P_CN] * ln
            ax = 2.0 * (p[P_CT] * ln) * abs(ut)
            for a in range(3):
                for b in range(3):
                    ttab = tt[a] * tt[b]
                    eye = 1.0 if a == b else 0.0
                    K[j, a, b] = p[P_EA] * ttab + geo * (eye - ttab)
                    C[j, a, b] = p[P_BA] * ttab
                    dn = cn * (un * (eye - ttab) + nn[a] * nn[b] * inv)
                    D[j, a, b] = -0.25 * (dn + ax * ttab)
    depth0 = p[P_DEPTH]
    for i in range(1, n):
        depth = -depth0 - rr[i, 1]
        if depth > 0.0:
            f[i, 1] += p[P_KB] * depth - p[P_CB] * vv[i, 1]
    return OK


@njit(cache=True)
def _tangents(t, tm):
    """Unit mean tangents tm (n-1, 3) of the free nodes (the next segment's where the line folds)."""
    for i in range(tm.shape[0]):
        x, y, z = t[i, 0] + t[i + 1, 0], t[i, 1] + t[i + 1, 1], t[i, 2] + t[i + 1, 2]
        nrm = math.sqrt(x * x + y * y + z * z)
        if nrm < 1e-6:
            x, y, z, nrm = t[i + 1, 0], t[i + 1, 1], t[i + 1, 2], 1.0
        tm[i, 0], tm[i, 1], tm[i, 2] = x / nrm, y / nrm, z / nrm


@njit(cache=True)
def _inv3(a, out):
    """out = a^-1 for a 3x3 block; False if singular (or not finite)."""
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    scale = abs(a[0, 0]) + abs(a[1, 1]) + abs(a[2, 2])
    if not abs(det) > 1e-13 * scale * scale * scale:
        return False
    d = 1.0 / det
    out[0, 0] = c00 * d
    out[1, 0] = c01 * d
    out[2, 0] = c02 * d
    out[0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) * d
    out[1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) * d
    out[2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) * d
    out[0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) * d
    out[1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) * d
    out[2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) * d
    return True


@njit(cache=True)
def _factor(p, tm, K, C, D, kb, hg, dinv, up):
    """Block LU of W (block-tridiagonal, free nodes): dinv[i] = inverse of the i-th pivot block,
    up[i] = upper block (i, i+1). The lower block (i+1, i) is up[i] transposed (K, C, D symmetric)."""
    nf = tm.shape[0]
    alpha, beta = p[P_ALPHA], p[P_BETA]
    h2 = hg * hg
    blk = np.empty((3, 3))
    tmp = np.empty((3, 3))
    for i in range(nf):
        for a in range(3):
            for b in range(3):
                # segments i (above free node i) and i+1 (below it)
                g = (h2 * (K[i, a, b] + K[i + 1, a, b]) + hg * (C[i, a, b] + C[i + 1, a, b])
                     - hg * (D[i, a, b] + D[i + 1, a, b]))
                blk[a, b] = (alpha if a == b else 0.0) + beta * tm[i, a] * tm[i, b] + g
                if i < nf - 1:
                    up[i, a, b] = -(h2 * K[i + 1, a, b] + hg * C[i + 1, a, b] + hg * D[i + 1, a, b])
        if kb[i] > 0.0:
            blk[1, 1] += h2 * kb[i] + hg * p[P_CB]
        if i > 0:   # blk -= L_i dinv[i-1] U_{i-1}, L_i = up[i-1]^T
            for a in range(3):
                for b in range(3):
                    s = 0.0
                    for c in range(3):
                        s += dinv[i - 1, a, c] * up[i - 1, c, b]
                    tmp[a, b] = s
            for a in range(3):
                for b in range(3):
                    s = 0.0
                    for c in range(3):
                        s += up[i - 1, c, a] * tmp[c, b]
                    blk[a, b] -= s
        if not _inv3(blk, dinv[i]):
            return False
    return True


@njit(cache=True)
def _solve(dinv, up, rhs, out, y):
    """out = W^-1 rhs with the factors of _factor (rhs is kept; y is scratch)."""
    nf = rhs.shape[0]
    for i in range(nf):
        b0, b1, b2 = rhs[i, 0], rhs[i, 1], rhs[i, 2]
        if i > 0:   # b -= L_i y_{i-1}, L_i = up[i-1]^T
            for a in range(3):
                s = up[i - 1, 0, a] * y[i - 1, 0] + up[i - 1, 1, a] * y[i - 1, 1] + up[i - 1, 2, a] * y[i - 1, 2]
                if a == 0:
                    b0 -= s
                elif a == 1:
                    b1 -= s
                else:
                    b2 -= s
        for a in range(3):
            y[i, a] = dinv[i, a, 0] * b0 + dinv[i, a, 1] * b1 + dinv[i, a, 2] * b2
    for i in range(nf - 1, -1, -1):
        if i < nf - 1:
            # x_i = y_i - dinv_i U_i x_{i+1}
            u0 = up[i, 0, 0] * out[i + 1, 0] + up[i, 0, 1] * out[i + 1, 1] + up[i, 0, 2] * out[i + 1, 2]
            u1 = up[i, 1, 0] * out[i + 1, 0] + up[i, 1, 1] * out[i + 1, 1] + up[i, 1, 2] * out[i + 1, 2]
            u2 = up[i, 2, 0] * out[i + 1, 0] + up[i, 2, 1] * out[i + 1, 1] + up[i, 2, 2] * out[i + 1, 2]
            for a in range(3):
                out[i, a] = y[i, a] - (dinv[i, a, 0] * u0 + dinv[i, a, 1] * u1 + dinv[i, a, 2] * u2)
        else:
            for a in range(3):
                out[i, a] = y[i, a]


@njit(cache=True)
def _stage_rhs(K, kb, p_r, top_dr, mq, hg, rhs):
    """rhs = mq + hg dF/dr p, the top node displaced by top_dr and the anchor fixed."""
    nf = p_r.shape[0]
    for i in range(nf):
        for a in range(3):
            s = 0.0
            for b in range(3):
                lo = top_dr[b] if i == 0 else p_r[i - 1, b]      # node above free node i
                hi = p_r[i + 1, b] if i < nf - 1 else 0.0        # node below
                s += K[i + 1, a, b] * (hi - p_r[i, b]) - K[i, a, b] * (p_r[i, b] - lo)
            rhs[i, a] = mq[i, a] + hg * s
        if kb[i] > 0.0:
            rhs[i, 1] -= hg * kb[i] * p_r[i, 1]


@njit(cache=True)
def _fill(rr, vv, top, vtop, r, v):
    n = rr.shape[0] - 1
    for a in range(3):
        rr[0, a] = top[a]
        vv[0, a] = vtop[a]
        vv[n, a] = 0.0
    for i in range(n - 1):
        for a in range(3):
            rr[i + 1, a] = r[i, a]
            vv[i + 1, a] = v[i, a]


@njit(cache=True)
def _mass_solve(p, tm, f, out):
    """out = M^-1 f per free node, f the free-node rows of the full force array (n+1, 3)."""
    alpha, beta = p[P_ALPHA], p[P_BETA]
    c = beta / (alpha + beta)
    for i in range(tm.shape[0]):
        d = tm[i, 0] * f[i + 1, 0] + tm[i, 1] * f[i + 1, 1] + tm[i, 2] * f[i + 1, 2]
        for a in range(3):
            out[i, a] = (f[i + 1, a] - c * d * tm[i, a]) / alpha


@njit(cache=True)
def loads(p, rr, vv, jac, f, t, tension, K, C, D):
    """_segments for callers outside the ROS2 loop (CableModel.node_forces, segment_loads): the
    full node arrays rr, vv (n+1, 3) of a line of n >= 1 segments; f (n+1, 3), t (n, 3),
    tension (n,) and, with jac, K, C, D (n, 3, 3) are written (without jac, K, C, D may be empty).
    Returns a status code."""
    return _segments(rr, vv, p, jac, t, tension, np.empty(rr.shape[0] - 1), f, K, C, D)


@njit(cache=True)
def acceleration(p, anchor, top, vtop, r, v, out):
    """Free-node accelerations M^-1 F (n-1, 3) into out (m/s2), the top node at top moving at
    vtop and the anchor fixed (CableModel.acceleration; the reference's ODE). Returns a status code."""
    n = r.shape[0] + 1
    rr, vv = np.empty((n + 1, 3)), np.empty((n + 1, 3))
    for a in range(3):
        rr[n, a] = anchor[a]
    _fill(rr, vv, top, vtop, r, v)
    f, t, tm = np.empty((n + 1, 3)), np.empty((n, 3)), np.empty((n - 1, 3))
    none = np.empty((0, 3, 3))
    status = _segments(rr, vv, p, False, t, np.empty(n), np.empty(n), f, none, none, none)
    if status != OK:
        return status
    _tangents(t, tm)
    _mass_solve(p, tm, f, out)
    return OK


@njit(cache=True)
def _end_force(rr, vv, p, out):
    """Force of the line on the top node (segment 0's tension, its drag and wet-weight share;
    _segment's law, summed in this order since the first release: _segments adds the same terms
    as tension force + share, which can differ in the last bit)."""
    ok, ln, tx, ty, tz, ten, nx, ny, nz, un, ut, kn, kt = _segment(rr, vv, 0, p)
    if not ok:
        return False
    out[0] = ten * tx + kn * nx + kt * tx
    out[1] = ten * ty + kn * ny + kt * ty - 0.5 * p[P_WL]
    out[2] = ten * tz + kn * nz + kt * tz
    return True


@njit(cache=True)
def end_loads(p, anchor, top, vtop, r, v, shape_matrix, out):
    """The line's end loads and shape, for the outputs: into out, the force of the line on the
    top node (3; N, inertial: _end_force), its magnitude, the force of the line on the anchor (3;
    _end_force of the last segment seen from the anchor), then the stations shape_matrix @ nodes
    (shape_matrix.shape[0] x 3, m). False if the end nodes of a segment coincide."""
    n = r.shape[0] + 1
    rr, vv = np.empty((n + 1, 3)), np.empty((n + 1, 3))
    for a in range(3):
        rr[n, a] = anchor[a]
    _fill(rr, vv, top, vtop, r, v)
    f = np.empty(3)
    if not _end_force(rr, vv, p, f):
        return False
    out[0], out[1], out[2] = f[0], f[1], f[2]
    out[3] = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    er, ev = np.empty((2, 3)), np.empty((2, 3))
    for a in range(3):
        er[0, a], er[1, a] = anchor[a], rr[n - 1, a]
        ev[0, a], ev[1, a] = 0.0, vv[n - 1, a]
    if not _end_force(er, ev, p, f):
        return False
    out[4], out[5], out[6] = f[0], f[1], f[2]
    for k in range(shape_matrix.shape[0]):
        for a in range(3):
            acc = 0.0
            for j in range(n + 1):
                acc += shape_matrix[k, j] * rr[j, a]
            out[7 + 3 * k + a] = acc
    return True


@njit(cache=True)
def end_loads_at(p, anchor, top, vtop, r, v, shape_matrix, pos, out):
    """end_loads, its value i written to out[pos[i]] (an FMU's output array) instead."""
    values = np.empty(pos.shape[0])
    if not end_loads(p, anchor, top, vtop, r, v, shape_matrix, values):
        return False
    for i in range(pos.shape[0]):
        out[pos[i]] = values[i]
    return True


@njit(cache=True)
def workspace(n):
    """Scratch arrays of one ROS2 step for n segments (allocated once per macro step)."""
    nf = n - 1
    return (np.empty((n + 1, 3)), np.empty((n + 1, 3)), np.empty((n + 1, 3)), np.empty((n + 1, 3)),
            np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty(n),
            np.empty((n, 3, 3)), np.empty((n, 3, 3)), np.empty((n, 3, 3)),
            np.empty((nf, 3, 3)), np.empty((max(nf - 1, 1), 3, 3)), np.empty(nf),
            np.empty((14, nf, 3)), np.empty((3, 3)))


@njit(cache=True)
def step(p, anchor, top0, vtop, atop, r, v, h, r_new, v_new, impulse):
    """One ROS2 step of length h (s) from free-node state r, v (n-1, 3) into r_new, v_new, the top
    node on top0 + vtop tau + atop tau^2/2; impulse (3,) gets the top-node force's impulse over
    the step (N s). Returns (status, error estimate as a force on the line (N)).

    With y = (r, v), f(y) = (v, M^-1 F) and W = I - gamma h J, each stage solves
        a - gamma h b = p,   (M - gamma h dF/dv - (gamma h)^2 dF/dr) b = M q + gamma h dF/dr p
    plus the top node's own stage increments through segment 0 (the top node is a state with
    d(r_top)/dt = v_top, d(v_top)/dt = a_top, integrated exactly); M frozen at the step start.
    The impulse I is one more state, I' = F_top(y), integrated by the same two stages:
        k_i = F_top(stage i) [- 2 k_1 for i = 2] + gamma h dF_top/dy (stage increments i),
    so a stiff transient of segment 0 that ROS2 damps out adds nothing to it, as in the exact
    solution (the trapezoidal rule over the internal step would add h/2 of its initial value).
    The error estimate is that of the embedded first-order solution y + h k1 (linearly implicit
    Euler), ~ h (k1 + k2)/2, as a force on the line: the largest over the free nodes of the
    position error times EA/L plus the velocity error times BA/L, L = n l0 (not per segment: a
    segment's stiffness EA/l0 grows with n, and so would the steps; the fairlead force error at a
    fixed step does not)."""
    return _step(p, anchor, top0, vtop, atop, r, v, h, r_new, v_new, workspace(r.shape[0] + 1), impulse)


@njit(cache=True)
def _step(p, anchor, top0, vtop, atop, r, v, h, r_new, v_new, ws, impulse):
    nf = r.shape[0]
    n = nf + 1
    hg = GAMMA * h
    rr, vv, f, f2, t, t2, tension, length, K, C, D, dinv, up, kb, w, v3 = ws
    tm, tm2, rhs, mq, b1, a1, r2, v2, acc2, p2, b2, a2, y = (w[0], w[1], w[2], w[3], w[4], w[5], w[6],
                                                             w[7], w[8], w[9], w[10], w[11], w[12])
    top_dr, top2, vtop2 = v3[0], v3[1], v3[2]
    for a in range(3):
        rr[n, a] = anchor[a]
    _fill(rr, vv, top0, vtop, r, v)
    status = _segments(rr, vv, p, True, t, tension, length, f, K, C, D)
    if status != OK:
        return status, 0.0
    _tangents(t, tm)
    for i in range(nf):
        kb[i] = p[P_KB] if -p[P_DEPTH] - r[i, 1] > 0.0 else 0.0
    if not _factor(p, tm, K, C, D, kb, hg, dinv, up):
        return SINGULAR, 0.0
    # stage 1: f(y_n)
    for a in range(3):
        top_dr[a] = vtop[a] + hg * atop[a]
    for i in range(nf):
        for a in range(3):
            mq[i, a] = f[i + 1, a]
    _stage_rhs(K, kb, v, top_dr, mq, hg, rhs)
    _solve(dinv, up, rhs, b1, y)
    for i in range(nf):
        for a in range(3):
            a1[i, a] = v[i, a] + hg * b1[i, a]
            r2[i, a] = r[i, a] + h * a1[i, a]
            v2[i, a] = v[i, a] + h * b1[i, a]
    # stage 2: f(y_n + h k1) - 2 k1
    for a in range(3):
        top2[a] = top0[a] + h * top_dr[a]
        vtop2[a] = vtop[a] + h * atop[a]
    _fill(rr, vv, top2, vtop2, r2, v2)
    status = _segments(rr, vv, p, False, t2, tension, length, f2, K, C, D)
    if status != OK:
        return status, 0.0
    _tangents(t2, tm2)
    _mass_solve(p, tm2, f2, acc2)
    alpha, beta = p[P_ALPHA], p[P_BETA]
    for i in range(nf):    # M (acc2 - 2 b1), M with the tangents of the step start
        x0, x1, x2 = acc2[i, 0] - 2.0 * b1[i, 0], acc2[i, 1] - 2.0 * b1[i, 1], acc2[i, 2] - 2.0 * b1[i, 2]
        d = tm[i, 0] * x0 + tm[i, 1] * x1 + tm[i, 2] * x2
        mq[i, 0] = alpha * x0 + beta * d * tm[i, 0]
        mq[i, 1] = alpha * x1 + beta * d * tm[i, 1]
        mq[i, 2] = alpha * x2 + beta * d * tm[i, 2]
    for a in range(3):
        top_dr[a] = -vtop[a] + (h - 3.0 * hg) * atop[a]
    for i in range(nf):
        for a in range(3):
            p2[i, a] = v2[i, a] - 2.0 * a1[i, a]
    _stage_rhs(K, kb, p2, top_dr, mq, hg, rhs)
    _solve(dinv, up, rhs, b2, y)
    for i in range(nf):
        for a in range(3):
            a2[i, a] = p2[i, a] + hg * b2[i, a]
    finite = 0.0
    for i in range(nf):
        for a in range(3):
            r_new[i, a] = r[i, a] + h * (1.5 * a1[i, a] + 0.5 * a2[i, a])
            v_new[i, a] = v[i, a] + h * (1.5 * b1[i, a] + 0.5 * b2[i, a])
            finite += r_new[i, a] + v_new[i, a]
    if not math.isfinite(finite):
        return NON_FINITE, 0.0
    # the top-node force's impulse, integrated by the same ROS2 step as one more state
    # (I' = F(y), dF/dy from segment 0's blocks; see step)
    for a in range(3):
        g1 = 0.0
        g2 = 0.0
        for b in range(3):
            g1 += (K[0, a, b] * (a1[0, b] - vtop[b] - hg * atop[b]) + C[0, a, b] * (b1[0, b] - atop[b])
                   + D[0, a, b] * (b1[0, b] + atop[b]))
            g2 += (K[0, a, b] * (a2[0, b] + vtop[b] - (h - 3.0 * hg) * atop[b]) + C[0, a, b] * (b2[0, b] + atop[b])
                   + D[0, a, b] * (b2[0, b] - atop[b]))
        k1 = f[0, a] + hg * g1
        k2 = f2[0, a] - 2.0 * k1 + hg * g2
        impulse[a] = h * (1.5 * k1 + 0.5 * k2)
    # error of the embedded first-order solution, as a force on the line (see step)
    err = 0.0
    for i in range(nf):
        d0, d1, d2 = a1[i, 0] + a2[i, 0], a1[i, 1] + a2[i, 1], a1[i, 2] + a2[i, 2]
        e0, e1, e2 = b1[i, 0] + b2[i, 0], b1[i, 1] + b2[i, 1], b1[i, 2] + b2[i, 2]
        err = max(err, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) * p[P_EA]
                  + math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) * p[P_BA])
    return OK, 0.5 * h * err / n


@njit(cache=True)
def advance(p, anchor, top0, vtop, atop, r, v, h, dt, limit, out_force):
    """Advance by h (s) with adaptive internal steps (CableModel.advance). out_force[0] gets the
    mean fairlead force over the step, out_force[1] the force at its end; with five rows, also
    the top node's position and velocity at the end of the step (top0 + h vtop + h^2/2 atop,
    vtop + h atop) and the mean force predicted for the next step (2 end - mean) in rows 2-4.
    Returns (status, new r, new v, step to try next, largest segment length, internal steps taken
    (rejected ones included))."""
    p_tol, maxdt = p[P_TOL], p[P_MAXDT]
    n = r.shape[0] + 1
    rr = np.empty((n + 1, 3))
    vv = np.empty((n + 1, 3))
    for a in range(3):
        rr[n, a] = anchor[a]
    top = top0.copy()
    vt = vtop.copy()
    _fill(rr, vv, top, vt, r, v)
    f_now = np.empty(3)
    if not _end_force(rr, vv, p, f_now):     # the start state must be a line
        return COINCIDENT, r, v, dt, 0.0, 0
    impulse = np.zeros(3)
    r1 = np.empty_like(r)
    v1 = np.empty_like(v)
    ws = workspace(n)
    d_imp = np.empty(3)
    r = r.copy()
    v = v.copy()
    tau, tiny = 0.0, h * 1e-6
    floor = min(h / 256.0, maxdt)
    count = 0
    while tau < h - tiny:
        count += 1
        if count > limit:
            return TOO_MANY_STEPS, r, v, dt, 0.0, count
        stp = min(dt, h - tau)
        if h - tau - stp < 0.1 * stp:           # do not leave a sliver for the last step
            stp = h - tau
        status, err = _step(p, anchor, top, vt, atop, r, v, stp, r1, v1, ws, d_imp)
        if status != OK:
            return status, r, v, dt, 0.0, count
        if err > p_tol and stp > h / 256.0:
            dt = stp * max(0.2, 0.9 * math.sqrt(p_tol / err))
            continue
        tau += stp
        r, r1 = r1, r
        v, v1 = v1, v
        for a in range(3):
            top[a] = top0[a] + tau * vtop[a] + 0.5 * tau * tau * atop[a]
            vt[a] = vtop[a] + tau * atop[a]
            impulse[a] += d_imp[a]
        dt = stp * min(4.0, max(0.2, 0.9 * math.sqrt(p_tol / max(err, 1e-300))))
        dt = min(maxdt, max(floor, dt))   # no step longer than max_step, none shorter than h/256
    _fill(rr, vv, top, vt, r, v)
    if not _end_force(rr, vv, p, f_now):
        return COINCIDENT, r, v, dt, 0.0, count
    longest = 0.0
    for j in range(n):
        dx, dy, dz = rr[j + 1, 0] - rr[j, 0], rr[j + 1, 1] - rr[j, 1], rr[j + 1, 2] - rr[j, 2]
        longest = max(longest, math.sqrt(dx * dx + dy * dy + dz * dz))
    for a in range(3):
        out_force[0, a] = impulse[a] / h
        out_force[1, a] = f_now[a]
    if out_force.shape[0] >= 5:
        c = 0.5 * h * h
        for a in range(3):
            out_force[2, a] = top0[a] + h * vtop[a] + c * atop[a]
            out_force[3, a] = vtop[a] + h * atop[a]
            out_force[4, a] = 2.0 * out_force[1, a] - out_force[0, a]
    return OK, r, v, min(dt, maxdt), longest, count
