"""The JSBSim aircraft file kind: a nonlinear model named by a ``[jsbsim]`` table.

A file of this kind names a JSBSim model (``model = "f16"``, one of the models shipped in the
``jsbsim`` package, or a path to a user's own aircraft folder ``<dir>/<name>/<name>.xml``,
relative to the TOML file), the flight condition in SI, the bench's surfaces mapped to the
model's properties with their sign, properties to set before the trim, and the PCUs as for
every aircraft. Loading it opens the model, trims it and linearises it at once
(``plant.jsbsim_linear``): the returned :class:`plant.aircraft.Aircraft` carries the
linearised derivatives (so every linear tool of the bench works on it) and, in its
``jsbsim`` field, the :class:`JsbsimModel` the nonlinear plant flies.

Surface positions are perturbations from the trimmed positions, in the bench's signs
(``plant.state``); ``sign`` converts them to the model's: model position = trim position +
``sign`` * bench position.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import msgspec

if TYPE_CHECKING:
    from plant.aircraft import _Reader
    from plant.jsbsim_linear import Linearisation

JSBSIM_SURFACES = ("eta", "xi", "zeta")
"""The bench's surfaces (tailplane/elevator, aileron, rudder), each mapped to a property."""


class FlightCondition(msgspec.Struct, frozen=True):
    """Level flight at ``altitude_m`` (above sea level) and ``tas_m_s`` or ``mach``."""

    altitude_m: float
    tas_m_s: float | None
    mach: float | None
    heading_deg: float = 0.0


class SurfaceMapping(msgspec.Struct, frozen=True):
    """One bench surface driven onto one model property (rad), ``sign`` = +1 or -1."""

    surface: str
    property: str
    sign: float


class JsbsimSpec(msgspec.Struct, frozen=True):
    """What the file says about the model: where it is, the condition and the mapping."""

    model: str
    """The model's name (its XML file is ``<aircraft_dir>/<model>/<model>.xml``)."""
    aircraft_dir: Path | None
    """The folder holding the model's folder; ``None`` for the ``jsbsim`` package's own."""
    condition: FlightCondition
    surfaces: tuple[SurfaceMapping, ...]
    settings: Mapping[str, float]
    """Properties set before the trim (gear up, engines running, ...), in file order."""


class JsbsimModel(msgspec.Struct, frozen=True):
    """A loaded JSBSim aircraft: its file's spec and its linearisation at the trim."""

    spec: JsbsimSpec
    linearisation: Linearisation


_TOP_KEYS = ("name", "reference", "jsbsim", "condition", "surfaces", "actuators")


def parse_jsbsim_spec(reader: _Reader, data: Mapping[str, Any]) -> JsbsimSpec:
    """The ``[jsbsim]``, ``[condition]`` and ``[surfaces]`` tables, checked for form (the
    model and its properties are checked when the model is opened)."""
    reader.known(data, "", _TOP_KEYS)
    jsb = reader.table(data, "jsbsim", required=True)
    reader.known(jsb, "jsbsim.", ("model", "set"))
    model_text = jsb.get("model")
    if not isinstance(model_text, str) or not model_text.strip():
        raise reader.fail("jsbsim.model", "expected a JSBSim model name or an aircraft folder path")
    model, aircraft_dir = _model_location(reader, model_text.strip())
    settings = _settings(reader, reader.table(jsb, "set", required=False))

    cond = reader.table(data, "condition", required=True)
    reader.known(cond, "condition.", ("altitude_m", "tas_m_s", "mach", "heading_deg"))
    has_tas, has_mach = "tas_m_s" in cond, "mach" in cond
    if has_tas == has_mach:
        raise reader.fail("condition.tas_m_s", "give exactly one of tas_m_s or mach")
    altitude = reader.number(cond, "condition.", "altitude_m")
    if not -500.0 <= altitude <= 30000.0:
        raise reader.fail("condition.altitude_m", f"expected -500 to 30000 m, got {altitude!r}")
    condition = FlightCondition(
        altitude_m=altitude,
        tas_m_s=reader.positive(cond, "condition.", "tas_m_s") if has_tas else None,
        mach=reader.positive(cond, "condition.", "mach") if has_mach else None,
        heading_deg=reader.number(cond, "condition.", "heading_deg", 0.0),
    )

    surf_t = reader.table(data, "surfaces", required=True)
    reader.known(surf_t, "surfaces.", JSBSIM_SURFACES)
    surfaces: list[SurfaceMapping] = []
    for surface in JSBSIM_SURFACES:
        key = f"surfaces.{surface}"
        one = surf_t.get(surface)
        if not isinstance(one, dict):
            raise reader.fail(key, "missing required table")
        reader.known(one, f"{key}.", ("property", "sign"))
        prop = one.get("property")
        if not isinstance(prop, str) or not prop.strip():
            raise reader.fail(f"{key}.property", "expected a JSBSim property name (rad)")
        sign = reader.number(one, f"{key}.", "sign")
        if sign not in (1.0, -1.0):
            raise reader.fail(f"{key}.sign", f"expected 1 or -1, got {sign!r}")
        surfaces.append(SurfaceMapping(surface, prop.strip(), sign))
    for index, mapping in enumerate(surfaces):
        earlier = [s.surface for s in surfaces[:index] if s.property == mapping.property]
        if earlier:
            raise reader.fail(
                f"surfaces.{mapping.surface}.property",
                f"{mapping.property!r} is already mapped to {earlier[0]}",
            )
    return JsbsimSpec(
        model=model,
        aircraft_dir=aircraft_dir,
        condition=condition,
        surfaces=tuple(surfaces),
        settings=MappingProxyType(settings),
    )


def _model_location(reader: _Reader, text: str) -> tuple[str, Path | None]:
    """A shipped model's name, or a user's aircraft folder (relative to the TOML file)."""
    if "/" not in text and "\\" not in text:
        return text, None
    folder = Path(text).expanduser()
    if not folder.is_absolute():
        folder = reader.path.parent / folder
    folder = folder.resolve()
    if not (folder / f"{folder.name}.xml").is_file():
        raise reader.fail(
            "jsbsim.model",
            f"no JSBSim aircraft folder at {folder} (expected {folder.name}/{folder.name}.xml)",
        )
    return folder.name, folder.parent


def _settings(reader: _Reader, table: Mapping[str, Any]) -> dict[str, float]:
    """``[jsbsim.set]``: property = number (booleans allowed for switches)."""
    settings: dict[str, float] = {}
    for prop, value in table.items():
        key = f'jsbsim.set."{prop}"'
        if isinstance(value, bool):
            value = float(value)
        if not isinstance(value, int | float) or not math.isfinite(float(value)):
            raise reader.fail(key, f"expected a finite number, got {value!r}")
        settings[prop] = float(value)
    return settings
