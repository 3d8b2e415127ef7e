"""Settings of one episode, as validated data."""

from __future__ import annotations

from functools import cache

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from trajgen.errors import InvalidValueError, one_of
from trajgen.llm.images import DETAILS
from trajgen.prompts import VISION, PromptVariant, get_variant
from trajgen.robots.catalog import robot_entry
from trajgen.viz.overlays import OVERLAYS, parse_overlays

__all__ = [
    "BETWEEN_ATTEMPTS",
    "JUDGE_MODES",
    "LOOP_MODES",
    "PERCEPTION_MODES",
    "TRACK_MODES",
    "VIDEO_POLICIES",
    "VISION_MODES",
    "EpisodeConfig",
]

PERCEPTION_MODES = ("camera", "ground-truth")
"""How detect_object measures what it prints. camera: the top camera's depth image,
segmented and boxed (the paper's pipeline). ground-truth: the same printout from the
simulator's object geometry (the paper's Code-as-Policies comparison ran both methods
so). The success-detection tracks come from the camera in both."""

VISION_MODES = ("none", "start", "every-detect")
"""Which camera images the model sees. none: numbers only (the paper's). start: the
top-down RGB image (and the front view with vision_front) in the first user message,
beside the instruction. every-detect: each detect_object result comes with the top-down
image it was measured in, the detected boxes drawn on it."""

JUDGE_MODES = ("tracks", "frames", "both")
"""What the success-detection message shows. tracks: the track table (the paper's).
frames: judge_frames top-down and front images sampled over the attempt, time-stamped,
instead of the table. both: the table and the frames."""


LOOP_MODES = ("trajgen", "paper")
"""How a reply's code runs and what the loop says back. paper: the authors' loop (a turn
ends at the first block that raises or prints; no message their loop did not send; a
cumulative summary and a new conversation for each re-plan). trajgen: every block of a
reply runs, with this project's nudges and correction counter (a named addition)."""

TRACK_MODES = ("paper", "dense")
"""What the success-detection table holds. paper: each tracked object's position and
orientation at every 20th frame rendered while the arm moves, as the authors' judge read.
dense: this project's table (simplified paths, sizes, timestamps, the gripper; a named
addition)."""

BETWEEN_ATTEMPTS = ("arm-home", "scene-reset")
"""What happens before a re-plan. arm-home: the arm returns home and the objects stay
where the failed attempt left them (the authors' loop). scene-reset: the whole scene is
built again from the episode's seed (a named addition)."""


VIDEO_POLICIES = ("all", "failures", "none")
"""Which episodes keep an mp4: all; failures (the simulator's states are kept and the
video rendered only when the ground truth is not a success); none (no video)."""


@cache
def _variant(name: str, images: bool) -> PromptVariant:
    """The prompt variant name, with the "vision" addition when images are sent."""
    variant = get_variant(name)
    if images and VISION not in variant.additions:
        return variant.plus(VISION)
    return variant


class EpisodeConfig(BaseModel):
    """How an episode runs.

    max_attempts: attempts including re-plans (1 = re-planning off).
    max_turns: model replies per attempt. max_corrections: consecutive replies
    whose code failed before the attempt ends as non-executable (the paper: 3).
    max_tokens: prompt + completion tokens over the whole episode.
    max_model_s: s of the model's time over the whole episode: its replies' latency plus its
    code's own time (a block's duration less the time inside its API calls). The
    simulator's work, bounded by its own per-block budgets, and trajgen's do not count,
    so how busy the machine is never ends an episode. (Records before schema 5 stored
    max_wall_s, the episode's wall time; it is read as this.)
    prompt_variant: a named variant of the main prompt (trajgen.prompts.VARIANTS;
    "main" = the full prompt). The variant also sets the output mode (code, or
    poses as numbers between <trajectory> tags) and the gripper mode (functions,
    or a fifth pose value).
    method: a key of trajgen.wiring.METHODS ("zero_shot" = the paper's; checked when the
    episode is assembled, where the methods are registered).
    robot: the --robot name of trajgen.robots.catalog.ROBOTS the episode runs on.
    temperature: sampling temperature; max_reply_tokens: per reply.
    video: which episodes keep an mp4, one of VIDEO_POLICIES (a bool reads as "all" or
    "none", as records before the policy stored it). video_fps: frames per second of it.
    overlays: what the video (and a viewer) draws in the scene, names of
    trajgen.viz.OVERLAYS (detected boxes, planned and executed path, gripper, caption).
    track_hz: Hz at which top-camera frames are kept for object tracking.
    perception: one of PERCEPTION_MODES.
    vision: one of VISION_MODES; any but "none" switches on the prompt's "vision"
    addition. vision_front: with "start", the front view as well. vision_size: px of
    the longer side of images sent for planning (a provider's own limit may lower it,
    with a note in the record). vision_detail: OpenAI's detail level (DETAILS).
    judge: one of JUDGE_MODES. judge_frames: time steps sampled for "frames"/"both"
    (each a top-down and a front image). judge_size: px of the longer side of those.
    loop: one of LOOP_MODES. track: one of TRACK_MODES. between_attempts: one of
    BETWEEN_ATTEMPTS (the trajgen loop's re-plan messages say the scene was reset, so it
    takes scene-reset only).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    max_attempts: int = Field(default=3, ge=1, le=20)
    max_turns: int = Field(default=12, ge=1, le=200)
    max_corrections: int = Field(default=3, ge=0, le=20)
    max_tokens: int = Field(default=400_000, ge=1)
    max_model_s: float = Field(default=900.0, gt=0)
    prompt_variant: str = "main"
    method: str = "zero_shot"
    robot: str = "panda"
    temperature: float = Field(default=0.0, ge=0.0, le=2.0)
    max_reply_tokens: int = Field(default=4096, ge=16)
    video: str = "all"
    video_fps: float = Field(default=10.0, gt=0, le=60)
    overlays: tuple[str, ...] = OVERLAYS
    track_hz: float = Field(default=5.0, gt=0, le=50)
    perception: str = "camera"
    vision: str = "none"
    vision_front: bool = False
    vision_size: int = Field(default=640, ge=16, le=8192)
    vision_detail: str = "auto"
    judge: str = "tracks"
    judge_frames: int = Field(default=6, ge=1, le=32)
    judge_size: int = Field(default=320, ge=16, le=8192)
    loop: str = "trajgen"
    track: str = "dense"
    between_attempts: str = "scene-reset"

    @model_validator(mode="before")
    @classmethod
    def _older_names(cls, data: object) -> object:
        if isinstance(data, dict) and "max_wall_s" in data and "max_model_s" not in data:
            data = {k: v for k, v in data.items() if k != "max_wall_s"} | {
                "max_model_s": data["max_wall_s"]
            }
        return data

    @field_validator("video", mode="before")
    @classmethod
    def _video_policy(cls, value: object) -> object:
        if isinstance(value, bool):
            return "all" if value else "none"
        return value

    @field_validator("video")
    @classmethod
    def _known_video(cls, policy: str) -> str:
        return one_of("video policy", policy, VIDEO_POLICIES)

    @field_validator("loop")
    @classmethod
    def _known_loop(cls, mode: str) -> str:
        return one_of("loop mode", mode, LOOP_MODES)

    @field_validator("track")
    @classmethod
    def _known_track(cls, mode: str) -> str:
        return one_of("track mode", mode, TRACK_MODES)

    @field_validator("between_attempts")
    @classmethod
    def _known_between(cls, mode: str) -> str:
        return one_of("between-attempts mode", mode, BETWEEN_ATTEMPTS)

    @model_validator(mode="after")
    def _loop_tells_the_truth(self) -> EpisodeConfig:
        if self.loop == "trajgen" and self.between_attempts != "scene-reset":
            raise InvalidValueError(
                f"loop 'trajgen' re-plans saying the scene was reset, so it takes "
                f"between_attempts 'scene-reset' only (got {self.between_attempts!r}); "
                "with 'arm-home' use loop 'paper'"
            )
        return self

    @field_validator("vision")
    @classmethod
    def _known_vision(cls, mode: str) -> str:
        return one_of("vision mode", mode, VISION_MODES)

    @field_validator("vision_detail")
    @classmethod
    def _known_detail(cls, detail: str) -> str:
        return one_of("image detail", detail, DETAILS)

    @field_validator("judge")
    @classmethod
    def _known_judge(cls, mode: str) -> str:
        return one_of("judge mode", mode, JUDGE_MODES)

    @field_validator("perception")
    @classmethod
    def _known_perception(cls, mode: str) -> str:
        return one_of("perception mode", mode, PERCEPTION_MODES)

    @field_validator("overlays")
    @classmethod
    def _known_overlays(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        return parse_overlays(",".join(names) or "none")

    @field_validator("prompt_variant")
    @classmethod
    def _known_variant(cls, name: str) -> str:
        _variant(name, False)
        return name

    @field_validator("robot")
    @classmethod
    def _known_robot(cls, name: str) -> str:
        try:
            robot_entry(name)
        except KeyError as exc:
            raise InvalidValueError(str(exc)) from None
        return name

    def variant(self) -> PromptVariant:
        """The prompt variant, with its output and gripper modes (and the "vision"
        addition when images are sent for planning); a name is parsed once per process."""
        return _variant(self.prompt_variant, self.vision != "none")

    @property
    def records_video(self) -> bool:
        """Whether the episode records a video (kept for every episode or failures only)."""
        return self.video != "none"

    @property
    def images_to_model(self) -> bool:
        """Whether the planning model or the judge is sent images."""
        return self.vision != "none" or self.judge != "tracks"
