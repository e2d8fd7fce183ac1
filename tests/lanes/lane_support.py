"""Helpers of the lane-process tests: free loopback ports, process checks, AHRS samples.

A plain module (imported by name) rather than ``conftest``: several test folders have a
conftest, and ``from lane_support import`` would pick whichever pytest imported last.
"""

from __future__ import annotations

import os
import socket

from plant.state import AhrsSample

SAMPLE_PERIOD_S = 0.005


def free_tcp_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
    return port


def process_gone(pid: int) -> bool:
    """True when no process ``pid`` exists any more (reaped; a zombie still counts as there)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def level_sample(lane: str, seq: int, q_rad_s: float = 0.0) -> AhrsSample:
    """Sample ``seq`` of ``lane`` in level flight at 1 g, pitching at ``q_rad_s``."""
    return AhrsSample(
        lane=lane,
        seq=seq,
        t_s=seq * SAMPLE_PERIOD_S,
        p=0.0,
        q=q_rad_s,
        r=0.0,
        ax=0.0,
        ay=0.0,
        az=-9.80665,
        phi=0.0,
        theta=0.0,
        psi=0.0,
        beta=0.0,
        quaternion=(1.0, 0.0, 0.0, 0.0),
    )
