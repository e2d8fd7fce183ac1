"""Conversion of run data (numpy scalars and arrays, records, paths) to strict JSON values."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import msgspec
import numpy as np


def to_jsonable(value: Any) -> Any:
    """``value`` as plain JSON data; non-finite floats become ``None`` (strict JSON has no NaN)."""
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return [to_jsonable(item) for item in value.tolist()]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, msgspec.Struct):
        return to_jsonable(msgspec.structs.asdict(value))
    if isinstance(value, Mapping):
        return {str(key): to_jsonable(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(item) for item in value]
    raise TypeError(f"cannot record a value of type {type(value).__name__} as JSON: {value!r}")


def dumps_line(value: Any) -> str:
    """One compact line of strict JSON (no newline inside, none at the end)."""
    return json.dumps(to_jsonable(value), allow_nan=False, separators=(",", ":"))
