"""The FCC frame schedule: which plant cycle samples the AHRS, steps each lane and runs the
manager, and where side tasks go (telemetry in a manager cycle that records no row: the AHRS
and lane cycles are the heavy ones)."""

from __future__ import annotations

from bench.runner.frame_schedule import FrameSchedule
from bench.scenario.model import Rates

TRIPLEX = ("A", "B", "C")


def _schedule(plant_hz: float = 1000.0, fcc_hz: float = 200.0) -> FrameSchedule:
    return FrameSchedule.of(Rates(plant_hz=plant_hz, ahrs_hz=fcc_hz, fcc_hz=fcc_hz), TRIPLEX)


def test_the_default_frame_staggers_ahrs_lanes_and_manager() -> None:
    schedule = _schedule()
    assert (schedule.fcc_every, schedule.ahrs_every, schedule.manager_phase) == (5, 5, 4)
    assert [schedule.lanes_due(k) for k in range(5)] == [(), ("A",), ("B",), ("C",), ()]
    assert [schedule.ahrs_due(k) for k in range(6)] == [True, False, False, False, False, True]
    assert [k for k in range(10) if schedule.manager_due(k)] == [4, 9]


def test_with_the_fcc_at_the_plant_rate_everything_runs_in_one_cycle() -> None:
    schedule = _schedule(plant_hz=200.0)
    assert schedule.fcc_every == 1 and schedule.manager_phase == 0
    assert schedule.lanes_due(7) == TRIPLEX and schedule.manager_due(7)


def test_default_rates_put_telemetry_in_the_manager_cycle_without_a_row() -> None:
    # 1 kHz plant, telemetry 50 Hz (every 20), FCC 200 Hz (manager at cycle 4 of 5), rows
    # at 100 Hz (cycle 9 of 10): cycles 4 and 14 qualify, the last is taken
    assert _schedule().quiet_cycle(20, 10) == 14


def test_without_such_a_cycle_the_period_ends_it() -> None:
    assert _schedule().quiet_cycle(5, 5) == 4  # the only manager cycle also records
    assert _schedule().quiet_cycle(3, 10) == 2  # shorter than the FCC frame
