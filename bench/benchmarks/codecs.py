"""Row 4: CANaerospace and MAVLink HIL_SENSOR codec rates against cantools and bare pymavlink."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

import cantools
import numpy as np
from cantools.database.can import Database as CanDatabase
from pymavlink.dialects.v20 import common as mavlink2

from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite
from bench.benchmarks.synthetic import synthetic_sample
from bench.errors import BenchError
from bench.paths import configs_dir
from links.can.canaerospace import LaneEncoder
from links.can.idmap import load_id_map
from links.can.integrity import LaneReceiver
from links.mavlink.dialect import new_mavlink
from links.mavlink.framing import PacketParser
from links.mavlink.hil_messages import ACCEL, GYRO, AirData, hil_sensor


class _Sink:
    """A ``file`` for pymavlink that drops the bytes (pack returns them anyway)."""

    def write(self, data: bytes) -> None:
        del data


def _load_dbc(path: Path) -> CanDatabase:
    """The shipped lane DBC as a cantools CAN database."""
    database = cantools.database.load_file(str(path))
    if not isinstance(database, CanDatabase):
        raise BenchError(f"{path}: not a CAN database")
    return database


def _rate(repeats: int, items: int, work: Callable[[], object]) -> float:
    """Median items per second of ``work`` over ``repeats`` timed calls."""
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        rates.append(items / (time.perf_counter() - start))
    return finite(statistics.median(rates))


def measure(profile: BenchProfile) -> list[BenchRow]:
    """Encode/decode frames per second and pack/parse messages per second."""
    id_map = load_id_map(configs_dir() / "can" / "canaerospace.toml")
    database = _load_dbc(configs_dir() / "can" / "canaerospace_laneA.dbc")
    rng = np.random.default_rng(2)
    samples = [synthetic_sample("A", seq, rng) for seq in range(profile.codec_count)]
    frames = [f for s in samples for f in LaneEncoder(id_map, "A").encode_ahrs(s)]
    known = {m.frame_id for m in database.messages}
    frames = [f for f in frames if f.arbitration_id in known]
    decoded = [
        (f.arbitration_id, database.decode_message(f.arbitration_id, bytes(f.data))) for f in frames
    ]

    def bench_encode() -> None:
        encoder = LaneEncoder(id_map, "A")
        for sample in samples:
            encoder.encode_ahrs(sample)

    def bench_decode() -> None:
        receiver = LaneReceiver(id_map, "A")
        for index, frame in enumerate(frames):
            receiver.feed(frame, index * 1e-4)

    def cantools_encode() -> None:
        for frame_id, values in decoded:
            database.encode_message(frame_id, values)

    def cantools_decode() -> None:
        for frame in frames:
            database.decode_message(frame.arbitration_id, bytes(frame.data))

    n_frames = len(frames)
    mav = new_mavlink(_Sink(), 1, 1)
    still = AirData((0.0, 0.0, 0.0), 0.0, 0.0, 0.0, 0.0)  # accelerometer and gyro only, as bare
    packets = [hil_sensor(0, i, s, still, ACCEL | GYRO).pack(mav) for i, s in enumerate(samples)]
    stream = b"".join(packets)

    def bench_pack() -> None:
        for index, sample in enumerate(samples):
            hil_sensor(0, index, sample, still, ACCEL | GYRO).pack(mav)

    def bare_pack() -> None:
        bare = mavlink2.MAVLink(_Sink(), srcSystem=1, srcComponent=1)
        for index, s in enumerate(samples):
            bare.hil_sensor_encode(
                index, s.ax, s.ay, s.az, s.p, s.q, s.r, 0, 0, 0, 0, 0, 0, 0, 0x3F, 0
            ).pack(bare)

    def bench_parse() -> None:
        parsed = PacketParser(new_mavlink(_Sink(), 2, 1)).feed(stream)
        if len(parsed) != len(packets):
            raise RuntimeError(f"bench parser returned {len(parsed)} of {len(packets)}")

    def bare_parse() -> None:
        bare = mavlink2.MAVLink(_Sink(), srcSystem=2, srcComponent=1)
        parsed = bare.parse_buffer(stream) or []
        if len(parsed) != len(packets):
            raise RuntimeError(f"pymavlink returned {len(parsed)} of {len(packets)}")

    n_ahrs_frames = len(samples) * len(LaneEncoder(id_map, "A").encode_ahrs(samples[0]))
    reps = profile.repeats
    return [
        BenchRow(
            "CANaerospace encode (AHRS)",
            "frames/s",
            _rate(reps, n_ahrs_frames, bench_encode),
            _rate(reps, n_frames, cantools_encode),
            "cantools encode_message",
        ),
        BenchRow(
            "CANaerospace decode + checks (LaneReceiver.feed)",
            "frames/s",
            _rate(reps, n_frames, bench_decode),
            _rate(reps, n_frames, cantools_decode),
            "cantools decode_message",
        ),
        BenchRow(
            "MAVLink HIL_SENSOR pack",
            "msgs/s",
            _rate(reps, len(samples), bench_pack),
            _rate(reps, len(samples), bare_pack),
            "bare pymavlink",
        ),
        BenchRow(
            "MAVLink HIL_SENSOR parse",
            "msgs/s",
            _rate(reps, len(samples), bench_parse),
            _rate(reps, len(samples), bare_parse),
            "pymavlink parse_buffer",
        ),
    ]
