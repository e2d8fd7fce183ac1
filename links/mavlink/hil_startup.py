"""The start-up before the scenario's time 0, as PX4's own simulators do it.

PX4 cannot answer its first sensor steps (its control chain starts once sensor data has
arrived), so Gazebo Classic's ``mavlink_interface`` does not wait for actuator messages until
the first one has come (``received_first_actuator_``). Likewise the bench free-runs HIL steps
at the FCC rate on the wall clock, the aircraft held at trim, without waiting for replies,
until the first HIL_ACTUATOR_CONTROLS arrives; then it asks the autopilot to arm (over the
API link, :mod:`links.mavlink.hil_arming`; again every ``ARM_RETRY_S`` until armed) and
keeps stepping until a reply carries the armed bit. The scenario's clock then starts where
PX4's stopped (``HilEndpoint.time_offset_usec``). A timeout says what was missing: no reply,
or not armed (with what the API link heard).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import msgspec
from msgspec.structs import asdict

from links.errors import LinkError
from links.mavlink.hil import HilEndpoint
from links.mavlink.hil_arming import ArmingLink
from plant.kinematics import quaternion_from_euler
from plant.state import AhrsSample, AircraftState

ARM_RETRY_S = 1.0


class StartUpError(LinkError):
    """The autopilot did not reply or did not arm before the scenario's time 0."""


class StartUpTimeouts(msgspec.Struct, frozen=True):
    """How long to wait for the first reply (from the first step), and to be armed (from it)."""

    reply_s: float = 30.0
    armed_s: float = 30.0


class StartUpReport(msgspec.Struct, frozen=True):
    """What the start-up took: steps sent, wall time, the step of the first reply and of the
    first armed one, arm requests, and the autopilot time the scenario continues from."""

    steps: int
    wall_s: float
    first_reply_step: int
    first_reply_time_usec: int
    armed_step: int
    arm_requests: int
    scenario_start_usec: int

    def to_dict(self) -> dict[str, Any]:
        """For ``summary.json``."""
        return asdict(self)


def truth_samples(lanes: Sequence[str], state: AircraftState) -> list[AhrsSample]:
    """Every lane's sample of the truth ``state`` (the start-up holds the aircraft at trim)."""
    quaternion = quaternion_from_euler(state.phi, state.theta, state.psi)
    return [
        AhrsSample(
            lane,
            0,
            state.t_s,
            state.p,
            state.q,
            state.r,
            state.ax,
            state.ay,
            state.az,
            state.phi,
            state.theta,
            state.psi,
            state.beta,
            quaternion,
        )
        for lane in lanes
    ]


def start_up(
    endpoint: HilEndpoint,
    arming: ArmingLink | None,
    trim: AircraftState,
    dt_s: float,
    timeouts: StartUpTimeouts,
) -> StartUpReport:
    """Free-run until the autopilot answers armed (see the module docstring); ``arming``
    None leaves arming to someone else (a ground station) and only waits for it."""
    samples = truth_samples(endpoint.config.lanes, trim)
    start = time.monotonic()
    deadline = start
    step = 0
    first: tuple[int, int, float] | None = None  # step, time_usec, wall time
    next_request = start
    while True:
        step += 1
        endpoint.send_sensors(samples, trim, step * dt_s)
        endpoint.poll()
        now = time.monotonic()
        if arming is not None:
            arming.poll()
        if endpoint.first is not None and first is None:  # the earliest of those arrived
            first = (step, endpoint.first.time_usec, now)
        if endpoint.armed and first is not None:
            break
        if not endpoint.connected:
            raise StartUpError(f"no connection: the autopilot disconnected at start-up step {step}")
        if first is None and now - start > timeouts.reply_s:
            raise StartUpError(
                f"no reply: no HIL_ACTUATOR_CONTROLS to {step} HIL steps in {timeouts.reply_s:g} s"
            )
        if first is not None:
            if now - first[2] > timeouts.armed_s:
                heard = "nobody asked it to arm" if arming is None else arming.describe()
                raise StartUpError(
                    f"not armed: {endpoint.counters.replies} replies in {timeouts.armed_s:g} s "
                    f"after the first, none with MAV_MODE_FLAG_SAFETY_ARMED; {heard}"
                )
            if arming is not None and now >= next_request and arming.request_arm():
                next_request = now + ARM_RETRY_S
        deadline = max(deadline + dt_s, now)
        time.sleep(max(0.0, deadline - time.monotonic()))
    endpoint.time_offset_usec = endpoint.wire_time_usec(0.0) + round((step + 1) * dt_s * 1e6)
    return StartUpReport(
        steps=step,
        wall_s=time.monotonic() - start,
        first_reply_step=first[0],
        first_reply_time_usec=first[1],
        armed_step=step,
        arm_requests=0 if arming is None else arming.state.requests,
        scenario_start_usec=endpoint.time_offset_usec,
    )
