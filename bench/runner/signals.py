"""One row of ``signals.csv``: plant truth, surfaces, lane values and votes (display units).

A row is taken in two steps: :meth:`SignalRow.snapshot` keeps references to the rig's
(immutable) values of the cycle, which is cheap enough for any real-time cycle, and
:meth:`SignalRow.values` turns a snapshot into the floats of the row later, in slack time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import msgspec

from bench.recording import REQUIRED_SIGNAL_COLUMNS, voted_columns
from bench.runner.comparison import NOSAS_COLUMNS, truth_columns
from bench.runner.rig import BenchRig
from plant.state import AhrsSample, AircraftState, Surfaces

VOTED_SIGNALS = (("q_dps", "q"), ("p_dps", "p"), ("r_dps", "r"))
"""Voted signals recorded per lane: column stem and ``AhrsSample`` field."""
_NAN = math.nan


class RowSnapshot(msgspec.Struct, frozen=True):
    """What one row is made of, as the rig held it after plant step ``step``."""

    step: int
    state: AircraftState
    demand: Surfaces
    sas_engaged: bool
    samples: tuple[AhrsSample | None, ...]
    """The latest AHRS sample of each lane, in the row's lane order."""
    votes: dict[str, float | None]


COLLECTIVE_COLUMNS = ("collective_deg", "collective_cmd_deg", "w_mps")
"""Recorded only for an aircraft with a collective: its position and demand, and the heave
velocity (body ``w`` perturbation, m/s, down positive) the collective law acts on."""


class SignalRow:
    """Builds rows in a fixed column order for a rig's lanes (``collective``: the aircraft
    has one, and ``COLLECTIVE_COLUMNS`` follow ``sas_engaged``)."""

    def __init__(
        self, lanes: tuple[str, ...], *, with_nosas: bool, collective: bool = False
    ) -> None:
        self.lanes = lanes
        self.with_nosas = with_nosas
        self.collective = collective
        columns = [*REQUIRED_SIGNAL_COLUMNS, "xi_cmd_deg", "zeta_cmd_deg", "sas_engaged"]
        if collective:
            columns.extend(COLLECTIVE_COLUMNS)
        for stem, _field in VOTED_SIGNALS:
            columns.extend(voted_columns(stem, lanes))
        if with_nosas:
            columns.extend(f"{name}_nosas" for name in NOSAS_COLUMNS)
        self.columns = tuple(columns)
        # the column names of each voted signal, worked out once rather than for every row
        self._vote_keys = tuple(
            (field, tuple(f"{stem}_{lane}" for lane in lanes), f"{stem}_voted")
            for stem, field in VOTED_SIGNALS
        )
        self._nosas_keys = tuple(f"{name}_nosas" for name in NOSAS_COLUMNS)

    def snapshot(self, rig: BenchRig, step: int) -> RowSnapshot:
        """The rig's values for the row of plant step ``step`` (references, no formatting)."""
        samples = rig.ahrs.samples
        return RowSnapshot(
            step=step,
            state=rig.state,
            demand=rig.demand,
            sas_engaged=rig.sas_state.value == "engaged",
            samples=tuple(samples.get(lane) for lane in self.lanes),
            votes=rig.voted_rates(),
        )

    def values(self, snapshot: RowSnapshot, nosas: Sequence[float] | None) -> list[float]:
        """The row of ``snapshot``, with the no-SAS shadow's values at the same step
        (``nosas_values``; NaN for a lane without a value)."""
        deg = math.degrees
        state = snapshot.state
        named = truth_columns(state)
        named["t_s"] = state.t_s
        demand = snapshot.demand
        named["eta_cmd_deg"] = deg(demand.eta_rad)
        named["xi_cmd_deg"] = deg(demand.xi_rad)
        named["zeta_cmd_deg"] = deg(demand.zeta_rad)
        named["sas_engaged"] = 1.0 if snapshot.sas_engaged else 0.0
        if self.collective:
            named["collective_deg"] = deg(state.surfaces.collective_rad)
            named["collective_cmd_deg"] = deg(demand.collective_rad)
            named["w_mps"] = state.w
        votes = snapshot.votes
        samples = snapshot.samples
        for field, lane_keys, voted_key in self._vote_keys:
            for key, sample in zip(lane_keys, samples, strict=True):
                named[key] = _NAN if sample is None else deg(getattr(sample, field))
            voted = votes.get(field)
            named[voted_key] = _NAN if voted is None else deg(voted)
        if self.with_nosas and nosas is not None:
            named.update(zip(self._nosas_keys, nosas, strict=True))
        return [named.get(column, _NAN) for column in self.columns]
