"""Frequency-domain and perception analysis of a study's best trial (thesis 5.2.2c,
5.2.3, appendix D) — what ``mcatune analyze`` prints for one MCA, for the parameters a study found.

The best trial's ride is re-simulated by :func:`studies.replay.replay` (deterministic, as for the RSI
download) and:

* for a linear MCA (``mcas.analysis.frequency.LINEAR_MCAS``): Bode data of HP, LP, HP + LP
  (eq. 5.1, Fig. 5.5), the Sinacori/Schroeder point with its region boundaries, the Zaichik levels;
  otherwise ``linear = False`` with the reason (``NotLinearMCAError``);
* for every MCA: the perceived-error indices beside the physical ones (``criteria.perception``)
  with the default ``PerceptionConfig`` (Reid-Nahon organ models and thresholds, Tab. D.1-D.3).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from service.encoding import jsonable
from studies.config import Study


def best_trial_analysis(config: Mapping[str, Any], params: Mapping[str, Any], *, trial: int | None = None,
                        perception_config: Any = None) -> dict[str, Any]:
    """JSON-ready analysis of ``params`` (a trial's searched values) of the study ``config``.

    Keys: ``mca, scale, trial, MF, level, linear, reason, frequency, perception, assumptions``;
    ``frequency`` is None (and ``reason`` says why) when the MCA is not linear time-invariant.
    """
    from criteria.perception import PerceptionConfig, perceived_errors
    from mcas.analysis.frequency import NotLinearMCAError, analyze_frequency
    from studies.replay import replay

    ride = replay(Study.stored(config), params)  # a stored record, as stored
    motion, k = ride.motion, ride.k
    report = ride.report.as_dict()
    perception = perceived_errors(motion, perception_config or PerceptionConfig())
    try:
        freq = analyze_frequency(ride.spec, ride.params, Ts=motion.Ts, k=k)
        reason = None
    except NotLinearMCAError as exc:
        freq, reason = None, str(exc)
    assumptions = list(dict.fromkeys([*(freq.assumptions if freq else ()), *perception.assumptions,
                                      *motion.assumptions, *report.get("assumptions", [])]))
    return jsonable({"mca": ride.spec.name, "scale": k, "track": ride.track.name, "trial": trial,
                      "MF": report["MF"], "level": report["level"], "linear": freq is not None,
                      "reason": reason, "frequency": freq.as_dict() if freq else None,
                      "perception": perception.as_dict(), "assumptions": assumptions})
