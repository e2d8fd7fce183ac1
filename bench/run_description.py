"""A scenario resolved once into everything a run needs, typed.

The run, its warm-up, the lane processes and the benchmarks each used to load the aircraft,
the FCC configuration and the ID map from the scenario on their own; :func:`describe` does it
once and checks what only a resolved scenario can tell (a fault on a lane the architecture
does not have, an external FCC in lockstep), so the error names the file and key before any
bus or process is opened.
"""

from __future__ import annotations

import re
import uuid

import can
import msgspec
from msgspec.structs import replace

from bench.errors import ScenarioError
from bench.fcc.architecture import Architecture
from bench.fcc.config import FccConfig, load_fcc_config
from bench.lanes.channels import lane_bus_config
from bench.paths import configs_dir
from bench.runner.cpu_split import allowed_cpus
from bench.scenario.model import LaneHosting, Rates, RunMode, Scenario
from bench.scenario.pilot_inputs import Axis
from links.can.bus import BusConfig
from links.can.idmap import ID_MAP_FILE_NAME, IdMap, load_id_map
from links.errors import LinkConfigurationError
from links.mavlink.hil_messages import IMU_IDS
from links.mavlink.transport import check_url
from links.zenoh.session import DEFAULT_ENDPOINT
from plant.aircraft import Aircraft, load_aircraft, require_actuators

_THREADLESS = frozenset({"inprocess", "virtual", "socketcan", "udp_multicast"})
"""Bus interfaces whose buses start no thread (python-can's source, 4.x; the bench's own)."""

SEA_LEVEL_DENSITY_KG_M3 = 1.225
"""Air density where the aircraft file gives none (ISA sea level)."""


class RunDescription(msgspec.Struct, frozen=True):
    """One run of a scenario: what it flies, with which FCC, on which buses, in which mode.

    ``buses`` is the bench-side bus of each lane; for lanes in the bench process the FCC side
    opens the same configuration (one in-process channel per lane and per description, so two
    runs in one process never share a bus).
    """

    scenario: Scenario
    aircraft: Aircraft
    fcc: FccConfig
    id_map: IdMap
    mode: RunMode
    seed: int
    hosting: LaneHosting
    lane_endpoint: str
    buses: dict[str, BusConfig]

    @property
    def architecture(self) -> Architecture:
        """The redundancy architecture."""
        return self.fcc.redundancy.architecture

    @property
    def lanes(self) -> tuple[str, ...]:
        """The lanes of the architecture, in order."""
        return self.architecture.lanes

    @property
    def rates(self) -> Rates:
        """The scenario's loop rates."""
        return self.scenario.rates

    @property
    def qbar_pa(self) -> float:
        """Dynamic pressure of the trim condition (gain schedules are keyed on it)."""
        trim = self.aircraft.trim
        rho = trim.rho_kg_m3 or SEA_LEVEL_DENSITY_KG_M3
        return 0.5 * rho * trim.U0_m_s**2

    @property
    def opens_threads(self) -> bool:
        """Whether opening the rig's buses may start threads: zenoh's sessions (CAN over
        zenoh) and any interface not known to start none, whose threads belong off the
        real-time loop's CPU (``bench.runner.cpu_split``)."""
        return any(bus.interface not in _THREADLESS for bus in self.buses.values())

    def in_process(self) -> RunDescription:
        """The same run with every lane in the bench process on fresh ``inprocess`` buses and
        nothing reaching a real bus or FCC (the real-time run's lockstep warm-up)."""
        scenario = replace(
            self.scenario,
            lanes=LaneHosting.INLINE,
            can=replace(self.scenario.can, interface="inprocess", options={}, lane_options={}),
        )
        return replace(
            self,
            scenario=scenario,
            mode=RunMode.LOCKSTEP,
            hosting=LaneHosting.INLINE,
            buses=_bus_configs(scenario, self.id_map, self.lanes, LaneHosting.INLINE, ""),
        )


ZENOH_ENDPOINT = re.compile(r"[a-z][a-z0-9-]*/[^\s/?#][^\s]*")
"""What zenoh accepts as an endpoint: ``<protocol>/<address>[?<metadata>][#<config>]``."""


def describe(
    scenario: Scenario,
    *,
    mode: RunMode | None = None,
    seed: int | None = None,
    lane_endpoint: str | None = None,
) -> RunDescription:
    """Resolve ``scenario`` (its mode and seed unless given); ``ScenarioError`` naming the
    file and key for what does not fit together."""
    mode = mode or scenario.mode
    aircraft = load_aircraft(scenario.aircraft, configs_dir() / "aircraft")
    require_actuators(aircraft)
    fcc = load_fcc_config(scenario.fcc, scenario.path, scenario.architecture)
    # an aircraft without a collective has no collective frame on its buses
    id_map = load_id_map(configs_dir() / "can" / ID_MAP_FILE_NAME).with_collective(
        aircraft.has_collective
    )
    lanes = fcc.redundancy.architecture.lanes
    for index, pilot_input in enumerate(scenario.inputs):
        if pilot_input.axis is Axis.COLLECTIVE and not aircraft.has_collective:
            raise ScenarioError(
                scenario.path,
                f"inputs.{index}.axis",
                f"{aircraft.name} has no collective actuator (no [actuators] table of a "
                f"collective channel)",
            )
    heli = fcc.laws.helicopter
    if heli is not None and heli.collective is not None and not aircraft.has_collective:
        raise ScenarioError(
            scenario.path,
            "fcc.laws.helicopter.collective",
            f"{aircraft.name} has no collective actuator for the collective law to drive",
        )
    for index, fault in enumerate(scenario.faults):
        if fault.lane not in lanes:
            raise ScenarioError(
                scenario.path,
                f"faults.{index}.lane",
                f"no lane {fault.lane!r} in {scenario.architecture} (lanes: {', '.join(lanes)})",
            )
    _check_links(scenario, lanes)
    allowed = allowed_cpus()
    loop_cpu = scenario.timing.loop_cpu
    if loop_cpu is not None and allowed is not None and loop_cpu not in allowed:
        cpus = ", ".join(str(cpu) for cpu in sorted(allowed))
        raise ScenarioError(
            scenario.path, "timing.loop_cpu", f"CPU {loop_cpu}: this process may use {cpus}"
        )
    hosting = _lane_hosting(scenario, mode)
    endpoint = lane_endpoint or (*scenario.zenoh.listen, DEFAULT_ENDPOINT)[0]
    return RunDescription(
        scenario=scenario,
        aircraft=aircraft,
        fcc=fcc,
        id_map=id_map,
        mode=mode,
        seed=scenario.seed if seed is None else seed,
        hosting=hosting,
        lane_endpoint=endpoint,
        buses=_bus_configs(scenario, id_map, lanes, hosting, endpoint),
    )


def _check_links(scenario: Scenario, lanes: tuple[str, ...]) -> None:
    """The ``[links]`` settings that only make sense together with the rest of the scenario
    (or with what is installed): ``ScenarioError`` naming the key, before anything opens."""
    can_settings = scenario.can
    for key, per_lane in (
        ("channels", can_settings.channels),
        ("lane_options", can_settings.lane_options),
    ):
        for lane in per_lane:
            if lane not in lanes:
                raise ScenarioError(
                    scenario.path,
                    f"links.can.{key}.{lane}",
                    f"no lane {lane!r} in {scenario.architecture} (lanes: {', '.join(lanes)})",
                )
    if can_settings.interface not in can.interfaces.VALID_INTERFACES:
        raise ScenarioError(
            scenario.path,
            "links.can.interface",
            f"no python-can interface {can_settings.interface!r} is installed (installed: "
            f"{', '.join(sorted(can.interfaces.VALID_INTERFACES))})",
        )
    if scenario.mavlink.hil_enabled and len(lanes) > IMU_IDS:
        raise ScenarioError(
            scenario.path,
            "links.mavlink.hil_enabled",
            f"the HIL link gives each lane a HIL_SENSOR id, and PX4 takes ids 0..{IMU_IDS - 1}: "
            f"{scenario.architecture} has {len(lanes)} lanes ({', '.join(lanes)})",
        )
    try:
        check_url(scenario.mavlink.telemetry_url)
    except LinkConfigurationError as error:
        raise ScenarioError(scenario.path, "links.mavlink.telemetry_url", str(error)) from None
    for key in ("listen", "connect"):
        for index, endpoint in enumerate(getattr(scenario.zenoh, key)):
            if not ZENOH_ENDPOINT.fullmatch(endpoint):
                raise ScenarioError(
                    scenario.path,
                    f"links.zenoh.{key}.{index}",
                    f"{endpoint!r} is not a zenoh endpoint (PROTOCOL/ADDRESS, e.g. "
                    f"{DEFAULT_ENDPOINT})",
                )


def _lane_hosting(scenario: Scenario, mode: RunMode) -> LaneHosting:
    """Where the lanes run: lockstep is one process, so process lanes run inline there."""
    if scenario.lanes is LaneHosting.EXTERNAL and mode is RunMode.LOCKSTEP:
        raise ScenarioError(
            scenario.path, "redundancy.lanes", "an external FCC needs a real-time run (--realtime)"
        )
    return scenario.lanes if mode is RunMode.REALTIME else LaneHosting.INLINE


def _bus_configs(
    scenario: Scenario,
    id_map: IdMap,
    lanes: tuple[str, ...],
    hosting: LaneHosting,
    endpoint: str,
) -> dict[str, BusConfig]:
    """The bench-side bus of each lane, as the lanes' own side opens it: the scenario's
    interface, channels and options (``[links.can]``), with a channel suffix of this run's
    own on the software buses; for lanes meant to be processes but flown in the bench
    (lockstep), fresh ``inprocess`` buses on the same channel names."""
    if hosting is not LaneHosting.INLINE:
        return {
            lane: lane_bus_config(
                scenario, id_map, lane, zenoh_endpoint=endpoint, cross_process=True
            )
            for lane in lanes
        }
    if scenario.lanes is not LaneHosting.INLINE:
        scenario = replace(
            scenario,
            can=replace(scenario.can, interface="inprocess", options={}, lane_options={}),
        )
    run_tag = f"-run{uuid.uuid4().hex[:12]}"
    return {
        lane: lane_bus_config(
            scenario,
            id_map,
            lane,
            suffix=run_tag,
            zenoh_endpoint=endpoint or None,
            cross_process=False,
        )
        for lane in lanes
    }
