"""Side tasks of the run loop go where the FCC frame leaves room: telemetry in a manager
cycle that records no row (the AHRS and lane cycles are the heavy ones)."""

from __future__ import annotations

from bench.runner.run import quiet_cycle


def test_default_rates_put_telemetry_in_the_manager_cycle_without_a_row() -> None:
    # 1 kHz plant, telemetry 50 Hz (every 20), FCC 200 Hz (manager at cycle 4 of 5), rows
    # at 100 Hz (cycle 9 of 10): cycles 4 and 14 qualify, the last is taken
    assert quiet_cycle(20, 5, 4, 10) == 14


def test_without_such_a_cycle_the_period_ends_it() -> None:
    assert quiet_cycle(5, 5, 4, 5) == 4  # the only manager cycle also records
    assert quiet_cycle(3, 5, 4, 10) == 2  # shorter than the FCC frame
