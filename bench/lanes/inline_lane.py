"""Emulated FCC lanes inside the bench process, wired to the CAN buses like real ones.

The FCC side holds one python-can bus per sensor lane's channel, shared by every emulated
lane that listens to it (a real FCC lane has its own bus interface; in one process a shared
receiving bus object is the same wire at a third of the copying cost). Each lane feeds every
frame of the buses of its group into its own integrity-checking receivers and sends its surface
commands, through the CANaerospace codec, on its own lane's bus: nothing it computes from
comes from anywhere but the wire.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence

import can

from bench.fcc.lane import FccLane, LaneOutput
from links.can.bus import pending_frames, send_frames, undecodable_samples
from links.can.canaerospace import LaneEncoder
from links.can.idmap import IdMap
from links.can.integrity import LaneReceiver
from plant.state import AhrsSample, Surfaces

BusFactory = Callable[[str], can.BusABC]
"""Opens a bus on the channel of the given sensor lane."""

Frames = Mapping[str, Sequence[can.Message]]
"""The frames read from each sensor lane's bus in one FCC step."""


class InlineFccLane:
    """One FCC lane stepped by the runner: check its frames, vote, run the laws, send."""

    def __init__(self, lane: FccLane, id_map: IdMap, command_bus: can.BusABC) -> None:
        self.lane = lane
        self.name = lane.name
        self.alive = True
        self._command_bus = command_bus
        self._receivers = {  # the laws fly on the rates and angles, not on a quaternion
            sensor: LaneReceiver(id_map, sensor, quaternions=False) for sensor in lane.group
        }
        self._encoder = LaneEncoder(id_map, lane.name)

    def step(
        self, now_s: float, pilot: Surfaces, qbar_pa: float, frames: Frames
    ) -> LaneOutput | None:
        """One FCC frame at bench time ``now_s``; ``None`` once the lane has been killed."""
        if not self.alive:
            return None
        samples: dict[str, AhrsSample | None] = {}
        for sensor_lane, receiver in self._receivers.items():
            receiver.feed_batch(frames[sensor_lane], now_s)
            samples[sensor_lane] = receiver.latest_ahrs(now_s)
        output = self.lane.step(samples, pilot, qbar_pa, now_s)
        if output.command is not None:
            send_frames(self._command_bus, self._encoder.encode_command(output.command, now_s))
        return output

    @property
    def counters(self) -> Mapping[str, Mapping[str, int]]:
        """Reject counters of this lane's receivers, per sensor bus."""
        return {lane: receiver.counters() for lane, receiver in self._receivers.items()}

    def kill(self) -> None:
        """Stop computing (a lane-kill fault): its commands go stale on the bus."""
        self.alive = False


class InlineFccLanes:
    """Every emulated FCC lane of a run and the FCC-side buses they share."""

    def __init__(self, lanes: Iterable[FccLane], id_map: IdMap, open_bus: BusFactory) -> None:
        chosen = list(lanes)
        self._buses: dict[str, can.BusABC] = {}
        self._undecodable: dict[str, int] = {}
        try:
            for lane in chosen:
                for sensor_lane in (*lane.group, lane.name):
                    if sensor_lane not in self._buses:
                        self._buses[sensor_lane] = open_bus(sensor_lane)
        except BaseException:
            self.close()
            raise
        self.lanes = {
            lane.name: InlineFccLane(lane, id_map, self._buses[lane.name]) for lane in chosen
        }
        self._pending: dict[str, dict[str, list[can.Message]]] = {
            lane.name: {sensor: [] for sensor in lane.group} for lane in chosen
        }
        self._listeners: dict[str, list[list[can.Message]]] = {
            sensor: [queues[sensor] for queues in self._pending.values() if sensor in queues]
            for sensor in self._buses
        }

    def step_lane(
        self, name: str, now_s: float, pilot: Surfaces, qbar_pa: float
    ) -> LaneOutput | None:
        """Read every FCC-side bus, then step lane ``name`` on the frames it has not seen.

        Frames read for the other lanes wait in their own queues until their turn, so lanes
        stepped in different plant cycles (the runner staggers them) still see every frame.
        """
        self.read()
        lane = self.lanes[name]
        pending = self._pending[name]
        output = lane.step(now_s, pilot, qbar_pa, pending)
        for queue in pending.values():
            queue.clear()
        return output

    def read(self, keep_going: Callable[[], bool] | None = None) -> None:
        """Move the frames waiting on the FCC-side buses into the queues of the lanes that
        listen to that bus (a lane feeds them to its receivers at its next step): all of
        them, or while ``keep_going()`` says so (checked before each bus's batch; what is left
        waits on the bus, in order, for the next read)."""
        for sensor_lane, bus in self._buses.items():
            if keep_going is not None and not keep_going():
                return
            frames = pending_frames(bus)
            if frames:
                for queue in self._listeners[sensor_lane]:
                    queue.extend(frames)

    def undecodable(self) -> dict[str, int]:
        """Per FCC-side bus: samples that were not a frame at all (``undecodable_samples``),
        as counted until now or until the buses closed."""
        self._undecodable.update(
            {lane: undecodable_samples(bus) for lane, bus in self._buses.items()}
        )
        return dict(self._undecodable)

    def close(self) -> None:
        """Shut every bus down (their counts are kept); closing twice is harmless."""
        self.undecodable()
        for bus in self._buses.values():
            bus.shutdown()
        self._buses.clear()
