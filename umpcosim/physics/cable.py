"""The mooring cable: a lumped-mass line (PHYSICS.md section 7; Buckham et al. 2003, MoorDyn).

Nodes 0..n, node 0 at the fairlead (prescribed by the platform), node n at the anchor (fixed).
Segment j joins nodes j and j+1, unstretched length l0 = L/n. On each segment:

    tension   T_j = EA*max(eps_j, 0) + BA*deps_j/dt      (BA also in slack segments, as MoorDyn)
    weight    (mu - rho*A)*g*l0 along -Y, half to each end node
    drag      1/2 rho d Cd_n |u_n| u_n l_j + 1/2 rho pi d Cd_t |u_t| u_t l_j,
              u = current - mean velocity of the two nodes, half to each end node

Node i has mass mu*l0 (half of each neighbour segment) and added mass
rho*A*(Ca_n (I - t t^T) + Ca_t t t^T)*l0 with t the mean tangent of its segments.

The free nodes 1..n-1 are integrated with the two-stage linearly implicit Rosenbrock method
ROS2 (Verwer et al. 1999; L-stable, second order for any Jacobian approximation). Its W
matrix is block-tridiagonal (3x3 blocks) and is solved as a banded system, so one step costs
two force evaluations, one Jacobian and one banded LU, linear in the segment count.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg import solve_banded

GAMMA = 1.0 + 1.0 / np.sqrt(2.0)
EPS_MAX = 1.0      # strain beyond which the state is called divergent


class CableDivergence(RuntimeError):
    """The line left the range where the model holds (non-finite state, absurd strain)."""


@dataclass(frozen=True)
class CableModel:
    """Constant data of one line (SI units, see interface.CABLE)."""

    n: int
    l0: float
    ea: float
    ba: float
    mu: float
    diameter: float
    rho: float
    g: float
    current: np.ndarray
    cd_n: float
    cd_t: float
    ca_n: float
    ca_t: float
    anchor: np.ndarray
    max_step: float

    @classmethod
    def from_parameters(cls, p: dict) -> "CableModel":
        n = int(p["segments"])
        l0 = p["length"] / n
        area = 0.25 * np.pi * p["diameter"] ** 2
        ea = p["youngs_modulus"] * area
        ba = p["internal_damping"]
        if ba < 0.0:  # -zeta: zeta of critical damping of one segment (MoorDyn)
            ba = -ba * l0 * np.sqrt(ea * p["mass_per_length"])
        return cls(n=n, l0=l0, ea=ea, ba=ba, mu=p["mass_per_length"], diameter=p["diameter"],
                   rho=p["water_density"], g=p["gravity"], current=np.array([p["current_speed"], 0.0, 0.0]),
                   cd_n=p["cd_normal"], cd_t=p["cd_tangential"], ca_n=p["ca_normal"], ca_t=p["ca_tangential"],
                   anchor=np.array([p[f"anchor.{a}"] for a in "xyz"], dtype=float),
                   max_step=p["max_internal_step"])

    @property
    def area(self) -> float:
        return 0.25 * np.pi * self.diameter**2

    @property
    def wet_weight(self) -> float:
        """Submerged weight per unit length (N/m)."""
        return (self.mu - self.rho * self.area) * self.g

    @property
    def top_node_mass(self) -> float:
        """Mass plus normal added mass of the top node (kg)."""
        return 0.5 * self.l0 * (self.mu + self.rho * self.area * self.ca_n)

    def straight_line(self, fairlead: np.ndarray) -> np.ndarray:
        """Free-node positions (n-1, 3) evenly spaced on the straight line fairlead-anchor (m)."""
        s = np.arange(1, self.n)[:, None] / self.n
        return fairlead + s * (self.anchor - fairlead)

    # ------------------------------------------------------------------------------------------
    def segment_loads(self, r: np.ndarray, v: np.ndarray, jacobian: bool = False):
        """Loads on the segments of the full node set r, v (n+1, 3) (m, m/s).

        Returns (tension (n,) N, tangents (n, 3), end-node force f (n, 3) N: the force segment
        j puts on its upper node j from tension alone, drag+weight share (n, 3) N per end node)
        and, with jacobian=True, the 3x3 blocks K_j = d(f_j)/d(r_j+1 - r_j), C_j = d(f_j)/d(v_j+1 - v_j)
        and D_j = d(share_j)/d(v_j) = d(share_j)/d(v_j+1).
        """
        d = r[1:] - r[:-1]
        length = np.linalg.norm(d, axis=1)
        if not np.all(length > 1e-9 * self.l0):
            raise CableDivergence("two cable nodes coincide")
        t = d / length[:, None]
        eps = length / self.l0 - 1.0
        dv = v[1:] - v[:-1]
        eps_rate = np.einsum("ij,ij->i", t, dv) / self.l0
        stretched = eps > 0.0
        tension = self.ea * np.where(stretched, eps, 0.0) + self.ba * eps_rate
        f_tension = tension[:, None] * t
        u = self.current - 0.5 * (v[1:] + v[:-1])
        ut_s = np.einsum("ij,ij->i", u, t)
        ut = ut_s[:, None] * t
        un = u - ut
        un_mag = np.linalg.norm(un, axis=1)
        cn = 0.5 * self.rho * self.diameter * self.cd_n * length
        ct = 0.5 * self.rho * np.pi * self.diameter * self.cd_t * length
        drag = cn[:, None] * un_mag[:, None] * un + ct[:, None] * np.abs(ut_s)[:, None] * ut
        share = 0.5 * drag
        share[:, 1] -= 0.5 * self.wet_weight * self.l0
        if not jacobian:
            return tension, t, f_tension, share, None
        tt = t[:, :, None] * t[:, None, :]
        eye = np.eye(3)
        dtdl = np.where(stretched, self.ea / self.l0, 0.0)
        K = dtdl[:, None, None] * tt + (tension / length)[:, None, None] * (eye - tt)
        C = (self.ba / self.l0) * tt
        safe = np.where(un_mag > 1e-12, un_mag, 1.0)
        dn = cn[:, None, None] * (un_mag[:, None, None] * (eye - tt)
                                  + un[:, :, None] * un[:, None, :] / safe[:, None, None])
        dd = dn + (2.0 * ct * np.abs(ut_s))[:, None, None] * tt
        # share = drag/2 with u = current - (v_j + v_j+1)/2: d share / d v_end = -dd/4
        D = -0.25 * dd
        return tension, t, f_tension, share, (K, C, D)

    def node_forces(self, r, v, jacobian=False):
        """Net force (n+1, 3) on every node (N), plus the segment results of segment_loads."""
        tension, t, ft, share, jac = self.segment_loads(r, v, jacobian)
        f = np.zeros_like(r)
        f[:-1] += ft + share
        f[1:] += -ft + share
        return f, (tension, t, ft, share, jac)

    def mass_blocks(self, t: np.ndarray) -> np.ndarray:
        """3x3 mass + added-mass matrices (n-1, 3, 3) of the free nodes (kg) from segment tangents t."""
        tm = t[:-1] + t[1:]
        tm /= np.linalg.norm(tm, axis=1)[:, None]
        tt = tm[:, :, None] * tm[:, None, :]
        added = self.rho * self.area * self.l0 * (self.ca_n * (np.eye(3) - tt) + self.ca_t * tt)
        return self.mu * self.l0 * np.eye(3) + added

    def fairlead_force(self, r_top: np.ndarray, v_top: np.ndarray, r: np.ndarray, v: np.ndarray):
        """Cable force on the platform at the fairlead (N, inertial), top-segment tension (N), anchor force (N).

        The force is the resultant on node 0 from the rest of the line (top-segment tension,
        half of its drag and wet weight); node 0's inertia belongs to the platform (eq. 14).
        """
        rr, vv = self._full(r_top, v_top, r, v)
        tension, t, ft, share, _ = self.segment_loads(rr, vv)
        return ft[0] + share[0], float(tension[0]), share[-1] - ft[-1]

    def _full(self, r_top, v_top, r, v):
        rr = np.vstack((r_top, r, self.anchor))
        vv = np.vstack((v_top, v, np.zeros(3)))
        return rr, vv

    # ------------------------------------------------------------------------------------------
    def acceleration(self, r_top, v_top, r, v):
        """Free-node accelerations (n-1, 3) (m/s2)."""
        rr, vv = self._full(r_top, v_top, r, v)
        f, (_, t, *_rest) = self.node_forces(rr, vv)
        return np.linalg.solve(self.mass_blocks(t), f[1:-1][:, :, None])[:, :, 0]

    def _banded_w(self, M, K, C, D, hg):
        """Banded storage (scipy solve_banded, 5 sub- and 5 super-diagonals) of
        M - hg*dF/dv - hg^2*dF/dr over the free nodes, from the segment blocks K, C, D.

        dF_i/dr_i = -(K_i-1 + K_i), dF_i/dr_i+1 = K_i; dF_i/dv_i = -(C_i-1 + C_i) + D_i-1 + D_i,
        dF_i/dv_i+1 = C_i + D_i (full node and segment indices; all blocks symmetric).
        """
        diag = M + hg * (C[:-1] + C[1:] - D[:-1] - D[1:]) + hg**2 * (K[:-1] + K[1:])
        off = -hg * (C[1:-1] + D[1:-1]) - hg**2 * K[1:-1]
        rows, cols = self.band_index
        ab = np.zeros((11, 3 * (self.n - 1)))
        ab[rows, cols] = np.concatenate((diag.reshape(-1), off.reshape(-1), off.transpose(0, 2, 1).reshape(-1)))
        return ab

    @cached_property
    def band_index(self):
        """Row and column indices in banded storage of the diagonal, upper and lower 3x3 blocks."""
        nf = self.n - 1
        a, b = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")
        k = np.arange(nf)[:, None, None]
        ku = np.arange(nf - 1)[:, None, None]
        i_d, j_d = 3 * k + a, 3 * k + b
        i_u, j_u = 3 * ku + a, 3 * (ku + 1) + b
        i_l, j_l = 3 * (ku + 1) + a, 3 * ku + b
        i = np.concatenate([x.reshape(-1) for x in (i_d, i_u, i_l)])
        j = np.concatenate([x.reshape(-1) for x in (j_d, j_u, j_l)])
        return 5 + i - j, j

    def step(self, r_top0, v_top, r, v, h):
        """One ROS2 step of length h (s) with the top node moving as r_top0 + v_top*tau.

        r, v: free-node positions (m) and velocities (m/s), (n-1, 3). Returns the new (r, v).
        """
        nf = self.n - 1
        hg = GAMMA * h
        rr, vv = self._full(r_top0, v_top, r, v)
        f, (_, t, _, _, (K, C, D)) = self.node_forces(rr, vv, jacobian=True)
        M = self.mass_blocks(t)
        ab = self._banded_w(M, K, C, D, hg)

        def solve(p_r, force_minus_mq, top_dr):
            # rows: a - hg b = p_r ; (M - hg C - hg^2 K) b = Mq + hg (K p_r + K_top top_dr)
            kp = self._k_times(K, p_r)
            kp[0] += K[0] @ top_dr      # coupling of node 1 to the moving top node through segment 0
            rhs = force_minus_mq + hg * kp
            b = solve_banded((5, 5), ab, rhs.reshape(-1), overwrite_ab=False, check_finite=False).reshape(nf, 3)
            return p_r + hg * b, b

        # stage 1: f(y_n); the top node rate is v_top
        a1, b1 = solve(v.copy(), f[1:-1], v_top)
        # stage 2: f(y_n + h k1) - 2 k1
        r2, v2 = r + h * a1, v + h * b1
        rr2, vv2 = self._full(r_top0 + h * v_top, v_top, r2, v2)
        f2, (_, t2, *_unused) = self.node_forces(rr2, vv2)
        acc2 = np.linalg.solve(self.mass_blocks(t2), f2[1:-1][:, :, None])[:, :, 0]
        mq = np.einsum("nij,nj->ni", M, acc2 - 2.0 * b1)
        a2, b2 = solve(v2 - 2.0 * a1, mq, v_top - 2.0 * v_top)
        r_new = r + h * (1.5 * a1 + 0.5 * a2)
        v_new = v + h * (1.5 * b1 + 0.5 * b2)
        if not (np.all(np.isfinite(r_new)) and np.all(np.isfinite(v_new))):
            raise CableDivergence("non-finite cable state")
        return r_new, v_new

    @staticmethod
    def _k_times(K, p):
        """(K_tot p) for the free nodes: sum over adjacent segments of K_seg (p_other - p_self)."""
        nf = p.shape[0]
        out = np.zeros_like(p)
        # segment j joins full nodes j and j+1; free index i = full index - 1
        # segment i+1 (free i to free i+1): force on i is K (p_{i+1} - p_i), on i+1 is -K (p_{i+1} - p_i)
        if nf > 1:
            dp = np.einsum("nij,nj->ni", K[1:-1], p[1:] - p[:-1])
            out[:-1] += dp
            out[1:] -= dp
        out[0] -= K[0] @ p[0]           # segment 0: top node (handled by the caller) to free node 0
        out[-1] -= K[-1] @ p[-1]        # last segment to the fixed anchor
        return out

    def advance(self, r_top0, v_top, r, v, h):
        """Advance by h (s) in equal internal steps no longer than max_step; returns (r, v)."""
        n_sub = max(1, int(np.ceil(h / self.max_step - 1e-9)))
        dt = h / n_sub
        for k in range(n_sub):
            r, v = self.step(r_top0 + k * dt * v_top, v_top, r, v, dt)
        strain = np.linalg.norm(np.diff(self._full(r_top0 + h * v_top, v_top, r, v)[0], axis=0), axis=1) / self.l0 - 1
        if strain.max() > EPS_MAX:
            raise CableDivergence(f"cable strain {strain.max():.3g} exceeds {EPS_MAX:g}")
        return r, v

    def shape(self, r_top, r, stations: int) -> np.ndarray:
        """Line positions (stations, 3) at evenly spaced unstretched arc length, fairlead to anchor (m)."""
        full = np.vstack((r_top, r, self.anchor))
        s_nodes = np.linspace(0.0, 1.0, self.n + 1)
        s = np.linspace(0.0, 1.0, stations)
        return np.column_stack([np.interp(s, s_nodes, full[:, k]) for k in range(3)])
