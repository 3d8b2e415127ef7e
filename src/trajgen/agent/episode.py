"""One episode end to end: scene -> world -> conversation -> verdicts -> record and video."""

from __future__ import annotations

import subprocess
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.environment import SimEnvironment
from trajgen.agent.loop import EpisodeOutcome, run_attempts
from trajgen.agent.methods import Method, get_method
from trajgen.agent.nomodel import NoModelError, no_model_help
from trajgen.agent.observer import EpisodeObserver
from trajgen.agent.record import AttemptRecord, EpisodeRecord
from trajgen.agent.runner import SandboxJudge, SandboxRunner
from trajgen.agent.vision import check_image_support, image_file
from trajgen.llm import LLM, ControlLLM, Message, ReferenceLLM
from trajgen.perception import Segmenter
from trajgen.prompts import RobotFacts
from trajgen.robots import SimPanda
from trajgen.tasks import Task, episode_rng, get_task
from trajgen.tasks.controls import control_policy
from trajgen.viz.viewer import LiveViewer

__all__ = [
    "FRAMES_JUDGE_REPLY",
    "REFERENCE_JUDGE_REPLY",
    "TABLE_JUDGE_LABEL",
    "Provenance",
    "control_llm",
    "episode_id",
    "provenance",
    "reference_llm",
    "robot_facts",
    "run_episode",
    "save_images",
    "table_judge_llm",
]

POINTS_PER_TRAJECTORY = 100
"""Poses of one trajectory at the default speed (code output; the paper's 100)."""
POINT_SPACING_M = 0.01
"""m between consecutive poses at the default speed (numbers output; the paper's 0.01)."""

REFERENCE_JUDGE_REPLY = (
    "[scripted reference policy, not a language model] This task has no table-only judge; "
    "the scripted reference reports completion.\n```python\ntask_completed()\n```"
)
TABLE_JUDGE_LABEL = "[table-only scripted judge, not a language model]"
FRAMES_JUDGE_REPLY = (
    "[scripted reference policy, not a language model] No scripted judge reads camera "
    "frames and this message has no track table; the scripted reference reports "
    "completion.\n```python\ntask_completed()\n```"
)


@dataclass(frozen=True)
class Provenance:
    """The code an episode ran: git commit (None outside a checkout) and uncommitted changes."""

    commit: str | None
    dirty: bool | None


@cache
def provenance() -> Provenance:
    """The git state of the trajgen source tree (cached per process)."""
    root = Path(__file__).resolve().parents[3]
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True,
            timeout=10,
        ).stdout.strip()  # fmt: skip
        status = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
            capture_output=True, text=True, check=True, timeout=10,
        ).stdout  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return Provenance(None, None)
    return Provenance(commit or None, bool(status.strip()))


def robot_facts(robot: SimPanda) -> RobotFacts:
    """What the prompt tells the model about this robot, from the robot itself."""
    g = robot.gripper
    home = robot.ee_pose()
    return RobotFacts(
        finger_length_m=g.finger_length,
        max_opening_m=g.max_opening,
        start_pose=(round(home.x, 3), round(home.y, 3), round(home.z, 3), round(home.yaw, 3)),
        workspace=robot.limits,
        points_per_trajectory=POINTS_PER_TRAJECTORY,
        point_spacing_m=POINT_SPACING_M,
    )


def reference_llm(task: Task, method: Method | None = None) -> ReferenceLLM:
    """The task's scripted reference policy for method (default: the paper's zero-shot
    prompt) behind the LLM interface. It is not a language model."""
    chosen = method or get_method("zero_shot")
    if task.reference is None:
        raise NoModelError(no_model_help(task.instruction))
    policy = chosen.reference(task)
    if policy is None:
        raise ValueError(
            f"method {chosen.name!r} has no scripted reference for task {task.id!r}; give a "
            "language model (e.g. --llm openai:gpt-4o)"
        )
    name = task.id if chosen.name == "zero_shot" else f"{task.id}/{chosen.name}"
    return ReferenceLLM(policy, policy_name=name)


def control_llm(task: Task, name: str) -> ControlLLM:
    """The control `name` (trajgen.tasks.controls.CONTROLS) for task behind the LLM
    interface. It is not a language model."""
    return ControlLLM(control_policy(name, task.id), policy_name=f"{name}/{task.id}")


def table_judge_llm(task: Task, judge_mode: str = "tracks") -> ReferenceLLM:
    """The task's table-only judge behind the LLM interface: it reads only the
    success-check message (the last one) and answers task_completed() or task_failed().
    In judge mode "frames" that message has no table and it cannot judge: it reports
    completion, labelled as such (no scripted judge reads images)."""
    judge = task.table_judge

    def reply(messages: Sequence[Message]) -> str:
        if judge_mode == "frames":
            return FRAMES_JUDGE_REPLY
        if judge is None:
            return REFERENCE_JUDGE_REPLY
        ok = judge(messages[-1].content)
        verdict = "task_completed()" if ok else "task_failed()"
        return (
            f"{TABLE_JUDGE_LABEL} The task's table-only judge read the track table and "
            f"found the criterion {'met' if ok else 'not met'}.\n```python\n{verdict}\n```"
        )

    return ReferenceLLM(reply, policy_name=f"{task.id}/table-judge")


def verdict_lines(attempt: AttemptRecord) -> list[str]:
    """The caption at the end of an episode's video: the model's verdict and the ground
    truth's, of its last attempt."""
    said = {"completed": "completed", "failed": "failed", "unclear": "no verdict"}
    j = attempt.judgement
    model = "not asked" if j is None else said[j.verdict]
    truth = attempt.ground_truth
    gt = "no check" if truth is None else ("success" if truth.success else "failure")
    reason = "" if truth is None else f" ({truth.reason[:90]})"
    return [f"model's verdict: {model}", f"ground truth: {gt}{reason}"]


def episode_id(task_id: str, trial: int, seed: int) -> str:
    return f"{task_id}-trial{trial}-seed{seed}"


def run_episode(
    task: Task | str,
    llm: LLM | None = None,
    *,
    trial: int = 0,
    seed: int = 0,
    config: EpisodeConfig | None = None,
    out_dir: Path | None = None,
    observer: EpisodeObserver | None = None,
    judge_llm: LLM | None = None,
    control: str | None = None,
    segmenter: Segmenter | None = None,
    viewer_speed: float | None = None,
) -> EpisodeRecord:
    """Run one episode of task with llm (default: the task's scripted reference policy,
    or the control named by `control`: "null" or "near-miss").

    trial, seed: choose the scene (every variant of an experiment sees the same
    scene for the same pair). out_dir: where the record (<id>.json) and the
    video (<id>.mp4) go; None keeps nothing on disk. judge_llm: who judges
    success from the tracks (default: llm; for the scripted reference and the
    controls, the task's table-only judge). segmenter: what
    detect_object segments with (default: the simulated camera's segmentation).
    viewer_speed: open MuJoCo's viewer following the episode at this multiple of real
    time (None: no viewer; needs a display, else ViewerError).
    """
    t0 = time.perf_counter()
    task = get_task(task) if isinstance(task, str) else task
    config = config or EpisodeConfig()
    method = get_method(config.method)
    if llm is not None and control is not None:
        raise ValueError(f"give a model or a control, not both (control {control!r})")
    model = llm or (control_llm(task, control) if control else reference_llm(task, method))
    scripted_judge = model.provider in ("reference", "control")
    judge_model = judge_llm or (table_judge_llm(task, config.judge) if scripted_judge else model)
    check_image_support(model, judge_model, config)
    variant = config.variant()
    scene = task.build_scene(episode_rng(task.id, trial, seed))
    ident = episode_id(task.id, trial, seed)
    video_path = out_dir / f"{ident}.mp4" if out_dir is not None else None
    env = SimEnvironment(task, scene, config, segmenter=segmenter, video_path=video_path)
    viewer = None
    if viewer_speed is not None:
        viewer = LiveViewer(env.world.model, env.overlays, speed=viewer_speed)
        env.attach_viewer(viewer)
    t_built = time.perf_counter()
    runner = SandboxRunner(
        method.api(env, variant), trajectory_handler=env.api()["execute_trajectory"]
    )
    judge = SandboxJudge()
    try:
        outcome = run_attempts(
            instruction=task.instruction,
            llm=model,
            judge_llm=judge_model,
            env=env,
            runner=runner,
            prompts=method.prompts(variant, robot_facts(env.robot)),
            judge=judge,
            config=config,
            observer=observer,
            sampling_seed=seed * 1_000_003 + trial,
            vision=env if config.images_to_model else None,
        )
        lines = verdict_lines(outcome.attempts[-1])
        env.show_verdicts(lines)
        if viewer is not None:
            env.overlays.verdicts(env.world.time, lines)
            viewer.offer(env.world.data, force=True)
        video = env.finish_video()
    finally:
        if viewer is not None:
            viewer.close(linger_s=2.0)
        runner.close()
        judge.close()
        env.close()
    last = outcome.attempts[-1]
    judged = last.judgement
    prov = provenance()
    wall = time.perf_counter() - t0
    record = EpisodeRecord(
        task_id=task.id,
        task_source=task.source,
        instruction=task.instruction,
        trial=trial,
        seed=seed,
        llm=f"{model.provider}:{model.model}",
        scripted_reference=not model.is_llm,
        config=config.model_dump(),
        attempts=outcome.attempts,
        success_ground_truth=None if last.ground_truth is None else last.ground_truth.success,
        success_model=None if judged is None or judged.verdict == "unclear"
        else judged.verdict == "completed",
        end_reason=outcome.end_reason,
        turns=outcome.turns,
        tokens=outcome.tokens,
        wall_s=wall,
        timings={
            "build_s": t_built - t0,
            "llm_s": outcome.llm_s,
            "sim_s": sum(a.sim_time_s for a in outcome.attempts),
            "wall_s": wall,
        },
        video=None if video is None else video.name,
        git_commit=prov.commit,
        git_dirty=prov.dirty,
        llm_retries=outcome.llm_retries,
    )  # fmt: skip
    if out_dir is not None:
        if outcome.images:
            record = record.model_copy(update={"images": save_images(out_dir, ident, outcome)})
        record.save(out_dir / f"{ident}.json")
    return record


def save_images(out_dir: Path, ident: str, outcome: EpisodeOutcome) -> str:
    """Write every image the episode sent as <out_dir>/<ident>.images/<file>; the folder's
    name (relative to out_dir, as the record keeps it)."""
    folder = f"{ident}.images"
    (out_dir / folder).mkdir(parents=True, exist_ok=True)
    for image in (outcome.images or {}).values():
        path = out_dir / folder / image_file(image)
        if not path.exists():
            path.write_bytes(image.png)
    return folder
