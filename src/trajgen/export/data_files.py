"""The frame tables of a dataset (data/chunk-NNN/file-NNN.parquet): one row per frame,
written episode by episode, a new file begun once one passes DATA_FILE_MB."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from numpy.typing import NDArray

from trajgen.export.layout import DATA_FILE_MB, DATA_PATH, chunk_file

__all__ = ["DataFiles", "frame_schema", "frame_table"]


def frame_schema(state_dim: int, action_dim: int) -> pa.Schema:
    """The frame table's columns: vectors as fixed-size float32 lists, scalars."""
    return pa.schema(
        [
            ("observation.state", pa.list_(pa.float32(), state_dim)),
            ("action", pa.list_(pa.float32(), action_dim)),
            ("timestamp", pa.float32()),
            ("frame_index", pa.int64()),
            ("episode_index", pa.int64()),
            ("index", pa.int64()),
            ("task_index", pa.int64()),
        ]
    )


def _vectors(a: NDArray[np.float32]) -> pa.FixedSizeListArray:
    flat = pa.array(np.ascontiguousarray(a, dtype=np.float32).reshape(-1), pa.float32())
    return pa.FixedSizeListArray.from_arrays(flat, a.shape[1])


def frame_table(
    state: NDArray[np.float32],
    action: NDArray[np.float32],
    timestamp: NDArray[np.float32],
    *,
    episode_index: int,
    first_index: int,
    task_index: int,
) -> pa.Table:
    """One episode's rows; index counts frames over the whole dataset from first_index."""
    n = len(state)
    return pa.Table.from_arrays(
        [
            _vectors(state),
            _vectors(action),
            pa.array(timestamp, pa.float32()),
            pa.array(np.arange(n, dtype=np.int64)),
            pa.array(np.full(n, episode_index, dtype=np.int64)),
            pa.array(np.arange(first_index, first_index + n, dtype=np.int64)),
            pa.array(np.full(n, task_index, dtype=np.int64)),
        ],
        schema=frame_schema(state.shape[1], action.shape[1]),
    )


class DataFiles:
    """The data files under root; add() an episode's table, for its (chunk, file)."""

    def __init__(self, root: Path) -> None:
        self._root = root
        self._files = 0
        self._writer: pq.ParquetWriter | None = None
        self._bytes = 0

    def add(self, table: pa.Table) -> tuple[int, int]:
        if self._writer is not None and self._bytes >= DATA_FILE_MB * 1_000_000:
            self._writer.close()
            self._writer = None
            self._files += 1
        chunk, file = chunk_file(self._files)
        if self._writer is None:
            path = self._root / DATA_PATH.format(chunk_index=chunk, file_index=file)
            path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = pq.ParquetWriter(path, table.schema, compression="snappy")
            self._bytes = 0
        self._writer.write_table(table)
        self._bytes += table.nbytes
        return chunk, file

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
