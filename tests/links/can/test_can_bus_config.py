"""Bus factory and ID-map loader: clear errors, safe closing."""

from __future__ import annotations

import uuid
from pathlib import Path

import can
import pytest

from links.can.bus import BusConfig, LaneBuses, lane_bus_configs, open_bus
from links.can.idmap import IdMap, load_id_map
from links.errors import LinkClosedError, LinkConfigurationError


def test_missing_interface_names_it_and_how_to_get_it() -> None:
    with pytest.raises(LinkConfigurationError) as caught:
        open_bus(BusConfig(interface="no_such_can_iface", channel="x"))
    message = str(caught.value)
    assert "no_such_can_iface" in message
    assert "pip install" in message
    assert "virtual" in message


@pytest.mark.skipif(Path("/sys/class/net/vcan9").exists(), reason="vcan9 exists here")
def test_missing_socketcan_channel_gives_the_vcan_recipe() -> None:
    with pytest.raises(LinkConfigurationError) as caught:
        open_bus(BusConfig(interface="socketcan", channel="vcan9"))
    assert "ip link add dev vcan9 type vcan" in str(caught.value)
    assert "socketcan" in str(caught.value)


def test_lane_buses_open_one_bus_per_lane_and_close_twice(id_map: IdMap) -> None:
    prefix = uuid.uuid4().hex[:8]
    configs = {
        lane: BusConfig(channel=f"{prefix}{c.channel}")
        for lane, c in lane_bus_configs(id_map).items()
    }
    buses = LaneBuses(configs)
    assert set(buses) == set(id_map.lanes)
    assert buses.bus("A") is not buses.bus("B")
    buses.close()
    buses.close()
    assert buses.closed
    with pytest.raises(LinkClosedError):
        buses.bus("A")


def test_a_failing_lane_closes_the_ones_already_open() -> None:
    good = BusConfig(channel=uuid.uuid4().hex)
    with pytest.raises(LinkConfigurationError, match="nope"):
        LaneBuses({"A": good, "B": BusConfig(interface="nope")})


def test_bad_id_map_names_the_file_and_the_key(tmp_path: Path, id_map: IdMap) -> None:
    path = tmp_path / "map.toml"
    text = id_map.source.read_text()
    path.write_text(text.replace('unit = "deg/s"', 'unit = "rpm"', 1))
    with pytest.raises(LinkConfigurationError, match=r"map\.toml: signals\[3\]\.unit"):
        load_id_map(path)
    path.write_text(text.replace("id = 311", "id = 300", 1))
    with pytest.raises(LinkConfigurationError, match="ID 300"):
        load_id_map(path)
    path.write_text(text.replace('field = "beta"', 'field = "gamma"', 1))
    with pytest.raises(LinkConfigurationError, match=r"signals\[8\]\.field"):
        load_id_map(path)
    with pytest.raises(LinkConfigurationError, match="cannot read"):
        load_id_map(tmp_path / "absent.toml")


def test_inprocess_bench_buses_take_nothing_from_the_users_python_can_config(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # what ~/.canrc or can.ini would put in can.rc; can.Bus merges it into every bus it opens
    monkeypatch.setitem(can.rc, "receive_own_messages", True)
    config = BusConfig(interface="inprocess", channel="hilbench-test-rc")
    frame = can.Message(arbitration_id=0x12C, data=bytes(8), is_extended_id=False)
    with open_bus(config) as bench_bus:
        bench_bus.send(frame)
        assert bench_bus.recv(0.0) is None  # as configured: not its own frames
    with can.Bus(interface="inprocess", channel="hilbench-test-rc") as user:
        user.send(frame)
        assert user.recv(0.0) is frame  # the same interface through can.Bus takes the setting
