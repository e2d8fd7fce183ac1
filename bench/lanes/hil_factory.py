"""The HIL lane set of a scenario: the endpoint configured from ``[links.mavlink]``, the
autopilot connected, started up and armed (:mod:`links.mavlink.hil_startup`) before the
scenario's time 0; what was missing otherwise, as :class:`ExternalFccError`."""

from __future__ import annotations

from typing import TYPE_CHECKING

from msgspec.structs import replace

from bench.errors import BenchError
from bench.lanes.hil_lanes import HilLaneSet
from links.errors import LinkError
from links.mavlink.hil import HilConfig, HilEndpoint
from links.mavlink.hil_arming import ArmingLink
from links.mavlink.hil_environment import GeoOrigin, isa_altitude_of_density
from links.mavlink.hil_startup import StartUpTimeouts, start_up
from plant.aircraft import Aircraft

if TYPE_CHECKING:
    from bench.lanes.factory import LaneSetContext

AUTOPILOT_WAIT_S = 30.0
"""How long an external-HIL run waits for the autopilot to connect before its start-up."""


class ExternalFccError(BenchError):
    """The external FCC did not come up: no autopilot connected, no reply, not armed."""


def hil_origin(context: LaneSetContext) -> GeoOrigin:
    """The scenario's origin at its altitude, or at the trim density's ISA altitude."""
    mavlink = context.scenario.mavlink
    return replace(
        mavlink.origin, alt_m=_altitude(mavlink.origin_alt_m, context.aircraft, mavlink.origin)
    )


def _altitude(given: float | None, aircraft: Aircraft, origin: GeoOrigin) -> float:
    if given is not None:
        return given
    rho = aircraft.trim.rho_kg_m3
    return origin.alt_m if rho is None else isa_altitude_of_density(rho)


def start_hil_lane_set(context: LaneSetContext) -> HilLaneSet:
    """Open the endpoint, wait for the autopilot, start it up and arm it; the lane set."""
    scenario = context.scenario
    mavlink = scenario.mavlink
    config = HilConfig(
        host=mavlink.hil_host,
        port=mavlink.hil_port,
        channel_map=mavlink.outputs,
        trim_airspeed_m_s=context.aircraft.trim.U0_m_s,
        origin=hil_origin(context),
        gps_rate_hz=mavlink.gps_hz,
        sensors=mavlink.sensors,
        lanes=context.fcc_config.redundancy.architecture.lanes,
    )
    endpoint = HilEndpoint(config)
    arming = None
    try:
        if not endpoint.wait_for_autopilot(AUTOPILOT_WAIT_S):
            host, port = endpoint.address
            raise ExternalFccError(
                f"{scenario.path}: links.mavlink: no connection: no autopilot connected to the "
                f"HIL endpoint tcp {host}:{port} within {AUTOPILOT_WAIT_S:g} s"
            )
        arming = ArmingLink(mavlink.command_url) if mavlink.arm else None
        _, trim, _ = context.step_source()
        timeouts = StartUpTimeouts(mavlink.reply_timeout_s, mavlink.arm_timeout_s)
        report = start_up(endpoint, arming, trim, context.fcc_dt_s, timeouts)
    except LinkError as error:
        endpoint.close()
        raise ExternalFccError(f"{scenario.path}: links.mavlink: {error}") from error
    except BaseException:
        endpoint.close()
        raise
    finally:
        if arming is not None:
            arming.close()
    return HilLaneSet(endpoint, context.step_source, context.latency, report)
