"""Load and validate scenario TOML files (``configs/scenarios/*.toml``).

Degrees, g and deg/s in the file; SI in the returned :class:`Scenario`. Every error is a
``ScenarioError`` naming the file and the dotted key, which the CLI turns into exit code 2.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from bench.errors import ScenarioError
from bench.paths import configs_dir
from bench.scenario.faults import (
    PROCESS_FAULT_KINDS,
    SENSOR_FAULT_KINDS,
    FaultKind,
    ScheduledFault,
)
from bench.scenario.hil_settings import mavlink_settings
from bench.scenario.model import (
    CanSettings,
    Criteria,
    FoxgloveSettings,
    LaneHosting,
    OverloadAction,
    Rates,
    RecordingSettings,
    RunMode,
    Scenario,
    TimingSettings,
    ZenohSettings,
)
from bench.scenario.pilot_inputs import Axis, PilotInput, WaveformKind
from bench.scenario.rotor_vibration import rotor_vibration
from bench.scenario.toml_table import TomlTable, read_toml
from plant.ahrs import AhrsLaneConfig
from plant.state import GRAVITY_M_S2

ARCHITECTURES = ("simplex", "duplex", "dual_dual", "triplex")
DEFAULT_SCENARIO = "triplex_pitch_sas"

_SIGNAL_SCALE = {
    # signal name -> factor from the file's unit (deg/s, deg, g) to SI
    "p": math.radians(1.0),
    "q": math.radians(1.0),
    "r": math.radians(1.0),
    "phi": math.radians(1.0),
    "theta": math.radians(1.0),
    "psi": math.radians(1.0),
    "beta": math.radians(1.0),
    "ax": GRAVITY_M_S2,
    "ay": GRAVITY_M_S2,
    "az": GRAVITY_M_S2,
    "*": 1.0,
}


def scenario_path(name_or_path: str | Path) -> Path:
    """A path as given, or a shipped scenario name resolved in ``configs/scenarios``
    (``ScenarioError`` listing the shipped names when there is no such one)."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" or candidate.exists() or len(candidate.parts) > 1:
        return candidate
    folder = configs_dir() / "scenarios"
    path = folder / f"{candidate}.toml"
    if not path.is_file():
        shipped = ", ".join(sorted(p.stem for p in folder.glob("*.toml"))) or "none"
        raise ScenarioError(
            path,
            "<file>",
            f"no scenario {str(candidate)!r} in {folder} (there: {shipped}; or give a TOML path)",
        )
    return path


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Read, validate and convert one scenario file."""
    path = scenario_path(name_or_path)
    return scenario_from_data(path, read_toml(path))


def scenario_from_data(path: Path, data: dict[str, Any]) -> Scenario:
    """Validate and convert a parsed scenario (``path`` names it in errors): the loader of a
    file, and of a campaign's runs, which exist as data only."""
    root = TomlTable(path, data)
    name = root.string("name", path.stem)
    description = root.string("description", "")
    aircraft = root.string("aircraft", "combat_book")
    mode = RunMode(root.string("mode", RunMode.LOCKSTEP, choices=tuple(RunMode)))
    duration_s = root.number("duration_s", 10.0, positive=True)
    seed = root.integer("seed", 0, minimum=0)
    compare_without_sas = root.boolean("compare_without_sas", False)

    redundancy = root.table("redundancy")
    architecture = redundancy.string("architecture", "triplex", choices=ARCHITECTURES)
    lanes = LaneHosting(redundancy.string("lanes", LaneHosting.INLINE, choices=tuple(LaneHosting)))
    redundancy.finish()

    rates = _rates(root.table("rates"))
    links = root.table("links")
    can = _can(links.table("can"))
    mavlink = mavlink_settings(links.table("mavlink"))
    zenoh = _zenoh(links.table("zenoh"))
    foxglove = _foxglove(links.table("foxglove"))
    links.finish()

    inputs = tuple(_pilot_input(table) for table in root.tables("inputs"))
    faults = tuple(_fault(table, duration_s, lanes) for table in root.tables("faults"))
    criteria = _criteria(root.table("criteria"))
    timing = _timing(root.table("timing"))
    fcc = root.table("fcc").raw()
    ahrs = _ahrs(root.table("ahrs"))
    recording = _recording(root.table("recording"))
    root.finish()
    return Scenario(
        name=name,
        path=path,
        description=description,
        aircraft=aircraft,
        mode=mode,
        duration_s=duration_s,
        seed=seed,
        architecture=architecture,
        lanes=lanes,
        rates=rates,
        can=can,
        mavlink=mavlink,
        zenoh=zenoh,
        criteria=criteria,
        timing=timing,
        inputs=inputs,
        faults=faults,
        compare_without_sas=compare_without_sas,
        fcc=fcc,
        ahrs=ahrs,
        foxglove=foxglove,
        recording=recording,
    )


def _rates(table: TomlTable) -> Rates:
    defaults = Rates()
    plant_hz = table.number("plant_hz", defaults.plant_hz, positive=True)
    values = {"plant_hz": plant_hz}
    for key in ("ahrs_hz", "fcc_hz", "telemetry_hz", "record_hz", "monitor_hz"):
        rate = table.number(key, getattr(defaults, key), positive=True, maximum=plant_hz)
        ratio = plant_hz / rate
        if abs(ratio - round(ratio)) > 1e-9:
            table.fail(key, f"must divide plant_hz = {plant_hz:g} exactly, got {rate:g}")
        values[key] = rate
    table.finish()
    return Rates(**values)


def _can(table: TomlTable) -> CanSettings:
    defaults = CanSettings()
    settings = CanSettings(
        interface=table.string("interface", defaults.interface),
        channel_prefix=table.string("channel_prefix", defaults.channel_prefix),
        channels=_channels(table),
        options=table.table("options").raw(),
        lane_options=_lane_options(table),
        bitrate=table.integer("bitrate", defaults.bitrate, minimum=10_000),
        log_formats=table.strings("log_formats", defaults.log_formats),
    )
    for fmt in settings.log_formats:
        if fmt not in ("log", "asc", "blf"):
            table.fail("log_formats", f"unknown log format {fmt!r} (expected log, asc or blf)")
    table.finish()
    return settings


def _channels(table: TomlTable) -> dict[str, str]:
    """``channels = { A = "...", ... }``: a lane name to a channel string."""
    raw = table.table("channels").raw()
    for lane, channel in raw.items():
        if not isinstance(channel, str) or not channel:
            table.fail(f"channels.{lane}", f"expected a channel name, got {channel!r}")
    return {str(lane): str(channel) for lane, channel in raw.items()}


def _lane_options(table: TomlTable) -> dict[str, dict[str, Any]]:
    """``[links.can.lane_options] A = { port = 43001 }``: bus keyword arguments per lane."""
    raw = table.table("lane_options").raw()
    for lane, options in raw.items():
        if not isinstance(options, dict):
            table.fail(f"lane_options.{lane}", f"expected a table, got {options!r}")
    return {str(lane): dict(options) for lane, options in raw.items()}


def _zenoh(table: TomlTable) -> ZenohSettings:
    defaults = ZenohSettings()
    settings = ZenohSettings(
        enabled=table.boolean("enabled", defaults.enabled),
        listen=table.strings("listen", defaults.listen),
        connect=table.strings("connect", defaults.connect),
        security=_zenoh_security(table),
    )
    table.finish()
    return settings


_ZENOH_TLS = {
    "certificate": "transport/link/tls/listen_certificate",
    "private_key": "transport/link/tls/listen_private_key",
    "root_ca": "transport/link/tls/root_ca_certificate",
}
"""``[links.zenoh.tls]`` keys (files) and the zenoh configuration key each sets."""
_ZENOH_AUTH = {
    "user": "transport/auth/usrpwd/user",
    "password": "transport/auth/usrpwd/password",
}


def _zenoh_security(table: TomlTable) -> dict[str, Any]:
    """TLS, user/password authentication and access control for zenoh's own configuration
    (paths relative to the scenario file; every file must exist)."""
    config: dict[str, Any] = {}
    folder = table.path.parent
    tls = table.table("tls")
    for key, zenoh_key in _ZENOH_TLS.items():
        value = tls.optional_string(key)
        if value is not None:
            path = (folder / value).resolve()
            if not path.is_file():
                tls.fail(key, f"no such file: {path}")
            config[zenoh_key] = str(path)
    tls.finish()
    listens = [zenoh_key in config for zenoh_key in list(_ZENOH_TLS.values())[:2]]
    if any(listens) and not all(listens):
        table.fail("tls", "certificate and private_key go together (the listener's TLS)")
    auth = table.table("auth")
    identity = {key: auth.optional_string(key) for key in _ZENOH_AUTH}
    if (identity["user"] is None) != (identity["password"] is None):
        auth.fail("user", "user and password go together (the bench's own identity)")
    for key, value in identity.items():
        if value is not None:
            config[_ZENOH_AUTH[key]] = value
    credentials = auth.optional_string("credentials_file")
    if credentials is not None:
        path = (folder / credentials).resolve()
        if not path.is_file():
            auth.fail("credentials_file", f"no such file: {path}")
        config["transport/auth/usrpwd/dictionary_file"] = str(path)
    auth.finish()
    access = table.table("access_control").raw()
    if access:
        config["access_control"] = access
    return config


def _foxglove(table: TomlTable) -> FoxgloveSettings:
    """``[links.foxglove]``: the live Foxglove server (enabled, host, port)."""
    defaults = FoxgloveSettings()
    settings = FoxgloveSettings(
        enabled=table.boolean("enabled", defaults.enabled),
        host=table.string("host", defaults.host),
        port=table.integer("port", defaults.port, minimum=0),
    )
    if settings.port > 65535:
        table.fail("port", f"expected a TCP port up to 65535, got {settings.port}")
    table.finish()
    return settings


def _recording(table: TomlTable) -> RecordingSettings:
    """``[recording]``: ``mcap = false`` leaves ``run.mcap`` out of the run folder."""
    settings = RecordingSettings(mcap=table.boolean("mcap", RecordingSettings().mcap))
    table.finish()
    return settings


def _pilot_input(table: TomlTable) -> PilotInput:
    axis = Axis(table.string("axis", choices=tuple(Axis)))
    kind = WaveformKind(table.string("kind", choices=tuple(WaveformKind)))
    duration = table.optional_number("duration_s", positive=True)
    if kind is not WaveformKind.STEP and duration is None:
        table.fail("duration_s", f"a {kind} input needs a duration")
    pilot_input = PilotInput(
        axis=axis,
        kind=kind,
        start_s=table.number("start_s", 0.0, minimum=0.0),
        amplitude_rad=math.radians(table.number("amplitude_deg")),
        duration_s=duration,
        f0_hz=table.number("f0_hz", 0.1, positive=True),
        f1_hz=table.number("f1_hz", 2.0, positive=True),
    )
    table.finish()
    return pilot_input


def _fault(table: TomlTable, run_duration_s: float, hosting: LaneHosting) -> ScheduledFault:
    kind = FaultKind(table.string("kind", choices=tuple(FaultKind)))
    if kind in PROCESS_FAULT_KINDS and hosting is not LaneHosting.PROCESS:
        table.fail("kind", f'{kind} needs lane processes ([redundancy] lanes = "process")')
    t_s = table.number("t_s", minimum=0.0)
    if t_s > run_duration_s:
        table.fail("t_s", f"fault at {t_s:g} s is after the end of the run ({run_duration_s:g} s)")
    lane = table.string("lane")
    signal = table.string("signal", "*", choices=tuple(_SIGNAL_SCALE))
    magnitude = table.number("magnitude", 0.0)
    if kind in SENSOR_FAULT_KINDS and kind is not FaultKind.DELAY:
        magnitude *= _SIGNAL_SCALE[signal]
    if kind is FaultKind.GARBAGE_FRAMES and magnitude < 0.0:
        table.fail("magnitude", f"garbage_frames needs a rate >= 0 frames/s, got {magnitude:g}")
    if kind is FaultKind.LANE_SLOW_CLOCK and not magnitude > 0.0:
        table.fail("magnitude", f"lane_slow_clock needs a clock rate > 0, got {magnitude:g}")
    fault = ScheduledFault(
        t_s=t_s,
        lane=lane,
        kind=kind,
        signal=signal,
        magnitude=magnitude,
        duration_s=table.optional_number("duration_s", positive=True),
    )
    table.finish()
    return fault


def _criteria(table: TomlTable) -> Criteria:
    def maybe_int(key: str) -> int | None:
        return table.integer(key, minimum=0) if table.has(key) else None

    criteria = Criteria(
        min_damping=table.optional_number("min_damping"),
        max_damping=table.optional_number("max_damping"),
        max_transient_surface_deg=table.optional_number("max_transient_surface_deg"),
        max_transient_q_dps=table.optional_number("max_transient_q_dps"),
        max_transient_nz_g=table.optional_number("max_transient_nz_g"),
        max_detection_time_s=table.optional_number("max_detection_time_s", positive=True),
        max_overruns=maybe_int("max_overruns"),
        max_overrun_fraction=_fraction(table, "max_overrun_fraction"),
        max_lateness_periods=table.optional_number("max_lateness_periods", positive=True),
        max_latency_p99_us=table.optional_number("max_latency_p99_us", positive=True),
        max_rotor_harmonic_cmd_deg=table.optional_number(
            "max_rotor_harmonic_cmd_deg", positive=True
        ),
        min_rotor_harmonic_cmd_deg=table.optional_number(
            "min_rotor_harmonic_cmd_deg", positive=True
        ),
        damping_signal=table.string("damping_signal", "q", choices=("q", "p", "r")),
        damping_window_s=table.number("damping_window_s", 3.0, positive=True),
        damping_settle_s=table.number("damping_settle_s", 0.5, minimum=0.0),
        expect_events=table.strings("expect_events", ()),
        forbid_events=table.strings("forbid_events", ()),
    )
    table.finish()
    return criteria


def _fraction(table: TomlTable, key: str) -> float | None:
    """An optional number from 0 to 1."""
    if not table.has(key):
        return None
    return table.number(key, minimum=0.0, maximum=1.0)


def _timing(table: TomlTable) -> TimingSettings:
    """``[timing]``: the capacity check's load limit and what an overloaded run does."""
    defaults = TimingSettings()
    settings = TimingSettings(
        max_load=table.number("max_load", defaults.max_load, positive=True, maximum=1.0),
        on_overload=OverloadAction(
            table.string("on_overload", defaults.on_overload, choices=tuple(OverloadAction))
        ),
        max_behind_s=table.number("max_behind_s", defaults.max_behind_s, positive=True),
        pin_loop=table.boolean("pin_loop", defaults.pin_loop),
        loop_cpu=table.optional_integer("loop_cpu", minimum=0),
        busy_wait=table.boolean("busy_wait", defaults.busy_wait),
    )
    table.finish()
    return settings


def _ahrs(table: TomlTable) -> AhrsLaneConfig:
    """The AHRS lanes' error model; degrees and g in the file, SI in the config."""
    defaults = AhrsLaneConfig()
    deg, g = math.radians(1.0), GRAVITY_M_S2

    def scaled(key: str, default_si: float, scale: float) -> float:
        return table.number(key, default_si / scale, minimum=0.0) * scale

    config = AhrsLaneConfig(
        rate_noise_rad_s=scaled("rate_noise_dps", defaults.rate_noise_rad_s, deg),
        accel_noise_m_s2=scaled("accel_noise_g", defaults.accel_noise_m_s2, g),
        angle_noise_rad=scaled("angle_noise_deg", defaults.angle_noise_rad, deg),
        vibration_rate_rad_s=scaled("vibration_rate_dps", 0.0, deg),
        vibration_accel_m_s2=scaled("vibration_accel_g", 0.0, g),
        vibration_hz=table.number("vibration_hz", 0.0, minimum=0.0),
        latency_s=table.number("latency_s", 0.0, minimum=0.0),
        rotor=rotor_vibration(table.table("rotor")),
    )
    table.finish()
    return config
