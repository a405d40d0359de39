"""Import a target ride from CSV (SPEC §2 "Other tracks").

Format: comma separated, one header row naming each column with its unit in brackets,
then one row per sample on a uniform time grid::

    t[s],f_y[m/s^2],omega_x[rad/s]
    0.0,0.0,0.0
    0.0125,0.01,0.0

Columns (any order): ``t`` (required; s or ms), ``f_y`` — the lateral specific force f_Vy,
also accepted as ``a_y`` since f_Vy = a_Vy without banking (required; m/s^2 or g, g = 9.81
m/s²) — and ``omega_x``, the roll rate ω_Vx (optional, default 0; rad/s or deg/s).
Blank lines and lines starting with ``#`` are ignored.  The yaw rate ω_Vz is set to 0 and
the XY path to ``None``: neither follows from f_y alone.  Time values are kept as written
(converted to s; a file need not start at t = 0).

Every problem raises ``TrackCSVError`` naming the 1-based data row (``.row``, the first data
row after the header is row 1), the file line (``.line``) and the column (``.column``);
nothing is silently fixed.  Resampling to another Ts is explicit (``resample=True``, linear
interpolation with ``numpy.interp``) and reported in ``Track.assumptions``.
"""

from __future__ import annotations

import csv
import os
import re
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from mcas.errors import FieldError, McatuneError, read_input_file
from mcas.motion import G
from mcas.tracks.track import Track


class TrackCSVError(McatuneError):
    """Bad track CSV; ``row`` is the 1-based data row (None: header/file), ``column`` the column name."""

    def __init__(self, message: str, *, row: int | None = None, column: str | None = None,
                 line: int | None = None, source: str = "<text>") -> None:
        where = []
        if row is not None:
            where.append(f"data row {row}")
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column {column!r}")
        super().__init__(f"{source}: {', '.join(where) + ': ' if where else ''}{message}")
        self.row = row
        self.column = column
        self.line = line
        self.source = source


@dataclass(frozen=True)
class CSVTrackLimits:
    """Plausibility limits of an imported track (documented defaults, overridable).

    ``time_rtol``: every time step must equal the median step within this relative tolerance
    (1e-6 — loose enough for times printed with 7+ significant digits, tight enough to catch
    any dropped sample or jitter).  ``max_abs_f_y``: 30 m/s² (≈ 3 g, SPEC §2; no car or ride
    sustains more).  ``max_abs_omega_x``: 2π rad/s (one full roll per second, 360 deg/s —
    above any car and the heartline rolls of roller coasters).
    """

    time_rtol: float = 1e-6
    max_abs_f_y: float = 30.0           # m/s²
    max_abs_omega_x: float = 2 * np.pi  # rad/s


COLUMN_SYNONYMS = MappingProxyType({"t": "t", "f_y": "f_y", "a_y": "f_y", "omega_x": "omega_x"})
"""Accepted column names -> canonical name."""

UNITS = MappingProxyType({
    "t": MappingProxyType({"s": 1.0, "ms": 1e-3}),
    "f_y": MappingProxyType({"m/s^2": 1.0, "m/s²": 1.0, "m/s2": 1.0, "g": G}),
    "omega_x": MappingProxyType({"rad/s": 1.0, "deg/s": np.pi / 180, "°/s": np.pi / 180}),
})
"""Accepted units per canonical column -> factor to SI."""

REQUIRED = ("t", "f_y")
MIN_SAMPLES = 3  # the plant's second-order derivatives (np.gradient, edge_order=2) need 3 samples

_HEADER_CELL = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*\[\s*([^\]]*?)\s*\]\s*$")


@dataclass(frozen=True)
class _Column:
    name: str        # as written in the file
    canonical: str   # t, f_y or omega_x
    unit: str
    factor: float


def _read_source(path_or_text: str | os.PathLike) -> tuple[str, str, str]:
    """(text, source label, default name).  A str with a newline (or empty) is CSV text."""
    if isinstance(path_or_text, str) and ("\n" in path_or_text or path_or_text == ""):
        return path_or_text, "<text>", "csv"
    path = Path(path_or_text)
    return read_input_file(path, encoding="utf-8-sig"), str(path), path.stem


def _parse_header(cells: list[str], line: int, source: str) -> list[_Column]:
    columns: list[_Column] = []
    for j, cell in enumerate(cells, start=1):
        match = _HEADER_CELL.match(cell)
        if match is None:
            label = cell.strip() or f"#{j}"
            try:
                float(cell)
            except ValueError:
                raise TrackCSVError(f"header cell {j} {cell.strip()!r} is not of the form name[unit], "
                                    "e.g. f_y[m/s^2]", line=line, column=label, source=source) from None
            raise TrackCSVError("missing header row: expected e.g. 't[s],f_y[m/s^2],omega_x[rad/s]', "
                                f"found numbers {','.join(cells)!r}", line=line, column=label,
                                source=source)
        name, unit = match.group(1), match.group(2)
        if name not in COLUMN_SYNONYMS:
            raise TrackCSVError(f"unknown column; known: {', '.join(COLUMN_SYNONYMS)}",
                                line=line, column=name, source=source)
        canonical = COLUMN_SYNONYMS[name]
        if unit not in UNITS[canonical]:
            raise TrackCSVError(f"unknown unit [{unit}]; accepted: "
                                f"{', '.join(f'[{u}]' for u in UNITS[canonical])}",
                                line=line, column=name, source=source)
        previous = next((c for c in columns if c.canonical == canonical), None)
        if previous is not None:
            same = "" if previous.name == name else f" (synonym of {previous.name!r})"
            raise TrackCSVError(f"duplicate column{same}", line=line, column=name, source=source)
        columns.append(_Column(name, canonical, unit, UNITS[canonical][unit]))
    for required in REQUIRED:
        if all(c.canonical != required for c in columns):
            alias = " (or 'a_y')" if required == "f_y" else ""
            raise TrackCSVError(f"missing required column {required!r}{alias}", line=line,
                                column=required, source=source)
    return columns


def _parse_rows(rows: list[tuple[int, list[str]]], columns: list[_Column], source: str) -> np.ndarray:
    """Float matrix (rows × columns) in file units; errors name data row, line and column."""
    data = np.empty((len(rows), len(columns)))
    for i, (line, cells) in enumerate(rows):
        if len(cells) != len(columns):
            column = columns[len(cells)].name if len(cells) < len(columns) else None
            raise TrackCSVError(f"{len(cells)} cells, the header has {len(columns)}",
                                row=i + 1, line=line, column=column, source=source)
        for j, cell in enumerate(cells):
            try:
                data[i, j] = float(cell)
            except ValueError:
                raise TrackCSVError(f"not a number: {cell.strip()!r}", row=i + 1, line=line,
                                    column=columns[j].name, source=source) from None
    return data


def _check_values(data: np.ndarray, lines: np.ndarray, columns: list[_Column], limits: CSVTrackLimits,
                  source: str) -> None:
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        i, j = bad[0]
        raise TrackCSVError(f"value {float(data[i, j])!r} is not finite (NaN/inf)", row=int(i) + 1,
                            line=int(lines[i]), column=columns[j].name, source=source)
    bounds = {"f_y": (limits.max_abs_f_y, "m/s^2"), "omega_x": (limits.max_abs_omega_x, "rad/s")}
    for j, col in enumerate(columns):
        if col.canonical not in bounds:
            continue
        bound, unit = bounds[col.canonical]
        over = np.flatnonzero(np.abs(data[:, j] * col.factor) > bound)
        if over.size:
            i = over[0]
            value = float(data[i, j])
            raise TrackCSVError(f"absurd value {value!r} [{col.unit}] = {value * col.factor:.6g} "
                                f"{unit}, beyond the plausibility bound |{col.canonical}| <= {bound:.6g} "
                                f"{unit} (CSVTrackLimits)", row=int(i) + 1, line=int(lines[i]),
                                column=col.name, source=source)


def _check_time(t: np.ndarray, lines: np.ndarray, column: str, rtol: float, source: str) -> float:
    """Strictly increasing, uniform time; returns the file's step."""
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0)
    if back.size:
        i = back[0] + 1
        raise TrackCSVError(f"time is not strictly increasing: {float(t[i])!r} after {float(t[i - 1])!r}",
                            row=int(i) + 1, line=int(lines[i]), column=column, source=source)
    step = float(np.median(dt))
    off = np.flatnonzero(np.abs(dt - step) > rtol * step)
    if off.size:
        i = off[0] + 1
        kind = "gap in time" if dt[i - 1] > 1.5 * step else "non-uniform time"
        raise TrackCSVError(f"{kind}: step {float(dt[i - 1])!r} s from the previous row, "
                            f"median step {step!r} s (relative tolerance {rtol:g})",
                            row=int(i) + 1, line=int(lines[i]), column=column, source=source)
    return float((t[-1] - t[0]) / (t.size - 1))


def read_track_csv(path_or_text: str | os.PathLike, *, Ts: float | None = None, resample: bool = False,
                   name: str | None = None, limits: CSVTrackLimits = CSVTrackLimits()) -> Track:
    """Read a track from a CSV file (or CSV text: a str containing a newline).

    ``Ts``: the sample time expected; a file on another grid is an error unless
    ``resample=True``, which interpolates linearly (``numpy.interp``) onto
    t0 + k·Ts, k = 0 … ⌊(t_end − t0)/Ts⌋, and records it in ``assumptions``.
    ``name`` defaults to the file stem.
    """
    text, source, default_name = _read_source(path_or_text)
    if resample and Ts is None:
        raise FieldError("Ts", "resample=True needs a target Ts")
    if Ts is not None and (not np.isfinite(Ts) or Ts <= 0):
        raise FieldError("Ts", f"must be a positive finite number, got {Ts!r}")

    numbered = [(k, cells) for k, cells in enumerate(csv.reader(text.splitlines()), start=1)
                if cells and any(c.strip() for c in cells) and not cells[0].lstrip().startswith("#")]
    if not numbered:
        raise TrackCSVError("empty file: no header row and no data", source=source)
    header_line, header_cells = numbered[0]
    columns = _parse_header(header_cells, header_line, source)
    rows = numbered[1:]
    index = {c.canonical: j for j, c in enumerate(columns)}
    t_name = columns[index["t"]].name
    data = _parse_rows(rows, columns, source)
    lines = np.array([line for line, _ in rows])
    _check_values(data, lines, columns, limits, source)
    if len(rows) < MIN_SAMPLES:
        raise TrackCSVError(f"{len(rows)} data row(s): a track needs at least {MIN_SAMPLES} samples "
                            "(the plant differentiates to second order)",
                            row=len(rows) or None, line=rows[-1][0] if rows else header_line,
                            column=t_name, source=source)
    si = data * np.array([c.factor for c in columns])
    t = si[:, index["t"]]
    file_Ts = _check_time(t, lines, t_name, limits.time_rtol, source)
    f_y = si[:, index["f_y"]]
    omega_x = si[:, index["omega_x"]] if "omega_x" in index else np.zeros_like(t)

    track_name = name if name is not None else default_name
    assumptions = [f"track {track_name}: imported from CSV {source}; omega_z = 0 and no XY path "
                   "(not known from f_y alone)"]
    if "omega_x" not in index:
        assumptions.append("no omega_x column: roll rate omega_x = 0")
    for c in columns:
        if c.name != c.canonical:
            assumptions.append(f"column {c.name!r} read as {c.canonical!r} (f_Vy = a_Vy, no banking)")
        if c.factor != 1.0:
            assumptions.append(f"column {c.name!r} converted from [{c.unit}] to SI (x {c.factor:.10g})")

    if Ts is not None and abs(Ts - file_Ts) > limits.time_rtol * file_Ts:
        if not resample:
            raise TrackCSVError(f"file sample time {file_Ts!r} s differs from the requested Ts = {Ts!r} s; "
                                "pass resample=True to interpolate explicitly", column=t_name, source=source)
        n_new = int(np.floor((t[-1] - t[0]) / Ts * (1 + 1e-12))) + 1
        if n_new < MIN_SAMPLES:
            raise TrackCSVError(f"resampling to Ts = {Ts!r} s leaves {n_new} sample(s) over "
                                f"{float(t[-1] - t[0])!r} s", column=t_name, source=source)
        t_new = t[0] + np.arange(n_new) * Ts
        f_y, omega_x = np.interp(t_new, t, f_y), np.interp(t_new, t, omega_x)
        assumptions.append(f"resampled explicitly from Ts = {file_Ts:.10g} s ({t.size} samples) to "
                           f"Ts = {Ts:.10g} s ({n_new} samples, last at {t_new[-1]:.10g} s) by linear "
                           "interpolation (numpy.interp, no anti-alias filter)")
        t = t_new
    elif resample:
        assumptions.append(f"resample=True: the file is already at Ts = {file_Ts:.10g} s, no interpolation")

    return Track(name=track_name, t=t, f_y=f_y, omega_x=omega_x, omega_z=np.zeros_like(t), path=None,
                 description=f"imported from {source}", assumptions=tuple(assumptions))
