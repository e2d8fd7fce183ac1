"""Whether a run records ``run.mcap`` and serves Foxglove, and the recording process that
does both (see ``bench.recording.mcap_writer``)."""

from __future__ import annotations

from pathlib import Path

from bench.recording.folder import MCAP_FILE
from bench.recording.mcap_process import RecordingProcess
from bench.recording.mcap_setup import WriterSetup
from bench.run_description import RunDescription
from bench.runner.signals import SignalRow

LIVE_HOST = "127.0.0.1"


def start_recording(
    description: RunDescription,
    folder: Path,
    *,
    mcap: bool | None,
    foxglove_port: int | None,
) -> RecordingProcess | None:
    """The recording process of a run in ``folder`` (``None`` when it records no MCAP and
    serves no live view). ``mcap`` and ``foxglove_port`` override the scenario's
    ``[recording] mcap`` and ``[links.foxglove]`` (``None``: as the scenario says)."""
    scenario = description.scenario
    record = scenario.recording.mcap if mcap is None else mcap
    live: tuple[str, int] | None = None
    if foxglove_port is not None:
        live = (scenario.foxglove.host, foxglove_port)
    elif scenario.foxglove.enabled:
        live = (scenario.foxglove.host, scenario.foxglove.port)
    if not record and live is None:
        return None
    columns = SignalRow(
        description.lanes,
        with_nosas=scenario.compare_without_sas,
        collective=description.aircraft.has_collective,
    ).columns
    setup = WriterSetup(
        lanes=description.lanes,
        columns=columns,
        id_map=str(description.id_map.source),
        mcap_path=str(folder / MCAP_FILE) if record else None,
        foxglove=live,
        metadata={
            "source": "run",
            "scenario": scenario.name,
            "mode": description.mode.value,
            "seed": str(description.seed),
        },
    )
    return RecordingProcess(setup)
