"""zenoh sessions opened the bench's way: explicit endpoints, multicast scouting always off.

The library default scouts the LAN by UDP multicast and listens on every interface; nothing in
hilbench may open a session like that. :class:`ZenohEndpoints` names exactly where a session
listens and connects, :func:`open_session` builds a ``zenoh.Config`` from it with multicast
scouting and gossip disabled and nothing else left to chance.

Topology used across the bench (verified with three processes on zenoh 1.10): one *hub* session
listens as a ``peer``; every other session connects to it as a ``client``. A peer hub routes
between its clients, so two clients that only know the hub still reach each other; two *peers*
that both connect to a peer hub do not (with gossip off there is no peer-to-peer routing).
:meth:`ZenohEndpoints.hub` and :meth:`ZenohEndpoints.join` build the two sides.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable, Mapping, Sequence
from types import MappingProxyType
from typing import Any, Literal

import msgspec
import zenoh

from links.errors import LinkConfigurationError

__all__ = [
    "DEFAULT_ENDPOINT",
    "SessionRole",
    "ZenohEndpoints",
    "ZenohMode",
    "close_session",
    "open_hub_or_join",
    "open_session",
    "subscribe_synced",
    "sync_with_hub",
]

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
"""Where the bench's hub session listens unless a config says otherwise (loopback only)."""

ZenohMode = Literal["peer", "client", "router"]
_MODES: tuple[ZenohMode, ...] = ("peer", "client", "router")

# Keys open_session always sets itself; passing them through ``extra`` would silently undo them.
_RESERVED_PREFIXES = ("mode", "listen", "connect", "scouting")


def _empty_extra() -> Mapping[str, Any]:
    return MappingProxyType({})


class ZenohEndpoints(msgspec.Struct, frozen=True):
    """Where one zenoh session listens and connects.

    ``extra`` maps zenoh config keys (``"transport/link/tls/root_ca_certificate"``,
    ``"access_control"``, ...) to JSON-able values, inserted verbatim for multi-host rigs with
    TLS or access control. Mode, endpoints and scouting are not accepted there.
    """

    mode: ZenohMode = "peer"
    listen: tuple[str, ...] = (DEFAULT_ENDPOINT,)
    connect: tuple[str, ...] = ()
    extra: Mapping[str, Any] = msgspec.field(default_factory=_empty_extra)

    def __post_init__(self) -> None:
        if self.mode not in _MODES:
            raise LinkConfigurationError(
                f"zenoh mode {self.mode!r} is not one of {', '.join(_MODES)}"
            )
        for name in ("listen", "connect"):
            value = getattr(self, name)
            if isinstance(value, str) or not all(isinstance(e, str) and e for e in value):
                raise LinkConfigurationError(
                    f"zenoh {name} must be a sequence of endpoint strings, got {value!r}"
                )
            msgspec.structs.force_setattr(self, name, tuple(value))
        if not self.listen and not self.connect:
            raise LinkConfigurationError("zenoh session needs at least one listen or connect")
        if self.mode == "client" and self.listen:
            raise LinkConfigurationError(
                f"a zenoh client cannot listen (listen={list(self.listen)}); use mode 'peer'"
            )
        for key in self.extra:
            if key.strip("/").startswith(_RESERVED_PREFIXES):
                raise LinkConfigurationError(
                    f"zenoh extra config key {key!r} is reserved: mode, listen, connect and "
                    "scouting are set from the endpoints"
                )
        msgspec.structs.force_setattr(self, "extra", MappingProxyType(dict(self.extra)))

    @classmethod
    def hub(
        cls, endpoint: str = DEFAULT_ENDPOINT, extra: Mapping[str, Any] | None = None
    ) -> ZenohEndpoints:
        """The session others join: a peer listening on ``endpoint`` and connecting nowhere."""
        return cls(mode="peer", listen=(endpoint,), connect=(), extra=extra or {})

    @classmethod
    def join(
        cls, endpoint: str = DEFAULT_ENDPOINT, extra: Mapping[str, Any] | None = None
    ) -> ZenohEndpoints:
        """A session that reaches everything through the hub at ``endpoint`` (client mode)."""
        return cls(mode="client", listen=(), connect=(endpoint,), extra=extra or {})

    @classmethod
    def from_mapping(cls, table: Mapping[str, Any], source: str) -> ZenohEndpoints:
        """Build from a config table (keys ``mode``, ``listen``, ``connect``, ``extra``).

        Errors name ``source`` (file and table) and the offending key.
        """
        known = {"mode", "listen", "connect", "extra"}
        for key in table:
            if key not in known:
                raise LinkConfigurationError(f"{source}: {key}: unknown zenoh setting")
        kwargs: dict[str, Any] = {}
        if "mode" in table:
            kwargs["mode"] = table["mode"]
        for key in ("listen", "connect"):
            if key in table:
                value = table[key]
                if isinstance(value, str):
                    value = [value]
                if not isinstance(value, Sequence):
                    raise LinkConfigurationError(f"{source}: {key}: expected a list of endpoints")
                kwargs[key] = tuple(value)
        if "extra" in table:
            if not isinstance(table["extra"], Mapping):
                raise LinkConfigurationError(f"{source}: extra: expected a table")
            kwargs["extra"] = table["extra"]
        if kwargs.get("mode") == "client" and "listen" not in kwargs:
            kwargs["listen"] = ()  # a client only connects; the default listen is for hubs
        try:
            return cls(**kwargs)
        except LinkConfigurationError as error:
            raise LinkConfigurationError(f"{source}: {error}") from error

    def describe(self) -> str:
        """Short human text for messages: mode and endpoints."""
        parts: list[str] = [self.mode]
        if self.listen:
            parts.append("listen " + ",".join(self.listen))
        if self.connect:
            parts.append("connect " + ",".join(self.connect))
        return " ".join(parts)

    def to_config(self) -> zenoh.Config:
        """The zenoh config: these endpoints only, multicast scouting and gossip off.

        Built whole from JSON5, so no library default (which scouts the LAN) is ever in play.
        """
        document: dict[str, Any] = {}
        for key, value in self.extra.items():
            if not self.listen and key.strip("/").startswith(LISTENER_ONLY_KEYS):
                continue
            _set_path(document, key, value)
        _set_path(document, "mode", self.mode)
        _set_path(document, "scouting/multicast/enabled", False)
        _set_path(document, "scouting/gossip/enabled", False)
        _set_path(document, "listen/endpoints", list(self.listen))
        _set_path(document, "connect/endpoints", list(self.connect))
        try:
            return zenoh.Config.from_json5(json.dumps(document))
        except (zenoh.ZError, TypeError, ValueError) as error:
            raise LinkConfigurationError(
                f"zenoh config for {self.describe()} rejected: {error}"
            ) from error


LISTENER_ONLY_KEYS = (
    "access_control",
    "transport/auth/usrpwd/dictionary_file",
    "transport/link/tls/listen_",
)
"""``extra`` keys that only a listening session (the hub the others join) applies: its TLS
certificate, the credentials it accepts and its access control. A session that only connects
leaves them out: it has nobody to check, and an access-control list there would judge the hub,
whose own identity a member is not told, and deny it everything."""


def _set_path(document: dict[str, Any], key: str, value: Any) -> None:
    """Set ``value`` at the slash-separated ``key`` of a nested dict (zenoh's key syntax)."""
    *parents, leaf = key.split("/")
    node = document
    for part in parents:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise LinkConfigurationError(f"zenoh config key {key!r} crosses the value at {part!r}")
        node = child
    node[leaf] = value


def open_session(endpoints: ZenohEndpoints) -> zenoh.Session:
    """Open a zenoh session on exactly ``endpoints`` with multicast scouting off.

    A port already in use, a malformed endpoint or an unreachable client endpoint raise
    :class:`LinkConfigurationError` naming the endpoints.
    """
    config = endpoints.to_config()
    try:
        return zenoh.open(config)
    except zenoh.ZError as error:
        raise LinkConfigurationError(
            f"cannot open zenoh session ({endpoints.describe()}): {error}"
        ) from error


SessionRole = Literal["hub", "member"]


def open_hub_or_join(
    endpoint: str = DEFAULT_ENDPOINT, extra: Mapping[str, Any] | None = None
) -> tuple[zenoh.Session, SessionRole]:
    """Listen on ``endpoint`` as the hub or, if that fails (address taken), join it as a client.

    The discovery rule without scouting: the first process to claim the address is the hub and
    routes for everyone who joins later. When the hub exits its members keep retrying the
    address and reconnect to whichever process listens there next, but none of them takes over
    the hub role: start the longest-lived process (the bench) first.
    """
    try:
        return open_session(ZenohEndpoints.hub(endpoint, extra)), "hub"
    except LinkConfigurationError as listen_error:
        try:
            return open_session(ZenohEndpoints.join(endpoint, extra)), "member"
        except LinkConfigurationError as join_error:
            raise LinkConfigurationError(
                f"zenoh endpoint {endpoint}: cannot listen ({listen_error}) "
                f"nor connect ({join_error})"
            ) from join_error


def close_session(session: zenoh.Session) -> None:
    """Close ``session`` and everything declared on it; a second close is harmless."""
    with contextlib.suppress(zenoh.ZError):
        session.close()  # type: ignore[no-untyped-call]  # the zenoh stub has no return type


def sync_with_hub(session: zenoh.Session, key_expr: str, timeout_s: float = 2.0) -> None:
    """Return once every declaration made so far on ``session`` has reached its hub.

    A query on ``key_expr/@sync`` (which nothing answers) travels the same ordered link as the
    earlier subscriber declarations, so its final reply proves they arrived: anything published
    after this returns is routed to those subscribers.
    """
    try:
        for _reply in session.get(f"{key_expr}/@sync", timeout=timeout_s):
            pass
    except zenoh.ZError as error:
        raise LinkConfigurationError(f"zenoh sync on {key_expr} failed: {error}") from error


def subscribe_synced(
    session: zenoh.Session,
    key_expr: str,
    callback: Callable[[zenoh.Sample], None],
    what: str,
    *,
    sync_key: str | None = None,
    remote_only: bool = False,
) -> None:
    """Subscribe ``callback`` to ``key_expr`` and return once the hub routes it to us
    (:func:`sync_with_hub` on ``sync_key``, by default ``key_expr``). With ``remote_only``
    the session's own puts are not delivered to ``callback``.

    On failure ``session`` is closed (the caller opened it for this) and the
    ``LinkConfigurationError`` starts with ``what``.
    """
    try:
        origin = zenoh.Locality.REMOTE if remote_only else zenoh.Locality.ANY
        session.declare_subscriber(key_expr, callback, allowed_origin=origin)
        sync_with_hub(session, sync_key or key_expr)
    except (zenoh.ZError, LinkConfigurationError) as error:
        close_session(session)
        raise LinkConfigurationError(f"{what}: {error}") from error
