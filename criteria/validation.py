"""Input checks for the criteria: a ``SimulatedMotion`` must be finite and on one time grid.

Errors name the field and the first offending row, never fix anything silently.
"""

from __future__ import annotations

import numpy as np

from mcas.errors import McatuneError
from mcas.kernels.arrays import first_nonfinite
from mcas.motion import SimulatedMotion

SERIES_FIELDS = ("a_Sy", "f_x", "f_y", "omega_x", "omega_y", "omega_z", "omega_dot_x", "omega_dot_y",
                 "alpha", "phi", "theta")
"""The 1-D time series of ``SimulatedMotion`` the criteria read."""


class MotionInputError(McatuneError):
    """A ``SimulatedMotion`` field is malformed (the message names field and row)."""


def _check_shape(name: str, values: object, n: int) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size != n:
        raise MotionInputError(f"shape {arr.shape}, expected ({n},) like t", field=f"SimulatedMotion.{name}")
    return arr


def _check_finite(name: str, values: np.ndarray) -> None:
    row = first_nonfinite(np.ascontiguousarray(values))
    if row >= 0:
        raise MotionInputError(f"non-finite value {float(values[row])} at row {row}",
                               field=f"SimulatedMotion.{name}")


def validate_motion(motion: SimulatedMotion) -> None:
    """Raise ``MotionInputError`` naming the field/row/column of the first malformed input."""
    if not isinstance(motion, SimulatedMotion):
        raise MotionInputError(f"expected a SimulatedMotion, got {type(motion).__name__}", field="criteria")
    t = np.asarray(motion.t, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise MotionInputError(f"need a 1-D time vector of at least 3 samples, "
                               f"got shape {t.shape}", field="SimulatedMotion.t")
    _check_finite("t", t)
    steps = np.diff(t)
    if not (steps > 0).all():
        row = int(np.argmax(steps <= 0)) + 1
        raise MotionInputError(f"not strictly increasing at row {row}", field="SimulatedMotion.t")
    n = t.size
    series = [(name, getattr(motion, name)) for name in SERIES_FIELDS]
    series += [("target.f_y", motion.target.f_y), ("target.omega_x", motion.target.omega_x)]
    checked = [(name, _check_shape(name, values, n)) for name, values in series]
    for name, values in checked:
        _check_finite(name, values)
    pose = np.asarray(motion.ee_pose, dtype=float)
    columns = SimulatedMotion.EE_POSE_COLUMNS
    if pose.shape != (n, len(columns)):
        raise MotionInputError(f"shape {pose.shape}, expected ({n}, {len(columns)}) "
                               f"with columns {columns}", field="SimulatedMotion.ee_pose")
    first = first_nonfinite(np.ascontiguousarray(pose).ravel())
    if first >= 0:
        row, col = divmod(first, len(columns))
        raise MotionInputError(f"non-finite value at row {row}, "
                               f"column {columns[col]}", field="SimulatedMotion.ee_pose")
    if not np.isfinite(motion.target.k) or motion.target.k <= 0:
        raise MotionInputError(f"must be positive and finite, "
                               f"got {motion.target.k!r}", field="SimulatedMotion.target.k")
