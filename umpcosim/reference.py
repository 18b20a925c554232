"""The single-process reference: the same coupled system as one ODE, no FMI, no coupling error.

    y = [platform state (12), cable free-node positions (3(n-1)), velocities (3(n-1)), rotor states]

the rotor's states being the water's travel past it (1) for the paper's rotor (Rotor.fmu), the
rotor speed and the electrical energy (2) for the physical turbine (Turbine.fmu, the SSD variant
ssp/variants/turbine/). The platform, cable and rotor kernels are exactly those packed in the FMUs; here the top
cable node is the platform's fairlead at every instant, so the only error left is the
integrator's. scipy's Radau (implicit, order 5, stiffly accurate) integrates it at tight
tolerance, with the sparsity of the Jacobian declared (platform block, its coupling to the
top cable node, block-tridiagonal cable) so that finite-difference Jacobians cost few
evaluations. The run is integrated in chunks and written as it goes.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.sparse import lil_matrix

from . import interrupt, ssp
from .design import DesignAccumulator
from .errors import SimulationError, StepFailure
from .estimate import BYTES_PER_VALUE, Estimate
from .master import _progress
from .ump import SUMMARY_COLUMNS
from .recording import Recorder, TimeGrid
from .physics import interface
from .physics.cable import EPS_MAX, CableModel
from .physics.platform import PlatformModel
from .physics.rotor import RotorModel
from .physics.turbine import TurbineModel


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
    """The three kernels joined as the SSD joins the FMUs (docs/physics.md section 8.3).

    rotor: the rotor instance's FMU, "Rotor" (the paper's) or "Turbine" (ROTOR_BLOCKS)."""

    def __init__(self, parameters: dict[str, dict], rotor: str = "Rotor"):
        if rotor not in ROTOR_BLOCKS:
            raise SimulationError(f"the reference has no rotor {rotor!r}; it knows {', '.join(ROTOR_BLOCKS)}")
        self.p = {inst: dict(interface.parameters(interface.COMPONENTS[m]), **parameters.get(inst, {}))
                  for inst, m in (("platform", "Platform"), ("cable", "Cable"), ("rotor", rotor))}
        self.cable = CableModel.from_parameters(self.p["cable"])
        if "top_node_mass" not in parameters.get("platform", {}):
            self.p["platform"]["top_node_mass"] = self.cable.top_node_mass     # as the master does
        self.platform = PlatformModel.from_parameters(self.p["platform"])
        self.rotor_block = ROTOR_BLOCKS[rotor](self.p["rotor"])
        self.rotor = self.rotor_block.model
        self.nf = self.cable.n - 1

    def initial_state(self) -> np.ndarray:
        x0 = self.platform.initial.copy()
        top = self.platform.kinematics(x0)["fairlead"]
        if self.p["cable"].get("static_start"):         # as Cable.fmu does (statics.static_shape)
            from .physics.statics import static_shape
            r0 = static_shape(self.cable, top)[0]
        else:
            r0 = self.cable.straight_line(top)
        return np.concatenate((x0, r0.reshape(-1), np.zeros(3 * self.nf), self.rotor_block.initial()))

    def split(self, y):
        """(platform state, free-node positions (n-1, 3), velocities (n-1, 3), rotor states)."""
        nf3 = 3 * self.nf
        return (y[:12], y[12:12 + nf3].reshape(self.nf, 3), y[12 + nf3:12 + 2 * nf3].reshape(self.nf, 3),
                y[12 + 2 * nf3:])

    def loads(self, x, r, v, z):
        """The kinematics, the loads on the platform [cable force, rotor force, rotor moment] and the
        rotor's outputs at the platform state x, the cable's r and v and the rotor states z."""
        k = self.platform.kinematics(x)
        force, _, _ = self.cable.fairlead_force(k["fairlead"], k["fairlead_velocity"], r, v)
        rot = self.rotor_block.outputs(z, k)
        return k, np.concatenate((force, rot["force"], rot["moment"])), rot

    def rhs(self, t, y):
        x, r, v, z = self.split(y)
        k, loads, rot = self.loads(x, r, v, z)
        acc = self.cable.acceleration(k["fairlead"], k["fairlead_velocity"], r, v)
        return np.concatenate((self.platform.derivative(x, loads), v.reshape(-1), acc.reshape(-1),
                               self.rotor_block.derivative(z, rot)))

    def sparsity(self):
        """Which state each derivative can depend on."""
        nr = self.rotor_block.n
        nf, n = self.nf, 12 + 6 * self.nf + nr
        S = lil_matrix((n, n), dtype=bool)
        pos = lambda i: 12 + 3 * i            # noqa: E731  free node i position block
        vel = lambda i: 12 + 3 * nf + 3 * i   # noqa: E731
        S[0:12, 0:12] = True
        S[6:12, pos(0):pos(0) + 3] = True     # cable force on the platform: top segment
        S[6:12, vel(0):vel(0) + 3] = True
        S[6:12, n - nr:] = True               # the rotor's ripple phase or speed
        S[n - nr:, 0:12] = True
        if self.rotor_block.self_coupled:
            S[n - nr:, n - nr:] = True
        for i in range(nf):
            S[pos(i):pos(i) + 3, vel(i):vel(i) + 3] = True
            for j in (i - 1, i, i + 1):
                if 0 <= j < nf:
                    S[vel(i):vel(i) + 3, pos(j):pos(j) + 3] = True
                    S[vel(i):vel(i) + 3, vel(j):vel(j) + 3] = True
        S[vel(0):vel(0) + 3, 0:12] = True     # node 1 feels the moving fairlead
        return S.tocsr()

    def strain(self, y) -> float:
        """The largest segment strain of the line at state y (Cable.fmu refuses a step beyond EPS_MAX)."""
        x, r, _v, _z = self.split(y)
        nodes = np.vstack((self.platform.kinematics(x)["fairlead"], r, self.cable.anchor))
        return float(np.sqrt((np.diff(nodes, axis=0) ** 2).sum(axis=1)).max() / self.cable.l0 - 1.0)

    def output_row(self, y) -> dict:
        """Every FMU output at state y, keyed instance.variable, as the co-simulation records it."""
        x, r, v, z = self.split(y)
        k = self.platform.kinematics(x)
        parts = {
            "cable": self.cable.outputs(k["fairlead"], k["fairlead_velocity"], r, v, interface.N_SHAPE),
            "rotor": self.rotor_block.outputs(z, k),
            "platform": self.platform.outputs(x),
        }
        row = {}
        for inst, outputs in parts.items():
            for key, value in outputs.items():
                for name, val in zip(interface.flat_names(key, value), np.ravel(value).tolist()):
                    row[f"{inst}.{name}"] = val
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
    rec = Recorder(grid, columns, keep or SUMMARY_COLUMNS, results_csv, monitor or DesignAccumulator)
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
                        strain = system.strain(sol.y[:, j])
                        if strain > EPS_MAX:           # as Cable.fmu: the line has left the model's range
                            raise StepFailure(f"reference: cable strain {strain:.3g} exceeds {EPS_MAX:g} at "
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
