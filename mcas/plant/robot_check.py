"""The KRSS check: can the robot drive the ride? (thesis 4.7, Fig. 4.15)

The thesis runs every MCA output through the circular trajectory converter and then through KRSS,
which simulates the KUKA KR500/1 and "verifies the boundary conditions of the robot's joints".
Here the EE pose history of a simulated ride is turned into the axis histories q1..q6 by the
profile's kinematic plant (``mcas.plant.kinematics``), their rates and accelerations by
``numpy.gradient`` (2nd-order central differences, as the plant's own derivatives), and checked
against the axis ranges, speeds, accelerations (an assumption: the KUKA table has none) and the
reach.  Compiled passes over each axis do the derivatives and the per-axis extremes; the first violation
is searched only when there is one.

Reports use the controller's convention: axis values in degrees, rates in deg/s, accelerations
in deg/s² (the ``_deg``, ``_deg_s``, ``_deg_s2`` keys), reach in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from mcas.kernels import compiled
from mcas.kernels.arrays import gradient_columns, gradient_into
from mcas.plant.kinematics import OUT_OF_REACH, WRIST_SINGULAR, Kinematics

LIMITS = ("range_min", "range_max", "speed", "accel", "reach")
"""What a first violation names: below/above the axis range, past its speed or acceleration, out of reach."""

WRIST_NOTE_DEG = 5.0
"""|A5| below which the report notes the wrist singularity (deg; at A5 = 0 the A4/A6 split is held)."""

CHECK_ASSUMPTIONS = (
    "robot check: axis rates and accelerations by numpy.gradient (2nd-order central differences) of the "
    "axis histories on the simulation grid; a ride is drivable when every sample is reachable and every "
    "axis stays inside its range, speed and acceleration limits (KRSS, thesis 4.7)",
)


@compiled
def _check_axes(Qt, h, q_min, q_max, qd_max, qdd_max, status):
    """Per-axis min, max, peak |rate|, peak |accel| (m, 4) of the axis histories Qt (m, n) and the
    first violation (sample, axis, limit index into LIMITS; -1 when none).

    Axis by axis on contiguous rows; the extremes skip NaN samples (as the limit comparisons do), so
    an axis violates a limit somewhere exactly when its extreme does, and the first violation is
    searched (:func:`_first_violation`) only then.
    """
    m, n = Qt.shape
    stats = np.empty((m, 4))
    qd, qdd = np.empty(n), np.empty(n)
    bad = False
    for k in range(n):
        bad |= (status[k] & 2) != 0
    for j in range(m):
        q = Qt[j]
        gradient_into(q, h, 2, qd)
        gradient_into(qd, h, 2, qdd)
        lo, hi, rate, acc = math.inf, -math.inf, 0.0, 0.0
        for k in range(n):
            lo = q[k] if q[k] < lo else lo
            hi = q[k] if q[k] > hi else hi
            rate = abs(qd[k]) if abs(qd[k]) > rate else rate
            acc = abs(qdd[k]) if abs(qdd[k]) > acc else acc
        stats[j, 0], stats[j, 1], stats[j, 2], stats[j, 3] = lo, hi, rate, acc
        bad |= lo < q_min[j] or hi > q_max[j] or rate > qd_max[j] or acc > qdd_max[j]
    first = _first_violation(Qt, h, q_min, q_max, qd_max, qdd_max, status) if bad else (-1, -1, -1)
    return stats, first


@compiled
def _first_violation(Qt, h, q_min, q_max, qd_max, qdd_max, status):
    """(sample, axis, limit) of the first violation in time: out of reach before the axes, the axes in
    order, each below/above its range, past its speed, past its acceleration; (-1, -1, -1) if none."""
    m, n = Qt.shape
    Qd, Qdd = np.empty((m, n)), np.empty((m, n))
    for j in range(m):
        gradient_into(Qt[j], h, 2, Qd[j])
        gradient_into(Qd[j], h, 2, Qdd[j])
    for k in range(n):
        if status[k] & 2:
            return k, -1, 4
        for j in range(m):
            q, qd, qdd = Qt[j, k], Qd[j, k], Qdd[j, k]
            if q < q_min[j]:
                return k, j, 0
            if q > q_max[j]:
                return k, j, 1
            if abs(qd) > qd_max[j]:
                return k, j, 2
            if abs(qdd) > qdd_max[j]:
                return k, j, 3
    return -1, -1, -1


@dataclass(frozen=True)
class RobotCheck:
    """The axes of one ride and whether the robot can drive it.

    ``Q`` (n, axes) in the kinematics' SI unit (rad); ``status`` the inverse kinematics' bits per
    sample; ``reach`` the wrist centre's margin to the arm's stretch/fold (m); ``stats`` per axis
    (min, max, peak |rate|, peak |accel|); ``first`` (sample, axis, limit) of the first violation.
    ``required`` is the plant profile's ``require_drivable``: False only for the thesis comparison.
    """

    robot: Kinematics
    t: np.ndarray
    Q: np.ndarray
    status: np.ndarray
    reach: np.ndarray
    stats: np.ndarray
    first: tuple[int, int, int]
    required: bool = True
    assumptions: tuple[str, ...] = field(default=CHECK_ASSUMPTIONS)

    @property
    def feasible(self) -> bool:
        """True when the robot can drive the ride: reachable, every axis inside its limits."""
        return self.first[0] < 0

    @property
    def blocks(self) -> bool:
        """True when the ride is undrivable and the profile requires drivability (tuner: infeasible)."""
        return self.required and not self.feasible

    @property
    def Ts(self) -> float:
        return float(self.t[1] - self.t[0])

    @cached_property
    def Qd(self) -> np.ndarray:
        """Axis rates (n, axes), numpy.gradient of Q."""
        return gradient_columns(np.ascontiguousarray(self.Q), self.Ts)

    @cached_property
    def Qdd(self) -> np.ndarray:
        """Axis accelerations (n, axes), numpy.gradient of the rates."""
        return gradient_columns(self.Qd, self.Ts)

    def first_violation(self) -> dict[str, Any] | None:
        """{t_s, axis, limit, value, limit_value} of the first violation (report units), None if drivable."""
        k, j, limit = self.first
        if k < 0:
            return None
        name = LIMITS[limit]
        if name == "reach":
            return {"t_s": float(self.t[k]), "axis": None, "limit": name, "value": float(self.reach[k]),
                    "limit_value": 0.0, "unit": "m"}
        r = self.robot
        unit = r.axis_unit
        series = {"range_min": (self.Q, r.q_min, ""), "range_max": (self.Q, r.q_max, ""),
                  "speed": (self.Qd, r.qd_max, "/s"), "accel": (self.Qdd, r.qdd_max, "/s^2")}[name]
        values, bound, per = series
        value = values[k, j]
        return {"t_s": float(self.t[k]), "axis": r.axis_names[j], "limit": name,
                "value": float(r.to_report_unit(value)),
                "limit_value": float(r.to_report_unit(bound[j])),
                "unit": unit + per}

    def axis_summary(self) -> dict[str, dict[str, float]]:
        """Per axis: min, max, peak rate and accel, its limits and the margin to each (report units)."""
        r = self.robot
        conv = r.to_report_unit
        u = "_" + r.axis_unit
        out = {}
        for j, name in enumerate(r.axis_names):
            lo, hi, rate, acc = (float(conv(v)) for v in self.stats[j])
            limits = (r.q_min[j], r.q_max[j], r.qd_max[j], r.qdd_max[j])
            q_lo, q_hi, qd, qdd = (float(conv(v)) for v in limits)
            out[name] = {f"min{u}": lo, f"max{u}": hi, f"peak_rate{u}_s": rate, f"peak_accel{u}_s2": acc,
                         f"range{u}": [q_lo, q_hi], f"speed_limit{u}_s": qd, f"accel_limit{u}_s2": qdd,
                         f"margin_min{u}": lo - q_lo, f"margin_max{u}": q_hi - hi,
                         f"margin_rate{u}_s": qd - rate, f"margin_accel{u}_s2": qdd - acc}
        return out

    def tightest(self) -> dict[str, Any]:
        """The limit the ride comes closest to, as a fraction of its size (range half-width, speed,
        acceleration; reach in m of the arm's stretch): {what, margin, unit, fraction}."""
        r = self.robot
        best: dict[str, Any] = {}
        for j, name in enumerate(r.axis_names):
            lo, hi, rate, acc = self.stats[j]
            width = float(r.q_max[j] - r.q_min[j])
            for limit, margin, size, per in (("range_min", lo - r.q_min[j], width, ""),
                                             ("range_max", r.q_max[j] - hi, width, ""),
                                             ("speed", r.qd_max[j] - rate, r.qd_max[j], "/s"),
                                             ("accel", r.qdd_max[j] - acc, r.qdd_max[j], "/s^2")):
                frac = float(margin / size)
                if not best or frac < best["fraction"]:
                    best = {"what": f"{name} {limit}", "margin": float(r.to_report_unit(margin)),
                            "unit": r.axis_unit + per, "fraction": frac}
        return best

    def wrist(self) -> dict[str, Any]:
        """Closest approach of A5 to the wrist singularity (A5 = 0) and the note the reports print."""
        a5 = np.abs(np.asarray(self.robot.to_report_unit(self.Q[:, 4])))
        k = int(np.argmin(a5))
        singular = int(np.count_nonzero(self.status & WRIST_SINGULAR))
        near = float(a5[k]) < WRIST_NOTE_DEG
        note = (f"A5 within {a5[k]:.2f} deg of the wrist singularity at t = {self.t[k]:.2f} s"
                f"{f' ({singular} samples exactly singular)' if singular else ''}: the A4/A6 split is held "
                "continuous there" if near else "")
        return {"min_abs_A5_deg": float(a5[k]), "t_s": float(self.t[k]), "singular_samples": singular,
                "near_singularity": near, "note": note}

    def as_dict(self) -> dict[str, Any]:
        """The ``robot`` block of every simulate/tune JSON and API answer (units in the keys)."""
        r = self.robot
        unreachable = int(np.count_nonzero(self.status & OUT_OF_REACH))
        return {"name": r.name, "kind": r.kind, "feasible": self.feasible, "required": self.required,
                "axis_unit": r.axis_unit, "axes": self.axis_summary(),
                "reach_margin_m": float(self.reach.min()), "unreachable_samples": unreachable,
                "first_violation": self.first_violation(), "tightest": self.tightest(),
                "wrist": self.wrist(), "assumptions": [*r.assumptions, *self.assumptions]}

    def text(self) -> str:
        """One line for the CLI (:func:`robot_text` of :meth:`as_dict`)."""
        return robot_text(self.as_dict())


def robot_text(block: dict[str, Any]) -> str:
    """One line of a ``robot`` block: drivable or the first violation, the tightest margin, a wrist note."""
    fv = block["first_violation"]
    tight = block["tightest"]
    head = ("robot: drivable" if fv is None else
            f"robot: NOT drivable - {fv['axis'] or 'wrist centre'} {fv['limit']} at t = {fv['t_s']:.2f} s "
            f"({fv['value']:.1f} vs limit {fv['limit_value']:.1f} {fv['unit']})")
    if fv is not None and not block["required"]:
        head += " (not required by this plant profile)"
    line = (f"{head}; tightest {tight['what']} margin {tight['margin']:.1f} {tight['unit']}, "
            f"reach margin {block['reach_margin_m'] * 1000:.0f} mm")
    note = block["wrist"]["note"]
    return f"{line}; {note}" if note else line


def check_robot(robot: Kinematics, t: np.ndarray, ee_pose: np.ndarray, required: bool = True,
                trig: np.ndarray | None = None) -> RobotCheck:
    """Axis histories of the EE pose history and the KRSS check of their limits (thesis 4.7); ``trig``
    the sines and cosines of the pose angles when the plant has them (``kinematics.bryant_trig``)."""
    Q, status, reach = robot.solve(ee_pose, trig)
    h = float(t[1] - t[0])
    stats, first = _check_axes(np.ascontiguousarray(Q.T), h, *robot.limit_arrays, status)
    return RobotCheck(robot=robot, t=t, Q=Q, status=status, reach=reach, stats=stats,
                      first=(int(first[0]), int(first[1]), int(first[2])), required=required)
