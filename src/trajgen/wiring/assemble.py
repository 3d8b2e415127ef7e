"""An EpisodeSpec resolved, once, into the typed parts an episode runs with: the Task,
the PromptVariant, the robot's catalogue entry, the method, the backend and its judge,
the segmenter. Every front door (`trajgen run`, `chat`, `bench`, trajgen.run, the
Session) assembles its spec here; nothing after it parses a string of the spec again."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trajgen.agent.spec import EpisodeSpec, Goal
from trajgen.agent.vision import check_image_support
from trajgen.environments.real import REAL_TRACK_ERROR
from trajgen.errors import InvalidValueError
from trajgen.llm import LLM, ResponseCache, as_cache_mode, choose_default_llm, make_llm, parse_spec
from trajgen.perception import Segmenter
from trajgen.perception.detectors import make_segmenter
from trajgen.prompts import PromptVariant
from trajgen.robots.catalog import RobotEntry
from trajgen.sim import SceneSpec
from trajgen.tasks import Task, get_task
from trajgen.tasks.controls import near_miss
from trajgen.tasks.freeform import FREEFORM_TAG, freeform_task, scene_task
from trajgen.wiring.backends import control_llm, no_detection_llm, reference_llm, table_judge_llm
from trajgen.wiring.cameras import CameraSetupError, parse_camera
from trajgen.wiring.methods import Method, get_method
from trajgen.wiring.robots import RobotSetupError, check_robot

__all__ = ["EpisodeParts", "assemble", "goal_task", "real_task"]


@dataclass(frozen=True)
class EpisodeParts:
    """What one EpisodeSpec resolves to.

    spec: the spec as run (an llm chosen from the environment written in, so that the
    record's spec runs the same episode again). task, variant, robot, method: the
    resolved Task, PromptVariant (with the vision addition when images are sent), the
    robot's catalogue entry and the method. llm: who answers (a model, or a stand-in: the
    task's scripted reference, a control); judge_llm: who judges success (the model, the
    task's table-only judge for a stand-in, or nobody for a method without success
    detection). Both are None for a session's scene answered by the scripted reference,
    which is chosen per typed command (trajgen.wiring.Session). segmenter: what
    detect_object segments with (None: the simulated camera's segmentation).
    chosen_because: why the environment chose llm (None: the
    spec named it)."""

    spec: EpisodeSpec
    task: Task
    variant: PromptVariant
    robot: RobotEntry
    method: Method
    llm: LLM | None
    judge_llm: LLM | None
    segmenter: Segmenter | None
    chosen_because: str | None = None

    @property
    def control(self) -> str | None:
        """The control that answers ("null", "near-miss"), else None."""
        if self.llm is None or self.llm.kind != "control":
            return None
        return self.llm.model.split("/")[0]

    @property
    def scripted(self) -> bool:
        """Whether a stand-in answers (the scripted reference or a control), not a model."""
        return self.llm is None or self.llm.kind in ("reference", "control")


def real_task(instruction: str) -> Task:
    """A free-form instruction for a real robot: the scene is the one in front of it (no
    scene is built, no ground truth)."""
    text = " ".join(instruction.split())
    if not text:
        raise InvalidValueError(
            'the instruction is empty: say what the robot should do, e.g. "pick up the apple"'
        )

    def no_scene(rng: np.random.Generator) -> SceneSpec:
        raise RuntimeError("a real robot's scene is the one in front of it; none is built")

    return Task(
        id=f"real_{hashlib.sha256(text.encode()).hexdigest()[:8]}",
        instruction=text,
        tags=(FREEFORM_TAG,),
        criterion="none: judged by the model only",
        build_scene=no_scene,
        check=None,
        reference=None,
        source="free-form instruction on the scene in front of a real robot",
    )


def goal_task(goal: Goal) -> Task:
    """The task a goal names: a registered one, a free-form instruction on a scene text or
    a task's scene, an instruction alone on a real robot's scene, or (no instruction) a
    session's scene. KeyError naming the valid task ids; SceneError for a scene text that
    cannot be built."""
    if goal.task is not None:
        return get_task(goal.task)
    where: str | Task | None = goal.scene
    if goal.scene_from is not None:
        where = get_task(goal.scene_from)
    if goal.instruction is None:
        if isinstance(where, Task):
            return where
        return scene_task(str(where))
    if where is None:
        return real_task(goal.instruction)
    return freeform_task(goal.instruction, where)


def _check_camera(spec: EpisodeSpec, entry: RobotEntry) -> None:
    camera = spec.real.camera
    if camera is None:
        return
    if entry.runs == "simulation":
        raise CameraSetupError(
            f"robot {entry.name!r} runs in simulation, where the scene's own cameras are "
            "used; --camera goes with a real robot (--robot franky --robot-host HOST)"
        )
    parse_camera(camera)


def _backend(
    spec: EpisodeSpec, task: Task, method: Method, entry: RobotEntry, limits_file: Path | None
) -> tuple[str, LLM | None, str | None]:
    """(the backend spec as run, the backend, why the environment chose it or None). The
    backend is None for a session's scene answered by the scripted reference."""
    chosen, because = spec.model.llm, None
    if chosen is None:
        choice = choose_default_llm()
        chosen, because = choice.spec, choice.reason
    parsed = parse_spec(chosen)
    if parsed.kind in ("reference", "control") and entry.runs == "real":
        raise RobotSetupError(
            f"robot {entry.name!r} is a real robot: an episode on it needs a model (the "
            f"{'scripted reference' if parsed.kind == 'reference' else 'control'} needs a "
            "simulated scene)"
        )
    if parsed.kind == "control":
        if parsed.model == "near-miss":
            near_miss(task.id)  # KeyError naming the tasks that have one
        return chosen, control_llm(task, parsed.model), because
    if parsed.kind == "reference":
        if spec.goal.task is None and spec.goal.instruction is None:
            return chosen, None, because  # a session's: the reference of each command
        return chosen, reference_llm(task, method), because
    m = spec.model
    cache = None if m.cache is None else ResponseCache(m.cache, as_cache_mode(m.cache_mode))
    llm = make_llm(chosen, cache=cache, base_url=m.base_url, calls=m.calls(limits_file))
    return chosen, llm, because


def _named(llm: LLM) -> str | None:
    """The backend spec that names llm, when one does."""
    text = f"{llm.provider}:{llm.model}"
    try:
        parse_spec(text)
    except ValueError:
        return None
    return text


def assemble(
    spec: EpisodeSpec,
    *,
    task: Task | None = None,
    llm: LLM | None = None,
    judge_llm: LLM | None = None,
    segmenter: Segmenter | None = None,
    limits_file: Path | None = None,
) -> EpisodeParts:
    """Resolve spec once into its parts, refusing what cannot run here before anything
    is built: an unknown task (KeyError naming the valid ones), a robot that is unknown,
    cannot be built or lacks its host (RobotSetupError), a malformed camera
    (CameraSetupError), a backend that cannot be made or takes no images the settings
    send (LLMConfigError), a task without a scripted reference when none is given a model
    (NoModelError), a segmenter that cannot load (DetectorSetupError).

    task, llm, judge_llm, segmenter: parts given as objects (the Python API takes a Task
    or an LLM object), used instead of resolving the spec's own; the spec as run then
    names llm by its provider and model. With output.keep_files off the spec as run
    records no video. limits_file: where a sweep's workers share the
    backends' rate limits (None: this process only)."""
    config = spec.config
    entry = check_robot(config.robot, spec.real.robot_host)
    _check_camera(spec, entry)
    if entry.runs == "real" and config.track != "dense":
        raise InvalidValueError(REAL_TRACK_ERROR)
    the_task = task if task is not None else goal_task(spec.goal)
    method = get_method(config.method)
    because = None
    model: LLM | None
    if llm is not None:
        model, named = llm, _named(llm)
    else:
        named, model, because = _backend(spec, the_task, method, entry, limits_file)
    judge = judge_llm
    if judge is None and model is not None:
        scripted = model.kind in ("reference", "control")
        judge = table_judge_llm(the_task, config.judge) if scripted else model
    if not method.success_detection:
        judge = no_detection_llm()
    if model is not None and judge is not None:
        check_image_support(model, judge, config)
    if segmenter is None and spec.segmenter.detector != "sim":
        segmenter = make_segmenter(spec.segmenter.detector, spec.segmenter.weights)
    as_run = spec if named == spec.model.llm else spec.with_fields(llm=named)
    if not spec.output.keep_files and config.records_video:
        as_run = as_run.with_fields(video="none")  # nothing is kept on disk
    return EpisodeParts(
        spec=as_run,
        task=the_task,
        variant=config.variant(),
        robot=entry,
        method=method,
        llm=model,
        judge_llm=judge,
        segmenter=segmenter,
        chosen_because=because,
    )
