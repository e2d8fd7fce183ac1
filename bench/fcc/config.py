"""Typed, validated FCC settings: control laws, monitors, redundancy and transient limits.

Inside, every value is SI (rad, rad/s, s). The gearings are "rad of surface per rad/s of body
rate", i.e. seconds, which is numerically the same as the seed's "degrees per degree per
second". The ``[fcc]`` table of a scenario uses degrees and Hz at the edge and is read by
``load_fcc_config``; every error is an ``FccConfigError`` naming the setting (and the file).
"""

from __future__ import annotations

import math
from enum import StrEnum
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import msgspec
from msgspec.structs import replace

from bench.errors import FccConfigError
from bench.fcc.architecture import Architecture
from bench.scenario.toml_table import TomlTable

if TYPE_CHECKING:
    from bench.fcc.heli_config import HeliSasConfig

SENSOR_SIGNALS = ("p", "q", "r")
"""Body rates the lanes vote and monitor (rad/s)."""

SURFACE_AXES = ("eta", "xi", "zeta")
"""The command axes every aircraft has; ``COLLECTIVE_AXES`` adds a helicopter's collective."""
COLLECTIVE_AXES = (*SURFACE_AXES, "collective")


def _invalid(setting: str, problem: str) -> FccConfigError:
    return FccConfigError(f"{setting}: {problem}")


def _check_positive(setting: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise _invalid(setting, f"must be a finite number > 0, got {value!r}")


def _check_non_negative(setting: str, value: float) -> None:
    if not (math.isfinite(value) and value >= 0.0):
        raise _invalid(setting, f"must be a finite number >= 0, got {value!r}")


class ScheduleMode(StrEnum):
    """Gain schedule between breakpoints: linear interpolation, or stepped (hold the gain of
    the highest breakpoint at or below the dynamic pressure). Both clamp at the ends."""

    LINEAR = "linear"
    STEP = "step"


class GainSchedule(msgspec.Struct, frozen=True):
    """Gearing against dynamic pressure: 1 to 3 breakpoints, ``qbar_pa`` strictly increasing."""

    qbar_pa: tuple[float, ...]
    gains_s: tuple[float, ...]
    mode: ScheduleMode = ScheduleMode.LINEAR

    def __post_init__(self) -> None:
        setting = "laws.pitch.schedule"
        if not 1 <= len(self.qbar_pa) <= 3 or len(self.qbar_pa) != len(self.gains_s):
            raise _invalid(setting, "needs 1 to 3 breakpoints, each with qbar_pa and gain")
        for index, (qbar, gain) in enumerate(zip(self.qbar_pa, self.gains_s, strict=True)):
            _check_non_negative(f"{setting}[{index}].qbar_pa", qbar)
            _check_non_negative(f"{setting}[{index}].gain", gain)
        if any(b <= a for a, b in zip(self.qbar_pa, self.qbar_pa[1:], strict=False)):
            raise _invalid(setting, f"qbar_pa must increase strictly, got {self.qbar_pa}")

    @classmethod
    def constant(cls, gain_s: float) -> GainSchedule:
        """One breakpoint: the same gearing at every dynamic pressure."""
        return cls((0.0,), (gain_s,))

    def gain_at(self, qbar_pa: float) -> float:
        """The scheduled gearing (s) at dynamic pressure ``qbar_pa``."""
        points = self.qbar_pa
        if qbar_pa <= points[0]:
            return self.gains_s[0]
        if qbar_pa >= points[-1]:
            return self.gains_s[-1]
        upper = next(i for i, point in enumerate(points) if point > qbar_pa)
        lower = upper - 1
        if self.mode is ScheduleMode.STEP:
            return self.gains_s[lower]
        fraction = (qbar_pa - points[lower]) / (points[upper] - points[lower])
        return self.gains_s[lower] + fraction * (self.gains_s[upper] - self.gains_s[lower])

    def with_gain(self, index: int, gain_s: float) -> GainSchedule:
        """A copy with breakpoint ``index``'s gearing replaced (validated)."""
        if not 0 <= index < len(self.gains_s):
            raise _invalid("laws.pitch.schedule", f"no breakpoint {index}")
        gains = list(self.gains_s)
        gains[index] = gain_s
        return replace(self, gains_s=tuple(gains))


class NotchConfig(msgspec.Struct, frozen=True):
    """Structural notch ``(s² + 2 d ζ ω s + ω²) / (s² + 2 ζ ω s + ω²)``.

    ``freq_rad_s`` is the centre ω, ``width_rad_s`` the bandwidth ``2 ζ ω`` of the pole pair,
    ``depth`` the gain at the centre ``d`` (0 < d < 1; 0.1 is −20 dB).
    """

    freq_rad_s: float
    width_rad_s: float
    depth: float

    def __post_init__(self) -> None:
        _check_positive("notch.freq_rad_s", self.freq_rad_s)
        _check_positive("notch.width_rad_s", self.width_rad_s)
        if not (math.isfinite(self.depth) and 0.0 < self.depth < 1.0):
            raise _invalid("notch.depth", f"must lie strictly between 0 and 1, got {self.depth!r}")


class PitchLawConfig(msgspec.Struct, frozen=True):
    """Pitch rate damper ``eta = delta_pilot − G_q(qbar) q``; ``authority_rad`` limits the SAS
    contribution (0.5° of tailplane is worth ±0.5 g on the combat aircraft)."""

    schedule: GainSchedule = msgspec.field(default_factory=lambda: GainSchedule.constant(0.12))
    authority_rad: float = math.radians(0.5)
    notch: NotchConfig | None = None

    def __post_init__(self) -> None:
        _check_positive("laws.pitch.authority", self.authority_rad)


class RollLawConfig(msgspec.Struct, frozen=True):
    """Roll rate damper ``xi = delta_pilot − G_p p``."""

    gain_s: float = 0.1
    authority_rad: float = math.radians(2.0)
    notch: NotchConfig | None = None

    def __post_init__(self) -> None:
        _check_non_negative("laws.roll.gain", self.gain_s)
        _check_positive("laws.roll.authority", self.authority_rad)


class YawLawConfig(msgspec.Struct, frozen=True):
    """Yaw damper ``zeta = delta_pilot − G_r BP(s) r`` with the band-pass
    ``BP(s) = s / (s + ω_w) · ω_c / (s + ω_c)``: the washout ω_w blocks a steady turn rate, the
    cut-off ω_c removes high-frequency noise, the Dutch-roll frequency sits between them."""

    gain_s: float = 0.5
    washout_rad_s: float = 0.5
    cutoff_rad_s: float = 15.0
    authority_rad: float = math.radians(3.0)
    notch: NotchConfig | None = None

    def __post_init__(self) -> None:
        _check_non_negative("laws.yaw.gain", self.gain_s)
        _check_positive("laws.yaw.washout_rad_s", self.washout_rad_s)
        _check_positive("laws.yaw.cutoff_rad_s", self.cutoff_rad_s)
        _check_positive("laws.yaw.authority", self.authority_rad)
        if self.cutoff_rad_s <= self.washout_rad_s:
            raise _invalid(
                "laws.yaw.cutoff_rad_s",
                f"must be above washout_rad_s = {self.washout_rad_s}, got {self.cutoff_rad_s}",
            )


class ControlLawConfig(msgspec.Struct, frozen=True):
    """The three dampers of one lane."""

    pitch: PitchLawConfig = msgspec.field(default_factory=PitchLawConfig)
    roll: RollLawConfig = msgspec.field(default_factory=RollLawConfig)
    yaw: YawLawConfig = msgspec.field(default_factory=YawLawConfig)
    helicopter: HeliSasConfig | None = None
    """The helicopter SAS (``bench.fcc.heli_sas``) flies instead of the dampers when set."""

    def series_authority(self) -> tuple[float, float, float, float]:
        """The series actuators' strokes ``(eta, xi, zeta, collective)``, rad: the flying
        laws' authorities (a collective stroke of 0 where no law flies the collective)."""
        if self.helicopter is not None:
            heli = self.helicopter
            collective = 0.0 if heli.collective is None else heli.collective.authority_rad
            return (
                heli.pitch.authority_rad,
                heli.roll.authority_rad,
                heli.yaw.authority_rad,
                collective,
            )
        return (self.pitch.authority_rad, self.roll.authority_rad, self.yaw.authority_rad, 0.0)


def _default_thresholds() -> MappingProxyType[str, float]:
    return MappingProxyType({signal: math.radians(3.0) for signal in SENSOR_SIGNALS})


class MonitorConfig(msgspec.Struct, frozen=True):
    """Cross-lane sensor monitor: a lane miscompares when it differs from the voted value (or,
    with two lanes, from the other) by more than ``thresholds_rad_s[signal]``; a failure is
    declared after ``persistence`` consecutive miscompares (a missing sample counts as one).
    ``nz_threshold_g`` is the normal load factor's, monitored where a law flies on it (the
    helicopter's collective law)."""

    thresholds_rad_s: MappingProxyType[str, float] = msgspec.field(
        default_factory=_default_thresholds
    )
    persistence: int = 5
    nz_threshold_g: float = 0.2

    def __post_init__(self) -> None:
        for signal in SENSOR_SIGNALS:
            if signal not in self.thresholds_rad_s:
                raise _invalid(f"monitor.thresholds.{signal}", "missing")
            _check_positive(f"monitor.thresholds.{signal}", self.thresholds_rad_s[signal])
        _check_positive("monitor.nz_threshold_g", self.nz_threshold_g)
        if isinstance(self.persistence, bool) or self.persistence < 1:
            raise _invalid(
                "monitor.persistence", f"must be an integer >= 1, got {self.persistence}"
            )


class OutputMonitorConfig(msgspec.Struct, frozen=True):
    """Output monitor: lane commands against each other (``command_threshold_rad``) and the
    measured surface against a first-order model of the PCU fed with the mechanism's demand
    (``actuator_threshold_rad``, model lag ``actuator_tau_s``), with a persistence count."""

    command_threshold_rad: float = math.radians(1.0)
    actuator_threshold_rad: float = math.radians(2.0)
    actuator_tau_s: float = 0.1
    persistence: int = 5

    def __post_init__(self) -> None:
        _check_positive("output_monitor.command_threshold", self.command_threshold_rad)
        _check_positive("output_monitor.actuator_threshold", self.actuator_threshold_rad)
        _check_non_negative("output_monitor.actuator_tau_s", self.actuator_tau_s)
        if isinstance(self.persistence, bool) or self.persistence < 1:
            raise _invalid(
                "output_monitor.persistence", f"must be an integer >= 1, got {self.persistence}"
            )


class RedundancyConfig(msgspec.Struct, frozen=True):
    """Architecture, monitors, how long a passive failure holds before reversion to manual
    (``passive_hold_s``) and how fast the SAS contribution is faded out then (``fade_s``)."""

    architecture: Architecture = Architecture.TRIPLEX
    monitor: MonitorConfig = msgspec.field(default_factory=MonitorConfig)
    output_monitor: OutputMonitorConfig = msgspec.field(default_factory=OutputMonitorConfig)
    passive_hold_s: float = 0.5
    fade_s: float = 1.0

    def __post_init__(self) -> None:
        _check_non_negative("redundancy.passive_hold_s", self.passive_hold_s)
        _check_non_negative("redundancy.fade_s", self.fade_s)


class TransientLimits(msgspec.Struct, frozen=True):
    """Window after an event over which peaks are taken, and the allowed peak changes."""

    window_s: float = 2.0
    surface_rad: float = math.radians(1.0)
    q_rad_s: float = math.radians(5.0)
    p_rad_s: float = math.radians(10.0)
    r_rad_s: float = math.radians(5.0)
    nz_g: float = 0.5

    def __post_init__(self) -> None:
        _check_positive("transients.window_s", self.window_s)
        for name in ("surface_rad", "q_rad_s", "p_rad_s", "r_rad_s", "nz_g"):
            _check_positive(f"transients.{name}", getattr(self, name))


class FccConfig(msgspec.Struct, frozen=True):
    """Everything the emulated FCC needs."""

    laws: ControlLawConfig = msgspec.field(default_factory=ControlLawConfig)
    redundancy: RedundancyConfig = msgspec.field(default_factory=RedundancyConfig)
    transients: TransientLimits = msgspec.field(default_factory=TransientLimits)


def _file_error(path: Path, key: str, problem: str) -> FccConfigError:
    return FccConfigError(f"{path}: {key}: {problem}")


def load_fcc_config(data: dict[str, Any], path: Path, architecture: str) -> FccConfig:
    """Read a scenario's ``[fcc]`` table (degrees, deg/s, Hz at the edge; see the README).

    ``architecture`` is the scenario's ``redundancy.architecture``. Unknown keys are errors.
    """
    root = TomlTable(path, data, "fcc", _file_error)
    try:
        arch = Architecture(architecture)
    except ValueError as exc:
        raise _file_error(path, "redundancy.architecture", f"unknown {architecture!r}") from exc
    try:
        config = FccConfig(
            laws=_laws(root.table("laws")),
            redundancy=_redundancy(root, arch),
            transients=_transients(root.table("transients")),
        )
    except FccConfigError as exc:
        if str(exc).startswith(str(path)):
            raise
        raise _file_error(path, "fcc", str(exc)) from exc
    root.finish()
    return config


def _notch(parent: TomlTable) -> NotchConfig | None:
    if not parent.has("notch"):
        return None
    table = parent.table("notch")
    notch = NotchConfig(
        freq_rad_s=2.0 * math.pi * table.number("freq_hz", positive=True),
        width_rad_s=2.0 * math.pi * table.number("width_hz", positive=True),
        depth=10.0 ** (-table.number("depth_db", positive=True) / 20.0),
    )
    table.finish()
    return notch


def _laws(table: TomlTable) -> ControlLawConfig:
    defaults = ControlLawConfig()
    pitch = table.table("pitch")
    points = pitch.tables("schedule")
    if points:
        qbars = tuple(point.number("qbar_pa", minimum=0.0) for point in points)
        gains = tuple(point.number("gain", minimum=0.0) for point in points)
        for point in points:
            point.finish()
        mode = ScheduleMode(
            pitch.string("schedule_mode", ScheduleMode.LINEAR, choices=tuple(ScheduleMode))
        )
        schedule = GainSchedule(qbars, gains, mode)
    else:
        schedule = GainSchedule.constant(pitch.number("gain", defaults.pitch.schedule.gains_s[0]))
    pitch_config = PitchLawConfig(
        schedule=schedule,
        authority_rad=math.radians(
            pitch.number("authority_deg", math.degrees(defaults.pitch.authority_rad), positive=True)
        ),
        notch=_notch(pitch),
    )
    pitch.finish()
    roll = table.table("roll")
    roll_config = RollLawConfig(
        gain_s=roll.number("gain", defaults.roll.gain_s, minimum=0.0),
        authority_rad=math.radians(
            roll.number("authority_deg", math.degrees(defaults.roll.authority_rad), positive=True)
        ),
        notch=_notch(roll),
    )
    roll.finish()
    yaw = table.table("yaw")
    yaw_config = YawLawConfig(
        gain_s=yaw.number("gain", defaults.yaw.gain_s, minimum=0.0),
        washout_rad_s=yaw.number("washout_rad_s", defaults.yaw.washout_rad_s, positive=True),
        cutoff_rad_s=yaw.number("cutoff_rad_s", defaults.yaw.cutoff_rad_s, positive=True),
        authority_rad=math.radians(
            yaw.number("authority_deg", math.degrees(defaults.yaw.authority_rad), positive=True)
        ),
        notch=_notch(yaw),
    )
    yaw.finish()
    helicopter = None
    if table.has("helicopter"):
        from bench.fcc.heli_config import heli_sas_config

        helicopter = heli_sas_config(table.table("helicopter"))
    table.finish()
    return ControlLawConfig(pitch_config, roll_config, yaw_config, helicopter)


def _redundancy(root: TomlTable, architecture: Architecture) -> RedundancyConfig:
    defaults = RedundancyConfig()
    monitor = root.table("monitor")
    thresholds = monitor.table("thresholds_dps")
    monitor_config = MonitorConfig(
        thresholds_rad_s=MappingProxyType(
            {
                signal: math.radians(
                    thresholds.number(
                        signal,
                        math.degrees(defaults.monitor.thresholds_rad_s[signal]),
                        positive=True,
                    )
                )
                for signal in SENSOR_SIGNALS
            }
        ),
        persistence=monitor.integer("persistence", defaults.monitor.persistence, minimum=1),
        nz_threshold_g=monitor.number(
            "nz_threshold_g", defaults.monitor.nz_threshold_g, positive=True
        ),
    )
    thresholds.finish()
    monitor.finish()
    output = root.table("output_monitor")
    out_defaults = defaults.output_monitor
    output_config = OutputMonitorConfig(
        command_threshold_rad=math.radians(
            output.number(
                "command_threshold_deg",
                math.degrees(out_defaults.command_threshold_rad),
                positive=True,
            )
        ),
        actuator_threshold_rad=math.radians(
            output.number(
                "actuator_threshold_deg",
                math.degrees(out_defaults.actuator_threshold_rad),
                positive=True,
            )
        ),
        actuator_tau_s=output.number("actuator_tau_s", out_defaults.actuator_tau_s, minimum=0.0),
        persistence=output.integer("persistence", out_defaults.persistence, minimum=1),
    )
    output.finish()
    return RedundancyConfig(
        architecture=architecture,
        monitor=monitor_config,
        output_monitor=output_config,
        passive_hold_s=root.number("passive_hold_s", defaults.passive_hold_s, minimum=0.0),
        fade_s=root.number("fade_s", defaults.fade_s, minimum=0.0),
    )


def _transients(table: TomlTable) -> TransientLimits:
    defaults = TransientLimits()
    limits = TransientLimits(
        window_s=table.number("window_s", defaults.window_s, positive=True),
        surface_rad=math.radians(
            table.number("surface_deg", math.degrees(defaults.surface_rad), positive=True)
        ),
        q_rad_s=math.radians(table.number("q_dps", math.degrees(defaults.q_rad_s), positive=True)),
        p_rad_s=math.radians(table.number("p_dps", math.degrees(defaults.p_rad_s), positive=True)),
        r_rad_s=math.radians(table.number("r_dps", math.degrees(defaults.r_rad_s), positive=True)),
        nz_g=table.number("nz_g", defaults.nz_g, positive=True),
    )
    table.finish()
    return limits
