"""Aircraft description: mass, trim, dimensional derivatives and actuators, loaded from TOML.

Derivatives are dimensional SI with their true body-axis signs (damping derivatives negative,
``Mw`` negative when statically stable), the surface signs of ``plant.state``. Degrees appear
only in the file (``theta0_deg``, ``limit_deg``, ``rate_limit_dps``) and are converted here,
once.

``load_aircraft`` takes a path, or a bare name (no suffix, no separator) that resolves to
``<aircraft_dir>/<name>.toml``. The default folder is ``$HILBENCH_CONFIGS/aircraft`` or the
shipped ``configs/aircraft``; the bench passes its own folder explicitly (``plant`` does not
import ``bench``).
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import msgspec

from plant.errors import AircraftConfigError, ModelError
from plant.state_space_model import StateSpaceModel

if TYPE_CHECKING:
    from plant.jsbsim_model import JsbsimModel

SURFACES = ("eta", "xi", "zeta")
"""Actuator keys: tailplane/elevator, aileron, rudder."""

CONFIGS_ENV = "HILBENCH_CONFIGS"


class MassProperties(msgspec.Struct, frozen=True):
    """Mass (kg) and principal moments of inertia (kg m^2)."""

    m_kg: float
    Ix_kgm2: float
    Iy_kgm2: float
    Iz_kgm2: float


class Trim(msgspec.Struct, frozen=True):
    """Trimmed flight condition the perturbation models linearise about."""

    U0_m_s: float
    W0_m_s: float = 0.0
    theta0_rad: float = 0.0
    rho_kg_m3: float | None = None
    phi0_rad: float = 0.0


class LongitudinalDerivatives(msgspec.Struct, frozen=True):
    """Dimensional longitudinal derivatives, SI, body axes (PHYSICS.md 3.34-3.36)."""

    Xu: float = 0.0
    Xw: float = 0.0
    Zu: float = 0.0
    Zw: float = 0.0
    Zwdot: float = 0.0
    Zq: float = 0.0
    Zeta: float = 0.0
    Mu: float = 0.0
    Mw: float = 0.0
    Mwdot: float = 0.0
    Mq: float = 0.0
    Meta: float = 0.0


class LateralDerivatives(msgspec.Struct, frozen=True):
    """Dimensional lateral derivatives, SI, body axes (PHYSICS.md 3.37-3.39).

    Standard convention: ``v`` positive to starboard, so ``Nv > 0`` is weathercock-stable and
    ``Lv < 0`` is stable dihedral effect.
    """

    Yv: float = 0.0
    Yzeta: float = 0.0
    Lv: float = 0.0
    Lp: float = 0.0
    Lr: float = 0.0
    Lxi: float = 0.0
    Lzeta: float = 0.0
    Nv: float = 0.0
    Np: float = 0.0
    Nr: float = 0.0
    Nxi: float = 0.0
    Nzeta: float = 0.0


class ShortPeriodBook(msgspec.Struct, frozen=True):
    """A stated short-period pitch-rate response ``q/eta = K (1 + T2 s) / (s^2 + A1 s + A2)``."""

    K: float
    T2_s: float
    A1: float
    A2: float


class ActuatorSpec(msgspec.Struct, frozen=True):
    """A PCU: first-order lag ``tau_s`` with position and rate limits (rad, rad/s)."""

    tau_s: float
    limit_rad: float
    rate_limit_rad_s: float


class Aircraft(msgspec.Struct, frozen=True):
    """One aircraft at one flight condition.

    ``longitudinal`` is ``None`` when the file gives the book form ``[short_period]`` instead
    of derivatives (the two are exclusive). ``reference`` is the cited source, if any.
    ``jsbsim`` is set for a JSBSim aircraft file (``plant.jsbsim_model``): the nonlinear model
    the plant flies; the derivatives are then its linearisation at the trim.
    ``state_space`` is set (and ``mass``, ``longitudinal`` and ``short_period`` are ``None``)
    for a model given as matrices (``plant.state_space_model``). ``actuators`` are keyed by
    channel: ``eta``, ``xi``, ``zeta``, and ``collective`` for a model that has one.
    """

    name: str
    source_path: Path
    mass: MassProperties | None
    trim: Trim
    longitudinal: LongitudinalDerivatives | None
    lateral: LateralDerivatives
    short_period: ShortPeriodBook | None
    actuators: Mapping[str, ActuatorSpec]
    reference: str = ""
    jsbsim: JsbsimModel | None = None
    state_space: StateSpaceModel | None = None

    @property
    def has_collective(self) -> bool:
        """Whether the aircraft has a collective actuator (the fourth command channel)."""
        return "collective" in self.actuators

    def require_mass(self) -> MassProperties:
        """``mass``, for the derivative models that need it (a state-space model has none)."""
        if self.mass is None:
            raise ModelError(f"{self.name}: a state-space model has no mass or derivatives")
        return self.mass


def default_aircraft_dir() -> Path:
    """``$HILBENCH_CONFIGS/aircraft`` if set, else the shipped ``configs/aircraft``."""
    override = os.environ.get(CONFIGS_ENV)
    base = Path(override) if override else Path(__file__).resolve().parent.parent / "configs"
    return base / "aircraft"


def _is_name(source: str | Path) -> bool:
    """Whether ``source`` is a bare aircraft name rather than a path."""
    text = str(source)
    return not (isinstance(source, Path) or "/" in text or os.sep in text or text.endswith(".toml"))


def resolve_aircraft_path(source: str | Path, aircraft_dir: Path | None = None) -> Path:
    """A path as given, or a bare name as ``<aircraft_dir>/<name>.toml``."""
    if not _is_name(source):
        return Path(source)
    return (aircraft_dir or default_aircraft_dir()) / f"{source}.toml"


def load_aircraft(source: str | Path, aircraft_dir: Path | None = None) -> Aircraft:
    """Read and validate one aircraft file (see the module docstring for name resolution).

    Raises ``AircraftConfigError`` naming the file and key for an unreadable file, invalid
    TOML, an unknown key, a wrong type, a missing required key or a non-finite value.
    """
    path = resolve_aircraft_path(source, aircraft_dir)
    try:
        with path.open("rb") as handle:
            data = tomllib.load(handle)
    except FileNotFoundError as error:
        raise AircraftConfigError(path, "<file>", _not_found(source, path)) from error
    except OSError as error:
        raise AircraftConfigError(path, "<file>", f"cannot read: {error.strerror}") from error
    except tomllib.TOMLDecodeError as error:
        raise AircraftConfigError(path, "<file>", f"invalid TOML: {error}") from error
    return _parse(path, data)


def _not_found(source: str | Path, path: Path) -> str:
    """Why ``path`` is missing: no such file, or no shipped aircraft of that name."""
    if not _is_name(source):
        return "file not found"
    shipped = ", ".join(sorted(p.stem for p in path.parent.glob("*.toml"))) or "none"
    return f"no aircraft {str(source)!r} in {path.parent} (there: {shipped}; or give a TOML path)"


class _Reader:
    """Validates one file's tables, naming the file and the dotted key on every error."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, problem: str) -> AircraftConfigError:
        return AircraftConfigError(self.path, key, problem)

    def table(self, data: Mapping[str, Any], key: str, *, required: bool) -> dict[str, Any]:
        value = data.get(key)
        if value is None:
            if required:
                raise self.fail(key, "missing required table")
            return {}
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a table, got {type(value).__name__}")
        return value

    def known(self, table: Mapping[str, Any], prefix: str, allowed: tuple[str, ...]) -> None:
        for key in table:
            if key not in allowed:
                raise self.fail(
                    f"{prefix}{key}", f"unknown key (expected one of: {', '.join(allowed)})"
                )

    def number(
        self, table: Mapping[str, Any], prefix: str, key: str, default: float | None = None
    ) -> float:
        dotted = f"{prefix}{key}"
        if key not in table:
            if default is None:
                raise self.fail(dotted, "missing required number")
            return default
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(dotted, f"expected a number, got {type(value).__name__}")
        number = float(value)
        if not math.isfinite(number):
            raise self.fail(dotted, f"expected a finite number, got {value!r}")
        return number

    def positive(self, table: Mapping[str, Any], prefix: str, key: str) -> float:
        number = self.number(table, prefix, key)
        if number <= 0.0:
            raise self.fail(f"{prefix}{key}", f"expected a positive number, got {number!r}")
        return number

    def text(self, data: Mapping[str, Any], key: str, default: str) -> str:
        value = data.get(key, default)
        if not isinstance(value, str):
            raise self.fail(key, f"expected a string, got {type(value).__name__}")
        return value


_TOP_KEYS = (
    "name",
    "reference",
    "mass",
    "trim",
    "longitudinal",
    "lateral",
    "short_period",
    "actuators",
)


def _derivatives(
    reader: _Reader, data: Mapping[str, Any], key: str, cls: type[msgspec.Struct]
) -> Any:
    table = reader.table(data, key, required=True)
    names = cls.__struct_fields__
    reader.known(table, f"{key}.", names)
    return cls(**{name: reader.number(table, f"{key}.", name, 0.0) for name in names})


def read_actuators(reader: _Reader, data: Mapping[str, Any]) -> Mapping[str, ActuatorSpec]:
    """The ``[actuators.eta|xi|zeta]`` PCU tables (the same for every aircraft file kind);
    none at all for a bare airframe (modal analysis needs none; a run asks for them, see
    :func:`require_actuators`), but a table given must give all three."""
    if "actuators" not in data:
        return MappingProxyType({})
    act_t = reader.table(data, "actuators", required=True)
    reader.known(act_t, "actuators.", SURFACES)
    actuators: dict[str, ActuatorSpec] = {}
    for surface in SURFACES:
        prefix = f"actuators.{surface}."
        one = act_t.get(surface)
        if not isinstance(one, dict):
            raise reader.fail(f"actuators.{surface}", "missing required table")
        reader.known(one, prefix, ("tau_s", "limit_deg", "rate_limit_dps"))
        actuators[surface] = ActuatorSpec(
            tau_s=reader.positive(one, prefix, "tau_s"),
            limit_rad=math.radians(reader.positive(one, prefix, "limit_deg")),
            rate_limit_rad_s=math.radians(reader.positive(one, prefix, "rate_limit_dps")),
        )
    return MappingProxyType(actuators)


def require_actuators(aircraft: Aircraft) -> None:
    """``AircraftConfigError`` unless ``aircraft`` has its three PCUs: a run flies the
    surfaces through them (a bare airframe is enough for ``hilbench modes``)."""
    if not aircraft.actuators:
        raise AircraftConfigError(
            aircraft.source_path,
            "actuators",
            "missing required table: a run moves the surfaces through PCUs "
            "([actuators.eta], [actuators.xi], [actuators.zeta]: tau_s, limit_deg, "
            "rate_limit_dps); modal analysis of the bare airframe needs none",
        )


def _parse(path: Path, data: Mapping[str, Any]) -> Aircraft:
    if "state_space" in data:
        from plant.state_space_aircraft import parse_state_space_aircraft

        return parse_state_space_aircraft(path, data)
    reader = _Reader(path)
    if "jsbsim" in data:  # the nonlinear file kind: plant.jsbsim_aircraft
        from plant.jsbsim_aircraft import load_jsbsim_aircraft

        return load_jsbsim_aircraft(reader, data)
    reader.known(data, "", _TOP_KEYS)

    mass_t = reader.table(data, "mass", required=True)
    mass_keys = ("m_kg", "Ix_kgm2", "Iy_kgm2", "Iz_kgm2")
    reader.known(mass_t, "mass.", mass_keys)
    mass = MassProperties(*(reader.positive(mass_t, "mass.", k) for k in mass_keys))

    trim_t = reader.table(data, "trim", required=True)
    reader.known(trim_t, "trim.", ("U0_m_s", "W0_m_s", "theta0_deg", "rho_kg_m3"))
    rho = reader.positive(trim_t, "trim.", "rho_kg_m3") if "rho_kg_m3" in trim_t else None
    trim = Trim(
        U0_m_s=reader.positive(trim_t, "trim.", "U0_m_s"),
        W0_m_s=reader.number(trim_t, "trim.", "W0_m_s", 0.0),
        theta0_rad=math.radians(reader.number(trim_t, "trim.", "theta0_deg", 0.0)),
        rho_kg_m3=rho,
    )

    has_long = "longitudinal" in data
    has_book = "short_period" in data
    if has_long and has_book:
        raise reader.fail("short_period", "give either [longitudinal] or [short_period], not both")
    if not (has_long or has_book):
        raise reader.fail("longitudinal", "missing required table (or a [short_period] table)")
    longitudinal: LongitudinalDerivatives | None = None
    book: ShortPeriodBook | None = None
    if has_long:
        longitudinal = _derivatives(reader, data, "longitudinal", LongitudinalDerivatives)
    else:
        book_t = reader.table(data, "short_period", required=True)
        reader.known(book_t, "short_period.", ("K", "T2_s", "A1", "A2"))
        book = ShortPeriodBook(
            K=reader.number(book_t, "short_period.", "K"),
            T2_s=reader.positive(book_t, "short_period.", "T2_s"),
            A1=reader.number(book_t, "short_period.", "A1"),
            A2=reader.number(book_t, "short_period.", "A2"),
        )
    lateral = _derivatives(reader, data, "lateral", LateralDerivatives)

    actuators = read_actuators(reader, data)

    return Aircraft(
        name=reader.text(data, "name", path.stem),
        source_path=path,
        mass=mass,
        trim=trim,
        longitudinal=longitudinal,
        lateral=lateral,
        short_period=book,
        actuators=actuators,
        reference=reader.text(data, "reference", ""),
    )
