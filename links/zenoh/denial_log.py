"""What zenoh's access control refused, counted from zenoh's own log.

An access-control list drops a refused message inside the listening session (the bench's hub)
before any subscriber sees it, so the bench has no callback to count it in. zenoh says so only
in its log: target ``zenoh::net::routing::interceptor::access_control``, a line ``<zid> on
<subject> is unauthorized to Put (ingress) on <key>`` at trace level (zenoh 1.10). zenoh-python
writes its log on the process's file descriptor 1, where the bench's ``--json`` summary goes,
so :class:`DenialLog` points descriptor 1 at a file in the run folder for the run's length,
keeps Python's ``sys.stdout`` on the real standard output, and counts the denial lines.

zenoh's log is configured once per process (later calls change nothing) and ``RUST_LOG``, when
set, replaces the filter given here: in either case the count covers only what zenoh logs.
"""

from __future__ import annotations

import os
import re
import sys
from collections import Counter
from pathlib import Path
from types import TracebackType
from typing import TextIO

import msgspec
import zenoh

ACCESS_CONTROL_TARGET = "zenoh::net::routing::interceptor::access_control"
LOG_FILTER = f"error,{ACCESS_CONTROL_TARGET}=trace"
"""zenoh's errors, and its access-control decisions (the denials are at trace level)."""

_ANSI_ESCAPE = re.compile(r"\x1b\[[0-9;]*m")
_THREAD = re.compile(r"ThreadId\(\d+\)")
_CACHING = re.compile(r"ACL \((?P<flow>ingress|egress)\): caching permissions for `(?P<key>[^`]+)`")
_DECISION = re.compile(
    r"is (?P<verdict>un)?authorized to (?P<action>[A-Za-z/ ]+?) \((?P<flow>ingress|egress)\) "
    r"on (?P<key>\S+)"
)
_WRITES = (("ingress", "Put"), ("ingress", "Delete"))


def access_control_enabled(security: dict[str, object]) -> bool:
    """Whether a run's zenoh security keys switch an access-control list on."""
    access = security.get("access_control")
    return isinstance(access, dict) and access.get("enabled") is True


class Denials(msgspec.Struct, frozen=True):
    """What zenoh's access control refused, read from its log.

    ``refused``: messages refused, each logged (decided then, or by a decision cached earlier),
    by ``"<action> (<flow>) on <key>"``. ``write_denied_keys``: keys a client declared (for a
    publisher, a subscriber, a put: the log does not say which) whose writes zenoh decided,
    then and once, to refuse from that client.
    """

    refused: dict[str, int]
    write_denied_keys: tuple[str, ...]


def read_denials(text: str) -> Denials:
    """The denials in zenoh log ``text``.

    An ``ACL (FLOW): caching permissions for `KEY``` line opens a block of decisions, one per
    action, that zenoh evaluates ahead for that flow and key and caches: on that line's thread,
    for as long as the decisions there are about that flow and key, each action once. Decisions
    outside such blocks, and the ``Using cached result: ...`` lines, are messages.
    """
    refused: Counter[str] = Counter()
    write_denied: set[str] = set()
    blocks: dict[str, tuple[str, str, set[str]]] = {}  # thread -> open block: flow, key, actions
    for line in _ANSI_ESCAPE.sub("", text).splitlines():
        thread_match = _THREAD.search(line)
        thread = thread_match.group(0) if thread_match else ""
        caching = _CACHING.search(line)
        if caching is not None:
            blocks[thread] = (caching["flow"], caching["key"], set())
            continue
        decision = _DECISION.search(line)
        if decision is None:
            continue
        what = f"{decision['action']} ({decision['flow']}) on {decision['key']}"
        block = blocks.get(thread)
        if (
            block is not None
            and "Using cached result" not in line
            and block[:2] == (decision["flow"], decision["key"])
            and decision["action"] not in block[2]
        ):
            block[2].add(decision["action"])
            if decision["verdict"] and (decision["flow"], decision["action"]) in _WRITES:
                write_denied.add(decision["key"])
            continue
        blocks.pop(thread, None)
        if decision["verdict"]:
            refused[what] += 1
    return Denials(dict(refused), tuple(sorted(write_denied)))


class DenialLog:
    """zenoh's log in ``path`` for the length of a ``with`` block, and its denials counted.

    Entered before the run opens its zenoh sessions and left after they close. Processes the
    run starts meanwhile inherit descriptor 1 as well, so what they print goes to the same file.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._saved_fd: int | None = None
        self._saved_stdout: TextIO | None = None

    def __enter__(self) -> DenialLog:
        sys.stdout.flush()
        self._saved_fd = os.dup(1)
        log_fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        try:
            os.dup2(log_fd, 1)
        finally:
            os.close(log_fd)
        self._saved_stdout = sys.stdout
        sys.stdout = open(  # closed in __exit__
            self._saved_fd, "w", encoding="utf-8", buffering=1, closefd=False
        )
        zenoh.init_log_from_env_or(LOG_FILTER)
        return self

    def denials(self) -> Denials:
        """The denials logged so far."""
        return read_denials(self.path.read_text(encoding="utf-8", errors="replace"))

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if self._saved_fd is None or self._saved_stdout is None:
            return
        sys.stdout.flush()
        sys.stdout.close()
        sys.stdout = self._saved_stdout
        os.dup2(self._saved_fd, 1)
        os.close(self._saved_fd)
        self._saved_fd = None
        self._saved_stdout = None
