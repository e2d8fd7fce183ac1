"""One row of ``signals.csv``: plant truth, surfaces, lane values and votes (display units)."""

from __future__ import annotations

import math

from bench.recording import REQUIRED_SIGNAL_COLUMNS, voted_columns
from bench.runner.comparison import NoSasShadow
from bench.runner.rig import BenchRig
from plant.state import AircraftState

VOTED_SIGNALS = (("q_dps", "q"), ("p_dps", "p"), ("r_dps", "r"))
"""Voted signals recorded per lane: column stem and ``AhrsSample`` field."""
NOSAS_COLUMNS = (
    "q_dps",
    "theta_deg",
    "alpha_deg",
    "nz_g",
    "p_dps",
    "r_dps",
    "phi_deg",
    "beta_deg",
    "eta_deg",
)
_NAN = math.nan


def _truth(state: AircraftState) -> dict[str, float]:
    deg = math.degrees
    return {
        "q_dps": deg(state.q),
        "theta_deg": deg(state.theta),
        "alpha_deg": deg(state.alpha),
        "nz_g": state.nz_g,
        "p_dps": deg(state.p),
        "r_dps": deg(state.r),
        "phi_deg": deg(state.phi),
        "beta_deg": deg(state.beta),
        "eta_deg": deg(state.surfaces.eta_rad),
        "xi_deg": deg(state.surfaces.xi_rad),
        "zeta_deg": deg(state.surfaces.zeta_rad),
    }


class SignalRow:
    """Builds rows in a fixed column order for a rig's lanes."""

    def __init__(self, lanes: tuple[str, ...], *, with_nosas: bool) -> None:
        self.lanes = lanes
        self.with_nosas = with_nosas
        columns = [*REQUIRED_SIGNAL_COLUMNS, "xi_cmd_deg", "zeta_cmd_deg", "sas_engaged"]
        for stem, _field in VOTED_SIGNALS:
            columns.extend(voted_columns(stem, lanes))
        if with_nosas:
            columns.extend(f"{name}_nosas" for name in NOSAS_COLUMNS)
        self.columns = tuple(columns)

    def values(self, rig: BenchRig, shadow: NoSasShadow | None) -> list[float]:
        """The row for the rig's current state (NaN for a lane without a value)."""
        deg = math.degrees
        named = _truth(rig.state)
        named["t_s"] = rig.state.t_s
        named["eta_cmd_deg"] = deg(rig.demand.eta_rad)
        named["xi_cmd_deg"] = deg(rig.demand.xi_rad)
        named["zeta_cmd_deg"] = deg(rig.demand.zeta_rad)
        named["sas_engaged"] = 1.0 if rig.sas_state.value == "engaged" else 0.0
        votes = rig.voted_rates()
        for stem, field in VOTED_SIGNALS:
            for lane in self.lanes:
                sample = rig.samples.get(lane)
                named[f"{stem}_{lane}"] = _NAN if sample is None else deg(getattr(sample, field))
            voted = votes.get(field)
            named[f"{stem}_voted"] = _NAN if voted is None else deg(voted)
        if shadow is not None:
            for name, value in _truth(shadow.state).items():
                if name in NOSAS_COLUMNS:
                    named[f"{name}_nosas"] = value
        return [named.get(column, _NAN) for column in self.columns]
