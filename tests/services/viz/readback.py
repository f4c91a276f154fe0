"""Read a recording back with rerun's own reader (``rerun.chunk.RrdReader``)."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import rerun as rr
from rerun.chunk import Chunk, RrdReader


@dataclass
class Readback:
    """The chunks of a recording's first recording store, by entity path (leading '/')."""

    application_id: str
    recording_id: str
    blueprints: int
    chunks: dict[str, list[Chunk]] = field(default_factory=lambda: defaultdict(list))

    @property
    def entities(self) -> set[str]:
        return set(self.chunks)

    def rows(self, entity: str, *, static: bool | None = None) -> int:
        return sum(
            c.num_rows for c in self.chunks[entity] if static is None or c.is_static == static
        )

    def temporal_chunks(self, entity: str) -> list[Chunk]:
        return [c for c in self.chunks[entity] if not c.is_static]

    def values(self, entity: str, component: str) -> list:
        out = []
        for chunk in self.chunks[entity]:
            batch = chunk.to_record_batch()
            if component in batch.schema.names:
                out += batch.column(component).to_pylist()
        return out

    def text(self, entity: str) -> str:
        texts = [t for row in self.values(entity, "TextDocument:text") for t in row or []]
        assert texts, f"{entity} holds no text document"
        return texts[-1]


def read(path: Path) -> Readback:
    reader = RrdReader(path)
    (store,) = reader.recordings()
    back = Readback(store.application_id, store.recording_id, len(reader.blueprints()))
    for chunk in reader.stream(store=store):
        back.chunks[chunk.entity_path].append(chunk)
    return back


def p(entity: str) -> str:
    """An entity path as the reader spells it."""
    return "/" + entity.lstrip("/")


def blueprint_fields(path: Path) -> dict[str, list]:
    """Component → every value in the recording's blueprint (view names, origins, timeline)."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    fields: dict[str, list] = defaultdict(list)
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if name.startswith(
                ("ViewBlueprint:", "TimePanelBlueprint:", "ContainerBlueprint:", "EyeControls3D:")
            ):
                fields[name] += [v for row in batch.column(name).to_pylist() for v in row or []]
    return fields


class CountingStream:
    """A real recording stream that counts its log and send_columns calls."""

    def __init__(self, rec: rr.RecordingStream) -> None:
        self.rec = rec
        self.calls = 0

    def __getattr__(self, name):
        attribute = getattr(self.rec, name)
        if name not in ("log", "send_columns"):
            return attribute

        def counted(*args, **kwargs):
            self.calls += 1
            return attribute(*args, **kwargs)

        return counted
