"""``[links.mavlink]`` of a scenario: telemetry and the PX4-compatible HIL endpoint's settings
(``[links.mavlink.outputs]``, ``[links.mavlink.origin]``), checked key by key.

``[links.mavlink.outputs]`` maps output numbers as PX4 counts them (``PWM_MAIN_FUNCn``, 1..16;
HIL_ACTUATOR_CONTROLS ``controls[n - 1]``) to a surface, with an optional sign (+1 or -1) and
full-scale deflection ``scale_deg``::

    [links.mavlink.outputs]
    6 = { surface = "xi", sign = -1 }   # left aileron
    7 = { surface = "xi" }              # right aileron
    8 = { surface = "eta" }
    3 = { surface = "zeta", scale_deg = 30 }

Given, it replaces the default layout whole; every surface needs one or two outputs.
"""

from __future__ import annotations

import math

from bench.scenario.model import MavlinkSettings
from bench.scenario.toml_table import TomlTable
from links.errors import LinkConfigurationError
from links.mavlink.hil_environment import GeoOrigin
from links.mavlink.hil_messages import HilSensors
from links.mavlink.hil_outputs import (
    HIL_CONTROL_CHANNELS,
    MAX_CHANNELS_PER_SURFACE,
    SURFACE_NAMES,
    ActuatorChannel,
    ActuatorChannelMap,
)
from links.mavlink.transport import check_url

DEFAULT_SCALE_DEG = {"eta": 20.0, "xi": 20.0, "zeta": 30.0}


def mavlink_settings(table: TomlTable) -> MavlinkSettings:
    """The ``[links.mavlink]`` table; ``ScenarioError`` naming the key for anything wrong."""
    defaults = MavlinkSettings()
    outputs = _outputs(table.table("outputs")) if table.has("outputs") else defaults.outputs
    origin, origin_alt_m = _origin(table.table("origin"))
    settings = MavlinkSettings(
        enabled=table.boolean("enabled", defaults.enabled),
        telemetry_url=table.string("telemetry_url", defaults.telemetry_url),
        hil_enabled=table.boolean("hil_enabled", defaults.hil_enabled),
        hil_host=table.string("hil_host", defaults.hil_host),
        hil_port=table.integer("hil_port", defaults.hil_port, minimum=0),
        outputs=outputs,
        sensors=HilSensors(
            mag=table.boolean("hil_mag", defaults.sensors.mag),
            baro=table.boolean("hil_baro", defaults.sensors.baro),
            airspeed=table.boolean("hil_airspeed", defaults.sensors.airspeed),
        ),
        gps_hz=table.number("gps_hz", defaults.gps_hz, minimum=0.0),
        origin=origin,
        origin_alt_m=origin_alt_m,
        arm=table.boolean("arm", defaults.arm),
        command_url=table.string("command_url", defaults.command_url),
        reply_timeout_s=table.number("reply_timeout_s", defaults.reply_timeout_s, positive=True),
        arm_timeout_s=table.number("arm_timeout_s", defaults.arm_timeout_s, positive=True),
    )
    if settings.hil_port > 65535:
        table.fail("hil_port", f"expected a port 0..65535, got {settings.hil_port}")
    try:
        check_url(settings.command_url)
    except LinkConfigurationError as error:
        table.fail("command_url", str(error))
    table.finish()
    return settings


def _outputs(table: TomlTable) -> ActuatorChannelMap:
    channels: dict[str, list[ActuatorChannel]] = {name: [] for name in SURFACE_NAMES}
    for key in table.present_keys():
        if not (key.isdigit() and 1 <= int(key) <= HIL_CONTROL_CHANNELS):
            table.fail(key, f"expected an output number 1..{HIL_CONTROL_CHANNELS} (PWM_MAIN_FUNCn)")
        entry = table.table(key)
        surface = entry.string("surface", choices=SURFACE_NAMES)
        sign = entry.number("sign", 1.0)
        if sign not in (1.0, -1.0):
            entry.fail("sign", f"expected 1 or -1, got {sign:g}")
        scale_deg = entry.number("scale_deg", DEFAULT_SCALE_DEG[surface], positive=True)
        entry.finish()
        channels[surface].append(ActuatorChannel(int(key) - 1, math.radians(scale_deg), sign))
    for name, mapped in channels.items():
        if not 1 <= len(mapped) <= MAX_CHANNELS_PER_SURFACE:
            table.fail(
                name if not mapped else str(mapped[-1].channel + 1),
                f"surface {name} needs 1 or {MAX_CHANNELS_PER_SURFACE} outputs, got {len(mapped)}",
            )
    table.finish()
    return ActuatorChannelMap(
        xi=tuple(channels["xi"]), eta=tuple(channels["eta"]), zeta=tuple(channels["zeta"])
    )


def _origin(table: TomlTable) -> tuple[GeoOrigin, float | None]:
    defaults = GeoOrigin()
    field_ned = table.numbers("field_ned_gauss", defaults.field_ned_gauss)
    if len(field_ned) != 3:
        table.fail(
            "field_ned_gauss", f"expected [north, east, down] in gauss, got {list(field_ned)}"
        )
    lat = table.number("lat_deg", defaults.lat_deg, minimum=-89.9, maximum=89.9)
    lon = table.number("lon_deg", defaults.lon_deg, minimum=-180.0, maximum=180.0)
    alt = table.optional_number("alt_m")
    if alt is not None and not -1000.0 <= alt <= 20_000.0:
        table.fail("alt_m", f"expected -1000..20000 m (the standard atmosphere), got {alt:g}")
    table.finish()
    origin = GeoOrigin(
        lat, lon, defaults.alt_m if alt is None else alt, (field_ned[0], field_ned[1], field_ned[2])
    )
    return origin, alt
