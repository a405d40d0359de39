"""One scored ride: simulate an MCA on a track through the plant and evaluate the criteria once.

:func:`score` is the one implementation; :func:`replay` re-simulates a trial of a study (its
searched values on the study's base preset, track, plant and criteria profile — deterministic, so
the ride is the one the trial was scored on).  The runner's best-ride artifact, the CLI's export,
the dashboard's downloads, the analysis and ``POST /api/simulate`` all come from here.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import criteria
from mcas.algorithms.base import MCASpec
from mcas.motion import SimulatedMotion
from mcas.pipeline import simulate_ride
from mcas.plant.profile import PlantProfile
from mcas.tracks.track import Track

if TYPE_CHECKING:
    from studies.config import Study

SERIES_CHANNELS = ("t", "f_Vy", "a_Sy", "f_x", "f_y", "omega_x", "omega_y", "omega_dot_x", "omega_dot_y",
                   "S_y", "alpha", "phi", "theta", "psi")
"""Time histories of a ride as the faces plot them (the panels of Fig. 5.15), SI units."""


@dataclass(frozen=True)
class ScoredRide:
    """A simulated ride with its criteria report and the wall time of MCA + plant + criteria."""

    spec: MCASpec
    preset: str
    params: Any
    track: Track
    k: float
    motion: SimulatedMotion
    report: criteria.CriteriaReport
    runtime_s: float

    @property
    def feasible(self) -> bool:
        """What the tuner ranks on: G1 (C1*) and, unless the plant profile waives it, drivable."""
        return bool(self.report.G[0]) and not self.motion.robot.blocks

    def report_dict(self, *assumptions: str) -> dict[str, Any]:
        """The criteria report with the robot check, the runtime and every assumption (ride first)."""
        rep = self.report.as_dict()
        rep["robot"] = self.motion.robot.as_dict()
        rep["drivable"] = self.motion.robot.feasible
        rep["feasible"] = self.feasible
        rep["runtime_s"] = self.runtime_s
        rep["assumptions"] = list(dict.fromkeys([*self.motion.assumptions, *rep.get("assumptions", []),
                                                 *assumptions]))
        return rep

    def as_dict(self) -> dict[str, Any]:
        """What ``mcatune simulate --json`` prints: names, parameters and the report."""
        return {"mca": self.spec.name, "scale": self.k, "preset": self.preset, "track": self.track.name,
                "params": dataclasses.asdict(self.params), **self.report_dict()}

    def series(self) -> dict[str, Any]:
        """The time histories of :data:`SERIES_CHANNELS`, the end-effector pose and the robot's axes
        (``axes_deg``, columns A1..A6 in degrees), as lists."""
        out = {name: getattr(self.motion, name).tolist() for name in SERIES_CHANNELS}
        out["ee_pose"] = self.motion.ee_pose.tolist()
        robot = self.motion.robot
        out["axes_deg"] = robot.robot.to_report_unit(robot.Q).tolist()
        return out


def score(spec: MCASpec, params: Any, track: Track, k: float, plant: PlantProfile,
          profile: criteria.CriteriaProfile, preset: str = "custom") -> ScoredRide:
    """Simulate (MCA + plant, ``mcas.pipeline``) and evaluate the criteria once, timed."""
    t0 = time.perf_counter()
    motion = simulate_ride(spec, params, track, k, plant)
    report = criteria.evaluate(motion, profile)
    return ScoredRide(spec=spec, preset=preset, params=params, track=track, k=k, motion=motion,
                      report=report, runtime_s=time.perf_counter() - t0)


def replay(study: Study, params: Mapping[str, Any]) -> ScoredRide:
    """The ride of a trial's ``params`` (searched values, ``k`` among them when searched) of ``study``."""
    from tuner.cost import problem_context

    problem = study.problem()
    ctx = problem_context(problem)
    mca_params, k = problem.mca_params(params, ctx.spec)
    return score(ctx.spec, mca_params, ctx.track, k, ctx.plant, ctx.profile, preset=problem.base_preset)
