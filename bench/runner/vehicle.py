"""The bench as a MAVLink vehicle: telemetry, SAS parameters, commands and failure injection.

Ground-station requests are decided here, against the rig: SAS engage/disengage goes to the
redundancy manager, ``MAV_CMD_INJECT_FAILURE`` becomes AHRS lane faults, parameter changes
reach every lane's control laws, in the bench or in lane processes. A value is judged by the
laws' own rules before it is echoed, so a refused one is answered with the old value (and a
STATUSTEXT saying why); an external FCC refuses them all.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

from msgspec.structs import asdict

from bench.errors import FccConfigError
from bench.fcc.laws import ControlLaws
from bench.runner.rig import BenchRig
from bench.scenario.model import LaneHosting
from links.mavlink import (
    FailureInjectionRequest,
    FailureType,
    FailureUnit,
    LaneStatus,
    ParameterSpec,
    ParameterTable,
    SasEngageRequest,
    TelemetryConfig,
    VehicleRequest,
    VehicleSnapshot,
    VehicleTelemetry,
)
from links.mavlink.vehicle_messages import ServoChannel, ServoOutputMap
from plant.ahrs import SensorFault

_FAILURE_SIGNALS = {
    FailureUnit.SENSOR_GYRO: ("p", "q", "r"),
    FailureUnit.SENSOR_ACCEL: ("ax", "ay", "az"),
}
_GARBAGE_SIGMA = 0.5
"""Noise sigma (SI) for ``FAILURE_TYPE_GARBAGE``: values that are obviously nonsense."""
_WRONG_VALUE = 0.35
"""Value (SI) forced by ``FAILURE_TYPE_WRONG``: plausible-looking but wrong (20 deg/s)."""
_SLOW_DRIFT = 0.02
"""Drift per second (SI) for ``FAILURE_TYPE_SLOW``."""
_DELAY_S = 0.2
_INTERMITTENT_PERIOD_S = 0.5
_SEVERITY_WARNING = 4
_SEVERITY_INFO = 6


class VehicleLink:
    """Vehicle telemetry of one run, driven from the run loop (``poll`` and ``due_sends``)."""

    def __init__(self, rig: BenchRig, url: str, tlog_path: Path | None) -> None:
        self._rig = rig
        inline = next(iter(rig.fcc_lanes.values()), None)
        # lanes in other processes (or an external FCC): a copy of the configured laws, kept
        # in step with the accepted changes, judges the values the lanes will be sent
        self._laws = (
            inline.lane.laws
            if inline is not None
            else ControlLaws(rig.description.fcc.laws, rig.schedule.fcc_dt_s)
        )
        self._mirrored = inline is None
        self._external = rig.description.hosting is LaneHosting.EXTERNAL
        self.parameters = ParameterTable(
            [
                ParameterSpec(name, value, 0.0, 100.0, partial(self._accepts, name))
                for name, value in self._laws.parameters().items()
            ]
        )
        aircraft = rig.description.aircraft
        collective = aircraft.actuators.get("collective")
        servo_map = ServoOutputMap(  # a helicopter's collective on servo 3, full scale its PCU's
            collective=None if collective is None else ServoChannel(3, collective.limit_rad)
        )
        config = TelemetryConfig(
            url=url, lane_names=rig.lanes, servo_map=servo_map, tlog_path=tlog_path
        )
        self.telemetry = VehicleTelemetry(config, self.parameters, self._decide)
        self.injected: list[FailureInjectionRequest] = []

    def poll(self, now_s: float) -> None:
        """Serve the ground station and apply accepted parameter changes to every lane."""
        self.telemetry.poll(now_s)
        for change in self.parameters.take_changes():
            try:
                self._rig.set_parameter(change.name, change.new)
                if self._mirrored:
                    self._laws.set_gain(change.name, change.new)
            except FccConfigError as error:
                self.parameters.set(change.name, change.old)
                self.telemetry.send_parameter(change.name)  # the ground station's value too
                self.telemetry.statustext(_SEVERITY_WARNING, f"param refused: {error}")

    def _accepts(self, name: str, value: float) -> bool:
        """Whether the lanes' laws take ``value`` for ``name`` (the value they hold already
        always: the table's own registration asks too); a STATUSTEXT says why not."""
        if value == self._laws.parameters()[name]:
            return True
        try:
            if self._external:
                self._rig.set_parameter(name, value)  # refuses, saying why
            self._laws.check_gain(name, value)
        except FccConfigError as error:
            self.telemetry.statustext(_SEVERITY_WARNING, f"param refused: {error}")
            return False
        return True

    def due_sends(self, now_s: float) -> list[Callable[[], None]]:
        """The telemetry due at ``now_s``, one call per message, each built from the rig as
        it is now; the run loop makes the calls when a cycle has time to spare."""
        names = self.telemetry.due(now_s)
        if not names:
            return []
        rig = self._rig
        health = rig.manager.lanes.health
        snapshot = VehicleSnapshot(
            t_s=rig.state.t_s,
            attitude=rig.state,
            surfaces=rig.surfaces,
            sas_engaged=rig.sas_state.value == "engaged",
            lanes=tuple(LaneStatus(lane, health[lane].value == "healthy") for lane in rig.lanes),
            airspeed_m_s=rig.description.aircraft.trim.U0_m_s + rig.state.u,
        )
        send = self.telemetry.send_named
        return [partial(send, name, snapshot) for name in names]

    def event(self, text: str, warning: bool) -> None:
        """Announce one bench event as STATUSTEXT."""
        self.telemetry.statustext(_SEVERITY_WARNING if warning else _SEVERITY_INFO, text)

    def _decide(self, request: VehicleRequest) -> bool:
        rig = self._rig
        t_s = rig.state.t_s
        if isinstance(request, SasEngageRequest):
            if request.engage:
                return rig.manager.engage(t_s, "ground station engage")
            rig.manager.disengage(t_s, "ground station disengage")
            return True
        signals = _FAILURE_SIGNALS.get(request.unit)
        if signals is None:
            return False
        lanes = rig.lanes if request.lane_index is None else (rig.lanes[request.lane_index],)
        for lane in lanes:
            model = rig.ahrs.models[lane]
            for signal in signals:
                if request.failure_type is FailureType.OK:
                    model.clear_faults(signal)
                else:
                    model.inject(_fault(request.failure_type, signal, t_s))
        self.injected.append(request)
        self.event(
            f"fault injected: {request.unit.name} {request.failure_type.name} "
            f"lanes {','.join(lanes)}",
            warning=True,
        )
        return True

    def link_summary(self) -> dict[str, int]:
        """What the link received (packets and every reason a byte or packet was refused)
        and sent, for ``summary.json``."""
        received = asdict(self.telemetry.link.counters)
        return {**received, "sent": self.telemetry.link.sent}

    def close(self) -> None:
        """Close the link and its tlog; closing twice is harmless."""
        self.telemetry.close()


def _fault(failure_type: FailureType, signal: str, t_s: float) -> SensorFault:
    """The AHRS lane fault that plays one MAVLink ``FAILURE_TYPE``."""
    kind, magnitude = {
        FailureType.OFF: ("dropout", 0.0),
        FailureType.STUCK: ("stuck", 0.0),
        FailureType.GARBAGE: ("noise", _GARBAGE_SIGMA),
        FailureType.WRONG: ("hardover", _WRONG_VALUE),
        FailureType.SLOW: ("drift", _SLOW_DRIFT),
        FailureType.DELAYED: ("delay", _DELAY_S),
        FailureType.INTERMITTENT: ("intermittent", _INTERMITTENT_PERIOD_S),
    }[failure_type]
    return SensorFault(kind, signal, magnitude, t_s)
