"""One episode as one value: what to do, who answers, how the loop runs, where it goes.

An EpisodeSpec is frozen and nested; its leaf names are unique across its parts, so
that a flat mapping of them (`EpisodeSpec.from_fields(task="...", max_attempts=1)`,
the CLI's options, `trajgen.run`'s keywords) names exactly one field each. It is
validated once, here, with messages naming the valid values; what depends on the
installation or the task registry (is the robot's package there, does the task id
exist, can the segmenter load) is checked when the spec is assembled
(trajgen.wiring.assemble), as are a real robot's host, camera and detector (a camera
may be given as a frame source there). It reads and writes JSON and TOML losslessly.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from trajgen.agent.config import EpisodeConfig
from trajgen.errors import InvalidValueError, one_of
from trajgen.llm import CACHE_MODES, CallSettings, LLMConfigError, parse_spec
from trajgen.perception.detectors import DETECTORS
from trajgen.robots.catalog import ROBOTS

__all__ = [
    "ALIASES",
    "FIELD_HELP",
    "PARTS",
    "EpisodeSpec",
    "Goal",
    "ModelSpec",
    "OutputSpec",
    "RealRobotSpec",
    "SegmenterSpec",
    "SpecError",
    "field_names",
    "spec_toml",
]


class SpecError(InvalidValueError):
    """A spec (or a field of one) that cannot describe an episode; the message names the
    field and the valid values."""


class _Part(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Goal(_Part):
    """What to do. task: a registered task id (`trajgen tasks`); or instruction, a
    free-form command, on scene (a scene text, see `trajgen kinds`) or on scene_from (a
    task id whose scene to build). On a real robot an instruction alone (the scene is the
    one in front of it). A scene or scene_from alone is a session's scene, its commands
    typed later (`trajgen chat`); an episode needs a task or an instruction. trial, seed:
    choose the scene (episode_rng(task, trial, seed)) and the sampling seed."""

    task: str | None = None
    instruction: str | None = None
    scene: str | None = None
    scene_from: str | None = None
    trial: int = Field(default=0, ge=0)
    seed: int = 0


class ModelSpec(_Part):
    """Who answers. llm: a backend spec ("openai:gpt-4o", "ollama:llama3.1", "reference",
    a control "null" / "near-miss"; None = chosen from the environment when assembled:
    TRAJGEN_LLM, then the first API key found, else the scripted reference). base_url: an
    OpenAI-compatible endpoint. cache: the response cache directory (None = no cache);
    cache_mode: record, replay or off. timeout_s: s per request (None = the backend's).
    max_concurrent, requests_per_minute, tokens_per_minute: override the backend's rate
    limits (None = keep them, 0 = no limit). max_retries: HTTP retries per call (None =
    the default policy's)."""

    llm: str | None = None
    base_url: str | None = None
    cache: Path | None = None
    cache_mode: str = "record"
    timeout_s: float | None = None
    max_concurrent: int | None = None
    requests_per_minute: float | None = None
    tokens_per_minute: float | None = None
    max_retries: int | None = None

    @field_validator("llm")
    @classmethod
    def _known_backend(cls, spec: str | None) -> str | None:
        if spec is not None:
            try:
                parse_spec(spec)
            except LLMConfigError as exc:
                raise ValueError(str(exc)) from None
        return spec

    @field_validator("cache_mode")
    @classmethod
    def _known_cache_mode(cls, mode: str) -> str:
        return one_of("cache mode", mode, CACHE_MODES)

    @model_validator(mode="after")
    def _calls_valid(self) -> ModelSpec:
        self.calls()
        return self

    def calls(self, limits_file: Path | None = None) -> CallSettings:
        """The backends' call settings; limits_file: where a sweep's workers share the
        rate limits (None = this process only)."""
        return CallSettings(
            timeout_s=self.timeout_s,
            max_concurrent=self.max_concurrent,
            requests_per_minute=self.requests_per_minute,
            tokens_per_minute=self.tokens_per_minute,
            limits_file=limits_file,
            max_retries=self.max_retries,
        )


class SegmenterSpec(_Part):
    """What detect_object segments with: detector, one of DETECTORS ("sim" = the
    simulated camera's segmentation); weights: the local weights directory of a model
    detector (never downloaded). How it measures (camera or ground-truth) is the
    config's perception."""

    detector: str = "sim"
    weights: Path | None = None

    @field_validator("detector")
    @classmethod
    def _known_detector(cls, name: str) -> str:
        return one_of("detector", name, DETECTORS)


class RealRobotSpec(_Part):
    """A real robot's connections (the robot itself is the config's robot). robot_host:
    the address of its controller. camera: recorded:DIR or realsense:CALIB."""

    robot_host: str | None = None
    camera: str | None = None


class OutputSpec(_Part):
    """Where the episode goes. out_dir: the directory of its record, video, images and
    stills; keep_files: False writes nothing there (and no video). Which episodes keep a
    video is the config's video. rerun: the file (.rrd) to write a Rerun recording of the
    episode to, also when keep_files is False (None: none; needs the extra rerun)."""

    out_dir: Path = Path("runs")
    keep_files: bool = True
    rerun: Path | None = None


PARTS: tuple[tuple[str, type[BaseModel]], ...] = (
    ("goal", Goal),
    ("model", ModelSpec),
    ("config", EpisodeConfig),
    ("segmenter", SegmenterSpec),
    ("real", RealRobotSpec),
    ("output", OutputSpec),
)
"""The spec's parts in order: (attribute, type). config is the loop's own settings
(trajgen.agent.EpisodeConfig: robot, perception and image modes, judge, prompt variant,
method, loop and track modes, attempts and budgets, video)."""


def _owners() -> dict[str, str]:
    owners: dict[str, str] = {}
    for part, kind in PARTS:
        for name in kind.model_fields:
            if name in owners:  # pragma: no cover - the parts' names are unique
                raise TypeError(f"field {name!r} is in both {owners[name]} and {part}")
            owners[name] = part
    return owners


_OWNER = _owners()


def field_names() -> tuple[str, ...]:
    """Every leaf field of an EpisodeSpec, in the order of its parts."""
    return tuple(_OWNER)


def _message(exc: ValidationError) -> str:
    """Each complaint of exc; pydantic's own (a type, a bound) after the field it is
    about (its leaf name), the validators' as they are (they name what they check)."""
    said = []
    for e in exc.errors():
        msg = str(e["msg"])
        if e["type"] == "value_error":
            said.append(msg.removeprefix("Value error, "))
            continue
        where = next((str(p) for p in reversed(e["loc"]) if str(p) in _OWNER), "")
        said.append(f"{where}: {msg}" if where else msg)
    return "; ".join(said)


class EpisodeSpec(_Part):
    """Everything one episode is: goal (what to do), model (who answers and how it is
    called), config (the loop: robot, perception mode, vision, judge, prompt variant,
    method, loop and track modes, attempts, budgets, video), segmenter (the detector),
    real (a real robot's host and camera) and output (where its files go).

    Build one with EpisodeSpec(goal=Goal(task="push_can_right")) or, by leaf names,
    EpisodeSpec.from_fields(task="push_can_right", max_attempts=1). Invalid values raise
    a ValueError naming the field and the valid values (SpecError from from_fields, parse,
    load and the readers)."""

    goal: Goal = Goal()
    model: ModelSpec = ModelSpec()
    config: EpisodeConfig = EpisodeConfig()
    segmenter: SegmenterSpec = SegmenterSpec()
    real: RealRobotSpec = RealRobotSpec()
    output: OutputSpec = OutputSpec()

    @model_validator(mode="after")
    def _consistent(self) -> EpisodeSpec:
        g = self.goal
        scenes = (g.scene is not None) + (g.scene_from is not None)
        if g.task is not None and g.instruction is not None:
            raise ValueError(
                "--task and --instruction exclude each other; for a task's scene with your "
                "own instruction use --scene-from ID (task=, instruction=, scene_from= in "
                "Python)"
            )
        if g.task is not None and scenes:
            raise ValueError("--scene and --scene-from go with --instruction, not with --task")
        if scenes > 1:
            raise ValueError("give one of --scene (a scene text) or --scene-from (a task id)")
        if g.task is None and g.instruction is None and not scenes:
            raise ValueError(
                "give --task ID (see `trajgen tasks`), or --instruction TEXT with --scene or "
                "--scene-from (task=, instruction=, scene=, scene_from= in Python)"
            )
        if g.instruction is not None and not scenes and ROBOTS[self.config.robot].runs != "real":
            raise ValueError(
                '--instruction needs exactly one of --scene "red apple, bowl" (see `trajgen '
                "kinds`) or --scene-from TASK (in Python: exactly one of scene= or scene_from=)"
            )
        return self

    # --- by leaf names ------------------------------------------------------------------
    @classmethod
    def from_fields(cls, base: EpisodeSpec | None = None, **values: Any) -> EpisodeSpec:
        """base (default: every default) with the leaf fields values replaced.
        SpecError naming the valid fields for a name that is none."""
        unknown = sorted(set(values) - set(_OWNER))
        if unknown:
            raise SpecError(
                f"unknown spec field(s) {', '.join(unknown)}; valid: {', '.join(_OWNER)}"
            )
        data = base.model_dump() if base is not None else {p: k().model_dump() for p, k in PARTS}
        for name, value in values.items():
            data[_OWNER[name]][name] = value
        return cls.parse(data)

    @classmethod
    def parse(cls, data: Mapping[str, Any]) -> EpisodeSpec:
        """The spec of data (part -> field -> value); SpecError with every complaint,
        each naming its field."""
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            raise SpecError(_message(exc)) from None

    @classmethod
    def from_names(cls, base: EpisodeSpec | None = None, **values: Any) -> EpisodeSpec:
        """from_fields, also taking the short names of ALIASES (attempts=, variant=, ...)."""
        both = [(a, f) for a, f in ALIASES.items() if a in values and f in values]
        if both:
            raise SpecError(f"{both[0][0]} is another name for {both[0][1]}: give one")
        return cls.from_fields(base, **{ALIASES.get(k, k): v for k, v in values.items()})

    def with_fields(self, **values: Any) -> EpisodeSpec:
        """This spec with the leaf fields values replaced (validated again)."""
        return EpisodeSpec.from_fields(self, **values)

    def fields(self) -> dict[str, Any]:
        """Every leaf field and its value (the flat view from_fields reads)."""
        return {name: getattr(getattr(self, part), name) for name, part in _OWNER.items()}

    # --- files --------------------------------------------------------------------------
    def to_json(self) -> str:
        return self.model_dump_json(indent=2)

    @classmethod
    def from_json(cls, text: str) -> EpisodeSpec:
        try:
            return cls.model_validate_json(text)
        except ValidationError as exc:
            raise SpecError(_message(exc)) from None

    def to_toml(self) -> str:
        return spec_toml(self.model_dump(mode="json"))

    @classmethod
    def from_toml(cls, text: str) -> EpisodeSpec:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise SpecError(f"not TOML: {exc}") from None
        return cls.parse(data)

    def save(self, path: Path) -> Path:
        """Write the spec as JSON (.json) or TOML (.toml)."""
        text = self.to_toml() if path.suffix == ".toml" else self.to_json()
        path.write_text(text, encoding="utf-8")
        return path

    @classmethod
    def load(cls, path: Path) -> EpisodeSpec:
        """Read a spec file: TOML for .toml, else JSON. SpecError when it is neither or
        describes no valid episode."""
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise SpecError(f"cannot read the spec file {path}: {exc}") from None
        return cls.from_toml(text) if path.suffix == ".toml" else cls.from_json(text)


# --- a small TOML writer (tomllib reads; nothing in the standard library writes) ----------
def _toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in ('"', "\\"):
            out.append("\\" + ch)
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F or 0xD800 <= ord(ch) <= 0xDFFF:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__} {value!r}")


def spec_toml(data: Mapping[str, Mapping[str, Any]]) -> str:
    """data (part -> field -> JSON-able value) as TOML, one table per part. A None is
    left out: every field that may be None has None as its default."""
    lines: list[str] = []
    for part, values in data.items():
        lines.append(f"[{part}]")
        for key, value in values.items():
            if value is not None:
                lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


ALIASES: dict[str, str] = {
    "record": "out_dir",
    "timeout": "timeout_s",
    "rpm": "requests_per_minute",
    "tpm": "tokens_per_minute",
    "attempts": "max_attempts",
    "variant": "prompt_variant",
}
"""Shorter names the front doors also take for some fields (--attempts, attempts=)."""

FIELD_HELP: dict[str, str] = {
    "task": "Task id (see `trajgen tasks`).",
    "instruction": "A free-form instruction instead of a task (with --scene or --scene-from).",
    "scene": 'Objects for --instruction (or a chat), e.g. "red apple, bowl, blue can" or '
    '"apple@0.1,0.5; bowl" (see `trajgen kinds`).',
    "scene_from": "Use this task's scene (for --instruction, or a chat's commands).",
    "trial": "Trial number: picks the scene.",
    "seed": "Seed: picks the scene (and the sampling seed).",
    "llm": "Backend and model, e.g. openai:gpt-4o, anthropic:claude-sonnet-4-5, "
    "ollama:llama3.1, reference, or a control (null, near-miss). Default: chosen from the "
    "environment (TRAJGEN_LLM, then the first API key found, else reference).",
    "base_url": "Any OpenAI-compatible endpoint.",
    "cache": "Response cache directory (record/replay).",
    "cache_mode": f"With --cache: {', '.join(CACHE_MODES)}.",
    "timeout_s": "s per model request (default: the backend's; 120 cloud).",
    "max_concurrent": "Model requests in flight at once, per backend (0 = no limit).",
    "requests_per_minute": "Model requests per minute, per backend (0 = no limit).",
    "tokens_per_minute": "Model tokens per minute, per backend (0 = no limit).",
    "max_retries": "HTTP retries per model call (default: the retry policy's).",
    "max_attempts": "Attempts incl. re-plans (1 = first try, re-planning off).",
    "max_turns": "Model replies per attempt.",
    "max_corrections": "Consecutive replies whose code failed before an attempt ends as "
    "non-executable (the paper: 3).",
    "max_tokens": "Prompt + completion tokens over the whole episode.",
    "max_model_s": "s of the model's time per episode: reply latency + its code's own time "
    "(the simulator's is not counted).",
    "prompt_variant": "Prompt variant (main, main+hints, ...; see `trajgen prompt`).",
    "method": "Method: zero_shot (the paper's) or a Code-as-Policies baseline (cap, ...).",
    "robot": "The robot, by name (see `trajgen robots`).",
    "temperature": "Sampling temperature.",
    "max_reply_tokens": "Tokens per model reply.",
    "video": "Which episodes keep an mp4: all, failures (rendered only when the ground "
    "truth is not a success) or none.",
    "video_fps": "Frames per second of the video.",
    "overlays": "What the video draws in the scene: a comma list of boxes, path, gripper, "
    "caption; or all, or none.",
    "track_hz": "Hz at which top-camera frames are kept for object tracking.",
    "perception": "How detect_object measures: camera or ground-truth.",
    "vision": "Camera images for planning: none (numbers only, the paper's), start (the "
    "top-down image beside the instruction) or every-detect (each detection's image, boxes "
    "drawn).",
    "vision_front": "With --vision start, the front view as well.",
    "vision_size": "px of the longer side of planning images.",
    "vision_detail": "OpenAI image detail: low, high or auto.",
    "judge": "What the success judge sees: tracks (the track table, the paper's), frames "
    "(time-stamped top-down and front images instead) or both.",
    "judge_frames": "Time steps shown to a frames judge.",
    "judge_size": "px of the longer side of the judge's images.",
    "loop": "The loop: trajgen (this project's) or paper (the authors').",
    "track": "The judge's table: dense (this project's) or paper (the authors').",
    "between_attempts": "Before a re-plan: scene-reset, or arm-home (objects stay; the "
    "authors'; with --loop paper).",
    "detector": f"What detect_object segments with: {', '.join(DETECTORS)}.",
    "weights": "Local weights directory for --detector (never downloaded).",
    "robot_host": "Address of a real robot's controller (with --robot).",
    "camera": "A real robot's camera: recorded:DIR (a recorded RGB-D sequence, its last frame "
    "held) or realsense:CALIB (a RealSense placed by a calibration JSON).",
    "out_dir": "Directory for the episode's record, video and images.",
    "rerun": "Also write the episode as a Rerun recording to this .rrd file (boxes, planned "
    "and executed paths, camera stills); needs pip install 'trajgen[rerun]'.",
    "keep_files": "Write the record and video (off: nothing is kept on disk, no video).",
}
"""One line of help per leaf field: the CLI's option help and the API's keyword docs."""
