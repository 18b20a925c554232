"""The single-process reference: the same coupled system as one ODE, no FMI, no coupling error.

    y = [platform state (12), per mooring line its free-node positions (3(n-1)) and velocities
         (3(n-1)), rotor states]

the rotor's states being the water's travel past it (1) for the paper's rotor (Rotor.fmu), the
rotor speed and the electrical energy (2) for the physical turbine (Turbine.fmu, the SSD variant
ssp/variants/turbine/). The platform, cable and rotor kernels are exactly those packed in the FMUs; here each
line's top node is its fairlead on the platform at every instant, so the only error left is the
integrator's. scipy's Radau (implicit, order 5, stiffly accurate) integrates it at tight
tolerance, with the sparsity of the Jacobian declared (platform block, its coupling to the
top cable node, block-tridiagonal cable) so that finite-difference Jacobians cost few
evaluations. The run is integrated in chunks and written as it goes.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.sparse import lil_matrix

from . import interrupt, ssp
from .design import DesignAccumulator
from .errors import SimulationError, StepFailure
from .estimate import BYTES_PER_VALUE, Estimate
from .master import _progress
from .ump import summary_columns, unrecorded
from .recording import Recorder, TimeGrid
from .packed import interface
from .packed.physics.cable import EPS_MAX, CableModel
from .packed.physics.platform import N_LOADS, PlatformModel, load_slice
from .packed.physics.rotor import RotorModel
from .packed.physics.turbine import TurbineModel


def model_name(comp: ssp.Component) -> str:
    return Path(comp.source).stem


class PaperRotor:
    """Rotor.fmu's kernel in the ODE: one state, the distance the water has travelled past the rotor."""

    n = 1
    self_coupled = False          # d(travel)/dt is the inflow, a function of the platform's state alone

    def __init__(self, p: dict):
        self.model = RotorModel.from_parameters(p)

    def initial(self) -> list:
        return [0.0]

    def outputs(self, z, k: dict) -> dict:
        return self.model.outputs(z[0], k["shaft_axis"], k["hub_velocity"])

    def derivative(self, z, out: dict) -> list:
        return [out["inflow_speed"]]


class Turbine:
    """Turbine.fmu's kernel in the ODE: the rotor speed and the electrical energy."""

    n = 2
    self_coupled = True

    def __init__(self, p: dict):
        self.model = TurbineModel.from_parameters(p)

    def initial(self) -> list:
        return [float(self.model.initial_speed), 0.0]

    def outputs(self, z, k: dict) -> dict:
        return self.model.outputs({"omega": float(z[0]), "energy": float(z[1])}, k["shaft_axis"], k["hub_velocity"],
                                  step_outputs=False)

    def derivative(self, z, out: dict) -> list:
        rate, _, _, _, electrical = self.model.rates(float(z[0]), out["inflow_speed"])
        return [rate, electrical]


ROTOR_BLOCKS = {"Rotor": PaperRotor, "Turbine": Turbine}


class CoupledSystem:
    """The kernels joined as the SSD joins the FMUs (docs/physics.md section 8.3).

    rotor: the rotor instance's FMU, "Rotor" (the paper's) or "Turbine" (ROTOR_BLOCKS).
    lines: (Cable instance, the platform's attachment group) of every mooring line
    (umpcosim.ump.mooring_lines of the SSD; default: the single line `cable` on group 1).

    The state y is [platform (12), then per line its free-node positions (3 nf) and velocities
    (3 nf), then the rotor's states]; `parts(y)` cuts it."""

    def __init__(self, parameters: dict[str, dict], rotor: str = "Rotor", lines=(("cable", 1),)):
        if rotor not in ROTOR_BLOCKS:
            raise SimulationError(f"the reference has no rotor {rotor!r}; it knows {', '.join(ROTOR_BLOCKS)}")
        self.lines = tuple((inst, int(group)) for inst, group in lines)
        models = (("platform", "Platform"), *((inst, "Cable") for inst, _ in self.lines), ("rotor", rotor))
        self.p = {inst: dict(interface.parameters(interface.COMPONENTS[m]), **parameters.get(inst, {}))
                  for inst, m in models}
        self.cables = {inst: CableModel.from_parameters(self.p[inst]) for inst, _ in self.lines}
        for inst, group in self.lines:
            name = interface.attachment_name("top_node_mass", group)
            if name not in parameters.get("platform", {}):
                self.p["platform"][name] = self.cables[inst].top_node_mass     # as the master does
        self.platform = PlatformModel.from_parameters(self.p["platform"])
        self.rotor_block = ROTOR_BLOCKS[rotor](self.p["rotor"])
        self.rotor = self.rotor_block.model
        self.group = dict(self.lines)
        self.nf = {inst: cable.n - 1 for inst, cable in self.cables.items()}    # free nodes per line
        self.slices, at = {}, 12
        for inst, _ in self.lines:
            n3 = 3 * self.nf[inst]
            self.slices[inst] = (slice(at, at + n3), slice(at + n3, at + 2 * n3))
            at += 2 * n3
        self.n_state = at + self.rotor_block.n
        self.unrecorded = frozenset(unrecorded(self.lines))   # as the master leaves them out (ump.wiring)

    def top(self, k: dict, inst: str) -> tuple[np.ndarray, np.ndarray]:
        """The fairlead position and velocity of line inst in the platform's kinematics k."""
        group = self.group[inst]
        return k[interface.attachment_name("fairlead", group)], k[interface.attachment_name("fairlead_velocity", group)]

    def initial_state(self) -> np.ndarray:
        y = np.zeros(self.n_state)
        y[:12] = self.platform.initial
        k = self.platform.kinematics(y[:12])
        for inst, cable in self.cables.items():
            top, _ = self.top(k, inst)
            if self.p[inst].get("static_start"):         # as Cable.fmu does (statics.static_shape)
                from .packed.physics.statics import static_shape
                r0 = static_shape(cable, top)[0]
            else:
                r0 = cable.straight_line(top)
            y[self.slices[inst][0]] = r0.reshape(-1)
        y[self.n_state - self.rotor_block.n:] = self.rotor_block.initial()
        return y

    def parts(self, y):
        """(platform state, {line: (free-node positions (nf, 3), velocities (nf, 3))}, rotor states)."""
        lines = {inst: (y[pos].reshape(-1, 3), y[vel].reshape(-1, 3)) for inst, (pos, vel) in self.slices.items()}
        return y[:12], lines, y[self.n_state - self.rotor_block.n:]

    def loads(self, x, lines: dict, z):
        """The kinematics, the loads on the platform (platform.N_LOADS: each line's force at its
        group, the rotor's force and moment) and the rotor's outputs at the platform state x, the
        lines' {inst: (r, v)} and the rotor states z."""
        k = self.platform.kinematics(x)
        loads = np.zeros(N_LOADS)
        for inst, (r, v) in lines.items():
            top, top_v = self.top(k, inst)
            loads[load_slice(self.group[inst])] += self.cables[inst].fairlead_force(top, top_v, r, v)[0]
        rot = self.rotor_block.outputs(z, k)
        loads[3:6], loads[6:9] = rot["force"], rot["moment"]
        return k, loads, rot

    def rhs(self, t, y):
        x, lines, z = self.parts(y)
        k, loads, rot = self.loads(x, lines, z)
        out = np.empty(self.n_state)
        out[:12] = self.platform.derivative(x, loads)
        for inst, (r, v) in lines.items():
            top, top_v = self.top(k, inst)
            pos, vel = self.slices[inst]
            out[pos] = v.reshape(-1)
            out[vel] = self.cables[inst].acceleration(top, top_v, r, v).reshape(-1)
        out[self.n_state - self.rotor_block.n:] = self.rotor_block.derivative(z, rot)
        return out

    def sparsity(self):
        """Which state each derivative can depend on."""
        nr, n = self.rotor_block.n, self.n_state
        S = lil_matrix((n, n), dtype=bool)
        S[0:12, 0:12] = True
        S[6:12, n - nr:] = True               # the rotor's ripple phase or speed
        S[n - nr:, 0:12] = True
        if self.rotor_block.self_coupled:
            S[n - nr:, n - nr:] = True
        for inst, (pos_all, vel_all) in self.slices.items():
            nf = self.nf[inst]
            pos = lambda i: pos_all.start + 3 * i     # noqa: E731  free node i position block
            vel = lambda i: vel_all.start + 3 * i     # noqa: E731
            S[6:12, pos(0):pos(0) + 3] = True     # the line's force on the platform: its top segment
            S[6:12, vel(0):vel(0) + 3] = True
            for i in range(nf):
                S[pos(i):pos(i) + 3, vel(i):vel(i) + 3] = True
                for j in (i - 1, i, i + 1):
                    if 0 <= j < nf:
                        S[vel(i):vel(i) + 3, pos(j):pos(j) + 3] = True
                        S[vel(i):vel(i) + 3, vel(j):vel(j) + 3] = True
            S[vel(0):vel(0) + 3, 0:12] = True     # node 1 feels the moving fairlead
        return S.tocsr()

    def strain(self, y) -> tuple[float, str]:
        """The largest segment strain of the lines at state y and the line's instance (Cable.fmu
        refuses a step beyond EPS_MAX)."""
        x, lines, _z = self.parts(y)
        k = self.platform.kinematics(x)
        worst = (-math.inf, self.lines[0][0])
        for inst, (r, _v) in lines.items():
            cable = self.cables[inst]
            nodes = np.vstack((self.top(k, inst)[0], r, cable.anchor))
            worst = max(worst, (float(np.sqrt((np.diff(nodes, axis=0) ** 2).sum(axis=1)).max() / cable.l0 - 1.0), inst))
        return worst

    def output_row(self, y) -> dict:
        """Every FMU output at state y, keyed instance.variable, as the co-simulation records it
        (the platform's unused attachment groups left out, as the master leaves them out: ump.wiring)."""
        x, lines, z = self.parts(y)
        k = self.platform.kinematics(x)
        parts = {inst: self.cables[inst].outputs(*self.top(k, inst), r, v, interface.N_SHAPE)
                 for inst, (r, v) in lines.items()}
        parts["rotor"] = self.rotor_block.outputs(z, k)
        parts["platform"] = self.platform.outputs(x)
        row = {}
        for inst, outputs in parts.items():
            for key, value in outputs.items():
                for name, val in zip(interface.flat_names(key, value), np.ravel(value).tolist()):
                    column = f"{inst}.{name}"
                    if column not in self.unrecorded:
                        row[column] = val
        return row


def integrate(system: CoupledSystem, grid: TimeGrid, rtol: float = 1e-8, atol: float = 1e-9,
              method: str = "Radau", results_csv: Path | None = None, chunk: float = 10.0,
              keep: list[str] | None = None, progress: bool | None = None, monitor=None) -> dict:
    """Integrate over the grid (a row at every step of it); the same result dict as the master.
    monitor: the design accumulator's factory (design.monitor; default DesignAccumulator, no window).

    SIGINT (SIGTERM, SIGHUP) stops the integration between two chunks (Interrupted); a failed integration raises
    StepFailure; both carry the rows computed so far in `.result`."""
    y = system.initial_state()
    row = system.output_row(y)
    columns = list(row)
    rec = Recorder(grid, columns, keep or summary_columns(system.lines), results_csv, monitor or DesignAccumulator)
    sparsity = system.sparsity()
    per_chunk = max(1, int(round(chunk / grid.h)))
    times = grid.t0 + np.arange(grid.n_steps + 1) * grid.h
    bar = _progress(grid.n_steps, progress)
    with interrupt.deferred():
        try:
            with rec.session(grid.t0):
                rec.open()
                rec.add(times[0], np.array([row[c] for c in columns]))
                k = 0
                while k < grid.n_steps:
                    if interrupt.requested():
                        raise interrupt.stopped(times[k])
                    k_end = min(grid.n_steps, k + per_chunk)
                    sol = solve_ivp(system.rhs, (times[k], times[k_end]), y, method=method, t_eval=times[k:k_end + 1],
                                    rtol=rtol, atol=atol, jac_sparsity=sparsity)
                    if not sol.success or not np.all(np.isfinite(sol.y)):
                        raise StepFailure(f"reference integration failed between t = {times[k]:g} and "
                                          f"{times[k_end]:g} s: {sol.message}")
                    for j in range(1, sol.y.shape[1]):
                        strain, line = system.strain(sol.y[:, j])
                        if strain > EPS_MAX:           # as Cable.fmu: the line has left the model's range
                            raise StepFailure(f"reference: {line} strain {strain:.3g} exceeds {EPS_MAX:g} at "
                                              f"t = {times[k + j]:g} s")
                        below = system.platform.below_seabed(sol.y[:12, j])
                        if below is not None:          # as Platform.fmu: no hull-seabed contact in the model
                            raise StepFailure(f"reference at t = {times[k + j]:g} s: {below}")
                        row = system.output_row(sol.y[:, j])
                        rec.add(times[k + j], np.array([row[c] for c in columns]))
                    y = sol.y[:, -1]
                    if bar is not None:
                        bar.update(k_end - k)
                    k = k_end
            return rec.result()
        finally:
            if bar is not None:
                bar.close()


# wall seconds of Radau: a start (the snap at t = 0 is the costly part) and a rate per simulated
# second, measured on the baseline (60 s in 14.9 s, 600 s in 32.5 s on a 2-core machine); the
# rows take estimate.BYTES_PER_VALUE a value, as the co-simulation's
REFERENCE_WALL = (13.0, 0.033)


def reference_estimate(system: CoupledSystem, grid: TimeGrid):
    """results.csv's size and the wall time of `umpcosim reference` on grid (estimate.Estimate)."""
    names = list(system.output_row(system.initial_state()))
    columns = 1 + len(names)
    header = sum(len(c) + 1 for c in names) + 5
    return Estimate(grid.n_rows, columns, header + grid.n_rows * columns * BYTES_PER_VALUE,
                    REFERENCE_WALL[0] + (grid.stop - grid.t0) * REFERENCE_WALL[1])
