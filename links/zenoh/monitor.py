"""Run monitoring over zenoh: the bench's publisher and a subscriber for viewers and tests.

Key expressions, all under ``hilbench/<run>/`` with JSON object payloads:

============================  ===========================================================
``timing``                    loop lateness and overruns
``latency/<link>``            end-to-end latency of one link
``vote/<signal>``             lane values, voted value, spread, lane status of one signal
``lanes/<lane>``              one lane's state and health
``events``                    lane/monitor events (never rate limited)
``transients``                disengage transients (never rate limited)
``state``                     decimated truth state
``status`` (queryable)        the current status dict set by the bench
============================  ===========================================================

The publisher is called from the bench's synchronous loop, so a publish is one dict lookup, a
JSON dump and a non-blocking zenoh put (congestion control DROP for rate-limited keys);
rate-limited keys keep their latest suppressed value and :meth:`MonitorPublisher.flush` (also
run by ``close``) sends it, so the last word of every key reaches the subscribers.
"""

from __future__ import annotations

import json
import math
import re
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from typing import Any

import msgspec
import zenoh

from links.errors import FrameError, LinkClosedError, LinkConfigurationError
from links.zenoh.session import (
    DEFAULT_ENDPOINT,
    SessionRole,
    ZenohEndpoints,
    close_session,
    open_hub_or_join,
    open_session,
    sync_with_hub,
)

__all__ = [
    "NAMED_TOPICS",
    "TOPICS",
    "UNLIMITED_TOPICS",
    "MonitorMessage",
    "MonitorPublisher",
    "MonitorSubscriber",
    "decode_payload",
    "encode_payload",
    "monitor_key",
]

ROOT = "hilbench"
TOPICS = ("timing", "latency", "vote", "lanes", "events", "transients", "state")
NAMED_TOPICS = frozenset({"latency", "vote", "lanes"})
"""Topics that carry a name chunk: ``latency/<link>``, ``vote/<signal>``, ``lanes/<lane>``."""
UNLIMITED_TOPICS = frozenset({"events", "transients"})
"""Topics never rate limited nor dropped by congestion control."""
STATUS = "status"
_RESERVED_RUNS = frozenset({"can"})  # hilbench/can/... carries the zenoh CAN buses
_CHUNK_RE = re.compile(r"^[A-Za-z0-9_.\-]+$")
DEFAULT_MAX_RATE_HZ = 20.0


def _check_chunk(what: str, value: str) -> str:
    if not _CHUNK_RE.match(value):
        raise LinkConfigurationError(
            f"monitor {what} {value!r}: use letters, digits, '_', '.' or '-'"
        )
    return value


def monitor_key(run: str, topic: str, name: str | None = None) -> str:
    """The key expression of ``topic`` (with ``name`` for named topics) in ``run``."""
    _check_chunk("run", run)
    if run in _RESERVED_RUNS:
        raise LinkConfigurationError(f"monitor run name {run!r} is reserved")
    if topic not in TOPICS:
        raise LinkConfigurationError(f"monitor topic {topic!r} is not one of {', '.join(TOPICS)}")
    if topic in NAMED_TOPICS:
        if name is None:
            raise LinkConfigurationError(f"monitor topic {topic!r} needs a name")
        return f"{ROOT}/{run}/{topic}/{_check_chunk(topic + ' name', name)}"
    if name is not None:
        raise LinkConfigurationError(f"monitor topic {topic!r} takes no name")
    return f"{ROOT}/{run}/{topic}"


def _to_json_value(value: Any) -> Any:
    """Fallback for numpy scalars and arrays (``.tolist()``/``.item()``)."""
    for method in ("tolist", "item"):
        convert = getattr(value, method, None)
        if callable(convert):
            return convert()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


_JSON = msgspec.json.Encoder(enc_hook=_to_json_value)
"""Compact JSON; NaN and infinities become null (msgspec's own rule), numpy values lists and
numbers. About a twentieth of ``json.dumps``' time for a monitor message."""


def encode_payload(payload: Mapping[str, Any]) -> bytes:
    """Compact JSON bytes of ``payload``; NaN and infinities become null."""
    if not isinstance(payload, Mapping):
        raise FrameError("not_object", f"monitor payload must be a mapping, got {payload!r}")
    try:
        return _JSON.encode(payload)
    except (TypeError, ValueError, msgspec.EncodeError) as error:
        raise FrameError("not_json", f"monitor payload: {error}") from error


def decode_payload(data: bytes) -> dict[str, Any]:
    """The JSON object in ``data``; anything else raises :class:`FrameError`."""
    try:
        value = json.loads(data)
    except (UnicodeDecodeError, ValueError) as error:
        raise FrameError("not_json", str(error)) from error
    if not isinstance(value, dict):
        raise FrameError("not_object", f"expected a JSON object, got {type(value).__name__}")
    return value


class MonitorPublisher:
    """Publishes one run's monitoring data and answers its status queryable.

    ``endpoints`` is either a :class:`ZenohEndpoints` used exactly, or one endpoint string
    handled by the hub-or-join rule (:func:`links.zenoh.session.open_hub_or_join`), so the
    bench and the zenoh CAN buses can share the default address. ``max_rate_hz`` caps every
    rate-limited key; ``rate_hz`` overrides it per topic (``0`` means unlimited).
    Counters: ``sent``, ``suppressed`` (rate-limited publishes held back).
    """

    def __init__(
        self,
        run: str,
        endpoints: ZenohEndpoints | str = DEFAULT_ENDPOINT,
        *,
        max_rate_hz: float = DEFAULT_MAX_RATE_HZ,
        rate_hz: Mapping[str, float] | None = None,
        clock: Callable[[], float] = time.monotonic,
        extra: Mapping[str, Any] | None = None,
    ) -> None:
        self.run = run
        self._status_key = f"{monitor_key(run, 'timing').rsplit('/', 1)[0]}/{STATUS}"
        self._periods = self._rate_periods(max_rate_hz, rate_hz or {})
        self._clock = clock
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._keys: dict[tuple[str, str | None], str] = {}  # checked once each
        self._next_allowed: dict[str, float] = {}
        self._pending: dict[str, bytes] = {}
        self._status: Mapping[str, Any] = {}
        self.sent = 0
        self.suppressed = 0
        self.role: SessionRole
        if isinstance(endpoints, ZenohEndpoints):
            self._session = open_session(endpoints)
            self.role = "hub" if endpoints.listen else "member"
        else:
            self._session, self.role = open_hub_or_join(endpoints, extra)
        self._closed = False
        try:
            self._queryable = self._session.declare_queryable(self._status_key, self._on_query)
        except zenoh.ZError as error:
            close_session(self._session)
            raise LinkConfigurationError(f"monitor status queryable: {error}") from error

    @staticmethod
    def _rate_periods(max_rate_hz: float, rate_hz: Mapping[str, float]) -> dict[str, float]:
        """Minimum seconds between two publishes on one key, per topic (0: unlimited)."""
        for topic in rate_hz:
            if topic not in TOPICS:
                raise LinkConfigurationError(f"monitor rate_hz: unknown topic {topic!r}")
        periods: dict[str, float] = {}
        for topic in TOPICS:
            hz = 0.0 if topic in UNLIMITED_TOPICS else rate_hz.get(topic, max_rate_hz)
            if not (hz >= 0.0 and math.isfinite(hz)):
                raise LinkConfigurationError(f"monitor rate for {topic!r} must be >= 0, got {hz}")
            periods[topic] = 1.0 / hz if hz > 0.0 else 0.0
        return periods

    def _publisher(self, key: str, topic: str) -> zenoh.Publisher:
        publisher = self._publishers.get(key)
        if publisher is None:
            congestion = (
                zenoh.CongestionControl.BLOCK
                if topic in UNLIMITED_TOPICS
                else zenoh.CongestionControl.DROP
            )
            publisher = self._session.declare_publisher(
                key, encoding=zenoh.Encoding.APPLICATION_JSON, congestion_control=congestion
            )
            self._publishers[key] = publisher
        return publisher

    def publish(self, topic: str, payload: Mapping[str, Any], name: str | None = None) -> bool:
        """Publish ``payload`` on ``topic`` (``name`` for named topics); False if held back."""
        if self._closed:
            raise LinkClosedError(f"monitor publisher of run {self.run} is closed")
        key = self._keys.get((topic, name))
        if key is None:
            key = self._keys[(topic, name)] = monitor_key(self.run, topic, name)
        data = encode_payload(payload)
        period = self._periods[topic]
        if period > 0.0:
            now = self._clock()
            if now < self._next_allowed.get(key, -math.inf):
                self._pending[key] = data
                self.suppressed += 1
                return False
            self._next_allowed[key] = now + period
            self._pending.pop(key, None)
        self._put(key, topic, data)
        return True

    def _put(self, key: str, topic: str, data: bytes) -> None:
        try:
            self._publisher(key, topic).put(data)
        except zenoh.ZError as error:
            raise LinkClosedError(f"monitor put on {key}: {error}") from error
        self.sent += 1

    def timing(self, payload: Mapping[str, Any]) -> bool:
        """Loop timing: lateness percentiles, overruns."""
        return self.publish("timing", payload)

    def latency(self, link: str, payload: Mapping[str, Any]) -> bool:
        """End-to-end latency of ``link``."""
        return self.publish("latency", payload, link)

    def vote(self, signal: str, payload: Mapping[str, Any]) -> bool:
        """Vote state of ``signal``."""
        return self.publish("vote", payload, signal)

    def lane(self, lane: str, payload: Mapping[str, Any]) -> bool:
        """State and health of ``lane``."""
        return self.publish("lanes", payload, lane)

    def event(self, payload: Mapping[str, Any]) -> bool:
        """One event; never held back."""
        return self.publish("events", payload)

    def transient(self, payload: Mapping[str, Any]) -> bool:
        """One disengage transient; never held back."""
        return self.publish("transients", payload)

    def state(self, payload: Mapping[str, Any]) -> bool:
        """Decimated truth state."""
        return self.publish("state", payload)

    def set_status(self, status: Mapping[str, Any]) -> None:
        """Make ``status`` (copied, encoded when queried) the answer of the status queryable."""
        self._status = dict(status)

    def _on_query(self, query: zenoh.Query) -> None:
        """zenoh thread: answer with the current status (an unencodable status answers an error)."""
        try:
            query.reply(self._status_key, encode_payload(self._status))
        except FrameError as error:
            query.reply_err(str(error).encode())

    def flush(self) -> int:
        """Send the latest held-back value of every rate-limited key; returns how many."""
        pending, self._pending = self._pending, {}
        for key, data in pending.items():
            topic = key.split("/")[2]
            self._put(key, topic, data)
        return len(pending)

    def close(self) -> None:
        """Flush held-back values and close the session; a second call does nothing."""
        if self._closed:
            return
        try:
            self.flush()
        finally:
            self._closed = True
            close_session(self._session)

    def __enter__(self) -> MonitorPublisher:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


class MonitorMessage(msgspec.Struct, frozen=True):
    """One decoded monitor sample: where it came from and its JSON object."""

    key: str
    run: str
    topic: str
    name: str | None
    payload: dict[str, Any]
    received_s: float


def _parse_key(key: str) -> tuple[str, str, str | None] | None:
    """(run, topic, name) of a monitor key, None if it is not one."""
    parts = key.split("/")
    if len(parts) < 3 or parts[0] != ROOT or parts[2] not in TOPICS:
        return None
    run, topic = parts[1], parts[2]
    if topic in NAMED_TOPICS:
        return (run, topic, parts[3]) if len(parts) == 4 else None
    return (run, topic, None) if len(parts) == 3 else None


class MonitorSubscriber:
    """Collects and decodes the monitor samples of ``run`` (``"*"``: every run).

    Malformed samples (not a JSON object, or an unknown key) are counted in ``invalid`` and
    skipped; nothing raises into the caller from the zenoh thread. The last ``history``
    messages are kept for :meth:`messages` and :meth:`wait_for`; :meth:`drain` hands out the
    ones not yet drained. ``endpoints`` is either a :class:`ZenohEndpoints` or one endpoint
    string, joined as a client (the bench is the hub).
    """

    def __init__(
        self,
        endpoints: ZenohEndpoints | str = DEFAULT_ENDPOINT,
        run: str = "*",
        *,
        history: int = 10_000,
    ) -> None:
        if run != "*":
            monitor_key(run, "timing")
        self.run = run
        self._lock = threading.Condition()
        self._new: deque[MonitorMessage] = deque(maxlen=history)
        self._history: deque[MonitorMessage] = deque(maxlen=history)
        self._latest: dict[str, MonitorMessage] = {}
        self._received = 0
        self._invalid = 0
        self._closed = False
        if isinstance(endpoints, str):
            endpoints = ZenohEndpoints.join(endpoints)
        self._session = open_session(endpoints)
        try:
            for topic in TOPICS:
                suffix = f"{topic}/*" if topic in NAMED_TOPICS else topic
                self._session.declare_subscriber(f"{ROOT}/{run}/{suffix}", self._on_sample)
            sync_with_hub(self._session, f"{ROOT}/{run}")
        except (zenoh.ZError, LinkConfigurationError) as error:
            close_session(self._session)
            raise LinkConfigurationError(
                f"monitor subscriber ({endpoints.describe()}): {error}"
            ) from error

    def _on_sample(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        parsed = _parse_key(key)
        try:
            if parsed is None:
                raise FrameError("bad_key", key)
            payload = decode_payload(sample.payload.to_bytes())
        except FrameError:
            with self._lock:
                self._invalid += 1
            return
        run, topic, name = parsed
        message = MonitorMessage(key, run, topic, name, payload, time.monotonic())
        with self._lock:
            self._received += 1
            self._new.append(message)
            self._history.append(message)
            self._latest[key] = message
            self._lock.notify_all()

    @property
    def received(self) -> int:
        """Valid samples received so far."""
        with self._lock:
            return self._received

    @property
    def invalid(self) -> int:
        """Malformed samples counted and skipped so far."""
        with self._lock:
            return self._invalid

    def drain(self) -> list[MonitorMessage]:
        """Messages received since the last drain, oldest first."""
        with self._lock:
            messages = list(self._new)
            self._new.clear()
        return messages

    def messages(self) -> list[MonitorMessage]:
        """The last ``history`` messages received, oldest first (not affected by ``drain``)."""
        with self._lock:
            return list(self._history)

    def latest(self) -> dict[str, MonitorMessage]:
        """The newest message of every key seen so far."""
        with self._lock:
            return dict(self._latest)

    def wait_for(
        self, predicate: Callable[[MonitorMessage], bool], timeout_s: float
    ) -> MonitorMessage | None:
        """The first kept message satisfying ``predicate``, waiting up to ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while True:
                for message in self._history:
                    if predicate(message):
                        return message
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    return None
                self._lock.wait(remaining)

    def query_status(self, timeout_s: float = 2.0) -> dict[str, dict[str, Any]]:
        """Current status of every matching run, by run name (runs that answer badly omitted)."""
        if self._closed:
            raise LinkClosedError("monitor subscriber is closed")
        statuses: dict[str, dict[str, Any]] = {}
        try:
            replies = self._session.get(f"{ROOT}/{self.run}/{STATUS}", timeout=timeout_s)
            for reply in replies:
                sample = reply.ok
                if sample is None:
                    continue
                try:
                    statuses[str(sample.key_expr).split("/")[1]] = decode_payload(
                        sample.payload.to_bytes()
                    )
                except FrameError:
                    with self._lock:
                        self._invalid += 1
        except zenoh.ZError as error:
            raise LinkClosedError(f"monitor status query: {error}") from error
        return statuses

    def close(self) -> None:
        """Stop receiving and close the session; a second call does nothing."""
        if self._closed:
            return
        self._closed = True
        close_session(self._session)

    def __enter__(self) -> MonitorSubscriber:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
