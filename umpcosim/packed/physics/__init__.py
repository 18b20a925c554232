"""The physics kernels of the moored-platform system: pure NumPy and numba, no FMI (docs/physics.md).

Each FMU's kernel is a module here (`platform`, `cable` with `cable_ros2` and `statics`, `rotor`,
`turbine`); `frames` holds the rotations, `jit` numba's set-up and `line_types` MoorPy's line
property database. They name the FMUs' variables by their declarations, `../interface.py`.
"""
