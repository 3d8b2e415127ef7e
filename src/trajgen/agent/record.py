"""The episode record: everything that happened in one episode, as typed data in one JSON file.

It is the single source for replays, reports and failure analysis. Times are
seconds; token counts are the provider's. Nothing here holds an API key.

Model text is stored losslessly (a lone surrogate as its JSON escape), a record file
is capped in size (RECORD_MAX_CHARS: its longest texts are cut, each with a marker
holding the size and sha256 of what was cut) and never overwritten.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Literal, TypeVar

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import PydanticSerializationError

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.spec import EpisodeSpec
from trajgen.errors import UsageError
from trajgen.llm import PROVIDERS, BackendKind
from trajgen.perception import Box3D
from trajgen.prompts import EXECUTE_TRAJECTORY
from trajgen.text import capped, json_lossless

__all__ = [
    "RECORD_MAX_CHARS",
    "SCHEMA_VERSION",
    "AttemptRecord",
    "BlockRecord",
    "CallRecord",
    "DetectedBox",
    "EpisodeRecord",
    "GroundTruth",
    "ImageRecord",
    "MessageRecord",
    "ModelJudgement",
    "Provenance",
    "RecordError",
    "StillRecord",
    "StillsRecord",
    "TokenCount",
    "TurnRecord",
    "load_record",
    "model_json",
    "read_model_json",
]

SCHEMA_VERSION = 5
"""5: the episode's time budget counts the model's time (config.max_model_s, end reason
budget_model_time; earlier records' max_wall_s is read as it); the episode's stills
(EpisodeRecord.stills) and provenance (Provenance: versions, machine, GL renderer); None
in older records.
4: the episode's spec (EpisodeSpec, whole; None in a record written without one).
3: the end reasons harness_error and interrupted, the record's error and
capped_from_chars. 2: config typed (EpisodeConfig), backend kind, detected boxes, error
types, per-call durations and truncation flags. Records of versions 1 and 2 still load
(the new fields are empty or derived)."""

RECORD_MAX_CHARS = 8_000_000
"""The most characters a record file holds; a longer record has its longest texts cut
(to the same length each, with a marker) until it fits."""

EndReason = Literal[
    "model_judged_success",
    "model_judged_failure",
    "model_no_verdict",
    "non_executable",
    "budget_turns",
    "budget_tokens",
    "budget_model_time",
    "budget_wall_time",
    "llm_error",
    "stopped",
    "harness_error",
    "interrupted",
]
"""Why an episode (or attempt) ended. budget_model_time: EpisodeConfig.max_model_s spent;
budget_wall_time: only in records before schema 5, whose budget was wall time.
harness_error: trajgen itself failed (the record's
error says how); interrupted: Ctrl-C or SIGTERM."""


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class TokenCount(_Frozen):
    """Tokens of model calls; cached = the part of prompt served from a provider cache."""

    prompt: int = 0
    cached: int = 0
    completion: int = 0

    def __add__(self, other: TokenCount) -> TokenCount:
        return TokenCount(
            prompt=self.prompt + other.prompt,
            cached=self.cached + other.cached,
            completion=self.completion + other.completion,
        )

    @property
    def total(self) -> int:
        return self.prompt + self.completion


class ImageRecord(_Frozen):
    """One image sent to a model, kept as a PNG file beside the record.

    file: its name inside the episode's images folder (EpisodeRecord.images). label: what
    it shows. width, height: px as sent. bytes: size of the PNG file. sha256: of the PNG
    bytes (as in the response-cache key). detail: OpenAI's detail level. note: why it
    differs from the rendered image (e.g. downscaled to a provider's limit), or None.
    """

    file: str
    label: str
    width: int
    height: int
    bytes: int
    sha256: str
    detail: str
    note: str | None = None


class MessageRecord(_Frozen):
    """One message as the model received it; images: sent after the text, in order."""

    role: Literal["system", "user", "assistant"]
    content: str
    images: list[ImageRecord] = Field(default_factory=list)


class CallRecord(_Frozen):
    """One API call made by model code: its arguments (plain data) and what came back.

    error: "Type: message" when the handler raised; error_type: that Type. duration_s: s
    in the handler (None in records of version 1)."""

    name: str
    args: list[Any] = Field(default_factory=list)
    kwargs: dict[str, Any] = Field(default_factory=dict)
    result: Any = None
    error: str | None = None
    error_type: str | None = None
    duration_s: float | None = None


class BlockRecord(_Frozen):
    """One executed part of a reply: a python block, a <trajectory> block, or an action
    tag of the numbers output mode (code: the tag as the model wrote it).

    error_type: the exception's class name when the part failed ("SandboxViolation",
    "TimeoutError", "TrajectoryError", ...). truncated: output was cut at the sandbox's
    output limit."""

    kind: Literal["code", "trajectory", "action"]
    code: str
    output: str
    error: str | None
    calls: list[CallRecord]
    duration_s: float
    worker_restarted: bool = False
    error_type: str | None = None
    truncated: bool = False


class TurnRecord(_Frozen):
    """One model reply and what running it produced.

    feedback: the user message sent back (printed output and errors), or None
    when the turn ended the attempt. llm_retries: HTTP requests of this reply's model
    call that were sent again (timeouts, 5xx, 429, cut-off or dropped responses).
    """

    index: int
    reply: str
    tokens: TokenCount
    llm_latency_s: float
    from_cache: bool
    blocks: list[BlockRecord]
    feedback: str | None
    llm_retries: int = 0


class ModelJudgement(_Frozen):
    """The model's own verdict from the tracked object motion (the paper's success detection).

    verdict "unclear": the reply called neither task_completed() nor task_failed(), or
    both; the attempt then ends as "model_no_verdict". llm_retries: as in TurnRecord.
    images: the frames the judge was shown (judge modes frames and both), in order.
    """

    prompt: str
    reply: str
    verdict: Literal["completed", "failed", "unclear"]
    tokens: TokenCount
    llm_retries: int = 0
    images: list[ImageRecord] = Field(default_factory=list)


class GroundTruth(_Frozen):
    """The benchmark's verdict from the simulator's trace; never shown to the model."""

    success: bool
    reason: str
    measured: dict[str, float]


class DetectedBox(_Frozen):
    """One object detect_object found, as its printout states it (typed, not text).

    query: what detect_object was asked. name: the name printed for it. box: perception's
    Box3D of it (m, rad; see trajgen.perception.Box3D), None when the camera saw too
    little of it to fit a box.
    """

    query: str
    name: str
    box: Box3D | None = None


class StillRecord(_Frozen):
    """One still of the episode (trajgen.environments.stills), a JPEG file beside the record.

    file: its name inside the stills folder (StillsRecord.folder). kind: start-top,
    start-front, end-top, end-front (the scene from the top or front camera at the
    episode's start or end) or strip (top views side by side, evenly spaced over the
    episode). width, height: px. bytes: the file's size. times_s: the episode time
    (simulated s from its first step, over all attempts) of each view, left to right."""

    file: str
    kind: Literal["start-top", "start-front", "end-top", "end-front", "strip"]
    width: int
    height: int
    bytes: int
    times_s: list[float]


class StillsRecord(_Frozen):
    """An episode's stills: folder (a name relative to the record's directory) and its
    files, kept whatever the video setting."""

    folder: str
    files: list[StillRecord]

    def file_of(self, kind: str) -> str | None:
        """The file of the still of kind, or None when there is none."""
        return next((f.file for f in self.files if f.kind == kind), None)


class Provenance(_Frozen):
    """What ran an episode, and where: the code (git commit, None outside a checkout; dirty:
    uncommitted changes; trajgen: its version), the packages that matter (name -> version,
    those installed; torch only where it was imported), Python's version, the platform
    (platform.platform()), the CPU model and the GL renderer string of the rendering
    context the process used (None: no image was rendered, or the driver did not say).
    Floating-point results of the simulation can differ between CPUs and libraries: this
    is what two runs of one episode are compared by."""

    commit: str | None = None
    dirty: bool | None = None
    trajgen: str | None = None
    packages: dict[str, str] = Field(default_factory=dict)
    python: str | None = None
    platform: str | None = None
    cpu: str | None = None
    gl_renderer: str | None = None


class AttemptRecord(_Frozen):
    """One attempt: from the prompt (plus the previous attempt's summary) to its end.

    detections: every box detect_object found in the attempt, typed, in call order."""

    index: int
    messages: list[MessageRecord]
    turns: list[TurnRecord]
    detected: list[str]
    tracks: str | None
    judgement: ModelJudgement | None
    ground_truth: GroundTruth | None
    summary: str | None
    end_reason: EndReason
    sim_time_s: float
    detections: list[DetectedBox] = Field(default_factory=list)

    def executed_paths(self) -> list[NDArray[np.float64]]:
        """The (x, y, z) positions (m) of each trajectory the attempt executed without an
        error, in call order, as (n, 3) arrays."""
        out = []
        for turn in self.turns:
            for block in turn.blocks:
                for call in block.calls:
                    if call.name != EXECUTE_TRAJECTORY.name or not call.args or call.error:
                        continue
                    try:
                        poses = np.asarray(call.args[0], dtype=np.float64)
                    except (TypeError, ValueError):
                        continue
                    if poses.ndim == 2 and poses.shape[1] >= 3 and len(poses):
                        out.append(poses[:, :3])
        return out


class EpisodeRecord(_Frozen):
    """A whole episode. success_model is None when the model never judged or gave no
    verdict. success_ground_truth is None when the task has no success check (a
    free-form instruction). llm_retries: HTTP retries over all of the episode's model
    calls (replies, verdicts, summaries and the call that failed, if one did).
    task_source: where the task came from ("trajgen", a module or a file of the user's,
    or the free-form instruction's scene). images: the folder beside the record (a name
    relative to it) holding the PNG files of every ImageRecord, or None when no image
    was sent. backend: what answered (trajgen.llm.BackendKind); scripted_reference: it
    was not a language model (backend != "model"), so its results never count as one's.
    config: the episode's settings. error: "Type: message" of what stopped an episode
    that ended harness_error or interrupted, else None. capped_from_chars: the size the
    record's JSON had before its longest texts were cut to RECORD_MAX_CHARS (None:
    nothing was cut). spec: the EpisodeSpec the episode ran (the backend chosen from the
    environment written in), from which `trajgen run --spec` runs it again; None in
    records of versions before 4. stills: the pictures kept beside the record whatever the
    video setting (None when nothing was kept on disk). provenance: the code, packages and
    machine that ran it (git_commit and git_dirty repeat its commit and dirty). Both None
    before version 5."""

    schema_version: int = SCHEMA_VERSION
    task_id: str
    task_source: str | None = None
    instruction: str
    trial: int
    seed: int
    llm: str
    backend: BackendKind
    scripted_reference: bool
    config: EpisodeConfig
    attempts: list[AttemptRecord]
    success_ground_truth: bool | None
    success_model: bool | None
    end_reason: EndReason
    turns: int
    tokens: TokenCount
    wall_s: float
    timings: dict[str, float]
    video: str | None
    git_commit: str | None
    git_dirty: bool | None
    llm_retries: int = 0
    images: str | None = None
    error: str | None = None
    capped_from_chars: int | None = None
    spec: EpisodeSpec | None = None
    stills: StillsRecord | None = None
    provenance: Provenance | None = None

    @model_validator(mode="before")
    @classmethod
    def _from_version_1(cls, data: Any) -> Any:
        """A version-1 record names no backend kind: it is read from the llm name."""
        if isinstance(data, dict) and "backend" not in data:
            provider = PROVIDERS.get(str(data.get("llm", "")).partition(":")[0])
            data = {**data, "backend": "model" if provider is None else provider.kind}
        return data

    @property
    def counts_as_model(self) -> bool:
        """Whether this episode is a language model's result (not a stand-in's)."""
        return self.backend == "model"

    def to_json(self, max_chars: int = RECORD_MAX_CHARS) -> str:
        """The record as JSON text that any UTF-8 file can hold and load_record reads back
        exactly (lone surrogates escaped); at most about max_chars long (see
        RECORD_MAX_CHARS)."""
        text = model_json(self)
        if len(text) <= max_chars:
            return text
        data = self.model_dump(mode="json")
        data["capped_from_chars"] = len(text)
        limit = max(max_chars // 8, 1_000)
        while True:
            shorter = _json_data(_cap_strings(data, limit))
            if len(shorter) <= max_chars or limit <= 200:
                return shorter
            limit //= 2

    def save(self, path: Path) -> Path:
        """Write the record to path (its folder made if need be). FileExistsError, naming
        the file, when path exists: a record is never overwritten."""
        path.parent.mkdir(parents=True, exist_ok=True)
        text = self.to_json()
        tmp = path.with_suffix(path.suffix + f".{os.getpid()}.tmp")
        try:
            tmp.write_text(text, encoding="utf-8")
            try:
                os.link(tmp, path)  # whole or not at all; fails if path exists
            except FileExistsError:
                raise
            except OSError:  # a file system without hard links: an exclusive create
                with path.open("x", encoding="utf-8") as f:
                    f.write(text)
        except FileExistsError:
            raise FileExistsError(
                f"{path} exists: an episode record is never overwritten (give the run "
                "another id or record directory)"
            ) from None
        finally:
            tmp.unlink(missing_ok=True)
        return path

    def without_timings(self) -> dict[str, Any]:
        """The record as data without its wall-clock and transport fields (times, cache
        hits, HTTP retries), for replay comparisons."""
        data = self.model_dump()
        data.pop("wall_s")
        data.pop("timings")
        data.pop("llm_retries")
        data.pop("provenance")
        for attempt in data["attempts"]:
            if attempt["judgement"] is not None:
                attempt["judgement"].pop("llm_retries")
            for turn in attempt["turns"]:
                turn.pop("llm_latency_s")
                turn.pop("from_cache")
                turn.pop("llm_retries")
                for block in turn["blocks"]:
                    block.pop("duration_s")
                    for call in block["calls"]:
                        call.pop("duration_s")
        return data


def model_json(model: BaseModel) -> str:
    """model as JSON text (indented) that UTF-8 can carry and read_model_json gives back
    exactly: a lone surrogate of model text is written as its JSON escape."""
    try:
        return model.model_dump_json(indent=1)
    except PydanticSerializationError:  # a lone surrogate: escaped, as JSON allows
        return _json_data(model.model_dump(mode="json"))


def _json_data(data: Any) -> str:
    return json_lossless(json.dumps(data, indent=1, ensure_ascii=False))


def _cap_strings(data: Any, limit: int) -> Any:
    """data with every string longer than limit chars cut to limit (with a marker)."""
    if isinstance(data, str):
        why = f"the record keeps at most {limit} characters of each text to fit its size cap"
        return capped(data, limit, why)[0]
    if isinstance(data, dict):
        return {k: _cap_strings(v, limit) for k, v in data.items()}
    if isinstance(data, list):
        return [_cap_strings(v, limit) for v in data]
    return data


_Model = TypeVar("_Model", bound=BaseModel)


def read_model_json(cls: type[_Model], text: str) -> _Model:
    """cls from JSON text written by model_json (lone surrogates, written escaped, come
    back; pydantic's own JSON reader refuses them). ValidationError or JSONDecodeError
    when text is not such a model."""
    try:
        return cls.model_validate_json(text)
    except ValidationError as exc:
        if exc.errors()[0]["type"] != "json_invalid":
            raise
    return cls.model_validate(json.loads(text))


class RecordError(UsageError, ValueError):
    """A file that is not an episode record this version can read; the message says why."""


def load_record(path: Path) -> EpisodeRecord:
    """Read an episode record written by EpisodeRecord.save (this schema version or an
    earlier one); RecordError naming the file and the first field that does not fit."""
    text = path.read_text(encoding="utf-8")
    try:
        return read_model_json(EpisodeRecord, text)
    except json.JSONDecodeError as exc:
        raise RecordError(f"{path} is not an episode record: not JSON ({exc})") from None
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(top level)"
        raise RecordError(
            f"{path} is not an episode record this version of trajgen can read: {where}: "
            f"{first['msg']} ({exc.error_count()} problem(s); schema version "
            f"{SCHEMA_VERSION} and earlier are read)"
        ) from None
