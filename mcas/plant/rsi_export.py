"""EE pose and axis value history on the KUKA RSI cycle, as the CSV a trajectory PC loads (thesis 3.1).

The robot controller takes set points every 12 ms (4 ms optional).  The simulated EE pose
``[x_E, y_E, z_E, φ_E, θ_E, ψ_E]`` (absolute position in K_0, angles of the cabin, see
``mcas.plant.robocoaster``) is linearly interpolated onto that grid, starting at the first
sample of the simulation and ending at the last grid point not after its end; beside it the axis
value sets A1..A6 the controller receives (degrees, the controller's convention), the inverse
kinematics of the plant profile's robot of each resampled pose (``mcas.plant.kinematics``), so the
robot's forward kinematics of a row's axes is that row's pose.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mcas.errors import McatuneError, read_input_file
from mcas.motion import SimulatedMotion

POSE_HEADER = ("t[s]", "x_E[m]", "y_E[m]", "z_E[m]", "phi_E[rad]", "theta_E[rad]", "psi_E[rad]")
"""The time and EE pose columns (files written before the axis columns have only these)."""

AXES_HEADER = ("A1[deg]", "A2[deg]", "A3[deg]", "A4[deg]", "A5[deg]", "A6[deg]")
"""The axis value columns (degrees, the controller's convention)."""

RSI_HEADER = (*POSE_HEADER, *AXES_HEADER)
"""Column headers with units of the exported file."""


class RsiExportError(McatuneError):
    """Bad export argument or malformed RSI file; the message names the argument, row or column."""


def _check_cycle(cycle: float) -> float:
    try:
        value = float(cycle)
    except (TypeError, ValueError) as exc:
        raise RsiExportError(f"rsi export: cycle must be a number of seconds, got {cycle!r}") from exc
    if not math.isfinite(value) or value <= 0.0:
        raise RsiExportError(f"rsi export: cycle must be > 0 s (12 ms default, 4 ms option), got {cycle!r}")
    return value


def resample_pose(motion: SimulatedMotion, cycle: float = 0.012) -> tuple[np.ndarray, np.ndarray]:
    """EE pose linearly interpolated onto the RSI grid t_0 + j·cycle, j = 0 … ⌊T/cycle⌋.

    Returns (t, pose) with pose of shape (len(t), 6), columns as ``SimulatedMotion.EE_POSE_COLUMNS``.
    """
    cycle = _check_cycle(cycle)
    t = np.asarray(motion.t, dtype=float)
    duration = float(t[-1] - t[0])
    n = int(math.floor(duration / cycle * (1.0 + 1e-12))) + 1
    t_rsi = t[0] + cycle * np.arange(n)
    pose = np.asarray(motion.ee_pose, dtype=float)
    resampled = np.column_stack([np.interp(t_rsi, t, pose[:, j]) for j in range(pose.shape[1])])
    return t_rsi, resampled


def resample_axes(motion: SimulatedMotion, cycle: float = 0.012) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, pose, axes) on the RSI grid: :func:`resample_pose` and the robot's axis values of each
    resampled pose (rad, followed from the start pose eq. 3.1 like the ride's own axes)."""
    t, pose = resample_pose(motion, cycle)
    axes, _, _ = motion.plant.robot.solve(pose)
    return t, pose, axes


def write_rsi_csv(motion: SimulatedMotion, path: str | Path, cycle: float = 0.012) -> Path:
    """Write the resampled EE pose and axis values as CSV with unit headers
    ``t[s],x_E[m],…,psi_E[rad],A1[deg],…,A6[deg]``."""
    t, pose, axes = resample_axes(motion, cycle)
    path = Path(path)
    np.savetxt(path, np.column_stack((t, pose, motion.plant.robot.to_report_unit(axes))), delimiter=",",
               fmt="%.10g", header=",".join(RSI_HEADER), comments="")
    return path


def read_rsi_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a file written by ``write_rsi_csv`` back into (t, pose); checks the header and values.

    Files with the pose columns only (:data:`POSE_HEADER`, written before the axis columns) read too."""
    data = _read_table(path, (RSI_HEADER, POSE_HEADER))
    return data[:, 0], data[:, 1:len(POSE_HEADER)]


def read_rsi_axes(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read the (t, axes in degrees) of a file written by ``write_rsi_csv``."""
    data = _read_table(path, (RSI_HEADER,))
    return data[:, 0], data[:, len(POSE_HEADER):]


def _read_table(path: str | Path, headers: tuple[tuple[str, ...], ...]) -> np.ndarray:
    """The numbers of an RSI file whose header is one of ``headers``; errors name the row and column."""
    path = Path(path)
    lines = read_input_file(path).splitlines()
    if not lines:
        raise RsiExportError(f"rsi file {path}: empty, expected header {','.join(headers[0])}")
    header = tuple(h.strip() for h in lines[0].split(","))
    if header not in headers:
        raise RsiExportError(f"rsi file {path}: header {','.join(header)} != {','.join(headers[0])}")
    rows = []
    for i, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(header):
            raise RsiExportError(f"rsi file {path}: row {i} has {len(cells)} columns, "
                                 f"expected {len(header)}")
        row = []
        for name, cell in zip(header, cells, strict=True):
            try:
                value = float(cell)
            except ValueError as exc:
                raise RsiExportError(f"rsi file {path}: row {i}, column {name}: not a number "
                                     f"{cell!r}") from exc
            if not math.isfinite(value):
                raise RsiExportError(f"rsi file {path}: row {i}, column {name}: not finite")
            row.append(value)
        rows.append(row)
    return np.array(rows, dtype=float).reshape(-1, len(header))
