"""Typed, strict reading of one TOML table: every error names the file and the dotted key.

A ``TomlTable`` hands out typed values and remembers which keys were read; ``finish()``
then refuses any key nobody asked for, so a typo in a scenario is an error, not a silent
default.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NoReturn

from bench.errors import ScenarioError

ErrorFactory = Callable[[Path, str, str], Exception]


def read_toml(path: Path, error: ErrorFactory = ScenarioError) -> dict[str, Any]:
    """Parse ``path`` as TOML, turning I/O and syntax errors into ``error(path, key, problem)``."""
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError as exc:
        raise error(path, "<file>", "file not found") from exc
    except OSError as exc:
        raise error(path, "<file>", f"cannot read: {exc.strerror}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise error(path, "<file>", f"not valid TOML: {exc}") from exc


class TomlTable:
    """One table of a parsed TOML document, read key by key with type checks."""

    def __init__(
        self,
        path: Path,
        data: Mapping[str, Any],
        prefix: str = "",
        error: ErrorFactory = ScenarioError,
    ) -> None:
        self.path = path
        self._data = data
        self._prefix = prefix
        self._error = error
        self._read: set[str] = set()

    def key_name(self, key: str) -> str:
        """The dotted name of ``key`` inside this table, as error messages show it."""
        return f"{self._prefix}.{key}" if self._prefix else key

    def fail(self, key: str, problem: str) -> NoReturn:
        """Raise the table's error for ``key``."""
        raise self._error(self.path, self.key_name(key), problem)

    def has(self, key: str) -> bool:
        """Whether ``key`` is present (does not mark it read)."""
        return key in self._data

    def present_keys(self) -> tuple[str, ...]:
        """The keys present (does not mark them read)."""
        return tuple(self._data)

    def _take(self, key: str) -> Any:
        self._read.add(key)
        return self._data[key]

    def number(
        self,
        key: str,
        default: float | None = None,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        positive: bool = False,
    ) -> float:
        """A finite float (ints accepted); missing uses ``default`` or is an error."""
        if key not in self._data:
            if default is None:
                self.fail(key, "missing (expected a number)")
            return default
        value = self._take(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(key, f"expected a number, got {type(value).__name__} {value!r}")
        number = float(value)
        if not math.isfinite(number):
            self.fail(key, f"expected a finite number, got {value!r}")
        if positive and number <= 0.0:
            self.fail(key, f"expected a number > 0, got {value!r}")
        if minimum is not None and number < minimum:
            self.fail(key, f"expected a number >= {minimum}, got {value!r}")
        if maximum is not None and number > maximum:
            self.fail(key, f"expected a number <= {maximum}, got {value!r}")
        return number

    def optional_number(self, key: str, *, positive: bool = False) -> float | None:
        """A finite float, or ``None`` when absent."""
        if key not in self._data:
            return None
        return self.number(key, positive=positive)

    def integer(self, key: str, default: int | None = None, *, minimum: int | None = None) -> int:
        """An integer; missing uses ``default`` or is an error."""
        if key not in self._data:
            if default is None:
                self.fail(key, "missing (expected an integer)")
            return default
        value = self._take(key)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected an integer, got {type(value).__name__} {value!r}")
        if minimum is not None and value < minimum:
            self.fail(key, f"expected an integer >= {minimum}, got {value!r}")
        return value

    def optional_integer(self, key: str, *, minimum: int | None = None) -> int | None:
        """An integer, or ``None`` when absent."""
        if key not in self._data:
            return None
        return self.integer(key, minimum=minimum)

    def boolean(self, key: str, default: bool) -> bool:
        """A boolean; missing uses ``default``."""
        if key not in self._data:
            return default
        value = self._take(key)
        if not isinstance(value, bool):
            self.fail(key, f"expected true or false, got {value!r}")
        return value

    def string(
        self, key: str, default: str | None = None, *, choices: tuple[str, ...] | None = None
    ) -> str:
        """A string, optionally one of ``choices``; missing uses ``default`` or is an error."""
        if key not in self._data:
            if default is None:
                self.fail(key, "missing (expected a string)")
            return default
        value = self._take(key)
        if not isinstance(value, str):
            self.fail(key, f"expected a string, got {type(value).__name__} {value!r}")
        if choices is not None and value not in choices:
            self.fail(key, f"expected one of {', '.join(choices)}; got {value!r}")
        return value

    def optional_string(self, key: str) -> str | None:
        """A non-empty string, or ``None`` when absent."""
        if key not in self._data:
            return None
        value = self.string(key)
        if not value:
            self.fail(key, "expected a non-empty string")
        return value

    def strings(self, key: str, default: tuple[str, ...]) -> tuple[str, ...]:
        """A list of strings; missing uses ``default``."""
        if key not in self._data:
            return default
        value = self._take(key)
        if not isinstance(value, list) or not all(isinstance(item, str) for item in value):
            self.fail(key, f"expected a list of strings, got {value!r}")
        return tuple(value)

    def numbers(self, key: str, default: tuple[float, ...]) -> tuple[float, ...]:
        """A list of finite numbers (ints accepted); missing uses ``default``."""
        if key not in self._data:
            return default
        value = self._take(key)
        if not isinstance(value, list) or not all(
            isinstance(item, int | float) and not isinstance(item, bool) and math.isfinite(item)
            for item in value
        ):
            self.fail(key, f"expected a list of finite numbers, got {value!r}")
        return tuple(float(item) for item in value)

    def table(self, key: str) -> TomlTable:
        """A sub-table (empty when absent)."""
        if key not in self._data:
            return TomlTable(self.path, {}, self.key_name(key), self._error)
        value = self._take(key)
        if not isinstance(value, dict):
            self.fail(key, f"expected a table, got {type(value).__name__}")
        return TomlTable(self.path, value, self.key_name(key), self._error)

    def tables(self, key: str) -> list[TomlTable]:
        """An array of tables (``[[key]]``), empty when absent."""
        if key not in self._data:
            return []
        value = self._take(key)
        if not isinstance(value, list) or not all(isinstance(item, dict) for item in value):
            self.fail(key, "expected an array of tables ([[...]])")
        return [
            TomlTable(self.path, item, f"{self.key_name(key)}[{index}]", self._error)
            for index, item in enumerate(value)
        ]

    def raw(self) -> dict[str, Any]:
        """The whole table as parsed, marking every key read (for pass-through sections)."""
        self._read.update(self._data)
        return dict(self._data)

    def finish(self) -> None:
        """Refuse any key that was never read: it is unknown (likely a typo)."""
        unknown = sorted(set(self._data) - self._read)
        if unknown:
            known = ", ".join(sorted(self._read)) or "none"
            self.fail(unknown[0], f"unknown key (known keys read here: {known})")
