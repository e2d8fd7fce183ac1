"""zenoh security for a lab network, the documented secure profile: TLS on the bench's
listener, user/password authentication, and an access-control list under which the bench's
identity does everything, monitors may only watch, and nobody else may write ``params``.
All on 127.0.0.1 with a throwaway CA the test makes (trustme)."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import pytest
import trustme
import zenoh

from bench.lanes.parameters import ParameterInbox, ParameterSender, params_key
from bench.paths import configs_dir
from bench.runner.verdict import TIMING_CRITERIA
from bench.scenario.loader import load_scenario
from links.errors import LinkConfigurationError
from links.zenoh.monitor import MonitorPublisher, MonitorSubscriber
from links.zenoh.session import ZenohEndpoints, close_session, open_session

PROFILE = """
[links.zenoh]
listen = ["tls/localhost:{port}"]

[links.zenoh.tls]
certificate = "bench-cert.pem"
private_key = "bench-key.pem"
root_ca = "ca.pem"

[links.zenoh.auth]
user = "bench"
password = "bench-secret"
credentials_file = "users.txt"

[links.zenoh.access_control]
enabled = true
default_permission = "deny"

[[links.zenoh.access_control.rules]]
id = "everything"
permission = "allow"
messages = ["put", "delete", "declare_subscriber", "query", "reply", "declare_queryable"]
key_exprs = ["hilbench/**"]

[[links.zenoh.access_control.rules]]
id = "watch"
permission = "allow"
flows = ["ingress"]
messages = ["declare_subscriber", "query"]
key_exprs = ["hilbench/**", "hilbench/**/@sync"]

[[links.zenoh.access_control.rules]]
id = "be-told"
permission = "allow"
flows = ["egress"]
messages = ["put", "reply"]
key_exprs = ["hilbench/**"]

[[links.zenoh.access_control.subjects]]
id = "the bench"
usernames = ["bench"]

[[links.zenoh.access_control.subjects]]
id = "monitors"
usernames = ["monitor"]

[[links.zenoh.access_control.policies]]
rules = ["everything"]
subjects = ["the bench"]

[[links.zenoh.access_control.policies]]
rules = ["watch", "be-told"]
subjects = ["monitors"]
"""


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


@pytest.fixture
def secure(tmp_path: Path) -> tuple[Path, dict[str, Any], int]:
    """A scenario with the secure profile (its files beside it); its security keys; port."""
    ca = trustme.CA()
    cert = ca.issue_cert("localhost", "127.0.0.1")
    ca.cert_pem.write_to_path(str(tmp_path / "ca.pem"))
    cert.private_key_pem.write_to_path(str(tmp_path / "bench-key.pem"))
    cert.cert_chain_pems[0].write_to_path(str(tmp_path / "bench-cert.pem"))
    (tmp_path / "users.txt").write_text(
        "bench:bench-secret\nmonitor:monitor-secret\nguest:guest-secret\n"
    )
    (tmp_path / "monitor-password").write_text("monitor-secret\n")
    port = _free_port()
    text = (configs_dir() / "scenarios" / "triplex_pitch_sas.toml").read_text()
    path = tmp_path / "secure.toml"
    path.write_text(text + PROFILE.format(port=port))
    return path, load_scenario(path).zenoh.security, port


def _join_when_up(
    endpoints: ZenohEndpoints, bench: subprocess.Popen[str], deadline_s: float = 120.0
) -> zenoh.Session:
    """A session joined to the hub that the starting ``bench`` opens once it is ready."""
    deadline = time.monotonic() + deadline_s
    while True:
        try:
            return open_session(endpoints)
        except LinkConfigurationError:
            if bench.poll() is not None or time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def _as(security: dict[str, Any], user: str | None, password: str | None) -> dict[str, Any]:
    """Another client's keys: the CA only, and its own identity if any."""
    keys: dict[str, Any] = {
        "transport/link/tls/root_ca_certificate": security["transport/link/tls/root_ca_certificate"]
    }
    if user is not None:
        keys["transport/auth/usrpwd/user"] = user
        keys["transport/auth/usrpwd/password"] = password
    return keys


def test_the_profile_is_read_into_zenohs_own_keys(secure: tuple[Path, dict[str, Any], int]) -> None:
    path, security, _ = secure
    assert security["transport/link/tls/listen_certificate"] == str(path.parent / "bench-cert.pem")
    assert security["transport/auth/usrpwd/user"] == "bench"
    assert security["transport/auth/usrpwd/dictionary_file"] == str(path.parent / "users.txt")
    assert security["access_control"]["default_permission"] == "deny"


def test_with_tls_a_plain_tcp_client_or_one_without_credentials_cannot_connect(
    secure: tuple[Path, dict[str, Any], int],
) -> None:
    _, security, port = secure
    with MonitorPublisher("secure", f"tls/localhost:{port}", extra=security):
        with pytest.raises(LinkConfigurationError):
            open_session(ZenohEndpoints.join(f"tcp/127.0.0.1:{port}"))
        with pytest.raises(LinkConfigurationError):
            open_session(ZenohEndpoints.join(f"tls/localhost:{port}", _as(security, None, None)))
        with pytest.raises(LinkConfigurationError):
            wrong = _as(security, "monitor", "guessed")
            open_session(ZenohEndpoints.join(f"tls/localhost:{port}", wrong))
        allowed = open_session(
            ZenohEndpoints.join(f"tls/localhost:{port}", _as(security, "monitor", "monitor-secret"))
        )
        close_session(allowed)


def test_a_monitor_may_watch_but_its_params_writes_change_nothing(
    secure: tuple[Path, dict[str, Any], int],
) -> None:
    _, security, port = secure
    endpoint = f"tls/localhost:{port}"
    monitor_keys = _as(security, "monitor", "monitor-secret")
    with ExitStack() as stack:
        bench = stack.enter_context(
            MonitorPublisher("secure", endpoint, extra=security, max_rate_hz=0.0)
        )
        lane = ParameterInbox(endpoint, "secure", security)  # a lane process's end
        stack.callback(lane.close)
        sender = stack.enter_context(ParameterSender(endpoint, "secure", security))
        watcher = stack.enter_context(
            MonitorSubscriber(ZenohEndpoints.join(endpoint, monitor_keys), "secure")
        )
        intruder = open_session(ZenohEndpoints.join(endpoint, monitor_keys))
        try:
            intruder.put(params_key("secure"), b'{"name": "SAS_Q_GAIN1", "value": 0.0}')
            sender.send("SAS_Q_GAIN1", 0.2)  # the bench's own change goes through
            bench.timing({"cycles": 1})
            heard = watcher.wait_for(lambda m: m.topic == "timing", 30.0)
            deadline = time.monotonic() + 30.0
            changes: list[tuple[str, float]] = []
            while not changes and time.monotonic() < deadline:
                changes = lane.take()
                time.sleep(0.05)
            time.sleep(0.5)  # the intruder's put, sent first, had every chance to arrive
            changes += lane.take()
        finally:
            close_session(intruder)
    assert heard is not None  # the monitor watches
    assert changes == [("SAS_Q_GAIN1", 0.2)]  # only the bench's identity writes params
    assert lane.invalid == 0


def test_a_client_the_acl_names_nowhere_may_connect_but_neither_watch_nor_write(
    secure: tuple[Path, dict[str, Any], int],
) -> None:
    """``guest`` has valid credentials but no policy: the default ``deny`` keeps its
    subscription from being served and drops its puts, while a monitor beside it watches."""
    _, security, port = secure
    endpoint = f"tls/localhost:{port}"
    with ExitStack() as stack:
        bench = stack.enter_context(
            MonitorPublisher("secure", endpoint, extra=security, max_rate_hz=0.0)
        )
        lane = ParameterInbox(endpoint, "secure", security)
        stack.callback(lane.close)
        watcher = stack.enter_context(
            MonitorSubscriber(
                ZenohEndpoints.join(endpoint, _as(security, "monitor", "monitor-secret")), "secure"
            )
        )
        guest = stack.enter_context(
            MonitorSubscriber(
                ZenohEndpoints.join(endpoint, _as(security, "guest", "guest-secret")), "secure"
            )
        )
        guest_session = open_session(
            ZenohEndpoints.join(endpoint, _as(security, "guest", "guest-secret"))
        )
        stack.callback(close_session, guest_session)
        guest_session.put(params_key("secure"), b'{"name": "SAS_Q_GAIN1", "value": 0.0}')
        for cycle in range(1, 6):
            bench.timing({"cycles": cycle})
        heard = watcher.wait_for(lambda m: m.payload.get("cycles") == 5, 30.0)
        time.sleep(1.0)  # the guest's copies, were they routed, had every chance to arrive
        changes = lane.take()
    assert heard is not None  # the monitor watches
    assert guest.received == 0  # the guest's subscription is not served
    assert changes == []  # and its write changed nothing


def test_the_secure_profiles_run_passes_and_is_watched_by_a_monitor(
    secure: tuple[Path, dict[str, Any], int], tmp_path: Path
) -> None:
    """A real-time run under the profile (low rates, judged on what it does, not on the
    host's timing), watched by a monitor with its own identity, which also tries to write on
    ``params`` meanwhile: the run carries on as the plain one does."""
    path, security, port = secure
    text = path.read_text()
    for old, new in (
        ("plant_hz = 1000", "plant_hz = 200"),
        ("ahrs_hz = 200", "ahrs_hz = 100"),
        ("fcc_hz = 200", "fcc_hz = 100"),
        ("compare_without_sas = true", ""),
    ):
        text = text.replace(old, new)
    path.write_text(text)
    base = [sys.executable, "-m", "bench.cli"]
    bench = subprocess.Popen(
        [
            *base,
            "run",
            str(path),
            "--duration",
            "8",
            "--force",
            "--on-overload",
            "continue",
            "--no-report",
            "--no-mavlink",
            "--json",
            "--out",
            str(tmp_path / "run"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    watcher = subprocess.Popen(  # joins when the bench's hub is up
        [
            *base,
            "monitor",
            "--connect",
            f"tls/localhost:{port}",
            "--once",
            "--duration",
            "60",
            "--tls-ca",
            str(tmp_path / "ca.pem"),
            "--user",
            "monitor",
            "--password-file",
            str(tmp_path / "monitor-password"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        monitor_keys = _as(security, "monitor", "monitor-secret")
        intruder = _join_when_up(ZenohEndpoints.join(f"tls/localhost:{port}", monitor_keys), bench)
        write = b'{"name": "SAS_Q_GAIN1", "value": 0.0}'
        intruder.put(params_key("triplex_pitch_sas"), write)  # refused, logged as it comes
        publisher = intruder.declare_publisher(params_key("triplex_pitch_sas"))
        publisher.put(write)  # refused by the decision zenoh cached at the declaration
        publisher.undeclare()
        close_session(intruder)
        watched_out, watched_err = watcher.communicate(timeout=120)
        out, err = bench.communicate(timeout=300)
    finally:
        for process in (bench, watcher):
            if process.poll() is None:
                process.kill()
    assert bench.returncode in (0, 1), err[-3000:]
    summary = json.loads(out)  # zenoh's own log went to the run folder, not into the JSON
    assert summary["sim_time_s"] == pytest.approx(8.0)
    refused = f"Put (ingress) on {params_key('triplex_pitch_sas')}"
    zenoh_summary = summary["zenoh"]
    # the intruder's put, and its publisher's (refused by a decision zenoh cached when the key
    # was declared) when the client sent it: nothing else was refused
    assert list(zenoh_summary["denied_by"]) == [refused]
    assert 1 <= zenoh_summary["denied"] <= 2
    assert f"x {refused}" in err  # and said
    assert params_key("triplex_pitch_sas") in zenoh_summary["write_denied_keys"]
    assert "unauthorized" in (tmp_path / "run" / "zenoh.log").read_text()
    assert not [
        c for c in summary["criteria"] if not c["passed"] and c["name"] not in TIMING_CRITERIA
    ]
    assert watcher.returncode == 0, watched_err[-2000:]
    assert "triplex_pitch_sas" in watched_out
