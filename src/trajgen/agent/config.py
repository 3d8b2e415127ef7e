"""Settings of one episode, as validated data."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["EpisodeConfig"]


class EpisodeConfig(BaseModel):
    """How an episode runs.

    max_attempts: attempts including re-plans (1 = re-planning off).
    max_turns: model replies per attempt. max_corrections: consecutive replies
    whose code failed before the attempt ends as non-executable (the paper: 3).
    max_tokens: prompt + completion tokens over the whole episode.
    max_wall_s: s of wall time for the whole episode.
    output_mode: "code" (python that calls execute_trajectory) or "numbers"
    (poses as numbers between <trajectory> tags). gripper_mode: "functions"
    (open_gripper/close_gripper) or "binary" (a fifth pose value, 0 open 1 closed).
    prompt_variant: a named variant of the main prompt ("main" = full).
    temperature: sampling temperature; max_reply_tokens: per reply.
    video: write an mp4 of the episode. video_fps: frames per second of it.
    track_hz: Hz at which top-camera frames are kept for object tracking.
    perception: "camera" (boxes from rendered depth + segmentation) or
    "ground_truth" (boxes from the simulator's state; the paper's CaP comparison).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    max_attempts: int = Field(default=3, ge=1, le=20)
    max_turns: int = Field(default=12, ge=1, le=200)
    max_corrections: int = Field(default=3, ge=0, le=20)
    max_tokens: int = Field(default=400_000, ge=1)
    max_wall_s: float = Field(default=900.0, gt=0)
    output_mode: Literal["code", "numbers"] = "code"
    gripper_mode: Literal["functions", "binary"] = "functions"
    prompt_variant: str = "main"
    temperature: float = Field(default=0.0, ge=0.0, le=2.0)
    max_reply_tokens: int = Field(default=4096, ge=16)
    video: bool = True
    video_fps: float = Field(default=15.0, gt=0, le=60)
    track_hz: float = Field(default=5.0, gt=0, le=50)
    perception: Literal["camera", "ground_truth"] = "camera"
