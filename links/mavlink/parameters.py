"""The MAVLink parameter table and protocol (PARAM_REQUEST_LIST / _READ, PARAM_SET, PARAM_VALUE).

Values travel as ``MAV_PARAM_TYPE_REAL32``. A PARAM_SET whose value is non-finite, outside
``[minimum, maximum]`` or refused by the entry's validator leaves the parameter unchanged and is
answered with a PARAM_VALUE carrying the old value, which is how a ground station learns of the
refusal. Accepted changes are queued for the bench in :meth:`ParameterTable.take_changes`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import msgspec

from links.errors import LinkConfigurationError
from links.mavlink.dialect import MavMessage, mavlink2

_MAX_NAME_LEN = 16


class ParameterSpec(msgspec.Struct, frozen=True):
    """One parameter: name (≤ 16 chars), initial value, inclusive bounds, optional validator."""

    name: str
    value: float
    minimum: float = -math.inf
    maximum: float = math.inf
    validator: Callable[[float], bool] | None = None

    def accepts(self, value: float) -> bool:
        """True if ``value`` may be set."""
        if not math.isfinite(value) or not self.minimum <= value <= self.maximum:
            return False
        return self.validator is None or self.validator(value)


class ParameterChange(msgspec.Struct, frozen=True):
    """A parameter a ground station changed: name, old and new value."""

    name: str
    old: float
    new: float


class ParameterTable:
    """Named float parameters in registration order (that order is the MAVLink index)."""

    def __init__(self, specs: Iterable[ParameterSpec] = ()) -> None:
        self._specs: dict[str, ParameterSpec] = {}
        self._values: dict[str, float] = {}
        self._changes: list[ParameterChange] = []
        for spec in specs:
            self.register(spec)

    def register(self, spec: ParameterSpec) -> None:
        """Add a parameter; bad names or an initial value it would refuse are config errors."""
        if not spec.name or len(spec.name) > _MAX_NAME_LEN or not spec.name.isascii():
            raise LinkConfigurationError(f"parameter name {spec.name!r}: 1-16 ASCII characters")
        if spec.name in self._specs:
            raise LinkConfigurationError(f"parameter {spec.name!r} registered twice")
        if not spec.accepts(spec.value):
            raise LinkConfigurationError(
                f"parameter {spec.name!r}: initial value {spec.value} outside its own limits"
            )
        self._specs[spec.name] = spec
        self._values[spec.name] = spec.value

    @property
    def names(self) -> list[str]:
        """Parameter names in index order."""
        return list(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def value(self, name: str) -> float:
        """Current value of ``name`` (KeyError if unknown)."""
        return self._values[name]

    def index(self, name: str) -> int:
        """MAVLink index of ``name``."""
        return self.names.index(name)

    def set(self, name: str, value: float) -> bool:
        """Set ``name`` to ``value`` if the spec accepts it; returns whether it did."""
        spec = self._specs.get(name)
        if spec is None or not spec.accepts(value):
            return False
        old = self._values[name]
        self._values[name] = value
        if old != value:
            self._changes.append(ParameterChange(name, old, value))
        return True

    def take_changes(self) -> list[ParameterChange]:
        """Changes since the last call, oldest first."""
        changes, self._changes = self._changes, []
        return changes


class ParameterCounters(msgspec.Struct):
    """Parameter protocol outcomes."""

    sets_accepted: int = 0
    sets_refused: int = 0
    unknown_names: int = 0


class ParameterService:
    """Answers the parameter messages addressed to this system with PARAM_VALUE messages."""

    def __init__(self, table: ParameterTable) -> None:
        self.table = table
        self.counters = ParameterCounters()

    def value_message(self, name: str) -> MavMessage:
        """The PARAM_VALUE of ``name`` as the table holds it now."""
        return mavlink2.MAVLink_param_value_message(
            name.encode("ascii"),
            self.table.value(name),
            mavlink2.MAV_PARAM_TYPE_REAL32,
            len(self.table),
            self.table.index(name),
        )

    def _lookup(self, param_id: str, param_index: int) -> str | None:
        names = self.table.names
        if param_index >= 0:
            return names[param_index] if param_index < len(names) else None
        return param_id if param_id in self.table else None

    def handle(self, message: MavMessage) -> list[MavMessage]:
        """Replies to a PARAM_* message (empty for other messages or unknown parameters)."""
        kind = message.get_type()
        if kind == "PARAM_REQUEST_LIST":
            return [self.value_message(name) for name in self.table.names]
        if kind == "PARAM_REQUEST_READ":
            name = self._lookup(message.param_id, message.param_index)
            if name is None:
                self.counters.unknown_names += 1
                return []
            return [self.value_message(name)]
        if kind == "PARAM_SET":
            name = self._lookup(message.param_id, -1)
            if name is None:
                self.counters.unknown_names += 1
                return []
            if self.table.set(name, float(message.param_value)):
                self.counters.sets_accepted += 1
            else:
                self.counters.sets_refused += 1
            return [self.value_message(name)]
        return []
