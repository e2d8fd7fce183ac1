"""Row 6: lockstep cost per simulated second against plant rate and number of lanes.

Plant-rate sweep (triplex): AHRS and FCC at 50 Hz, telemetry 25, record 50 and monitor
5 Hz for every plant rate, as they must divide it (250 to 2000 Hz), so only the plant rate
changes. The lanes run slower than in the shipped scenario so that their fixed cost, and the
machine's noise on it, does not drown the plant's share (at 125 Hz the fit's R^2 moved
between 0.63 and 0.99 from run to run). Lane sweep (1 kHz plant, shipped rates): simplex,
duplex, triplex. Each repeat runs every variant of a sweep in turn (so a noisy stretch of
the machine hits them alike) and each cost is the median over the repeats. A straight line
``cost = a + b * rate`` is fitted; R^2 says how linear it is.
"""

from __future__ import annotations

import statistics
import tempfile
from pathlib import Path

import numpy as np

from bench.benchmarks.profile import BenchProfile
from bench.benchmarks.results import BenchRow, finite
from bench.benchmarks.rig_runs import run_rig, variant_scenario
from bench.scenario.model import RunMode

PLANT_RATES = (250, 500, 1000, 2000)
SWEEP_RATES = {"ahrs_hz": 50, "fcc_hz": 50, "telemetry_hz": 25, "record_hz": 50, "monitor_hz": 5}
ARCHITECTURES = (("simplex", 1), ("duplex", 2), ("triplex", 3))
LINEAR_R2 = 0.95


def _costs(paths: list[Path], profile: BenchProfile) -> list[tuple[float, float, float]]:
    """Median, lowest and highest CPU seconds per simulated second of each scenario (the
    bench process's own cost: time the machine gives to others is not in it), the repeats
    interleaved; the spread shows how much a busy host moved the CPU itself."""
    runs: list[list[float]] = [[] for _ in paths]
    for _ in range(profile.repeats):
        for path, costs in zip(paths, runs, strict=True):
            summary = run_rig(path, RunMode.LOCKSTEP, profile.scaling_s)
            costs.append(float(summary["cpu_time_s"]) / float(summary["sim_time_s"]))
    return [(finite(statistics.median(costs)), min(costs), max(costs)) for costs in runs]


def _fit(xs: list[float], ys: list[float]) -> tuple[float, float, float]:
    """Least-squares ``a``, ``b`` and R^2 of ``y = a + b x``."""
    b, a = np.polyfit(xs, ys, 1)
    predicted = a + b * np.asarray(xs)
    residual = float(np.sum((np.asarray(ys) - predicted) ** 2))
    total = float(np.sum((np.asarray(ys) - np.mean(ys)) ** 2))
    return float(a), float(b), 1.0 - residual / total if total > 0 else 1.0


def measure(profile: BenchProfile) -> list[BenchRow]:
    """Cost rows for each rate and lane count, and one fit row per sweep."""
    rows: list[BenchRow] = []
    with tempfile.TemporaryDirectory(prefix="hilbench-scaling-") as tmp:
        folder = Path(tmp)
        rate_paths = [
            variant_scenario(folder, f"scale_rate_{rate}", rates={"plant_hz": rate, **SWEEP_RATES})
            for rate in PLANT_RATES
        ]
        rate_runs = _costs(rate_paths, profile)
        for rate, (cost, low, high) in zip(PLANT_RATES, rate_runs, strict=True):
            rows.append(
                BenchRow(
                    f"scaling: plant {rate} Hz, triplex",
                    "CPU s / sim s",
                    cost,
                    note=f"AHRS/FCC {SWEEP_RATES['fcc_hz']} Hz; repeats {low:.3g}-{high:.3g}",
                )
            )
        lane_paths = [
            variant_scenario(folder, f"scale_{architecture}", architecture=architecture)
            for architecture, _ in ARCHITECTURES
        ]
        lane_runs = _costs(lane_paths, profile)
        for (architecture, lanes), (cost, low, high) in zip(ARCHITECTURES, lane_runs, strict=True):
            rows.append(
                BenchRow(
                    f"scaling: {lanes} lane(s) ({architecture}), 1 kHz",
                    "CPU s / sim s",
                    cost,
                    note=f"AHRS/FCC 200 Hz; repeats {low:.3g}-{high:.3g}",
                )
            )
    rate_costs = [cost for cost, _, _ in rate_runs]
    lane_costs = [cost for cost, _, _ in lane_runs]
    for label, xs, ys, unit in (
        ("plant rate", [float(r) for r in PLANT_RATES], rate_costs, "Hz"),
        ("lanes", [float(n) for _, n in ARCHITECTURES], lane_costs, "lane"),
    ):
        a, b, r2 = _fit(xs, ys)
        rows.append(
            BenchRow(
                f"scaling fit vs {label}: R^2",
                "",
                finite(r2),
                target=f"linear if R^2 >= {LINEAR_R2:g}",
                met=r2 >= LINEAR_R2,
                note=f"cost = {a:.3g} + {b:.3g} s per {unit}",
            )
        )
    return rows
