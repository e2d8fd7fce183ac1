"""HIL_ACTUATOR_CONTROLS to surface positions: which output channels drive which surface.

PX4 (1.14 and later) fills ``controls[i]`` with output ``i + 1`` of its output functions
(``PWM_MAIN_FUNCn``, n counting from 1; ``SimulatorMavlink::actuator_controls_from_outputs``
copies ``actuator_outputs.output[i]``), servos normalised to -1..1. A surface is the mean of
``sign * rad_per_unit * controls[channel]`` over its one or two channels: two aileron servos
(left and right, opposite signs for a roll) give one ``xi``.

The default is the stock PX4 SITL plane (airframe ``1030_gazebo-classic_plane``):
``PWM_MAIN_FUNC3 = 204`` (servo 4: rudder), ``FUNC4 = 205`` (servo 5: left flap),
``FUNC5 = 101`` (motor 1), ``FUNC6 = 201`` (servo 1: left aileron), ``FUNC7 = 202`` (servo 2:
right aileron), ``FUNC8 = 203`` (servo 3: elevator), ``FUNC9 = 206`` (servo 6: right flap);
outputs 1 and 2 unassigned. Its control surfaces ``CA_SV_CS0_TRQ_R = -0.5`` (left aileron)
and ``CS1_TRQ_R = 0.5`` (right), ``CS2_TRQ_P = 1`` (elevator), ``CS3_TRQ_Y = 1`` (rudder): a
positive output makes a positive body torque, as positive ``eta``, ``xi`` (right aileron) and
``zeta`` do on the bench, so only the left aileron is reversed. Full scale is 20 deg of
aileron and elevator, 30 deg of rudder.
"""

from __future__ import annotations

import math

import msgspec

from links.errors import LinkConfigurationError
from plant.state import Surfaces

HIL_CONTROL_CHANNELS = 16
SURFACE_NAMES = ("eta", "xi", "zeta")
MAX_CHANNELS_PER_SURFACE = 2


class ActuatorChannel(msgspec.Struct, frozen=True):
    """One output channel of a surface: ``controls[channel]`` (0..15), radians per unit, sign."""

    channel: int
    rad_per_unit: float
    sign: float = 1.0

    def __post_init__(self) -> None:
        if not 0 <= self.channel < HIL_CONTROL_CHANNELS:
            raise LinkConfigurationError(f"HIL channel {self.channel} not in 0..15")
        if not (math.isfinite(self.rad_per_unit) and self.rad_per_unit > 0):
            raise LinkConfigurationError(f"HIL channel scale {self.rad_per_unit} must be > 0")
        if self.sign not in (1.0, -1.0):
            raise LinkConfigurationError(f"HIL channel sign {self.sign} must be +1 or -1")

    def angle(self, controls: list[float]) -> float:
        """This channel's share of the surface angle (rad)."""
        return self.sign * self.rad_per_unit * controls[self.channel]


def _deg(channel: int, degrees: float, sign: float = 1.0) -> ActuatorChannel:
    return ActuatorChannel(channel, math.radians(degrees), sign)


PX4_PLANE_XI = (_deg(5, 20.0, -1.0), _deg(6, 20.0))
PX4_PLANE_ETA = (_deg(7, 20.0),)
PX4_PLANE_ZETA = (_deg(2, 30.0),)


class ActuatorChannelMap(msgspec.Struct, frozen=True):
    """Each surface from one or two output channels (see the module docstring)."""

    xi: tuple[ActuatorChannel, ...] = PX4_PLANE_XI
    eta: tuple[ActuatorChannel, ...] = PX4_PLANE_ETA
    zeta: tuple[ActuatorChannel, ...] = PX4_PLANE_ZETA

    def __post_init__(self) -> None:
        for name in SURFACE_NAMES:
            count = len(getattr(self, name))
            if not 1 <= count <= MAX_CHANNELS_PER_SURFACE:
                raise LinkConfigurationError(
                    f"HIL surface {name} needs 1 or {MAX_CHANNELS_PER_SURFACE} channels, "
                    f"got {count}"
                )
        channels = [mapped.channel for mapped in self.mapped]
        if len(set(channels)) != len(channels):
            raise LinkConfigurationError(f"HIL channel map uses a channel twice: {channels}")

    @property
    def mapped(self) -> tuple[ActuatorChannel, ...]:
        """Every channel that drives a surface."""
        return (*self.xi, *self.eta, *self.zeta)

    def check(self, controls: list[float]) -> str | None:
        """None if every mapped control is finite and in -1..1, else the rejection reason."""
        for mapped in self.mapped:
            value = controls[mapped.channel]
            if not math.isfinite(value):
                return "non_finite"
            if not -1.0 <= value <= 1.0:
                return "out_of_range"
        return None

    def surfaces(self, controls: list[float]) -> Surfaces:
        """Surface positions (rad) for controls that passed :meth:`check`."""

        def angle(channels: tuple[ActuatorChannel, ...]) -> float:
            return sum(mapped.angle(controls) for mapped in channels) / len(channels)

        return Surfaces(eta_rad=angle(self.eta), xi_rad=angle(self.xi), zeta_rad=angle(self.zeta))
