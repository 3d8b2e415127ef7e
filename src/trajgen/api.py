"""The Python API: `import trajgen`, then run a task or any instruction on any scene.

    import trajgen
    ep = trajgen.run(task="place_apple_in_bowl")          # the scripted reference
    ep.success, ep.verdict                                 # ground truth, model's verdict
    ep = trajgen.run(instruction="put the apple on the plate", scene="red apple, plate",
                     llm="openai:gpt-4o")
    ep.show()                                              # the video, in a notebook
    with trajgen.Session(scene="red apple, bowl", llm="ollama:llama3.1") as s:
        s.run("pick up the apple")
        s.run("put it in the bowl")                        # from where the first left off

llm is a spec string ("openai:gpt-4o", "anthropic:claude-sonnet-4-5",
"ollama:llama3.1", "reference"), an LLM object (trajgen.llm), or None: chosen
from the environment as `trajgen run` does (TRAJGEN_LLM, then the first API key
found, else the scripted reference, which only solves the benchmark tasks). Every
other keyword is a field of trajgen.EpisodeSpec, named as `trajgen run`'s options are
(max_attempts=1 for --max-attempts 1); spec= takes a whole spec, or a spec file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from trajgen.agent import EpisodeRecord, EpisodeSpec, SpecError
from trajgen.llm import LLM
from trajgen.tasks import TASKS, Task, load_external_tasks
from trajgen.tasks.catalogue import CheckInfo, KindSummary, check_infos, kind_summaries
from trajgen.wiring import (
    EpisodeParts,
    RunOptions,
    assemble,
    new_run_id,
    record_name,
    run_parts,
)
from trajgen.wiring import session as _session

__all__ = ["Episode", "EpisodeSpec", "Session", "all_tasks", "checks", "kinds", "run"]

DEFAULT_OUT = Path("runs")
"""Where records and videos go unless out_dir is given."""


@dataclass(frozen=True)
class Episode:
    """One finished episode.

    record: everything that happened (trajgen.agent.EpisodeRecord). record_path,
    video: the files written (None when not kept).
    """

    record: EpisodeRecord
    record_path: Path | None = None
    video: Path | None = None

    @property
    def success(self) -> bool | None:
        """The ground truth: the task's success check; None without one (free-form)."""
        return self.record.success_ground_truth

    @property
    def verdict(self) -> bool | None:
        """The model's own verdict from the tracked objects; None when it never judged."""
        return self.record.success_model

    @property
    def instruction(self) -> str:
        return self.record.instruction

    def frames(self, every: int = 1) -> list[NDArray[np.uint8]]:
        """The video's RGB frames ((H, W, 3) uint8), every `every`-th; [] without a video."""
        if self.video is None:
            return []
        import imageio.v2 as imageio

        reader: Any = imageio.get_reader(str(self.video))
        try:
            return [np.asarray(f) for i, f in enumerate(reader) if i % every == 0]
        finally:
            reader.close()

    def summary(self) -> str:
        """One line: instruction, verdicts, how it ended."""
        words = {True: "success", False: "failure", None: "none"}
        stand_in = {
            "reference": "scripted reference",
            "control": "control",
            "scripted": "scripted replies",
            "client": "an MCP client",
        }
        who = stand_in.get(self.record.backend, self.record.llm)
        return (
            f"{self.instruction!r} by {who}: ground truth {words[self.success]}, verdict "
            f"{words[self.verdict]}, ended {self.record.end_reason}, "
            f"{len(self.record.attempts)} attempt(s)"
        )

    def show(self) -> Any:
        """In a notebook: the video inline (IPython). Elsewhere: print the summary and
        the video's path. Returns the IPython display object, or None."""
        try:
            from IPython.display import Video, display  # type: ignore[import-not-found]
        except ImportError:
            print(self.summary())
            if self.video is not None:
                print(f"video: {self.video}")
            return None
        print(self.summary())
        if self.video is None:
            return None
        shown = Video(str(self.video), embed=True)
        display(shown)
        return shown

    def __repr__(self) -> str:
        return f"Episode({self.summary()})"


def _spec(
    base: EpisodeSpec | Path | None,
    task: str | Task | None,
    out_dir: Path | Literal["spec"] | None,
    video: bool | str | None,
    fields: dict[str, Any],
) -> tuple[EpisodeSpec, Task | None]:
    """The EpisodeSpec of run's (or Session's) arguments, and the Task object given, if
    one was. Keywords are the spec's field names (and their ALIASES)."""
    if isinstance(base, Path):
        base = EpisodeSpec.load(base)
    if isinstance(task, Task):
        fields["task"], given = task.id, task
    else:
        given = None
        if task is not None:
            fields["task"] = task
    if base is not None and {"task", "instruction", "scene", "scene_from"} & set(fields):
        fields = {"task": None, "instruction": None, "scene": None, "scene_from": None, **fields}
    if video is not None:
        fields["video"] = video
    if out_dir != "spec":
        if out_dir is None:
            fields["keep_files"] = False
        else:
            fields["out_dir"], fields["keep_files"] = out_dir, True
    return EpisodeSpec.from_names(base, **fields), given


def _parts(spec: EpisodeSpec, task: Task | None, llm: str | LLM | None) -> EpisodeParts:
    if isinstance(llm, str):
        spec = spec.with_fields(llm=llm)
    return assemble(spec, task=task, llm=llm if isinstance(llm, LLM) else None)


def run(
    task: str | Task | None = None,
    *,
    llm: str | LLM | None = None,
    spec: EpisodeSpec | Path | None = None,
    out_dir: Path | Literal["spec"] | None = DEFAULT_OUT,
    video: bool | str | None = None,
    **fields: Any,
) -> Episode:
    """Run one episode: a task (its id or a Task), or instruction= on scene= (a scene
    text, see `trajgen kinds`) or on scene_from= (a task id whose scene to use).

    Every keyword is a field of trajgen.EpisodeSpec (trajgen.agent.spec.FIELD_HELP says
    what each does): trial=, seed=, max_attempts= (or attempts=), prompt_variant= (or
    variant=), robot=, robot_host=, loop=, track=, between_attempts=, vision=, judge=,
    detector=, weights=, base_url=, cache=, timeout_s=, ... as `trajgen run`'s options
    are. llm: a backend spec, an LLM object, or None (chosen from the environment).
    spec: a spec (or a spec file) the keywords replace fields of. out_dir: where the
    record and video go, named by task, trial, seed, robot and a new run id, so that no
    run replaces another's (None keeps nothing on disk; "spec": the spec's own). video:
    all, failures or none (True = all, False = none). Raises SpecError for a keyword or
    value the spec refuses, NoModelError when no model is given and the scripted
    reference cannot answer.
    """
    the_spec, given = _spec(spec, task, out_dir, video, dict(fields))
    parts = _parts(the_spec, given, llm)
    run_id = new_run_id()
    record = run_parts(parts, RunOptions(run_id=run_id))
    as_run = parts.spec
    if not as_run.output.keep_files:
        return Episode(record)
    folder = as_run.output.out_dir
    name = record_name(parts.task.id, as_run.goal.trial, as_run.goal.seed, as_run.config.robot,
                       run_id)  # fmt: skip
    return Episode(record, folder / f"{name}.json", None if record.video is None else
                   folder / record.video)  # fmt: skip


def all_tasks(tag: str | None = None, *, tasks_from: Path | None = None) -> list[Task]:
    """The registered tasks (with tag), after loading tasks_from and the entry points.

    (Not `trajgen.tasks`: that name is the package the tasks live in.)"""
    load_external_tasks([tasks_from] if tasks_from is not None else ())
    return [t for t in TASKS.values() if tag is None or tag in t.tags]


def kinds() -> list[KindSummary]:
    """The object kinds a scene can hold: names, size, parts, colour, what moves."""
    return kind_summaries()


def checks() -> list[CheckInfo]:
    """The ready-made success checks (trajgen.tasks.criteria), each with its criterion."""
    return check_infos()


class Session:
    """Several commands in one scene, each from where the last one left off.

    task: whose scene to build (an id or a Task), or scene=: a scene text (or
    scene_from=: a task id). llm, spec, out_dir, video and the other keywords (the
    EpisodeSpec's fields) as for run. fresh_context: start every command from the main
    prompt instead of continuing the conversation. out_dir: where each command's record
    and video go.
    """

    def __init__(
        self,
        task: str | Task | None = None,
        *,
        llm: str | LLM | None = None,
        spec: EpisodeSpec | Path | None = None,
        out_dir: Path | Literal["spec"] | None = DEFAULT_OUT,
        video: bool | str | None = None,
        fresh_context: bool = False,
        **fields: Any,
    ) -> None:
        the_spec, given = _spec(spec, task, out_dir, video, dict(fields))
        if the_spec.output.rerun is not None:
            raise SpecError(
                "rerun: a Rerun recording is one episode's, and a Session runs several "
                "commands; record one episode with trajgen.run(..., rerun=FILE)"
            )
        self._out = the_spec.output.out_dir if the_spec.output.keep_files else None
        parts = _parts(the_spec, given, llm)
        self._inner = _session.SessionRunner.from_parts(parts, fresh_context=fresh_context)

    def run(self, instruction: str) -> Episode:
        """Carry out one command from the current state; returns its Episode."""
        record = self._inner.run(instruction)
        index = len(self._inner.commands) - 1
        path = None
        if self._out is not None:
            path = self._out / f"{self._inner.id}-c{index:02d}.json"
        return Episode(record, path, self._inner.last_video)

    @property
    def episodes(self) -> list[Episode]:
        """Every command's record so far (as Episodes without files)."""
        return [Episode(c.record) for c in self._inner.commands]

    @property
    def scene(self) -> Any:
        """The scene as built (trajgen.sim.SceneSpec)."""
        return self._inner.scene

    def reset(self) -> None:
        """Put the scene back as first built and forget the conversation."""
        self._inner.reset()

    def save(self, path: Path) -> Path:
        """Write the session record (every command and its episode record)."""
        return self._inner.save(path)

    def close(self) -> None:
        self._inner.close()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
