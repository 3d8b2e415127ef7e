"""The LeRobot v3.0 dataset layout: file paths, the features and meta/info.json, and the
tables of meta/tasks.parquet and meta/episodes/.

A dataset directory holds meta/info.json, meta/stats.json, meta/tasks.parquet,
meta/episodes/chunk-NNN/file-NNN.parquet (one row per episode), data/chunk-NNN/
file-NNN.parquet (one row per frame) and videos/<camera key>/chunk-NNN/file-NNN.mp4
(episodes one after another in a file, found by their from/to timestamps). A chunk
holds at most CHUNKS_SIZE files.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import pyarrow as pa

__all__ = [
    "CHUNKS_SIZE",
    "CODEBASE_VERSION",
    "DATA_FILE_MB",
    "DATA_PATH",
    "EPISODES_PATH",
    "VIDEO_FILE_MB",
    "VIDEO_PATH",
    "camera_key",
    "chunk_file",
    "features",
    "info",
    "tasks_table",
]

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
"""Files per chunk directory."""
DATA_FILE_MB = 100
"""MB of frames after which a data file is closed and the next begun."""
VIDEO_FILE_MB = 200
"""MB of video after which a video file is closed and the next begun."""
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"


def chunk_file(n: int) -> tuple[int, int]:
    """The (chunk index, file index) of the n-th file (from 0) of a kind."""
    return divmod(n, CHUNKS_SIZE)


def camera_key(camera: str) -> str:
    """The feature key of a camera's images (observation.images.<camera>)."""
    return f"observation.images.{camera}"


def features(
    state_names: Sequence[str],
    action_names: Sequence[str],
    cameras: Sequence[str],
    fps: int,
    size: tuple[int, int],
) -> dict[str, dict[str, Any]]:
    """The features of info.json: dtype, shape and names of each frame's fields (videos
    with their codec's description)."""
    width, height = size
    out: dict[str, dict[str, Any]] = {
        "observation.state": {
            "dtype": "float32",
            "shape": [len(state_names)],
            "names": list(state_names),
        },
        "action": {"dtype": "float32", "shape": [len(action_names)], "names": list(action_names)},
    }
    for cam in cameras:
        out[camera_key(cam)] = {
            "dtype": "video",
            "shape": [height, width, 3],
            "names": ["height", "width", "channels"],
            "info": {
                "video.height": height,
                "video.width": width,
                "video.codec": "h264",
                "video.pix_fmt": "yuv420p",
                "video.is_depth_map": False,
                "video.fps": fps,
                "video.channels": 3,
                "has_audio": False,
            },
        }
    out["timestamp"] = {"dtype": "float32", "shape": [1], "names": None}
    for name in ("frame_index", "episode_index", "index", "task_index"):
        out[name] = {"dtype": "int64", "shape": [1], "names": None}
    return out


def info(
    feats: dict[str, dict[str, Any]],
    *,
    robot_type: str,
    fps: int,
    episodes: int,
    frames: int,
    tasks: int,
) -> dict[str, Any]:
    """meta/info.json's content."""
    return {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": robot_type,
        "total_episodes": episodes,
        "total_frames": frames,
        "total_tasks": tasks,
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": DATA_FILE_MB,
        "video_files_size_in_mb": VIDEO_FILE_MB,
        "fps": fps,
        "splits": {"train": f"0:{episodes}"},
        "data_path": DATA_PATH,
        "video_path": VIDEO_PATH,
        "features": feats,
    }


def tasks_table(tasks: Sequence[str]) -> pa.Table:
    """meta/tasks.parquet: one row per task, its text as the (pandas) index and its
    task_index, as pandas.read_parquet gives it back to LeRobot's reader."""
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": "task",
                "field_name": "task",
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.2.3",
    }
    schema = pa.schema(
        [("task_index", pa.int64()), ("task", pa.string())],
        metadata={b"pandas": json.dumps(pandas_meta).encode()},
    )
    return pa.table(
        {"task_index": pa.array(range(len(tasks)), pa.int64()), "task": pa.array(tasks)},
        schema=schema,
    )
