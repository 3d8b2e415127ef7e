"""One camera's video files of a dataset: episodes appended one after another to an H.264
mp4 (yuv420p, through the project's writer), a new file begun once one passes
VIDEO_FILE_MB. Frames are encoded as they come; none is kept."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from trajgen.export.layout import VIDEO_FILE_MB, VIDEO_PATH, chunk_file
from trajgen.sim.video import mp4_writer

__all__ = ["VideoFiles", "VideoSpan"]


@dataclass(frozen=True)
class VideoSpan:
    """Where an episode's frames lie: file (chunk, file index) and from/to timestamps (s
    from the file's first frame; to is one frame past the last)."""

    chunk_index: int
    file_index: int
    from_timestamp: float
    to_timestamp: float


class VideoFiles:
    """The video files of feature key under root at fps. begin() an episode, add() its
    frames, end() it for its span; close() finishes the last file."""

    def __init__(self, root: Path, key: str, fps: int) -> None:
        self._root, self._key, self._fps = root, key, fps
        self._files = 0
        self._writer: Any = None
        self._path: Path | None = None
        self._frames_in_file = 0
        self._start = 0

    def begin(self) -> None:
        if self._writer is not None and self._too_big():
            self._finish_file()
        if self._writer is None:
            chunk, file = chunk_file(self._files)
            self._path = self._root / VIDEO_PATH.format(
                video_key=self._key, chunk_index=chunk, file_index=file
            )
            self._path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = mp4_writer(self._path, self._fps)
            self._frames_in_file = 0
        self._start = self._frames_in_file

    def add(self, image: NDArray[np.uint8]) -> None:
        self._writer.append_data(image)
        self._frames_in_file += 1

    def end(self) -> VideoSpan:
        chunk, file = chunk_file(self._files)
        return VideoSpan(chunk, file, self._start / self._fps, self._frames_in_file / self._fps)

    def _too_big(self) -> bool:
        assert self._path is not None
        return self._path.stat().st_size >= VIDEO_FILE_MB * 1_000_000

    def _finish_file(self) -> None:
        self._writer.close()
        self._writer = None
        self._files += 1

    def close(self) -> None:
        if self._writer is not None:
            self._finish_file()
