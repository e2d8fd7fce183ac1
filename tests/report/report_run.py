"""A synthetic run folder written through the recorder, for the report tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bench.recording import (
    REQUIRED_SIGNAL_COLUMNS,
    PercentileStats,
    RunFolder,
    RunRecorder,
    histogram,
    voted_columns,
)

FAULT_T_S = 8.0
DETECT_T_S = 8.05
RATE_HZ = 100.0
DURATION_S = 20.0


def summary_for(events: list[dict[str, Any]], latency_us: np.ndarray) -> dict[str, Any]:
    """A complete summary: one failed criterion, one transient, two links, a comparison."""
    return {
        "verdict": "fail",
        "scenario": "synthetic_pitch",
        "mode": "lockstep",
        "sim_time_s": DURATION_S,
        "wall_time_s": 2.5,
        "timing": {
            "lateness_us": PercentileStats.from_samples(latency_us / 10).to_dict(),
            "overruns": 3,
        },
        "latency_us": {
            "can_A": PercentileStats.from_samples(latency_us).to_dict(),
            "mavlink": PercentileStats.from_samples(2 * latency_us).to_dict(),
        },
        "latency_applied_us": {"can_A": PercentileStats.from_samples(latency_us + 4000).to_dict()},
        "latency_hist": {"can_A": histogram(latency_us), "mavlink": histogram(2 * latency_us)},
        "events": events,
        "transients": [
            {
                "t_s": DETECT_T_S,
                "event": "lane_failed",
                "peak_delta_surface_deg": 0.42,
                "peak_delta_q_dps": 0.8,
                "peak_delta_nz_g": 0.031,
                "within_limits": True,
            }
        ],
        "criteria": [
            {"name": "short_period_damping", "value": 0.62, "limit": 0.5, "passed": True},
            {"name": "detection_time_s", "value": 0.35, "limit": 0.1, "passed": False},
        ],
        "comparison": {
            "label": "without SAS",
            "metrics": {"damping_with_sas": 0.62, "damping_without_sas": 0.21},
            "series": {"t_s": [0.0, 10.0, 20.0], "theta_deg": [0.0, 1.5, 0.5]},
        },
    }


def write_synthetic_run(path: Path) -> RunFolder:
    """20 s at 100 Hz: a pitch response, a lane-B hardover at 8 s, voted q, theta and duplex x."""
    columns = [
        *REQUIRED_SIGNAL_COLUMNS,
        *voted_columns("q_dps"),
        *voted_columns("theta_deg"),
        *voted_columns("x", lanes=("A", "B")),
        "q_dps_nosas",
    ]
    t = np.arange(int(DURATION_S * RATE_HZ)) / RATE_HZ
    rng = np.random.default_rng(11)
    folder = RunFolder.create("synthetic_pitch", out=path)
    with RunRecorder(folder, columns) as recorder:
        for t_s in t:
            q = 2.0 * np.exp(-0.5 * t_s) * np.sin(3.0 * t_s)
            row = {name: float(rng.normal(scale=0.1)) for name in columns}
            row.update(t_s=t_s, q_dps=q, q_dps_voted=q, q_dps_nosas=2.0 * np.sin(3.0 * t_s))
            row.update(q_dps_A=q, q_dps_B=30.0 if t_s >= FAULT_T_S else q, q_dps_C=q)
            if t_s >= DETECT_T_S:
                row["q_dps_B"] = float("nan")  # lane B failed: no value any more
            recorder.append_row([row[name] for name in columns])
        recorder.event(FAULT_T_S, "fault_injected", lane="B", signal="q", reason="hardover")
        recorder.event(
            DETECT_T_S, "lane_failed", lane="B", signal="q", reason="miscompare <b>&</b>"
        )
        latency = rng.gamma(3.0, 200.0, size=2000)
        recorder.write_summary(summary_for(recorder.events, latency))
    return folder
