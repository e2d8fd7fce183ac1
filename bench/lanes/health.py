"""The bench's view of the lane processes' health reports on zenoh.

Each lane process publishes on ``hilbench/<run>/lanes/<lane>.fcc`` every FCC cycle (see
``bench.lanes.process_lane``). :class:`LaneHealthSubscriber` keeps the newest one per lane
with its receive time on the bench's monotonic clock; :meth:`~LaneHealthSubscriber.reports`
hands the redundancy manager the sensor-monitor reports that are fresh. A silent lane simply
has no fresh report: its failure is the output monitor's to detect (missing commands).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable, Mapping
from typing import Any

import msgspec
import zenoh

from bench.fcc.monitors import MonitorReport
from bench.lanes.process_lane import health_name
from bench.lanes.report_codec import ReportDecodeError, report_from_dict, voted_from_dict
from links.errors import FrameError
from links.zenoh.monitor import decode_payload
from links.zenoh.session import close_session, open_hub_or_join, subscribe_synced

FRESH_S = 0.1
"""A report older than this (bench monotonic seconds) is not used."""


class _Heard(msgspec.Struct, frozen=True):
    """One lane's newest health message, decoded."""

    received_s: float
    payload: dict[str, Any]
    report: MonitorReport | None
    voted: dict[str, float | None] | None


class LaneHealthSubscriber:
    """Newest health payload of each lane of ``lanes`` in run ``run`` (see the module doc)."""

    def __init__(
        self,
        endpoint: str,
        run: str,
        lanes: Iterable[str],
        extra: Mapping[str, Any] | None = None,
    ) -> None:
        self._names = {health_name(lane): lane for lane in lanes}
        self._lock = threading.Lock()
        self._latest: dict[str, _Heard] = {}
        self.invalid = 0
        self._session, _role = open_hub_or_join(endpoint, extra)
        prefix = f"hilbench/{run}/lanes"
        subscribe_synced(
            self._session,
            f"{prefix}/*",
            self._on_sample,
            f"lane health subscriber on {endpoint}",
            sync_key=prefix,
        )
        self._closed = False

    def _on_sample(self, sample: zenoh.Sample) -> None:
        lane = self._names.get(str(sample.key_expr).rsplit("/", 1)[-1])
        if lane is None:
            return
        try:
            payload = decode_payload(sample.payload.to_bytes())
            raw = payload.get("report")
            report = None if raw is None else report_from_dict(raw)
            raw_voted = payload.get("voted")
            voted = None if raw_voted is None else voted_from_dict(raw_voted)
        except (FrameError, ReportDecodeError, AttributeError):
            with self._lock:
                self.invalid += 1
            return
        with self._lock:
            self._latest[lane] = _Heard(time.monotonic(), payload, report, voted)

    def reports(self, fresh_s: float = FRESH_S) -> dict[str, MonitorReport]:
        """The sensor-monitor report of every lane heard from within ``fresh_s``."""
        now = time.monotonic()
        with self._lock:
            return {
                lane: heard.report
                for lane, heard in self._latest.items()
                if heard.report is not None and now - heard.received_s <= fresh_s
            }

    def voted(self, fresh_s: float = FRESH_S) -> dict[str, float | None]:
        """The body rates voted by the first lane (in order) with a fresh report, rad/s;
        empty when none has one."""
        now = time.monotonic()
        with self._lock:
            for lane in self._names.values():
                heard = self._latest.get(lane)
                fresh = heard is not None and now - heard.received_s <= fresh_s
                if fresh and heard is not None and heard.voted is not None:
                    return dict(heard.voted)
        return {}

    def latest(self) -> dict[str, dict[str, Any]]:
        """The newest health payload of every lane heard from (timing, counters, pid)."""
        with self._lock:
            return {lane: heard.payload for lane, heard in self._latest.items()}

    def close(self) -> None:
        """Close the zenoh session; closing twice is harmless."""
        if not self._closed:
            self._closed = True
            close_session(self._session)
