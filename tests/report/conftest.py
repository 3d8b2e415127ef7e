"""Real episode records (the scripted reference with video, and a stand-in model) and rows."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import pytest

from trajgen.agent import EpisodeConfig, EpisodeRecord
from trajgen.bench import EpisodeRow, ResultStore
from trajgen.llm import Completion, GenerationParams, Message, Usage
from trajgen.tasks import get_task
from trajgen.wiring import RunOptions, record_name, run_episode

TASK = "pick_rightmost_can"
HOSTILE = (
    '<script>document.title="pwned"</script><img src=x onerror="document.title=1">'
    "</pre></div><b>bold?</b> & | pipes | in a reply {{ 7*7 }} {% raw %}"
)
REFERENCE_PREFIX = "[scripted reference policy, not a language model]"


class EchoModel:
    """A stand-in for a chat model: acts with the task's reference replies, prefixed by
    hostile text, and judges every attempt as failed (so its verdict disagrees)."""

    provider = "fake"
    model = "echo-1"
    name = "fake:echo-1"
    kind = "model"  # stands in for a chat model: its rows are model rows

    def __init__(self, task_id: str) -> None:
        self._policy = get_task(task_id).reference

    def complete(self, messages: Sequence[Message], *, params: GenerationParams) -> Completion:
        if "Judge only from these numbers" in messages[-1].content:
            text = f"{HOSTILE}\nThe can did not move enough.\n```python\ntask_failed()\n```"
        else:
            text = HOSTILE + "\n" + self._policy(messages).replace(REFERENCE_PREFIX, "")
        prompt = sum(len(m.content) for m in messages) // 4
        return Completion(
            text=text, usage=Usage(prompt_tokens=prompt, completion_tokens=len(text) // 4,
                                   cached_tokens=prompt // 2),
            latency_s=0.0, provider=self.provider, model=self.model, stop_reason="stop",
        )  # fmt: skip


def row_from(record: EpisodeRecord, base: Path, record_file: Path, **over: object) -> EpisodeRow:
    row = EpisodeRow(
        experiment="demo", variant="main", task_id=record.task_id, trial=record.trial,
        seed=record.seed, llm=record.llm, scripted_reference=record.scripted_reference,
        method="zero_shot", prompt_variant="main", replanning=False,
        success_ground_truth=record.success_ground_truth, success_model=record.success_model,
        executable=record.end_reason != "non_executable",
        failure_category=None if record.success_ground_truth else "unclassifiable",
        end_reason=record.end_reason, attempts=len(record.attempts), turns=record.turns,
        prompt_tokens=record.tokens.prompt, cached_tokens=record.tokens.cached,
        completion_tokens=record.tokens.completion, cost_usd=None, wall_s=record.wall_s,
        error_class=None, git_commit=record.git_commit, git_dirty=record.git_dirty,
        record_path=str(record_file.relative_to(base)),
        video_path=None if record.video is None else str((record_file.parent / record.video)
                                                          .relative_to(base)),
    )  # fmt: skip
    return replace(row, **over)  # type: ignore[arg-type]


def synthetic(n_ok: int, n: int, **over: object) -> list[EpisodeRow]:
    """n rows without records: the first n_ok succeed; fields as given."""
    base = dict(
        experiment="demo", variant="main", task_id="t", seed=0, llm="openai:gpt-x",
        scripted_reference=False, method="zero_shot", prompt_variant="main", replanning=False,
        success_model=True, executable=True, end_reason="model_judged_success", attempts=1,
        turns=3, prompt_tokens=1000, cached_tokens=200, completion_tokens=300, cost_usd=0.01,
        wall_s=10.0, error_class=None, git_commit="abc", git_dirty=False, record_path=None,
        video_path=None,
    )  # fmt: skip
    base.update(over)
    return [
        EpisodeRow(trial=i, success_ground_truth=i < n_ok,
                   failure_category=None if i < n_ok else "gripper_pose", **base)  # type: ignore[arg-type]
        for i in range(n)
    ]  # fmt: skip


def write_db(path: Path, rows: Sequence[EpisodeRow]) -> Path:
    """A results database holding rows, written through the bench's store."""
    with ResultStore(path) as store:
        for row in rows:
            assert store.insert(row)
    return path


@pytest.fixture(scope="session")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[EpisodeRow]]:
    """A results directory with two real episodes: reference (with video) and the echo model."""
    base = tmp_path_factory.mktemp("results")
    runs = base / "episodes"
    ref = run_episode(TASK, None, trial=0, config=EpisodeConfig(video=True, max_attempts=1),
                      out_dir=runs / "reference", run=RunOptions(run_id="r0"))  # fmt: skip
    fast = EpisodeConfig(video=False, max_attempts=1)
    model = run_episode(
        TASK,
        EchoModel(TASK),
        trial=0,
        config=fast,
        out_dir=runs / "echo",
        run=RunOptions(run_id="r0"),
    )
    name = f"{record_name(TASK, 0, 0, 'panda', 'r0')}.json"
    rows = [
        row_from(ref, base, runs / "reference" / name, variant="reference"),
        row_from(model, base, runs / "echo" / name, cost_usd=0.0123),
    ]
    return base, rows
