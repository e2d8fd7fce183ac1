"""What the run tells its recording process first (``bench.recording.mcap_writer``): kept
apart so the run's process imports neither ``mcap`` nor ``foxglove`` (start-up time)."""

from __future__ import annotations

from typing import Any

import msgspec
from msgspec.structs import asdict


class WriterSetup(msgspec.Struct, frozen=True):
    """What the recording process needs before the first message."""

    lanes: tuple[str, ...]
    columns: tuple[str, ...]
    id_map: str
    """The CANaerospace ID map's path (to decode the frames)."""
    mcap_path: str | None = None
    """Where ``run.mcap`` goes; ``None``: no file (the live view only)."""
    foxglove: tuple[str, int] | None = None
    """Host and port of the live Foxglove server; ``None``: no server."""
    metadata: dict[str, str] = msgspec.field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The chunk the run sends first."""
        return asdict(self)

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> WriterSetup:
        """The setup from its chunk."""
        foxglove = raw.get("foxglove")
        return cls(
            lanes=tuple(raw["lanes"]),
            columns=tuple(raw["columns"]),
            id_map=str(raw["id_map"]),
            mcap_path=raw.get("mcap_path"),
            foxglove=None if foxglove is None else (str(foxglove[0]), int(foxglove[1])),
            metadata=dict(raw.get("metadata", {})),
        )
