"""The typed scenario: everything a run needs to know, validated once at load time."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Any

import msgspec

from bench.scenario.faults import ScheduledFault
from bench.scenario.pilot_inputs import PilotInput
from links.mavlink.hil_arming import DEFAULT_COMMAND_URL
from links.mavlink.hil_environment import GeoOrigin
from links.mavlink.hil_messages import HilSensors
from links.mavlink.hil_outputs import ActuatorChannelMap
from plant.ahrs import AhrsLaneConfig


class RunMode(StrEnum):
    """How time advances: simulated as fast as possible, or against the wall clock."""

    LOCKSTEP = "lockstep"
    REALTIME = "realtime"


class LaneHosting(StrEnum):
    """Where the FCC lanes compute: inside the bench process, one process per lane, or in an
    FCC that is not the bench's (``external``: the bench only publishes and judges)."""

    INLINE = "inline"
    PROCESS = "process"
    EXTERNAL = "external"


class Rates(msgspec.Struct, frozen=True):
    """Loop rates in Hz; each divides the plant rate (one scheduler tick is one plant step)."""

    plant_hz: float = 1000.0
    ahrs_hz: float = 200.0
    fcc_hz: float = 200.0
    telemetry_hz: float = 50.0
    record_hz: float = 100.0
    monitor_hz: float = 10.0


class CanSettings(msgspec.Struct, frozen=True):
    """One python-can bus per lane: interface, channel per lane and bitrate.

    ``channels`` overrides the ID map's channel of a lane (e.g. a multicast group per lane for
    ``udp_multicast``, ``can0`` for hardware); ``options`` are passed to every bus as keyword
    arguments (``port`` of ``udp_multicast``, a hardware driver's settings) and
    ``lane_options`` per lane on top of them (one ``port`` per lane for ``udp_multicast``, whose
    sockets otherwise hear every group joined on their port).
    """

    interface: str = "inprocess"
    channel_prefix: str = "hilbench-lane"
    channels: dict[str, str] = msgspec.field(default_factory=dict)
    options: dict[str, Any] = msgspec.field(default_factory=dict)
    lane_options: dict[str, dict[str, Any]] = msgspec.field(default_factory=dict)
    bitrate: int = 1_000_000
    log_formats: tuple[str, ...] = ("log", "asc")


class MavlinkSettings(msgspec.Struct, frozen=True):
    """Ground-station telemetry and (optionally) the PX4-compatible HIL endpoint.

    HIL: ``outputs`` maps HIL_ACTUATOR_CONTROLS channels to surfaces (default: the stock PX4
    SITL plane's outputs); ``sensors`` says which of magnetometer, barometer and airspeed
    sensor the bench simulates; ``gps_hz`` the HIL_GPS rate (0: none); ``origin`` where the
    flight starts, ``origin_alt_m`` None meaning the standard-atmosphere altitude of the
    aircraft's trim density (else the origin's default); ``arm`` whether the bench arms the
    autopilot over ``command_url`` (its API link); the start-up waits ``reply_timeout_s``
    for a first reply and ``arm_timeout_s`` after it for the armed bit.
    """

    enabled: bool = True
    telemetry_url: str = "udpout:127.0.0.1:14550"
    hil_enabled: bool = False
    hil_host: str = "127.0.0.1"
    hil_port: int = 4560
    outputs: ActuatorChannelMap = msgspec.field(default_factory=ActuatorChannelMap)
    sensors: HilSensors = msgspec.field(default_factory=HilSensors)
    gps_hz: float = 0.0
    origin: GeoOrigin = msgspec.field(default_factory=GeoOrigin)
    origin_alt_m: float | None = None
    arm: bool = True
    command_url: str = DEFAULT_COMMAND_URL
    reply_timeout_s: float = 30.0
    arm_timeout_s: float = 30.0


class ZenohSettings(msgspec.Struct, frozen=True):
    """The run's zenoh sessions: loopback endpoints, multicast scouting always off.

    ``security`` holds zenoh configuration keys (``transport/link/tls/...``,
    ``transport/auth/usrpwd/...``, ``access_control``) from ``[links.zenoh.tls]``, ``.auth``
    and ``.access_control``, given to every session of the run: the bench's, its zenoh CAN
    buses' and its lane processes' (they share the bench's identity).
    """

    enabled: bool = True
    listen: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
    connect: tuple[str, ...] = ()
    security: dict[str, Any] = msgspec.field(default_factory=dict)


class FoxgloveSettings(msgspec.Struct, frozen=True):
    """The live Foxglove WebSocket server (``[links.foxglove]``): off unless asked for."""

    enabled: bool = False
    host: str = "127.0.0.1"
    port: int = 8765


class RecordingSettings(msgspec.Struct, frozen=True):
    """What the run folder holds beyond the fixed files (``[recording]``)."""

    mcap: bool = True


class OverloadAction(StrEnum):
    """What a real-time run does when it falls behind beyond recovery."""

    STOP = "stop"
    CONTINUE = "continue"


class TimingSettings(msgspec.Struct, frozen=True):
    """Real-time headroom: the capacity check before the clock starts and the overload rule.

    ``max_load``: the run does not start when the measured p99 execution time of a cycle is
    above this fraction of the period. ``max_behind_s``: a cycle that starts this late means
    the run has fallen behind beyond recovery; ``on_overload`` says whether it then stops
    (verdict ``fail``) or carries on (and is judged as usual). ``pin_loop``: in real time the
    loop's thread has a CPU of its own (``loop_cpu``, by default the lowest it may use) and
    the run's helper processes the others (``bench.runner.cpu_split``). ``busy_wait`` (off by
    default): a loop on a CPU of its own spins between its cycles instead of sleeping, unless a
    bus interface has threads of its own that need the interpreter's lock
    (``RunDescription.opens_threads``): a CPU that sleeps between cycles comes back cold, and
    the same cycle costs more; but a spinning loop at normal priority shares its CPU with any
    busy process the scheduler puts there, where a sleeping one is woken ahead of it.
    """

    max_load: float = 0.7
    on_overload: OverloadAction = OverloadAction.STOP
    max_behind_s: float = 0.5
    pin_loop: bool = True
    loop_cpu: int | None = None
    busy_wait: bool = False


class Criteria(msgspec.Struct, frozen=True):
    """Pass criteria; ``None`` means not judged."""

    min_damping: float | None = None
    max_damping: float | None = None
    max_transient_surface_deg: float | None = None
    max_transient_q_dps: float | None = None
    max_transient_nz_g: float | None = None
    max_detection_time_s: float | None = None
    max_overruns: int | None = None
    max_overrun_fraction: float | None = None
    max_lateness_periods: float | None = None
    max_latency_p99_us: float | None = None
    max_rotor_harmonic_cmd_deg: float | None = None
    min_rotor_harmonic_cmd_deg: float | None = None
    damping_signal: str = "q"
    damping_window_s: float = 3.0
    """Length of the free response the damping is fitted over (slow modes need longer)."""
    damping_settle_s: float = 0.5
    """Wait after the last input before the fit starts (longer to let fast modes die out)."""
    expect_events: tuple[str, ...] = ()
    forbid_events: tuple[str, ...] = ()


class Scenario(msgspec.Struct, frozen=True):
    """A validated scenario file."""

    name: str
    path: Path
    description: str
    aircraft: str
    mode: RunMode
    duration_s: float
    seed: int
    architecture: str
    lanes: LaneHosting
    rates: Rates
    can: CanSettings
    mavlink: MavlinkSettings
    zenoh: ZenohSettings
    criteria: Criteria
    timing: TimingSettings = msgspec.field(default_factory=TimingSettings)
    inputs: tuple[PilotInput, ...] = ()
    faults: tuple[ScheduledFault, ...] = ()
    compare_without_sas: bool = False
    ahrs: AhrsLaneConfig = msgspec.field(default_factory=AhrsLaneConfig)
    fcc: dict[str, Any] = msgspec.field(default_factory=dict)
    foxglove: FoxgloveSettings = msgspec.field(default_factory=FoxgloveSettings)
    recording: RecordingSettings = msgspec.field(default_factory=RecordingSettings)
