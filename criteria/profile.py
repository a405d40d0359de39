"""Criteria profile: the thresholds of the well-tuned index, penalties and objective measures.

Defaults are Tab. 5.9 (thesis 5.3.3); the auto-tuning presets of Tab. 5.13, C.1 and C.2
override the "selected limit values".  Profiles are data (``data/profiles.yaml``).  Every
value the thesis does not give is a field here and is named, with its value in force, in
``CriteriaProfile.assumptions`` (which ends up in every criteria report).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from importlib import resources
from typing import Any

import yaml

from criteria.finite_difference import DERIVATIVE_SCHEMES
from mcas.errors import McatuneError, names

PI_ERROR_MEASURES = ("rms", "mse")

_NONNEGATIVE = ("omega_th", "omega_dot_th", "k_S_min", "k_S_max", "k_S1_min", "k_S1_max", "k_a_min", "k_fT",
                "k_e", "h", "k_O", "k_Jsc")
_POSITIVE = ("delta_O", "delta_S", "a_max", "omega_max")
_BOOLEAN = ("pitch_in_C2", "surge_in_C3", "J_sc_continuous")
SCALE_CRITERIA = ("k_S", "k_S1")
"""What C4* and J_sc judge: the global scale k_S (Tab. 5.9) or the MCA's own factor k_S1 (eq. 5.15)."""
_TEXT = ("name", "description")
_INTERNAL = ("overridden",)


class CriteriaProfileError(McatuneError):
    """A criteria profile field is unknown or has an invalid value (the message names it)."""


@dataclass(frozen=True)
class CriteriaProfile:
    """Thresholds and method choices of the criteria (Tab. 5.8, 5.9, 5.12, 5.13).

    Thesis values: ``delta_O`` δ_O (m/s²), ``omega_th`` ω_th (rad/s), ``omega_dot_th`` ω̇_th
    (rad/s²), ``k_S_min``/``k_S_max`` range of the global scale k_S, ``k_a_min``, ``k_fT``
    (m/s²), ``k_e``, ``h`` (m) — Tab. 5.9; ``k_O`` (J_fsh shaping), ``delta_S`` δ_S (rad/s,
    J_ω and eq. 5.13) — Tab. 5.12/5.13.

    mcatune decisions (thesis silent or garbled): ``k_Jsc`` (in-range amplitude of J_sc),
    ``pitch_in_C2`` (C2*, J_ω, J_ω̇ also cover pitch), ``surge_in_C3`` (C3*, J_fsh also cover
    the surge shape error), ``a_max``/``omega_max`` (normalisers of Pouliot's eq. 5.2),
    ``derivative_scheme`` (see ``criteria.finite_difference``), ``pi_error_measure``
    (Pouliot's "average square error" as ``rms`` or ``mse``).

    ``scale_criterion`` says what C4* and J_sc judge: ``k_S`` ∈ [k_S_min, k_S_max] as Tab. 5.9
    prints (a ride whose k is free), or ``k_S1`` ∈ [k_S1_min, k_S1_max] = [0.9, 1], the internal
    range from which 5.3.3 derives [0.36, 1] = [0.4, 1] × [0.9, 1] (a ride at a fixed outer k
    must deliver that k within 10 %).
    """

    name: str = "default"
    description: str = "Tab. 5.9 criteria of the well-tuned index (thesis 5.3.3)"
    delta_O: float = 0.17
    omega_th: float = 6.0 * math.pi / 180.0
    omega_dot_th: float = 0.2
    k_S_min: float = 0.36
    k_S_max: float = 1.0
    k_S1_min: float = 0.9
    k_S1_max: float = 1.0
    scale_criterion: str = "k_S"
    k_a_min: float = 0.5
    k_fT: float = 0.1
    k_e: float = 1.0
    h: float = 0.5
    k_O: float = 1.0
    delta_S: float = 6.0 * math.pi / 180.0
    k_Jsc: float = 0.1
    J_sc_continuous: bool = True
    pitch_in_C2: bool = True
    surge_in_C3: bool = True
    a_max: float = 14.0
    omega_max: float = 1.0
    derivative_scheme: str = "central2"
    pi_error_measure: str = "rms"
    overridden: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in _POSITIVE + _NONNEGATIVE:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise CriteriaProfileError(f"criteria profile {self.name!r}: field {name} must be a number, "
                                           f"got {value!r}")
            if not math.isfinite(value):
                raise CriteriaProfileError(f"criteria profile {self.name!r}: field {name} must be finite, "
                                           f"got {value!r}")
            if name in _POSITIVE and value <= 0:
                raise CriteriaProfileError(f"criteria profile {self.name!r}: field {name} must be > 0, "
                                           f"got {value!r}")
            if value < 0:
                raise CriteriaProfileError(f"criteria profile {self.name!r}: field {name} must be >= 0, "
                                           f"got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in _BOOLEAN:
            if not isinstance(getattr(self, name), bool):
                raise CriteriaProfileError(f"criteria profile {self.name!r}: field {name} must be true or "
                                           f"false, got {getattr(self, name)!r}")
        for name in _TEXT:
            if not isinstance(getattr(self, name), str):
                raise CriteriaProfileError(f"criteria profile: field {name} must be a string")
        if self.k_O > 1:
            raise CriteriaProfileError(f"criteria profile {self.name!r}: field k_O must be in [0, 1] "
                                       f"(Tab. 5.12 remark 4), got {self.k_O!r}")
        if self.k_S_min > self.k_S_max:
            raise CriteriaProfileError(f"criteria profile {self.name!r}: field k_S_min ({self.k_S_min}) "
                                       f"must not exceed k_S_max ({self.k_S_max})")
        if self.k_S1_min > self.k_S1_max:
            raise CriteriaProfileError(f"criteria profile {self.name!r}: field k_S1_min ({self.k_S1_min}) "
                                       f"must not exceed k_S1_max ({self.k_S1_max})")
        if self.scale_criterion not in SCALE_CRITERIA:
            raise CriteriaProfileError(f"criteria profile {self.name!r}: field scale_criterion must be one "
                                       f"of {names(SCALE_CRITERIA)}, got {self.scale_criterion!r}")
        if self.derivative_scheme not in DERIVATIVE_SCHEMES:
            raise CriteriaProfileError(f"criteria profile {self.name!r}: field derivative_scheme must be one "
                                       f"of {names(DERIVATIVE_SCHEMES)}, got {self.derivative_scheme!r}")
        if self.pi_error_measure not in PI_ERROR_MEASURES:
            raise CriteriaProfileError(f"criteria profile {self.name!r}: field pi_error_measure must be one "
                                       f"of {names(PI_ERROR_MEASURES)}, got {self.pi_error_measure!r}")

    def with_overrides(self, **overrides: Any) -> CriteriaProfile:
        """A copy with some fields replaced; unknown or invalid fields raise, naming the field."""
        known = {f.name for f in fields(self)} - set(_INTERNAL)
        for key in overrides:
            if key not in known:
                raise CriteriaProfileError(f"criteria profile {self.name!r}: unknown field {key!r}; "
                                           f"known fields: {names(sorted(known))}")
        if not overrides:
            return self
        changed = tuple(dict.fromkeys((*self.overridden, *sorted(overrides))))
        return replace(self, **overrides, overridden=changed)

    def scale_bounds(self) -> tuple[str, float, float]:
        """(quantity, lower, upper) of C4* and J_sc: ("k_S", k_S_min, k_S_max) or ("k_S1", 0.9, 1)."""
        if self.scale_criterion == "k_S1":
            return "k_S1", self.k_S1_min, self.k_S1_max
        return "k_S", self.k_S_min, self.k_S_max

    @property
    def assumptions(self) -> tuple[str, ...]:
        """The non-thesis decisions in force, human-readable, with their values."""
        items = [
            f"criteria profile {self.name!r}: {self.description}",
            f"criteria: omega_dot_th = {self.omega_dot_th:g} rad/s^2 (Tab. 5.9 prints '11 (deg/s)'; "
            "the text of 5.3.3 and Tab. 5.13 use 0.2 rad/s^2)",
            f"criteria: delta_S = {self.delta_S:.4g} rad/s is the threshold of J_omega and of eq. 5.13 "
            "(Tab. 5.9 gives none: default = omega_th; AT presets 0.1 rad/s)",
            f"criteria: J_sc as reconstructed in SPEC 5 (Tab. 5.12 garbled): outside [k_S_min, k_S_max] "
            f"e^<k_min-k_S>^2 + e^<k_S-k_max>^2 - 2, inside k_Jsc*(e^((k_max-k_S)^2) - 1) with "
            f"k_Jsc = {self.k_Jsc:g} (value not given); "
            + ("made continuous at k_S_min (J_sc_continuous): below the range the in-range value at "
               "k_S_min is added, so the cost never prefers k_S just under k_S_min"
               if self.J_sc_continuous else "as printed it jumps at k_S = k_S_min (J_sc_continuous off)"),
            "criteria: C2*, J_omega and J_omega_dot cover "
            f"{'roll and pitch' if self.pitch_in_C2 else 'roll only'}"
            " (Tab. 5.8 prints roll; 5.4.3 scores pitch too)",
            f"criteria: C3* and J_fsh cover {'lateral and surge' if self.surge_in_C3 else 'lateral only'} "
            "shape errors (Tab. 6.1 C3,1 and C3,2)",
            "criteria: extra specific force read as f_T = h*max|omega_dot_Sx| <= k_fT (Tab. 5.5 C5; Tab. 5.8 "
            f"prints h*omega_dot_th <= k_fT, a constant) with h = {self.h:g} m",
            "criteria: k_a = int|a_Sy|dt / int|k*f_Vy|dt (C5*: the printed int a/int a is ~0 on a symmetric "
            "S-curve, so absolute values)",
            "criteria: k_S1 and k_a integrals by the trapezoid rule on the uniform grid; internal scale "
            "factors k_Sm by sums (eq. 5.4); a ratio whose target integral/sum is 0 is 0 (eq. 5.15)",
            "criteria: cue errors use the scaled target f_Vm = k*f_Vm (then k_Sy ~ k_S1, as the "
            "k_S1 >= 1 - delta_O/(k f_Vy) argument of 5.3.3 needs); the shape error does not depend on it",
            "criteria: surge target f_Vx = 0, so k_Sx = 0 and the surge shape error is max|f_Sx| (Tab. 6.1)",
            "criteria: comparisons are <= / >= exactly as printed, no tolerance",
            f"criteria: Pouliot normalisers a_max = {self.a_max:g} m/s^2 (|a_y| bound of Tab. B.10) and "
            f"omega_max = {self.omega_max:g} rad/s (thesis silent: mcatune choice)",
            f"criteria: Pouliot 'average square error' taken as {self.pi_error_measure} over the samples of "
            "the error vector (f over x, y; omega over roll, pitch)",
            "criteria: good criterion axes f over x, y (no heave target), omega over roll, pitch; "
            "1/N times the sum over the N+1 samples as printed in eq. 5.6",
            "criteria: omega_norm as printed in eq. 5.11-5.12: max(|omega_Vx + omega_Sx|, "
            "|omega_Vy + omega_Sy|, |omega_Sz|) (= max|omega_S| for a non-rotating target); "
            "a term whose norm is 0 counts 0",
            "criteria: lambda2 terms use the time derivatives of the same scale/shape error signals "
            "(same k_Sm as lambda1)",
            f"criteria: derivatives by finite differences, scheme {self.derivative_scheme!r} "
            "(central2 = numpy.gradient, 2nd-order central, 2nd-order edges)",
            "criteria: J_P sums over the six EE pose coordinates and alpha; the |phi_S|, |theta_S| tilt "
            "bound enters C1* only",
        ]
        if self.scale_criterion == "k_S1":
            items.append("criteria: C4* and J_sc judge k_S1 = k_S/k in "
                         f"[{self.k_S1_min:g}, {self.k_S1_max:g}] "
                         "(a ride at a fixed outer scale k must deliver k within 10 %: the internal range "
                         "of 5.3.3 around eq. 5.15), not k_S in [k_S_min, k_S_max]")
        else:
            items.append(f"criteria: C4* and J_sc judge k_S = k*k_S1 in [{self.k_S_min:g}, {self.k_S_max:g}] "
                         "(Tab. 5.9)")
        if self.k_S_min == self.k_S_max and self.scale_criterion == "k_S":
            items.append(f"criteria: k_S_min = k_S_max = {self.k_S_min:g}: C4* holds only for k_S exactly "
                         "equal (Tab. 5.13 presets are cost limits; score MF with 'default' for Tab. 5.9)")
        if self.overridden:
            values = ", ".join(f"{name}={getattr(self, name)!r}" for name in self.overridden)
            items.append(f"criteria profile {self.name!r} overridden: {values}")
        return tuple(items)


@lru_cache(maxsize=1)
def _profile_table() -> Mapping[str, Mapping[str, Any]]:
    text = resources.files("criteria").joinpath("data/profiles.yaml").read_text()
    data = yaml.safe_load(text) or {}
    table = data.get("profiles")
    if not isinstance(table, Mapping):
        raise CriteriaProfileError("criteria/data/profiles.yaml: missing 'profiles' mapping")
    return table


@lru_cache(maxsize=64)
def _resolved(name: str) -> CriteriaProfile:
    table = _profile_table()
    chain: list[Mapping[str, Any]] = []
    current: str | None = name
    while current is not None:
        if current not in table:
            raise CriteriaProfileError(f"unknown criteria profile {current!r}; "
                                       f"available: {names(sorted(table))}")
        entry = dict(table[current] or {})
        chain.append(entry)
        current = entry.pop("inherits", None)
        if len(chain) > len(table):
            raise CriteriaProfileError(f"criteria profile {name!r}: circular 'inherits'")
    merged: dict[str, Any] = {}
    for entry in reversed(chain):
        merged.update({k: v for k, v in entry.items() if k != "inherits"})
    known = {f.name for f in fields(CriteriaProfile)} - set(_INTERNAL)
    unknown = sorted(set(merged) - known)
    if unknown:
        raise CriteriaProfileError(f"criteria profile {name!r}: unknown field(s) {unknown}")
    merged["name"] = name
    return CriteriaProfile(**merged)


def get_profile(name: str = "default") -> CriteriaProfile:
    """The packaged criteria profile ``name`` (see ``profile_names()``)."""
    if not isinstance(name, str):
        raise CriteriaProfileError(f"criteria profile name must be a string, got {name!r}")
    return _resolved(name)


def profile_names() -> tuple[str, ...]:
    """Names of the packaged criteria profiles."""
    return tuple(_profile_table())
