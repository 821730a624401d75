"""Reading a scenario's ``.rrd`` recording back in tests (Rerun 0.41's ``RrdReader``)."""

from __future__ import annotations

from pathlib import Path

from rerun.chunk import RrdReader


def column_rows(path: Path, entity: str, column: str, index: str = "pose") -> list[tuple]:
    """``(index value, value)`` of ``column`` logged on ``entity``, sorted by the index.

    Chunks are split and merged by Rerun's batcher, so the column is gathered across chunks;
    static rows (no ``index`` column) come first with index ``None``. ``entity`` matches with or
    without its leading ``/``.
    """
    want = entity.lstrip("/")
    rows: list[tuple] = []
    for chunk in RrdReader(path).stream().to_chunks():
        if chunk.entity_path.lstrip("/") != want:
            continue
        rb = chunk.to_record_batch()
        if column not in rb.schema.names:
            continue
        values = rb.column(column).to_pylist()
        idx = rb.column(index).to_pylist() if index in rb.schema.names else [None] * len(values)
        rows += list(zip(idx, values, strict=True))
    rows.sort(key=lambda r: -1 if r[0] is None else r[0])
    return rows
