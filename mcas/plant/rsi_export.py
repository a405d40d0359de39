"""EE pose history on the KUKA RSI cycle, as the CSV a trajectory PC loads (thesis 3.1; SPEC §3).

The robot controller takes set points every 12 ms (4 ms optional).  The simulated EE pose
``[x_E, y_E, z_E, φ_E, θ_E, ψ_E]`` (absolute position in K_0, angles of the cabin, see
``mcas.plant.robocoaster``) is linearly interpolated onto that grid, starting at the first
sample of the simulation and ending at the last grid point not after its end.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mcas.errors import McatuneError, read_input_file
from mcas.motion import SimulatedMotion

RSI_HEADER = ("t[s]", "x_E[m]", "y_E[m]", "z_E[m]", "phi_E[rad]", "theta_E[rad]", "psi_E[rad]")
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


def write_rsi_csv(motion: SimulatedMotion, path: str | Path, cycle: float = 0.012) -> Path:
    """Write the resampled EE pose history as CSV with unit headers ``t[s],x_E[m],…,psi_E[rad]``."""
    t, pose = resample_pose(motion, cycle)
    path = Path(path)
    np.savetxt(path, np.column_stack((t, pose)), delimiter=",", fmt="%.10g",
               header=",".join(RSI_HEADER), comments="")
    return path


def read_rsi_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a file written by ``write_rsi_csv`` back into (t, pose); checks the header and values."""
    path = Path(path)
    lines = read_input_file(path).splitlines()
    if not lines:
        raise RsiExportError(f"rsi file {path}: empty, expected header {','.join(RSI_HEADER)}")
    header = tuple(h.strip() for h in lines[0].split(","))
    if header != RSI_HEADER:
        raise RsiExportError(f"rsi file {path}: header {','.join(header)} != {','.join(RSI_HEADER)}")
    rows = []
    for i, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(RSI_HEADER):
            raise RsiExportError(f"rsi file {path}: row {i} has {len(cells)} columns, "
                                 f"expected {len(RSI_HEADER)}")
        row = []
        for name, cell in zip(RSI_HEADER, cells, strict=True):
            try:
                value = float(cell)
            except ValueError as exc:
                raise RsiExportError(f"rsi file {path}: row {i}, column {name}: not a number "
                                     f"{cell!r}") from exc
            if not math.isfinite(value):
                raise RsiExportError(f"rsi file {path}: row {i}, column {name}: not finite")
            row.append(value)
        rows.append(row)
    data = np.array(rows, dtype=float).reshape(-1, len(RSI_HEADER))
    return data[:, 0], data[:, 1:]
