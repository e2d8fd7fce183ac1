"""An ``Aircraft`` from a state-space file (``plant.state_space_model`` describes the format).

Kept apart from ``plant.aircraft`` so that its loader only dispatches here: the
``[trim]`` table of such a file allows hover (``U0_m_s = 0``) and a trim bank
``phi0_deg``, and ``[actuators]`` is keyed by the model's input names, one table per input.
The aircraft's ``actuators`` are keyed by channel: ``eta``, ``xi``, ``zeta`` always, and
``collective`` when that channel drives an input.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

from plant.aircraft import ActuatorSpec, Aircraft, LateralDerivatives, Trim, _Reader
from plant.state_space_model import ALL_CHANNELS, CHANNELS, parse_state_space

_TOP_KEYS = ("name", "reference", "state_space", "trim", "actuators")
_TRIM_KEYS = ("U0_m_s", "W0_m_s", "theta0_deg", "phi0_deg", "rho_kg_m3")
_ACTUATOR_KEYS = ("tau_s", "limit_deg", "rate_limit_dps")


def parse_state_space_aircraft(path: Path, data: Mapping[str, Any]) -> Aircraft:
    """Validate a state-space aircraft file; ``AircraftConfigError`` naming file and key."""
    reader = _Reader(path)
    reader.known(data, "", _TOP_KEYS)
    model = parse_state_space(path, data)

    trim_t = reader.table(data, "trim", required=True)
    reader.known(trim_t, "trim.", _TRIM_KEYS)
    u0 = reader.number(trim_t, "trim.", "U0_m_s", 0.0)
    if u0 < 0.0:
        raise reader.fail("trim.U0_m_s", f"expected 0 (hover) or a positive speed, got {u0!r}")
    rho = reader.positive(trim_t, "trim.", "rho_kg_m3") if "rho_kg_m3" in trim_t else None
    trim = Trim(
        U0_m_s=u0,
        W0_m_s=reader.number(trim_t, "trim.", "W0_m_s", 0.0),
        theta0_rad=math.radians(reader.number(trim_t, "trim.", "theta0_deg", 0.0)),
        rho_kg_m3=rho,
        phi0_rad=math.radians(reader.number(trim_t, "trim.", "phi0_deg", 0.0)),
    )

    act_t = reader.table(data, "actuators", required=True)
    reader.known(act_t, "actuators.", model.inputs)
    by_input: dict[str, ActuatorSpec] = {}
    for name, one in act_t.items():
        prefix = f"actuators.{name}."
        if not isinstance(one, dict):
            raise reader.fail(f"actuators.{name}", "expected a table")
        reader.known(one, prefix, _ACTUATOR_KEYS)
        by_input[name] = ActuatorSpec(
            tau_s=reader.positive(one, prefix, "tau_s"),
            limit_rad=math.radians(reader.positive(one, prefix, "limit_deg")),
            rate_limit_rad_s=math.radians(reader.positive(one, prefix, "rate_limit_dps")),
        )
    actuators: dict[str, ActuatorSpec] = {}
    for channel in ALL_CHANNELS:
        index = model.channel_inputs.get(channel)
        if index is None and channel not in CHANNELS:
            continue  # the collective is optional: no actuator, no fourth channel
        if index is None:
            raise reader.fail(
                "state_space.channels",
                f"channel {channel!r} drives no input: name one in "
                f"[state_space] channels (inputs: {', '.join(model.inputs)})",
            )
        name = model.inputs[index]
        if name not in by_input:
            raise reader.fail(f"actuators.{name}", "missing required table (its channel drives it)")
        actuators[channel] = by_input[name]

    return Aircraft(
        name=reader.text(data, "name", path.stem),
        source_path=path,
        mass=None,
        trim=trim,
        longitudinal=None,
        lateral=LateralDerivatives(),
        short_period=None,
        actuators=MappingProxyType(actuators),
        reference=reader.text(data, "reference", ""),
        state_space=model,
    )
