"""The channels of ``run.mcap`` and the live Foxglove view: topics, schema names and JSON
Schemas (the messages themselves: ``bench.recording.mcap_channels``)."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any, Final

import msgspec

from bench.recording.signals import (
    STATE_COLUMNS,
    SURFACE_COMMAND_COLUMNS,
    SURFACE_POSITION_COLUMNS,
)

JSON: Final = "json"
TRUTH_COLUMNS: Final = STATE_COLUMNS
SURFACE_COLUMNS: Final = (*SURFACE_POSITION_COLUMNS, *SURFACE_COMMAND_COLUMNS)
RATE_STEMS: Final = ("q_dps", "p_dps", "r_dps")
"""The voted signals, recorded per lane and voted (``<stem>_<lane>``, ``<stem>_voted``)."""
NOSAS_SUFFIX: Final = "_nosas"


def _number() -> dict[str, Any]:
    return {"type": ["number", "null"]}


def _object(properties: Mapping[str, Any], **extra: Any) -> dict[str, Any]:
    return {"type": "object", "properties": dict(properties), **extra}


def _lane_numbers(lanes: Sequence[str]) -> dict[str, Any]:
    return _object({lane: _number() for lane in lanes})


def _time_property() -> dict[str, Any]:
    return {"t_s": {"type": "number", "description": "simulation time, s"}}


class ChannelSpec(msgspec.Struct, frozen=True):
    """One channel: topic, schema name and JSON Schema."""

    topic: str
    schema_name: str
    schema: Mapping[str, Any]

    @property
    def schema_bytes(self) -> bytes:
        """The JSON Schema as the bytes stored in the MCAP schema record."""
        return json.dumps(self.schema, separators=(",", ":"), sort_keys=True).encode()


def _foxglove_log_schema() -> dict[str, Any]:
    """``foxglove.Log`` (Foxglove's well-known log message) with the bench's event record."""
    time = _object(
        {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}}
    )
    return _object(
        {
            "timestamp": time,
            "level": {"type": "integer", "description": "1 debug, 2 info, 3 warning, 4 error"},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer", "minimum": 0},
            "event": {"type": "object", "description": "the events.jsonl record"},
        },
        title="foxglove.Log",
    )


def channel_specs(
    lanes: Sequence[str], nosas_columns: Sequence[str], *, live: bool = True
) -> list[ChannelSpec]:
    """Every channel of a run with ``lanes`` and the ``*_nosas`` row columns
    ``nosas_columns`` (``live=False``: those an export can rebuild)."""
    numbers = {name: _number() for name in TRUTH_COLUMNS}
    specs = [
        ChannelSpec(
            "/truth", "hilbench.Truth", _object({**_time_property(), **numbers}, title="truth")
        ),
    ]
    rates = {stem: _number() for stem in RATE_STEMS}
    specs.extend(
        ChannelSpec(
            f"/ahrs/{lane}",
            "hilbench.AhrsLane",
            _object({**_time_property(), **rates}, title=f"AHRS lane {lane}, as sampled"),
        )
        for lane in lanes
    )
    deviation = _object({stem: _lane_numbers(lanes) for stem in RATE_STEMS})
    specs.append(
        ChannelSpec(
            "/vote",
            "hilbench.Vote",
            _object(
                {**_time_property(), **rates, "deviation": deviation},
                title="voted rates and each lane's deviation from the vote",
            ),
        )
    )
    surfaces = {name: _number() for name in SURFACE_COLUMNS}
    specs.append(
        ChannelSpec(
            "/surfaces",
            "hilbench.Surfaces",
            _object(
                {**_time_property(), **surfaces, "sas_engaged": {"type": "boolean"}},
                title="surface positions and demands, deg",
            ),
        )
    )
    if nosas_columns:
        fields = {name[: -len(NOSAS_SUFFIX)]: _number() for name in nosas_columns}
        specs.append(
            ChannelSpec(
                "/nosas",
                "hilbench.NoSas",
                _object({**_time_property(), **fields}, title="the response without SAS"),
            )
        )
    specs.append(ChannelSpec("/events", "foxglove.Log", _foxglove_log_schema()))
    peaks = {
        name: _number()
        for name in (
            "peak_delta_surface_deg",
            "peak_delta_q_dps",
            "peak_delta_p_dps",
            "peak_delta_r_dps",
            "peak_delta_nz_g",
        )
    }
    specs.append(
        ChannelSpec(
            "/transients",
            "hilbench.Transient",
            _object(
                {
                    **_time_property(),
                    "event": {"type": "string"},
                    "lane": {"type": "string"},
                    **peaks,
                    "reference": {"type": "string"},
                    **{
                        f"vs_reference_{figure}": _number()
                        for figure in ("surface_deg", "q_dps", "p_dps", "r_dps", "nz_g")
                    },
                    "within_limits": {"type": "boolean"},
                    "complete": {"type": "boolean"},
                },
                title="the peak changes after one event",
            ),
        )
    )
    frame = _object(
        {
            "t_s": {"type": "number"},
            "id": {"type": "integer"},
            "dlc": {"type": "integer"},
            "data": {"type": "string", "description": "hex"},
            "direction": {"enum": ["rx", "tx"]},
            "signal": {"type": ["string", "null"]},
            "value": _number(),
            "unit": {"type": ["string", "null"]},
        },
        title="one CAN frame and its CANaerospace value",
    )
    specs.extend(ChannelSpec(f"/can/{lane}", "hilbench.CanFrame", frame) for lane in lanes)
    if live:
        specs.extend(_tick_channels(lanes))
    return specs


def _tick_channels(lanes: Sequence[str]) -> list[ChannelSpec]:
    """The monitor-tick channels (a live run only)."""
    percentiles = _object({"p50": _number(), "p99": _number(), "max": _number()})
    specs = [
        ChannelSpec(
            "/timing",
            "hilbench.Timing",
            _object(
                {
                    **_time_property(),
                    "lateness_us": percentiles,
                    "execution_us": percentiles,
                    "execution_cpu_us": percentiles,
                    "load": _object({"p50": _number(), "p99": _number()}),
                    "overruns": {"type": "integer"},
                    "overruns_machine": {"type": "integer"},
                    "cycles": {"type": "integer"},
                    "period_us": _number(),
                },
                title="loop timing over the recent cycles",
            ),
        ),
        ChannelSpec(
            "/lanes",
            "hilbench.Lanes",
            _object(
                {
                    **_time_property(),
                    "sas": {"type": "string"},
                    "lanes": _object({lane: {"type": "object"} for lane in lanes}),
                },
                title="lane states and the SAS engagement",
            ),
        ),
    ]
    figures = ("p50_us", "p99_us", "max_us", "applied_p50_us", "applied_p99_us")
    latency = _object(
        {
            **_time_property(),
            **{name: _number() for name in figures},
            "n": {"type": "integer"},
            "applied_n": {"type": "integer"},
        },
        title="AHRS sample to command received (p50_us ...) and applied (applied_*), recent",
    )
    specs.extend(ChannelSpec(f"/latency/can_{lane}", "hilbench.Latency", latency) for lane in lanes)
    fcc = _object(
        {
            **_time_property(),
            "command_deg": {"type": ["object", "null"]},
            "sas_deg": {"type": ["object", "null"]},
            "saturated": {"type": "array"},
            "pitch_gain_s": _number(),
            "suspects": {"type": "array"},
            "failed": {"type": "array"},
        },
        title="one FCC lane's laws and monitor",
    )
    specs.extend(ChannelSpec(f"/fcc/{lane}", "hilbench.FccLane", fcc) for lane in lanes)
    return specs
