"""Throwaway network namespaces with multicast on loopback: where udp_multicast may run.

The tests and `hilbench bench` run python-can's udp_multicast only inside one of these.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager

from bench.errors import BenchError


class NetnsUnavailableError(BenchError):
    """``ip netns`` cannot be used here (not root, no ``ip``, or the kernel refused)."""


def _ip(*args: str) -> None:
    result = subprocess.run(["ip", *args], capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise NetnsUnavailableError(f"ip {' '.join(args)}: {result.stderr.strip()}")


@contextmanager
def multicast_namespace(name: str) -> Iterator[str]:
    """Create namespace ``name`` (lo up, multicast, 239.0.0.0/8 on lo); delete it afterwards."""
    if shutil.which("ip") is None or os.geteuid() != 0:
        raise NetnsUnavailableError("no ip netns (needs root and iproute2)")
    _ip("netns", "add", name)
    try:
        _ip("netns", "exec", name, "ip", "link", "set", "lo", "up")
        _ip("netns", "exec", name, "ip", "link", "set", "lo", "multicast", "on")
        _ip("netns", "exec", name, "ip", "route", "add", "239.0.0.0/8", "dev", "lo")
        yield name
    finally:
        subprocess.run(["ip", "netns", "delete", name], capture_output=True, check=False)


class NotInNamespaceError(BenchError):
    """Code that opens ``udp_multicast`` buses was started outside a test network namespace."""


def in_own_network_namespace() -> bool:
    """True inside a named network namespace (``ip netns identify`` names it)."""
    try:
        result = subprocess.run(
            ["ip", "netns", "identify"], capture_output=True, text=True, timeout=5, check=False
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return result.returncode == 0 and bool(result.stdout.strip())


def require_own_network_namespace(what: str) -> None:
    """Refuse to open ``udp_multicast`` buses outside a named network namespace: on a host's
    own network the groups would reach the LAN."""
    if not in_own_network_namespace():
        raise NotInNamespaceError(f"{what}: run it inside a test network namespace")
