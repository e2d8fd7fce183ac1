"""``[links.mavlink]`` HIL settings: outputs, sensors, GPS, origin, arming; strict like every
other table (unknown keys, bad output numbers, unknown surfaces refused naming file and key);
more than three lanes refused for the HIL link when the scenario is resolved."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from bench.errors import ScenarioError
from bench.paths import configs_dir
from bench.run_description import describe
from bench.scenario.loader import load_scenario
from links.mavlink.hil_outputs import ActuatorChannel, ActuatorChannelMap


def _scenario(tmp_path: Path, mavlink: str, architecture: str = "simplex") -> Path:
    path = tmp_path / "hil.toml"
    path.write_text(
        f'mode = "realtime"\n[redundancy]\narchitecture = "{architecture}"\n'
        f'lanes = "external"\n[links.mavlink]\nhil_enabled = true\n{mavlink}'
    )
    return path


def test_defaults_are_the_px4_sitl_plane_with_every_sensor(tmp_path: Path) -> None:
    settings = load_scenario(_scenario(tmp_path, "")).mavlink
    assert settings.outputs == ActuatorChannelMap()
    assert [c.channel for c in settings.outputs.mapped] == [5, 6, 7, 2]  # controls[] indices
    assert settings.sensors.mag and settings.sensors.baro and settings.sensors.airspeed
    assert settings.gps_hz == 0.0 and settings.arm and settings.origin_alt_m is None
    assert settings.command_url == "udpin:127.0.0.1:14540"


def test_outputs_sensors_gps_and_origin_are_read(tmp_path: Path) -> None:
    text = """hil_mag = false
hil_baro = false
gps_hz = 5
arm = false
arm_timeout_s = 2.5
[links.mavlink.outputs]
1 = { surface = "xi", sign = -1, scale_deg = 15 }
2 = { surface = "xi", scale_deg = 15 }
3 = { surface = "eta" }
4 = { surface = "zeta" }
[links.mavlink.origin]
lat_deg = 52.0
lon_deg = -1.5
alt_m = 3000
field_ned_gauss = [0.19, -0.005, 0.45]
"""
    settings = load_scenario(_scenario(tmp_path, text)).mavlink
    xi = (ActuatorChannel(0, math.radians(15), -1.0), ActuatorChannel(1, math.radians(15)))
    assert settings.outputs.xi == xi
    assert settings.outputs.eta == (ActuatorChannel(2, math.radians(20)),)
    assert settings.outputs.zeta == (ActuatorChannel(3, math.radians(30)),)
    assert not settings.sensors.mag and not settings.sensors.baro and settings.sensors.airspeed
    assert settings.gps_hz == 5.0 and not settings.arm and settings.arm_timeout_s == 2.5
    assert settings.origin.lat_deg == 52.0 and settings.origin_alt_m == 3000.0
    assert settings.origin.field_ned_gauss == (0.19, -0.005, 0.45)


BAD = [
    ("[links.mavlink.outputs]\n0 = { surface = 'eta' }\n", "links.mavlink.outputs.0", "1..16"),
    ("[links.mavlink.outputs]\n17 = { surface = 'eta' }\n", "links.mavlink.outputs.17", "1..16"),
    ("[links.mavlink.outputs]\nleft = { surface = 'xi' }\n", "links.mavlink.outputs.left", "1..16"),
    (
        "[links.mavlink.outputs]\n8 = { surface = 'flap' }\n",
        "links.mavlink.outputs.8.surface",
        "expected one of eta, xi, zeta",
    ),
    (
        "[links.mavlink.outputs]\n8 = { surface = 'eta', gain = 2 }\n",
        "links.mavlink.outputs.8.gain",
        "unknown key",
    ),
    (
        "[links.mavlink.outputs]\n8 = { surface = 'eta', sign = 0.5 }\n",
        "links.mavlink.outputs.8.sign",
        "1 or -1",
    ),
    (
        "[links.mavlink.outputs]\n8 = { surface = 'eta' }\n3 = { surface = 'zeta' }\n",
        "links.mavlink.outputs.xi",
        "surface xi needs 1 or 2 outputs, got 0",
    ),
    (
        "[links.mavlink.outputs]\n1 = { surface = 'xi' }\n2 = { surface = 'xi' }\n"
        "3 = { surface = 'xi' }\n8 = { surface = 'eta' }\n4 = { surface = 'zeta' }\n",
        "links.mavlink.outputs.3",
        "got 3",
    ),
    ("hil_magnetometer = true\n", "links.mavlink.hil_magnetometer", "unknown key"),
    ("gps_hz = -1\n", "links.mavlink.gps_hz", ">= 0"),
    ("[links.mavlink.origin]\nalt = 100\n", "links.mavlink.origin.alt", "unknown key"),
    ("[links.mavlink.origin]\nlat_deg = 95\n", "links.mavlink.origin.lat_deg", "<= 89.9"),
    (
        "[links.mavlink.origin]\nfield_ned_gauss = [0.2, 0.4]\n",
        "links.mavlink.origin.field_ned_gauss",
        "[north, east, down]",
    ),
    ('command_url = "udpin:nohost"\n', "links.mavlink.command_url", "PORT"),
]


@pytest.mark.parametrize(("text", "key", "says"), BAD, ids=[k for _, k, _ in BAD])
def test_a_bad_hil_setting_is_refused_naming_file_and_key(
    tmp_path: Path, text: str, key: str, says: str
) -> None:
    path = _scenario(tmp_path, text)
    with pytest.raises(ScenarioError) as refused:
        load_scenario(path)
    assert refused.value.key == key and refused.value.path == path
    assert says in str(refused.value)


def test_more_than_three_lanes_are_refused_for_the_hil_link(tmp_path: Path) -> None:
    path = _scenario(tmp_path, "", architecture="dual_dual")
    with pytest.raises(ScenarioError) as refused:
        describe(load_scenario(path))
    assert refused.value.key == "links.mavlink.hil_enabled" and refused.value.path == path
    assert "PX4 takes ids 0..2" in str(refused.value) and "4 lanes" in str(refused.value)
    describe(load_scenario(_scenario(tmp_path, "", architecture="triplex")))  # three fit


def test_the_shipped_dual_dual_scenario_is_still_fine_without_hil() -> None:
    describe(load_scenario(configs_dir() / "scenarios" / "dual_dual_failures.toml"))
