"""Shared helpers of the CLI commands: the input-error type and JSON output."""

from __future__ import annotations

import datetime as dt
import json
from typing import Any

import numpy as np


class InputError(ValueError):
    """A user-input problem reported as one line with exit code 2."""


class Interrupted(Exception):
    """Ctrl-C (or SIGTERM) stopped a study run; reported as one line with exit code 130."""


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if np.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (dt.datetime, dt.date)):
        return obj.isoformat()
    return obj


def dump_json(obj: Any) -> str:
    return json.dumps(_jsonable(obj), indent=2)
