"""Frequency responses of the helicopter SAS's filters as discretised at the FCC rate.

For each signal path (``theta``, ``q``, ``phi``, ``p``, ``r`` through their notches, the
roll phase advance and the collective law's normal-acceleration lag ``nz`` when there are):
gain (dB) and phase (deg) at every rotor harmonic, at the lag-plane resonance and at the SAS
crossover, for the run's summary and report.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bench.fcc.heli_config import HeliSasConfig
from bench.fcc.heli_sas import HelicopterSas


def sas_filter_responses(config: HeliSasConfig, dt_s: float) -> dict[str, Any]:
    """``{"fcc_hz", "frequencies_hz": {label: Hz}, "paths": {path: {label: {gain_db,
    phase_deg}}}}``; without notches the paths are unity and say so."""
    frequencies = {f"harmonic {i + 1}": hz for i, hz in enumerate(config.rotor_harmonics_hz)}
    if config.roll.lag_plane_rad_s > 0.0:
        frequencies["lag plane"] = config.roll.lag_plane_rad_s / (2 * math.pi)
    frequencies["crossover"] = config.crossover_hz
    paths: dict[str, dict[str, dict[str, float]]] = {}
    for path, chain in HelicopterSas(config, dt_s).filters().items():
        paths[path] = {}
        for label, hz in frequencies.items():
            w = 2 * math.pi * hz
            response = complex(np.prod([f.response_at(w) for f in chain])) if chain else 1.0
            paths[path][label] = {
                "gain_db": 20 * math.log10(max(abs(response), 1e-300)),
                "phase_deg": math.degrees(math.atan2(response.imag, response.real)),
            }
    return {"fcc_hz": 1.0 / dt_s, "frequencies_hz": frequencies, "paths": paths}
