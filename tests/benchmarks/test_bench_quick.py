"""Smoke tests: every benchmark section produces its rows with finite numbers (no timing), and
``hilbench bench --quick`` runs the sections asked for."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from msgspec.structs import replace

from bench.benchmarks.profile import QUICK
from bench.benchmarks.suite import SECTIONS, run_suite
from bench.cli import main

EXPECTED_PREFIXES = (
    "lockstep CPU per sim s, whole rig",
    "real-time cycle execution p99 / period",
    "time to the first cycle",
    "lockstep sim speed",
    "lockstep CAN frames moved",
    "lockstep speed the raw virtual bus allows",
    "lockstep speed the wire allows",
    "lockstep models alone",
    "real-time lateness p50",
    "real-time lateness p99",
    "real-time lateness max",
    "latency AHRS->command applied p50, in process",
    "latency AHRS->command received p50, in process",
    "latency AHRS->command received p99",
    "FCC lane compute",
    "latency AHRS->command received p50, FCC in the AHRS cycle",
    "latency across processes, applied p50",
    "latency across processes, received p50 vs the same traffic raw",
    "CANaerospace encode",
    "CANaerospace decode",
    "MAVLink HIL_SENSOR pack",
    "MAVLink HIL_SENSOR parse",
    "peak RSS",
    "RSS growth",
    "scaling: plant 250 Hz",
    "scaling: plant 2000 Hz",
    "scaling: 1 lane(s)",
    "scaling: 3 lane(s)",
    "scaling fit vs plant rate",
    "scaling fit vs lanes",
    "garbage on live buses: injected frames accounted for",
    "garbage on live buses: failed criteria",
    "garbage on live buses: lateness p99",
    "campaign throughput, 2 local Dask workers",
    "campaign engine overhead per task",
)


OWN_TESTS = {"jsbsim", "mcap"}
"""Sections whose rows their own tests check (``test_bench_jsbsim.py``, ``test_mcap_bench.py``):
left out here, so the suite flies them once."""

SMOKE = replace(
    QUICK,
    name="smoke",
    repeats=1,
    lockstep_s=0.5,
    realtime_s=1.0,
    memory_s=3.0,
    memory_window_s=1.0,
    scaling_s=0.25,
    process_lanes_s=2.0,
)
"""Shorter than ``--quick`` (which took two minutes of the suite): every section's code and
rows, with one repeat of each measurement. The command line's ``--quick`` path is checked
below on single sections."""


def test_every_section_produces_its_rows() -> None:
    rows = [row.to_dict() for row in run_suite(SMOKE, [s for s in SECTIONS if s not in OWN_TESTS])]
    names = [row["name"] for row in rows]
    for prefix in EXPECTED_PREFIXES:
        assert any(name.startswith(prefix) for name in names), prefix
    for row in rows:
        if row["status"] != "ok":
            assert row["status"].startswith("skipped: "), row
            continue
        numbers = [row[key] for key in ("bench", "baseline", "ratio") if row[key] is not None]
        assert numbers, row
        assert all(math.isfinite(value) for value in numbers), row


def test_bench_only_runs_the_sections_asked_for(tmp_path: Path) -> None:
    out = tmp_path / "codecs.json"
    assert main(["bench", "--quick", "--only", "codecs", "--json", str(out)]) == 0
    document = json.loads(out.read_text(encoding="utf-8"))
    names = [row["name"] for row in document["rows"]]
    assert names and all(name.startswith(("CANaerospace", "MAVLink")) for name in names)
    assert set(document["machine"]) >= {"cores", "python", "date", "host_speed"}
    assert document["profile"] == "quick"


def test_bench_only_names_the_sections_on_a_typo(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--quick", "--only", "codecs,latncy"]) == 2
    err = capsys.readouterr().err
    assert "headroom, throughput, lateness, latency, codecs, memory, scaling" in err


def test_more_realtime_repeats_take_the_lateness_over_more_pairs(tmp_path: Path) -> None:
    out = tmp_path / "lateness.json"
    argv = ["bench", "--quick", "--only", "lateness", "--realtime-repeats", "2"]
    assert main([*argv, "--json", str(out)]) == 0
    document = json.loads(out.read_text(encoding="utf-8"))
    assert document["realtime_repeats"] == 2
    p99 = next(row for row in document["rows"] if row["name"].startswith("real-time lateness p99"))
    assert p99["note"].startswith("medians of 2 rig / bare pair(s)"), p99


def test_zero_realtime_repeats_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--quick", "--realtime-repeats", "0"]) == 2
    assert "--realtime-repeats 0: need at least 1" in capsys.readouterr().err


def test_every_section_has_its_measurement() -> None:
    """A section named in the table but not dispatched would be skipped without a word."""
    from bench.benchmarks.suite import _SECTIONS

    assert set(_SECTIONS) | {"lateness", "latency"} == set(SECTIONS)
