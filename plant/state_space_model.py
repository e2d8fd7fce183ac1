"""The general state-space aircraft file: a model that comes as matrices ``A`` and ``B``.

Helicopter models (and many identified fixed-wing ones) are published as full coupled
matrices rather than as separable longitudinal and lateral derivatives. Such a file names
its states with the bench's own names, in SI (m/s, rad, rad/s), and its inputs freely::

    name = "..."
    reference = "where the numbers come from"
    [state_space]
    states = ["theta", "phi", "p", "q", "r", "u", "v", "w"]
    inputs = ["collective", "long_cyclic", "lat_cyclic", "pedal"]
    A = [[...], ...]     # n x n
    B = [[...], ...]     # n x m, per unit of each input (rad of blade angle)
    channels = { eta = "long_cyclic", xi = "lat_cyclic", zeta = "pedal", collective = "collective" }
    [trim]               # U0_m_s (0 in hover), W0_m_s, theta0_deg, phi0_deg, rho_kg_m3
    [actuators.<input>]  # tau_s, limit_deg, rate_limit_dps for every input

The bench's three command channels (``eta``, ``xi``, ``zeta``: nose-up, roll right, yaw
right) drive the inputs named in ``channels``; by default ``long_cyclic``, ``lat_cyclic`` and
``pedal`` when the model has them. A fourth, optional channel ``collective`` (up: more blade
angle) drives the input it names, by default ``collective`` when the model has it; it is the
only channel a file may leave undriven. An input no channel drives is held at trim. Loading is
strict: a ragged or wrongly shaped matrix, an unknown or repeated state name, a non-finite
entry or a channel naming no input is an ``AircraftConfigError`` naming the file and key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
from numpy.typing import NDArray

from plant.errors import AircraftConfigError

FloatArray = NDArray[np.float64]

STATE_NAMES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi")
"""The state names a state-space file may use (perturbations from trim, SI)."""

CHANNELS = ("eta", "xi", "zeta")
"""The bench's command channels every aircraft has, in ``plant.state.Surfaces`` order."""

COLLECTIVE = "collective"
"""The optional fourth channel (``Surfaces.collective_rad``), after ``CHANNELS``."""

ALL_CHANNELS = (*CHANNELS, COLLECTIVE)

DEFAULT_CHANNEL_INPUTS = {
    "eta": "long_cyclic",
    "xi": "lat_cyclic",
    "zeta": "pedal",
    COLLECTIVE: "collective",
}
"""The input each channel drives when the file has no ``channels`` table and the input exists."""

_STATE_SPACE_KEYS = ("states", "inputs", "A", "B", "channels")


class StateSpaceModel(msgspec.Struct, frozen=True):
    """``x' = A x + B u`` about trim, states and inputs by name.

    ``channel_inputs`` maps each bench channel to the index of the input it drives (channels
    driving nothing are absent).
    """

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    a: FloatArray
    b: FloatArray
    channel_inputs: Mapping[str, int]

    @property
    def has_collective(self) -> bool:
        """Whether the collective channel drives an input."""
        return COLLECTIVE in self.channel_inputs

    def input_matrix_for_channels(self) -> FloatArray:
        """``B`` restricted to the bench's channels in ``Surfaces`` order: ``n x 3``, or
        ``n x 4`` when the collective channel drives an input (zero columns for channels
        that drive no input)."""
        channels = ALL_CHANNELS if self.has_collective else CHANNELS
        b = np.zeros((self.a.shape[0], len(channels)))
        for column, channel in enumerate(channels):
            index = self.channel_inputs.get(channel)
            if index is not None:
                b[:, column] = self.b[:, index]
        return b


def _names(path: Path, table: Mapping[str, Any], key: str) -> tuple[str, ...]:
    dotted = f"state_space.{key}"
    value = table.get(key)
    if value is None:
        raise AircraftConfigError(path, dotted, "missing required list of names")
    if not isinstance(value, list) or not value:
        raise AircraftConfigError(path, dotted, "expected a non-empty list of names")
    names: list[str] = []
    for index, name in enumerate(value):
        if not isinstance(name, str) or not name:
            raise AircraftConfigError(path, f"{dotted}[{index}]", f"expected a name, got {name!r}")
        if name in names:
            raise AircraftConfigError(path, f"{dotted}[{index}]", f"repeated name {name!r}")
        names.append(name)
    return tuple(names)


def _matrix(path: Path, table: Mapping[str, Any], key: str, rows: int, cols: int) -> FloatArray:
    """A ``rows x cols`` matrix of finite numbers; errors name the row and column."""
    dotted = f"state_space.{key}"
    value = table.get(key)
    if value is None:
        raise AircraftConfigError(path, dotted, "missing required matrix")
    if not isinstance(value, list) or len(value) != rows:
        got = len(value) if isinstance(value, list) else type(value).__name__
        raise AircraftConfigError(path, dotted, f"expected {rows} rows (one per state), got {got}")
    out = np.zeros((rows, cols))
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != cols:
            got = len(row) if isinstance(row, list) else type(row).__name__
            raise AircraftConfigError(path, f"{dotted}[{i}]", f"expected {cols} columns, got {got}")
        for j, entry in enumerate(row):
            where = f"{dotted}[{i}][{j}]"
            if isinstance(entry, bool) or not isinstance(entry, int | float):
                raise AircraftConfigError(path, where, f"expected a number, got {entry!r}")
            if not math.isfinite(entry):
                raise AircraftConfigError(path, where, f"expected a finite number, got {entry!r}")
            out[i, j] = float(entry)
    return out


def _channels(path: Path, table: Mapping[str, Any], inputs: tuple[str, ...]) -> dict[str, int]:
    value = table.get("channels")
    if value is None:
        return {
            channel: inputs.index(name)
            for channel, name in DEFAULT_CHANNEL_INPUTS.items()
            if name in inputs
        }
    if not isinstance(value, dict):
        raise AircraftConfigError(path, "state_space.channels", "expected a table")
    channels: dict[str, int] = {}
    for channel, name in value.items():
        where = f"state_space.channels.{channel}"
        if channel not in ALL_CHANNELS:
            raise AircraftConfigError(
                path, where, f"unknown channel (expected one of: {', '.join(ALL_CHANNELS)})"
            )
        if not isinstance(name, str) or name not in inputs:
            raise AircraftConfigError(
                path, where, f"{name!r} is not an input (inputs: {', '.join(inputs)})"
            )
        channels[channel] = inputs.index(name)
    return channels


def parse_state_space(path: Path, data: Mapping[str, Any]) -> StateSpaceModel:
    """The ``[state_space]`` table of an aircraft file."""
    table = data.get("state_space")
    if not isinstance(table, dict):
        raise AircraftConfigError(path, "state_space", "expected a table")
    for key in table:
        if key not in _STATE_SPACE_KEYS:
            raise AircraftConfigError(
                path,
                f"state_space.{key}",
                f"unknown key (expected one of: {', '.join(_STATE_SPACE_KEYS)})",
            )
    states = _names(path, table, "states")
    for index, name in enumerate(states):
        if name not in STATE_NAMES:
            raise AircraftConfigError(
                path,
                f"state_space.states[{index}]",
                f"unknown state {name!r} (the bench's states: {', '.join(STATE_NAMES)})",
            )
    inputs = _names(path, table, "inputs")
    n, m = len(states), len(inputs)
    a = _matrix(path, table, "A", n, n)
    b = _matrix(path, table, "B", n, m)
    return StateSpaceModel(
        states=states,
        inputs=inputs,
        a=a,
        b=b,
        channel_inputs=_channels(path, table, inputs),
    )
