"""Reading zenoh 1.10's access-control log: refused messages counted, the permissions zenoh
evaluates ahead for a declared key not mistaken for messages. The lines are zenoh's own
format (colours included), as a secure-profile run wrote them; the run itself is tested in
``test_zenoh_security.py``."""

from __future__ import annotations

from links.zenoh.denial_log import access_control_enabled, read_denials

_PREFIX = (
    "\x1b[2m2026-12-18T07:07:27.327040Z\x1b[0m \x1b[35mTRACE\x1b[0m rx-1 ThreadId({thread}) "
    "\x1b[2mzenoh::net::routing::interceptor::access_control\x1b[0m\x1b[2m:\x1b[0m "
)
_WHO = "be39 on Interface(lo)+Username(monitor)+Transport(Tls)+be39 "
PARAMS = "hilbench/demo/params"


def _line(text: str, thread: int = 10) -> str:
    return _PREFIX.format(thread=thread) + text


def _decision(verdict: str, action: str, flow: str, key: str, thread: int = 10) -> str:
    return _line(f"{_WHO}is {verdict} to {action} ({flow}) on {key}", thread)


def _caching(flow: str, key: str, thread: int = 10) -> str:
    return _line(f"ACL ({flow}): caching permissions for `{key}` ...", thread)


def test_a_refused_put_is_counted_and_allowed_traffic_is_not() -> None:
    log = [
        _decision("authorized", "Put", "egress", "hilbench/demo/timing"),
        _decision("unauthorized", "Put", "ingress", PARAMS),
        _decision("unauthorized", "Put", "ingress", PARAMS),
        _decision("unauthorized", "Query", "ingress", "hilbench/*/@sync"),
    ]
    denials = read_denials("\n".join(log))
    assert denials.refused == {
        f"Put (ingress) on {PARAMS}": 2,
        "Query (ingress) on hilbench/*/@sync": 1,
    }
    assert denials.write_denied_keys == ()


def test_permissions_cached_for_a_declared_key_are_not_messages_but_later_refusals_are() -> None:
    log = [
        _caching("ingress", PARAMS),
        _decision("authorized", "Query", "ingress", PARAMS),
        _decision("unauthorized", "Put", "ingress", PARAMS),
        _decision("unauthorized", "Delete", "ingress", PARAMS),
        _decision("unauthorized", "Put", "ingress", "hilbench/other", thread=11),  # elsewhere
        _caching("egress", PARAMS),
        _decision("unauthorized", "Delete", "egress", PARAMS),
        # after the egress block: the put that made zenoh cache, on the ingress flow
        _decision("unauthorized", "Put", "ingress", PARAMS),
        _line(f"Using cached result: {_WHO}is unauthorized to Put (ingress) on {PARAMS}"),
    ]
    denials = read_denials("\n".join(log))
    other = "Put (ingress) on hilbench/other"
    assert denials.refused == {f"Put (ingress) on {PARAMS}": 2, other: 1}
    assert denials.write_denied_keys == (PARAMS,)


def test_a_block_takes_each_action_once() -> None:
    """A second decision for an action already in the open block is a message."""
    log = [
        _caching("ingress", PARAMS),
        _decision("unauthorized", "Put", "ingress", PARAMS),
        _decision("unauthorized", "Put", "ingress", PARAMS),
    ]
    assert read_denials("\n".join(log)).refused == {f"Put (ingress) on {PARAMS}": 1}


def test_only_an_enabled_access_control_list_switches_the_log_on() -> None:
    assert access_control_enabled({"access_control": {"enabled": True}})
    assert not access_control_enabled({"access_control": {"enabled": False}})
    assert not access_control_enabled({"transport/auth/usrpwd/user": "bench"})
