"""Subjective ratings and their correlation with the numerical indices (thesis ch. 6).

* Ratings (6.3): German school marks 1 = very good … 5 = failed, +0.3 for a "minus" (all apart 5)
  and −0.3 for a "plus" (all apart 1), i.e. one of 1, 1.3, 1.7, 2, 2.3, …, 4.7, 5.
* Reliability (6.3): ICC(3,k) of Shrout & Fleiss (1979) — two-way mixed model, consistency, mean
  of the k raters ("the only judges of interest"): ICC(3,k) = (BMS − EMS)/BMS, with the F-test
  F = BMS/EMS on (n − 1, (n − 1)(k − 1)) degrees of freedom for H0: ICC = 0.
* Best fits (6.4, eq. 6.1-6.5, Tab. 6.2-6.3): least-squares multiple regressions of the mean
  rating on numerical indices (MATLAB ``regress``), each reported with the RMSE of the fit,
  √(mean residual²), and the Pearson correlation between the fitted and the rated scores.  BF1a
  (good criterion λ̄1*, λ̄2*), BF1b (normalised good criterion λ̄1&, λ̄2&), BF1c (its partial
  components, without and with intercept), BF2 (performance indicator λ̄1, λ̄2), BF3 (MF, eq. 6.4),
  BF4 (penalties J̄_ω, J̄_ω̇, J̄_sc, J̄_fsh, all 15 combinations).  A bar is the index divided by
  its maximum over the rides (the thesis's λ̄ = λ/max λ^(j)); MF enters unnormalised (eq. 6.4).

Tab. 6.1 is shipped as ``data/table_6_1.json`` (``load_table_6_1``); BF3 on it reproduces Tab. 6.2:
w0 = 1.9064, w_MF = 0.0364, RMSE = 0.2150, CORR = 0.1258.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
from scipy import linalg, stats

from mcas.errors import FieldError, read_input_file

SCHOOL_MARKS: tuple[float, ...] = (1.0, 1.3, 1.7, 2.0, 2.3, 2.7, 3.0, 3.3, 3.7, 4.0, 4.3, 4.7, 5.0)
"""The admissible scores (thesis 6.3): n ± 0.3 with no 0.7 and no 5.3."""

class RatingError(FieldError):
    """A rating with a bad field; the message names it."""


class FitError(FieldError):
    """Bad input to a best fit or an ICC; the message names the index, row or column."""


def validate_score(score: Any, field_name: str = "score") -> float:
    """The score as a float if it is a school mark of ``SCHOOL_MARKS``, else ``RatingError``."""
    if isinstance(score, bool):
        raise RatingError(field_name, f"expected a school mark, got {score!r}")
    try:
        v = float(score)
    except (TypeError, ValueError):
        raise RatingError(field_name, f"expected a school mark number, got {score!r}") from None
    for mark in SCHOOL_MARKS:
        if math.isclose(v, mark, abs_tol=1e-9):
            return mark
    raise RatingError(field_name, f"{score!r} is not a school mark; allowed: "
                      f"{', '.join(f'{m:g}' for m in SCHOOL_MARKS)} (1 = very good, 5 = failed, ±0.3)")


# ---------------------------------------------------------------------------------------------
# ICC(3,k)


@dataclass(frozen=True)
class ICCResult:
    """ICC(3,k) (and ICC(3,1)) of an n targets × k raters table, with its F-test."""

    icc: float
    icc_single: float
    F: float
    df_between: int
    df_error: int
    p_value: float
    n_targets: int
    k_raters: int
    ms_between: float
    ms_error: float

    def as_dict(self) -> dict[str, Any]:
        return {"ICC_3k": self.icc, "ICC_31": self.icc_single, "F": self.F, "df1": self.df_between,
                "df2": self.df_error, "p_value": self.p_value, "n_targets": self.n_targets,
                "k_raters": self.k_raters, "BMS": self.ms_between, "EMS": self.ms_error}


def icc_3k(ratings: Any) -> ICCResult:
    """ICC(3,k), Shrout & Fleiss (1979) case 3, from a complete targets × raters table.

    Two-way ANOVA: BMS = k·Σ(x̄_i − x̄)²/(n − 1) between targets, EMS the residual mean square
    after removing target and rater effects; ICC(3,k) = (BMS − EMS)/BMS,
    ICC(3,1) = (BMS − EMS)/(BMS + (k − 1)·EMS); p = P(F_{n−1,(n−1)(k−1)} > BMS/EMS).
    """
    Y = np.asarray(ratings, dtype=float)
    if Y.ndim != 2:
        raise FitError("ratings", f"expected a 2-D table targets × raters, got shape {Y.shape}")
    n, k = Y.shape
    if n < 2 or k < 2:
        raise FitError("ratings", f"need at least 2 targets (rows) and 2 raters (columns), got {n} × {k}")
    bad = np.argwhere(~np.isfinite(Y))
    if bad.size:
        r, c = bad[0]
        raise FitError("ratings", f"row {r} (target), column {c} (rater) is missing or not finite")
    grand = Y.mean()
    ss_rows = k * np.sum((Y.mean(axis=1) - grand) ** 2)
    ss_cols = n * np.sum((Y.mean(axis=0) - grand) ** 2)
    ss_err = np.sum((Y - grand) ** 2) - ss_rows - ss_cols
    df1, df2 = n - 1, (n - 1) * (k - 1)
    bms, ems = ss_rows / df1, max(ss_err, 0.0) / df2
    if bms <= 0:
        raise FitError("ratings", "all targets have the same mean rating (BMS = 0): ICC undefined")
    F = bms / ems if ems > 0 else math.inf
    return ICCResult(icc=float((bms - ems) / bms), icc_single=float((bms - ems) / (bms + (k - 1) * ems)),
                     F=float(F), df_between=df1, df_error=df2, p_value=float(stats.f.sf(F, df1, df2)),
                     n_targets=n, k_raters=k, ms_between=float(bms), ms_error=float(ems))


# ---------------------------------------------------------------------------------------------
# least-squares best fits


@dataclass(frozen=True)
class LinearFit:
    """y ≈ w0 + Σ w_i·x_i by least squares, with RMSE and Pearson correlation (Tab. 6.2)."""

    name: str
    predictors: tuple[str, ...]
    weights: Mapping[str, float]
    w0: float | None
    rmse: float
    corr: float
    n: int
    fitted: np.ndarray = field(repr=False)

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "predictors": list(self.predictors), "weights": dict(self.weights),
                "w0": self.w0, "RMSE": self.rmse, "CORR": self.corr, "n": self.n}


def _column(name: str, values: Any, n: int) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    if x.shape != (n,):
        raise FitError(f"index {name!r}", f"expected {n} values (one per ride), got shape {x.shape}")
    bad = np.nonzero(~np.isfinite(x))[0]
    if bad.size:
        raise FitError(f"index {name!r}", f"row {int(bad[0])} is not finite")
    return x


def fit_linear(y: Any, predictors: Mapping[str, Any], *, intercept: bool = True, name: str = "") -> LinearFit:
    """Least squares (``scipy.linalg.lstsq``) of ``y`` on the named predictor columns."""
    yy = np.asarray(y, dtype=float)
    if yy.ndim != 1 or yy.size < 2:
        raise FitError("ratings", f"expected a 1-D array of at least 2 mean ratings, got shape {yy.shape}")
    bad = np.nonzero(~np.isfinite(yy))[0]
    if bad.size:
        raise FitError("ratings", f"row {int(bad[0])} is not finite")
    names = tuple(predictors)
    if not names and not intercept:
        raise FitError("predictors", "need at least one predictor or the intercept")
    cols = [_column(nm, predictors[nm], yy.size) for nm in names]
    A = np.column_stack(([np.ones(yy.size)] if intercept else []) + cols)
    if A.shape[1] > yy.size:
        raise FitError("predictors", f"{A.shape[1]} coefficients but only {yy.size} ratings")
    w, *_ = linalg.lstsq(A, yy)
    fitted = A @ w
    rmse = float(np.sqrt(np.mean((fitted - yy) ** 2)))
    corr = float(stats.pearsonr(fitted, yy)[0]) if np.ptp(fitted) > 0 else 0.0
    off = 1 if intercept else 0
    weights = {nm: float(w[off + i]) for i, nm in enumerate(names)}
    return LinearFit(name=name, predictors=names, weights=weights, w0=float(w[0]) if intercept else None,
                     rmse=rmse, corr=corr, n=int(yy.size), fitted=fitted)


def normalise_by_max(name: str, values: Any) -> np.ndarray:
    """x̄ = x / max_j x^(j) (the bar of ch. 6.4)."""
    x = np.asarray(values, dtype=float)
    m = float(np.max(x)) if x.size else 0.0
    if not (np.isfinite(m) and m > 0):
        raise FitError(f"index {name!r}", f"its maximum over the rides must be > 0 to normalise, got {m!r}")
    return x / m


@dataclass(frozen=True)
class BestFitFamily:
    """One BF case of ch. 6.4: which indices, which combinations, intercept, normalisation."""

    name: str
    description: str
    subsets: tuple[tuple[str, ...], ...]
    intercepts: tuple[bool, ...]
    normalise: bool = True

    @property
    def indices(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(i for s in self.subsets for i in s))


def _singles_and_all(a: str, b: str) -> tuple[tuple[str, ...], ...]:
    return ((a,), (b,), (a, b))


PARTIAL_COMPONENTS = ("lambda1f_sc", "lambda2f_sc", "lambda1f_sh", "lambda2f_sh", "lambda1w_sh",
                      "lambda2w_sh")
"""The partial components of the good criterion fitted in BF1c (eq. 6.2-6.3, Tab. 6.2 columns)."""

PENALTY_INDICES = ("J_omega", "J_omega_dot", "J_sc", "J_fsh")
"""The penalties of BF4 (eq. 6.5)."""

BEST_FITS: Mapping[str, BestFitFamily] = {
    "BF1a": BestFitFamily("BF1a", "good criterion (eq. 6.1)", _singles_and_all("lambda1_GC", "lambda2_GC"),
                          (True, True, True)),
    "BF1b": BestFitFamily("BF1b", "normalized good criterion", _singles_and_all("lambda1_NGC", "lambda2_NGC"),
                          (True, True, True)),
    "BF1c": BestFitFamily("BF1c", "partial components of the good criterion (eq. 6.2-6.3)",
                          (PARTIAL_COMPONENTS, PARTIAL_COMPONENTS), (False, True)),
    "BF2": BestFitFamily("BF2", "performance indicator", _singles_and_all("lambda1_PI", "lambda2_PI"),
                         (True, True, True)),
    "BF3": BestFitFamily("BF3", "well-tuned index MF (eq. 6.4)", (("MF",),), (True,), normalise=False),
    "BF4": BestFitFamily("BF4", "penalty functions (eq. 6.5), all 15 combinations",
                         tuple(c for r in range(1, 5) for c in itertools.combinations(PENALTY_INDICES, r)),
                         (True,) * 15),
}
"""The six best-fit cases of ch. 6.4.  BF4 lists the combinations in ``itertools`` order (Tab. 6.3
orders the triples differently and repeats F11 as F14)."""

BEST_FIT_ASSUMPTIONS = (
    "best fits: RMSE = sqrt(mean residual^2) and CORR = Pearson(fitted, rated) — the definitions that "
    "reproduce Tab. 6.2 (BF3)",
    "best fits: bar indices are divided by their maximum over the rides (ch. 6.4); BF4 penalties are "
    "normalised the same way (the thesis writes J-bar without defining it); MF is not normalised (eq. 6.4)",
)


def best_fits(family: str, indices: Mapping[str, Any], ratings: Any) -> tuple[LinearFit, ...]:
    """All fits of one BF case of ch. 6.4 on per-ride indices and mean ratings."""
    if family not in BEST_FITS:
        raise FitError("family", f"unknown best fit {family!r}; known: {', '.join(BEST_FITS)}")
    fam = BEST_FITS[family]
    missing = [i for i in fam.indices if i not in indices]
    if missing:
        raise FitError("indices", f"{family} needs {', '.join(missing)} (missing)")
    cols = {i: (normalise_by_max(i, indices[i]) if fam.normalise else np.asarray(indices[i], dtype=float))
            for i in fam.indices}
    return tuple(fit_linear(ratings, {i: cols[i] for i in subset}, intercept=icpt, name=f"{family}/F{j}")
                 for j, (subset, icpt) in enumerate(zip(fam.subsets, fam.intercepts, strict=True), 1))


def indices_from_report(report: Mapping[str, Any]) -> dict[str, float]:
    """The per-ride indices of ch. 6.4 from a ``CriteriaReport.as_dict()`` (``simulate --json``)."""
    try:
        out = {"MF": float(report["MF"]),
               "lambda1_PI": float(report["performance_indicator"]["lambda1"]),
               "lambda2_PI": float(report["performance_indicator"]["lambda2"]),
               "lambda1_GC": float(report["good_criterion"]["lambda1"]),
               "lambda2_GC": float(report["good_criterion"]["lambda2"]),
               "lambda1_NGC": float(report["normalized_good_criterion"]["lambda1"]),
               "lambda2_NGC": float(report["normalized_good_criterion"]["lambda2"])}
        out.update({c: float(report["good_criterion"]["partial"][c]) for c in PARTIAL_COMPONENTS})
        out.update({j: float(report["penalties"][j]) for j in PENALTY_INDICES})
    except (KeyError, TypeError) as exc:
        raise FitError("report", f"missing index {exc}") from None
    return out


# ---------------------------------------------------------------------------------------------
# Tab. 6.1 data set


@dataclass(frozen=True)
class SubjectiveTable:
    """Tab. 6.1: per-ride numerical indices and mean ratings SR, as printed."""

    rides: tuple[str, ...]
    columns: Mapping[str, np.ndarray]
    raters: int
    icc_3k: float
    icc_p: float
    source: str

    @property
    def SR(self) -> np.ndarray:
        return self.columns["SR"]

    def as_dict(self) -> dict[str, Any]:
        return {"rides": list(self.rides), "columns": {k: v.tolist() for k, v in self.columns.items()},
                "raters": self.raters, "ICC_3k": self.icc_3k, "ICC_p": self.icc_p, "source": self.source}


def load_table_6_1(path: str | None = None) -> SubjectiveTable:
    """Tab. 6.1 from ``criteria/data/table_6_1.json`` (or a file of the same layout)."""
    text = (read_input_file(path) if path is not None
            else resources.files("criteria").joinpath("data/table_6_1.json").read_text(encoding="utf-8"))
    raw = json.loads(text)
    rows = raw.get("rows")
    if not isinstance(rows, list) or not rows:
        raise FitError("table_6_1", "'rows' must be a non-empty list")
    names = [c for c in raw.get("columns", {}) if c != "ride"]
    cols: dict[str, list[float]] = {c: [] for c in names}
    rides = []
    for i, row in enumerate(rows):
        if "ride" not in row:
            raise FitError("table_6_1", f"row {i}: missing column 'ride'")
        rides.append(str(row["ride"]))
        for c in names:
            if c not in row:
                raise FitError("table_6_1", f"row {i} ({row['ride']}): missing column {c!r}")
            cols[c].append(float(row[c]))
    table = {c: np.asarray(v) for c, v in cols.items()}
    for c in ("MF", "SR"):
        if c not in table:
            raise FitError("table_6_1", f"missing column {c!r}")
    for i, s in enumerate(table["SR"]):
        if not 1.0 <= s <= 5.0:
            raise FitError("table_6_1", f"row {i} ({rides[i]}): SR {s} outside the school-mark range [1, 5]")
    return SubjectiveTable(rides=tuple(rides), columns=table, raters=int(raw.get("raters", 0)),
                           icc_3k=float(raw.get("ICC_3k", math.nan)), icc_p=float(raw.get("ICC_p", math.nan)),
                           source=str(raw.get("source", "")))


def published_fits() -> dict[str, Any]:
    """Tab. 6.2/6.3 coefficients as printed (``criteria/data/table_6_2.json``), for comparison."""
    return json.loads(resources.files("criteria").joinpath("data/table_6_2.json").read_text(encoding="utf-8"))


def mean_ratings(ratings: Sequence[Any]) -> dict[str, float]:
    """Mean score per ride (the SR of Tab. 6.1) of ratings with a ``ride`` and a ``score``."""
    by_ride: dict[str, list[float]] = {}
    for r in ratings:
        by_ride.setdefault(r.ride, []).append(r.score)
    return {ride: float(np.mean(v)) for ride, v in by_ride.items()}
