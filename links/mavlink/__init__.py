"""MAVLink 2 links (pymavlink): vehicle telemetry for ground stations and a PX4-compatible HIL
endpoint, with optional signing, robust framing and ``.tlog`` recording."""

from __future__ import annotations

from typing import TYPE_CHECKING

from links.lazy_exports import lazy_exports

if TYPE_CHECKING:
    from links.mavlink.commands import (
        FailureInjectionRequest,
        FailureType,
        FailureUnit,
        RequestHandler,
        SasEngageRequest,
        VehicleRequest,
    )
    from links.mavlink.hil import ActuatorReply, HilConfig, HilEndpoint, LockstepTimeout
    from links.mavlink.hil_environment import GeoOrigin
    from links.mavlink.hil_outputs import ActuatorChannel, ActuatorChannelMap
    from links.mavlink.link import LinkIdentity
    from links.mavlink.parameters import ParameterChange, ParameterSpec, ParameterTable
    from links.mavlink.signing import SigningConfig, load_signing_key
    from links.mavlink.snapshot import LaneStatus, VehicleSnapshot
    from links.mavlink.telemetry import TelemetryConfig, VehicleTelemetry
    from links.mavlink.tlog import TlogWriter

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "links.mavlink.commands": (
            "FailureInjectionRequest",
            "FailureType",
            "FailureUnit",
            "RequestHandler",
            "SasEngageRequest",
            "VehicleRequest",
        ),
        "links.mavlink.hil": (
            "ActuatorReply",
            "HilConfig",
            "HilEndpoint",
            "LockstepTimeout",
        ),
        "links.mavlink.hil_environment": ("GeoOrigin",),
        "links.mavlink.hil_outputs": (
            "ActuatorChannel",
            "ActuatorChannelMap",
        ),
        "links.mavlink.link": ("LinkIdentity",),
        "links.mavlink.parameters": (
            "ParameterChange",
            "ParameterSpec",
            "ParameterTable",
        ),
        "links.mavlink.signing": (
            "SigningConfig",
            "load_signing_key",
        ),
        "links.mavlink.snapshot": (
            "LaneStatus",
            "VehicleSnapshot",
        ),
        "links.mavlink.telemetry": (
            "TelemetryConfig",
            "VehicleTelemetry",
        ),
        "links.mavlink.tlog": ("TlogWriter",),
    },
)

__all__ = [
    "ActuatorChannel",
    "ActuatorChannelMap",
    "ActuatorReply",
    "FailureInjectionRequest",
    "FailureType",
    "FailureUnit",
    "GeoOrigin",
    "HilConfig",
    "HilEndpoint",
    "LaneStatus",
    "LinkIdentity",
    "LockstepTimeout",
    "ParameterChange",
    "ParameterSpec",
    "ParameterTable",
    "RequestHandler",
    "SasEngageRequest",
    "SigningConfig",
    "TelemetryConfig",
    "TlogWriter",
    "VehicleRequest",
    "VehicleSnapshot",
    "VehicleTelemetry",
    "load_signing_key",
]
