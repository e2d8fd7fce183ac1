"""The CANaerospace ID map: which signal goes on which 11-bit ID, in which wire unit, per lane.

Loaded from an editable TOML file (default ``configs/can/canaerospace.toml``). Everything the
codec, the receivers, the DBC generator and the bus-load estimate need comes from here, so an
edit of that file is the only step to move a signal.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import msgspec
from msgspec.structs import replace

from links.errors import LinkConfigurationError
from plant.state import GRAVITY_M_S2

SI_TO_WIRE: Mapping[str, float] = {
    "g": 1.0 / GRAVITY_M_S2,
    "deg/s": 180.0 / math.pi,
    "deg": 180.0 / math.pi,
    "1": 1.0,
}
"""Factor from the SI value (m/s^2, rad/s, rad, dimensionless) to each wire unit."""

GROUP_FIELDS: Mapping[str, tuple[str, ...]] = {
    "ahrs": ("p", "q", "r", "ax", "ay", "az", "phi", "theta", "psi", "beta"),
    "surface_positions": ("eta_rad", "xi_rad", "zeta_rad"),
    "pilot_controls": ("pitch", "roll", "yaw", "throttle", "collective"),
    "surface_commands": ("eta_rad", "xi_rad", "zeta_rad", "collective_rad"),
}
"""The groups the codec knows and their fields, in the order values are built."""

COLLECTIVE_FIELDS: Mapping[str, str] = {
    "pilot_controls": "collective",
    "surface_commands": "collective_rad",
}
"""The optional fields of a helicopter's collective: a group need not cover them, and a run
whose aircraft has no collective drops their signals (``IdMap.with_collective``), so it
sends and expects no frame for them."""

SENDERS = ("bench", "fcc")
MAX_STANDARD_ID = 0x7FF
ID_MAP_FILE_NAME = "canaerospace.toml"


class SignalSpec(msgspec.Struct, frozen=True):
    """One CAN ID carrying one float: ``wire = si * si_to_wire`` (after ``sign``, then ``wrap``)."""

    name: str
    can_id: int
    group: str
    field: str
    unit: str
    minimum: float
    maximum: float
    lane: str | None = None
    sign: float = 1.0
    wrap: float | None = None

    @property
    def si_to_wire(self) -> float:
        """Factor from the SI field value to the wire value, sign included."""
        return self.sign * SI_TO_WIRE[self.unit]


class GroupSpec(msgspec.Struct, frozen=True):
    """A set of signals delivered together (one AHRS sample, one surface command, ...)."""

    name: str
    sender: str
    rate_hz: float
    stale_after_s: float


class LaneSpec(msgspec.Struct, frozen=True):
    """Node-IDs of one lane: the bench side (AHRS, positions, pilot) and the FCC lane."""

    name: str
    bench_node_id: int
    fcc_node_id: int

    def node_id(self, sender: str) -> int:
        """The node-ID that ``sender`` ("bench" or "fcc") puts in byte 0 on this lane's bus."""
        return self.bench_node_id if sender == "bench" else self.fcc_node_id


class BusSettings(msgspec.Struct, frozen=True):
    """Default bus of every lane: interface, bitrate and channel per lane."""

    interface: str
    bitrate: int
    channels: Mapping[str, str]


class IdMap(msgspec.Struct, frozen=True):
    """The whole ID map; ``source`` is the file it came from (for error messages)."""

    source: Path
    bus: BusSettings
    lanes: Mapping[str, LaneSpec]
    groups: Mapping[str, GroupSpec]
    signals: tuple[SignalSpec, ...]

    def lane(self, lane: str) -> LaneSpec:
        """The lane called ``lane``; a LinkConfigurationError names the known ones."""
        try:
            return self.lanes[lane]
        except KeyError:
            known = ", ".join(self.lanes)
            raise LinkConfigurationError(
                f"{self.source}: lanes: no lane {lane!r} (known: {known})"
            ) from None

    def lane_signals(self, lane: str) -> tuple[SignalSpec, ...]:
        """Signals on ``lane``'s bus: the shared ones plus those bound to this lane."""
        self.lane(lane)
        return tuple(s for s in self.signals if s.lane is None or s.lane == lane)

    def group_signals(self, lane: str, group: str) -> tuple[SignalSpec, ...]:
        """Signals of ``group`` on ``lane``'s bus, in ID-map order."""
        return tuple(s for s in self.lane_signals(lane) if s.group == group)

    def with_collective(self, enabled: bool) -> IdMap:
        """This map, or (``enabled`` False) this map without the collective's signals: what a
        run of an aircraft without a collective actuator sends and receives."""
        if enabled:
            return self
        signals = tuple(s for s in self.signals if COLLECTIVE_FIELDS.get(s.group) != s.field)
        return replace(self, signals=signals)

    def frame_rates(self, lane: str) -> dict[int, float]:
        """Frames per second of each ID on ``lane``'s bus, from the group rates."""
        return {s.can_id: self.groups[s.group].rate_hz for s in self.lane_signals(lane)}


def load_id_map(path: Path | str) -> IdMap:
    """Read and validate an ID map file; every problem names the file and the key.

    The shipped map is ``bench.paths.configs_dir() / "can" / ID_MAP_FILE_NAME``.
    """
    source = Path(path)
    try:
        with source.open("rb") as handle:
            raw = tomllib.load(handle)
    except OSError as error:
        raise LinkConfigurationError(f"{source}: cannot read ID map: {error}") from error
    except tomllib.TOMLDecodeError as error:
        raise LinkConfigurationError(f"{source}: not valid TOML: {error}") from error
    return parse_id_map(raw, source)


def parse_id_map(raw: Mapping[str, Any], source: Path) -> IdMap:
    """Build an IdMap from already parsed TOML (``source`` only labels errors)."""
    reader = _Reader(source)
    bus = _parse_bus(reader, _table(reader, raw, "bus"))
    lanes = {
        name: _parse_lane(reader, name, _table(reader, table, f"lanes.{name}", value=True))
        for name, table in _table(reader, raw, "lanes").items()
    }
    if not lanes:
        raise reader.error("lanes", "at least one lane is needed")
    missing = sorted(set(lanes) - set(bus.channels))
    if missing:
        raise reader.error("bus.channels", f"no channel for lane(s) {', '.join(missing)}")
    groups = {
        name: _parse_group(reader, name, _table(reader, table, f"groups.{name}", value=True))
        for name, table in _table(reader, raw, "groups").items()
    }
    unknown_groups = sorted(set(groups) - set(GROUP_FIELDS))
    if unknown_groups:
        known = ", ".join(GROUP_FIELDS)
        raise reader.error(f"groups.{unknown_groups[0]}", f"unknown group (known: {known})")
    entries = raw.get("signals")
    if not isinstance(entries, list) or not entries:
        raise reader.error("signals", "expected a non-empty array of [[signals]] tables")
    signals = tuple(
        _parse_signal(reader, index, entry, lanes, groups) for index, entry in enumerate(entries)
    )
    id_map = IdMap(source=source, bus=bus, lanes=lanes, groups=groups, signals=signals)
    _check_lanes(reader, id_map)
    return id_map


class _Reader:
    """Typed access to TOML values with errors that name the file and the key."""

    def __init__(self, source: Path) -> None:
        self.source = source

    def error(self, key: str, problem: str) -> LinkConfigurationError:
        return LinkConfigurationError(f"{self.source}: {key}: {problem}")

    def number(self, table: Mapping[str, Any], key: str, where: str) -> float:
        value = table.get(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"{where}.{key}", f"expected a number, got {value!r}")
        if not math.isfinite(value):
            raise self.error(f"{where}.{key}", "must be finite")
        return float(value)

    def integer(self, table: Mapping[str, Any], key: str, where: str, low: int, high: int) -> int:
        value = table.get(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(f"{where}.{key}", f"expected an integer, got {value!r}")
        if not low <= value <= high:
            raise self.error(f"{where}.{key}", f"{value} is outside {low}..{high}")
        return value

    def text(self, table: Mapping[str, Any], key: str, where: str) -> str:
        value = table.get(key)
        if not isinstance(value, str) or not value:
            raise self.error(f"{where}.{key}", f"expected a non-empty string, got {value!r}")
        return value


def _table(
    reader: _Reader, parent: Mapping[str, Any], key: str, *, value: bool = False
) -> Mapping[str, Any]:
    table = parent if value else parent.get(key)
    if not isinstance(table, Mapping):
        raise reader.error(key, "expected a table")
    return table


def _parse_bus(reader: _Reader, table: Mapping[str, Any]) -> BusSettings:
    channels = table.get("channels")
    if not isinstance(channels, Mapping) or not all(
        isinstance(v, str) and v for v in channels.values()
    ):
        raise reader.error("bus.channels", "expected a table of lane = channel strings")
    return BusSettings(
        interface=reader.text(table, "interface", "bus"),
        bitrate=reader.integer(table, "bitrate", "bus", 1, 100_000_000),
        channels=dict(channels),
    )


def _parse_lane(reader: _Reader, name: str, table: Mapping[str, Any]) -> LaneSpec:
    where = f"lanes.{name}"
    bench = reader.integer(table, "bench_node_id", where, 0, 255)
    fcc = reader.integer(table, "fcc_node_id", where, 0, 255)
    if bench == fcc:
        raise reader.error(where, "bench_node_id and fcc_node_id must differ on one bus")
    return LaneSpec(name=name, bench_node_id=bench, fcc_node_id=fcc)


def _parse_group(reader: _Reader, name: str, table: Mapping[str, Any]) -> GroupSpec:
    where = f"groups.{name}"
    sender = reader.text(table, "sender", where)
    if sender not in SENDERS:
        raise reader.error(f"{where}.sender", f"{sender!r} is not one of {', '.join(SENDERS)}")
    rate = reader.number(table, "rate_hz", where)
    stale = reader.number(table, "stale_after_s", where)
    if rate <= 0.0 or stale <= 0.0:
        raise reader.error(where, "rate_hz and stale_after_s must be positive")
    return GroupSpec(name=name, sender=sender, rate_hz=rate, stale_after_s=stale)


def _parse_signal(
    reader: _Reader,
    index: int,
    entry: object,
    lanes: Mapping[str, LaneSpec],
    groups: Mapping[str, GroupSpec],
) -> SignalSpec:
    where = f"signals[{index}]"
    if not isinstance(entry, Mapping):
        raise reader.error(where, "expected a table")
    group = reader.text(entry, "group", where)
    if group not in groups:
        raise reader.error(f"{where}.group", f"{group!r} has no [groups.{group}] table")
    field = reader.text(entry, "field", where)
    if field not in GROUP_FIELDS[group]:
        known = ", ".join(GROUP_FIELDS[group])
        raise reader.error(f"{where}.field", f"{field!r} is not a {group} field ({known})")
    unit = reader.text(entry, "unit", where)
    if unit not in SI_TO_WIRE:
        raise reader.error(f"{where}.unit", f"{unit!r} is not one of {', '.join(SI_TO_WIRE)}")
    lane = entry.get("lane")
    if lane is not None and lane not in lanes:
        raise reader.error(f"{where}.lane", f"{lane!r} is not a lane of [lanes]")
    minimum = reader.number(entry, "min", where)
    maximum = reader.number(entry, "max", where)
    if minimum >= maximum:
        raise reader.error(where, f"min {minimum} must be below max {maximum}")
    sign = reader.number(entry, "sign", where) if "sign" in entry else 1.0
    if sign not in (1.0, -1.0):
        raise reader.error(f"{where}.sign", "must be 1 or -1")
    wrap = reader.number(entry, "wrap", where) if "wrap" in entry else None
    if wrap is not None and wrap <= 0.0:
        raise reader.error(f"{where}.wrap", "must be positive")
    return SignalSpec(
        name=reader.text(entry, "name", where),
        can_id=reader.integer(entry, "id", where, 0, MAX_STANDARD_ID),
        group=group,
        field=field,
        unit=unit,
        minimum=minimum,
        maximum=maximum,
        lane=lane,
        sign=sign,
        wrap=wrap,
    )


def _check_lanes(reader: _Reader, id_map: IdMap) -> None:
    """Each lane's bus: unique IDs and names, and every group that has signals is complete."""
    for lane in id_map.lanes:
        signals = id_map.lane_signals(lane)
        seen: dict[int, str] = {}
        for spec in signals:
            if spec.can_id in seen:
                raise reader.error(
                    "signals",
                    f"lane {lane}: ID {spec.can_id} used by {seen[spec.can_id]} and {spec.name}",
                )
            seen[spec.can_id] = spec.name
        names = [spec.name for spec in signals]
        if len(set(names)) != len(names):
            raise reader.error("signals", f"lane {lane}: signal names must be unique")
        for group in id_map.groups:
            covered = {s.field for s in signals if s.group == group}
            optional = COLLECTIVE_FIELDS.get(group)
            missing = [f for f in GROUP_FIELDS[group] if f not in covered and f != optional]
            if covered and missing:
                raise reader.error(
                    "signals",
                    f"lane {lane}: group {group} lacks field(s) {', '.join(missing)}",
                )
