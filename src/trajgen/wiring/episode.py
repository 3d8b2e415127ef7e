"""One episode end to end: scene -> world and robot -> conversation -> verdicts -> record
and video. The assembly of an episode: robot from the catalogue, environment, sandbox,
backend and method; the loop itself (trajgen.agent) sees only their protocols."""

from __future__ import annotations

import secrets
import time
from contextlib import ExitStack, suppress
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

from trajgen.agent.config import EpisodeConfig
from trajgen.agent.loop import (
    EpisodeAbortedError,
    EpisodeOutcome,
    Models,
    Stage,
    run_attempts,
)
from trajgen.agent.observer import EpisodeObserver
from trajgen.agent.prompting import CappedFeedback
from trajgen.agent.record import AttemptRecord, EndReason, EpisodeRecord
from trajgen.agent.runner import SandboxJudge, SandboxRunner
from trajgen.agent.spec import EpisodeSpec, Goal, ModelSpec, OutputSpec, RealRobotSpec
from trajgen.agent.vision import image_file
from trajgen.environments import MAX_BLOCK_SIM_S, RealEnvironment, SimEnvironment
from trajgen.environments.state_log import states_path
from trajgen.environments.stills import Still, StillsRecorder, save_stills
from trajgen.llm import LLM
from trajgen.perception import FrameSource, Segmenter
from trajgen.prompts import api_tools, bind
from trajgen.sim import SceneSpec
from trajgen.tasks import Task, episode_rng
from trajgen.viz.viewer import LiveViewer
from trajgen.wiring.assemble import EpisodeParts, assemble
from trajgen.wiring.backends import NO_DETECTION_LABEL
from trajgen.wiring.provenance import provenance
from trajgen.wiring.rerun_file import GripperPath, load_rerun, write_rerun
from trajgen.wiring.robots import (
    RobotSetupError,
    build_real_robot,
    build_sim_robot,
    close_robot,
    real_build,
    robot_facts,
)

__all__ = [
    "RunOptions",
    "episode_id",
    "episode_record",
    "new_run_id",
    "record_name",
    "run_episode",
    "run_parts",
    "run_real_episode",
    "save_images",
    "sim_environment",
    "verdict_lines",
]


def verdict_lines(attempt: AttemptRecord) -> list[str]:
    """The caption at the end of an episode's video: the model's verdict and the ground
    truth's, of its last attempt."""
    said = {"completed": "completed", "failed": "failed", "unclear": "no verdict"}
    j = attempt.judgement
    asked = j is not None and not j.reply.startswith(NO_DETECTION_LABEL)
    model = said[j.verdict] if j is not None and asked else "not asked"
    truth = attempt.ground_truth
    gt = "no check" if truth is None else ("success" if truth.success else "failure")
    reason = "" if truth is None else f" ({truth.reason[:90]})"
    return [f"model's verdict: {model}", f"ground truth: {gt}{reason}"]


def sim_environment(
    task: Task,
    scene: SceneSpec,
    config: EpisodeConfig,
    *,
    segmenter: Segmenter | None = None,
    video_path: Path | None = None,
    defer_video: bool = False,
    max_block_sim_s: float = MAX_BLOCK_SIM_S,
) -> SimEnvironment:
    """task's simulated environment on scene: the world with config.robot mounted and the
    catalogue's Robot driving it (RobotSetupError for a robot that cannot be simulated)."""
    world, robot = build_sim_robot(config.robot, scene)
    return SimEnvironment(
        task,
        scene,
        world,
        robot,
        config,
        segmenter=segmenter,
        video_path=video_path,
        defer_video=defer_video,
        max_block_sim_s=max_block_sim_s,
    )


def episode_id(task_id: str, trial: int, seed: int) -> str:
    """An episode's place in an experiment (task, trial, seed); bench names its files so."""
    return f"{task_id}-trial{trial}-seed{seed}"


def new_run_id() -> str:
    """A run id no other run shares: UTC time to the second and 6 random hex digits
    ("20261223T211003-3fa2c1")."""
    return f"{time.strftime('%Y%m%dT%H%M%S', time.gmtime())}-{secrets.token_hex(3)}"


def record_name(task_id: str, trial: int, seed: int, robot: str, run_id: str) -> str:
    """The file name (without suffix) of one run's record, video and images: the episode,
    the robot and the run id, so that no run's files replace another's."""
    return f"{episode_id(task_id, trial, seed)}-{robot}-{run_id}"


def _aborted(outcome: EpisodeOutcome, cause: BaseException) -> tuple[EpisodeOutcome, str]:
    """outcome with its end reason that of its last attempt (harness_error or
    interrupted), and the cause as the record states it ("Type: message")."""
    end = outcome.attempts[-1].end_reason
    return replace(outcome, end_reason=end), f"{type(cause).__name__}: {cause}"


def _ended(outcome: EpisodeOutcome, cause: BaseException) -> EpisodeOutcome:
    """A finished conversation's outcome whose last attempt is marked as ended by cause
    (what failed after it: harness_error, or interrupted for Ctrl-C)."""
    end: EndReason = "interrupted" if isinstance(cause, KeyboardInterrupt) else "harness_error"
    last = outcome.attempts[-1].model_copy(update={"end_reason": end})
    return replace(outcome, attempts=[*outcome.attempts[:-1], last], end_reason=end)


@dataclass(frozen=True)
class RunOptions:
    """How one run is carried out and watched, beside what the episode is (its spec).

    observer: who is told of each step (None: nobody). viewer_speed: open MuJoCo's viewer
    following the episode at this multiple of real time (None: no viewer; needs a
    display, else ViewerError). camera: the frames of a real robot's camera (required for
    a real robot, with a segmenter that works on camera images; the caller closes it).
    run_id: the id in the record's name (None: a new one).
    """

    observer: EpisodeObserver | None = None
    viewer_speed: float | None = None
    camera: FrameSource | None = None
    run_id: str | None = None


def run_episode(
    task: Task | str,
    llm: LLM | str | None = None,
    *,
    trial: int = 0,
    seed: int = 0,
    config: EpisodeConfig | None = None,
    out_dir: Path | None = None,
    segmenter: Segmenter | None = None,
    robot_host: str | None = None,
    run: RunOptions = RunOptions(),
) -> EpisodeRecord:
    """Run one episode of task with llm: a model, or a name the spec's llm takes for a
    policy that needs no endpoint ("reference", the default: the task's scripted
    reference; a control: "null", "near-miss"). The EpisodeSpec of these arguments,
    assembled (trajgen.wiring.assemble) with the objects given, then run_parts.

    trial, seed: choose the scene (every variant of an experiment sees the same
    scene for the same pair). config.robot: the catalogue robot it runs on (a real one:
    robot_host, its controller, and run.camera). out_dir: where the record and video go
    (run_parts); None keeps nothing on disk. segmenter: what detect_object segments with
    (default: the simulated camera's segmentation). The judge is llm (for the scripted
    reference and the controls, the task's table-only judge); another judge: assemble
    the spec with judge_llm, then run_parts.
    """
    named = llm if isinstance(llm, str) else ("reference" if llm is None else None)
    spec = EpisodeSpec(
        goal=Goal(task=task if isinstance(task, str) else task.id, trial=trial, seed=seed),
        model=ModelSpec(llm=named),
        config=config or EpisodeConfig(),
        real=RealRobotSpec(robot_host=robot_host),
        output=OutputSpec(out_dir=out_dir or OutputSpec().out_dir, keep_files=out_dir is not None),
    )
    parts = assemble(
        spec,
        task=None if isinstance(task, str) else task,
        llm=None if isinstance(llm, str) else llm,
        segmenter=segmenter,
    )
    return run_parts(parts, run)


def run_parts(
    parts: EpisodeParts,
    run: RunOptions = RunOptions(),
    *,
    out_dir: Path | Literal["spec"] | None = "spec",
) -> EpisodeRecord:
    """Run the episode of an assembled spec; its record (which holds the spec as run).

    run: its observer, viewer, camera and run id.
    out_dir: where the record (<name>.json), the video (<name>.mp4) and the stills
    (<name>.stills/, trajgen.environments.stills, whatever the video setting) go, name =
    record_name(task, trial, seed, robot, run_id) (run_id: default a new one); "spec" =
    the spec's output.out_dir when it keeps files; None keeps nothing on disk. When the
    harness fails or is interrupted (KeyboardInterrupt) during the conversation, the
    record of what ran is written (end reason harness_error or interrupted, the cause in
    its error), no video is kept, and the exception is raised again. A real robot's
    episode needs run.camera (run_real_episode). The spec's video "failures" keeps the
    simulator's states for the video and renders it only when the ground truth is not a
    success (a successful episode then has no video and costs no rendering).
    """
    t0 = time.perf_counter()
    spec, task = parts.spec, parts.task
    if out_dir == "spec":
        out_dir = spec.output.out_dir if spec.output.keep_files else None
    if parts.robot.runs == "real":
        return run_real_episode(parts, run, out_dir=out_dir)
    if parts.llm is None or parts.judge_llm is None:
        raise ValueError("an episode needs a task or an instruction; a scene alone is a chat's")
    rerun = spec.output.rerun
    if rerun is not None:
        load_rerun()  # a missing extra is said before anything is built
    trial, seed, config = spec.goal.trial, spec.goal.seed, spec.config
    scene = task.build_scene(episode_rng(task.id, trial, seed))
    ident = record_name(task.id, trial, seed, config.robot, run.run_id or new_run_id())
    env = sim_environment(
        task,
        scene,
        config,
        segmenter=parts.segmenter,
        video_path=out_dir / f"{ident}.mp4" if out_dir is not None else None,
        defer_video=config.video == "failures",
    )
    gripper = GripperPath(env.world) if rerun is not None else None
    stills = StillsRecorder(env.world) if out_dir is not None or rerun is not None else None
    viewer = None
    if run.viewer_speed is not None:
        viewer = LiveViewer(env.world.model, env.overlays, speed=run.viewer_speed)
        env.attach_viewer(viewer)
    t_built = time.perf_counter()
    ending: _Ending | None = None
    try:
        ending = _converse(parts, env, viewer, stills, run.observer)
    finally:
        if viewer is not None:
            viewer.close(linger_s=2.0 if ending is not None and ending.cause is None else 0.0)
        env.close()
    outcome, error = ending.outcome, None
    if ending.cause is not None:
        outcome, error = _aborted(ending.outcome, ending.cause)
    record = episode_record(
        task,
        task.instruction,
        parts.llm,
        outcome,
        spec,
        video=ending.video if ending.cause is None else None,
        wall_s=time.perf_counter() - t0,
        build_s=t_built - t0,
        error=error,
    )
    if out_dir is not None:
        record = _save_files(record, out_dir, ident, outcome, ending.pictures)
        states_path(out_dir / f"{ident}.json").write_bytes(env.state_log.states().to_npz())
    if gripper is not None and rerun is not None:
        write_rerun(rerun, record, gripper, ending.pictures)
    if ending.cause is not None:
        raise ending.cause
    return record


@dataclass(frozen=True)
class _Ending:
    """What an episode's conversation left: its outcome, the video kept, the stills, and
    what stopped it before its end (None: nothing did)."""

    outcome: EpisodeOutcome
    video: Path | None = None
    pictures: tuple[Still, ...] = ()
    cause: BaseException | None = None


def _converse(
    parts: EpisodeParts,
    env: SimEnvironment,
    viewer: LiveViewer | None,
    stills: StillsRecorder | None,
    observer: EpisodeObserver | None,
) -> _Ending:
    """The attempts of parts' episode in env, their verdicts shown, the video finished
    (kept unless the spec's video is "failures" and it succeeded) and the stills
    rendered. A harness failure or an interrupt during the conversation, or after it,
    ends it with the outcome so far and that cause (no video kept); one before any
    outcome is raised."""
    config, variant, method = parts.spec.config, parts.variant, parts.method
    trial, seed = parts.spec.goal.trial, parts.spec.goal.seed
    assert parts.llm is not None and parts.judge_llm is not None  # run_parts refuses others
    runner = SandboxRunner(method.api(env, variant), trajectory_handler=env.execute_trajectory)
    judge = SandboxJudge()
    outcome: EpisodeOutcome | None = None
    try:
        outcome = run_attempts(
            instruction=parts.task.instruction,
            models=Models(parts.llm, parts.judge_llm, seed=seed * 1_000_003 + trial),
            stage=Stage(env, runner, judge, vision=env if config.images_to_model else None),
            prompts=CappedFeedback(method.prompts(variant, robot_facts(env.robot))),
            config=config,
            observer=observer,
        )
        lines = verdict_lines(outcome.attempts[-1])
        env.show_verdicts(lines)
        if viewer is not None:
            env.overlays.verdicts(env.world.time, lines)
            viewer.offer(env.world.data, force=True)
        truth = outcome.attempts[-1].ground_truth
        succeeded = truth is not None and truth.success
        video = env.finish_video(keep=not (config.video == "failures" and succeeded))
        return _Ending(outcome, video, stills.render() if stills is not None else ())
    except BaseException as exc:  # the record of what ran is written, then exc raised
        if isinstance(exc, EpisodeAbortedError):
            ending = _Ending(exc.outcome, cause=exc.cause)
        elif outcome is not None:  # after the conversation: the video, the verdict lines
            ending = _Ending(_ended(outcome, exc), cause=exc)
        else:
            raise
        with suppress(Exception):  # no partial video under the record's name
            env.finish_video(keep=False)
        return ending
    finally:
        runner.close()
        judge.close()


def _save_files(
    record: EpisodeRecord,
    out_dir: Path,
    ident: str,
    outcome: EpisodeOutcome,
    pictures: tuple[Still, ...],
) -> EpisodeRecord:
    """record, naming the images and stills written beside it, saved as
    <out_dir>/<ident>.json."""
    if outcome.images:
        record = record.model_copy(update={"images": save_images(out_dir, ident, outcome)})
    if pictures:
        record = record.model_copy(update={"stills": save_stills(pictures, out_dir, ident)})
    record.save(out_dir / f"{ident}.json")
    return record


def episode_record(
    task: Task,
    instruction: str,
    model: LLM,
    outcome: EpisodeOutcome,
    spec: EpisodeSpec,
    *,
    video: Path | None = None,
    wall_s: float,
    build_s: float | None = None,
    error: str | None = None,
) -> EpisodeRecord:
    """The record of a finished episode (or a session's command): what ran (spec: the
    episode's spec as run, stored whole; its trial, seed and config are the record's),
    who answered (model.kind), the verdicts and totals. video: the kept video, if any.
    wall_s: s the episode took; build_s: s spent building the world, if any. error:
    what stopped an episode the harness could not finish ("Type: message")."""
    trial, seed, config = spec.goal.trial, spec.goal.seed, spec.config
    last = outcome.attempts[-1]
    judged = last.judgement
    prov = provenance()
    timings = {} if build_s is None else {"build_s": build_s}
    timings |= {
        "llm_s": outcome.llm_s,
        "sim_s": sum(a.sim_time_s for a in outcome.attempts),
        "wall_s": wall_s,
    }
    return EpisodeRecord(
        task_id=task.id,
        task_source=task.source,
        instruction=instruction,
        trial=trial,
        seed=seed,
        llm=f"{model.provider}:{model.model}",
        backend=model.kind,
        scripted_reference=model.kind != "model",
        config=config,
        attempts=outcome.attempts,
        success_ground_truth=None if last.ground_truth is None else last.ground_truth.success,
        success_model=None
        if judged is None
        or judged.verdict == "unclear"
        or judged.reply.startswith(NO_DETECTION_LABEL)
        else judged.verdict == "completed",
        end_reason=outcome.end_reason,
        turns=outcome.turns,
        tokens=outcome.tokens,
        wall_s=wall_s,
        timings=timings,
        video=None if video is None else video.name,
        git_commit=prov.commit,
        git_dirty=prov.dirty,
        llm_retries=outcome.llm_retries,
        error=error,
        spec=spec,
        provenance=prov,
    )


def run_real_episode(
    parts: EpisodeParts, run: RunOptions, *, out_dir: Path | None = None
) -> EpisodeRecord:
    """One episode of the parts' instruction on their real robot at the spec's
    robot_host, seeing through run.camera with the parts' segmenter (a model segmenter: a
    real frame has no simulator labels). The scene is the one in front of the robot (the
    task's scene is not built); the zero-shot method only; no ground truth (the model's
    verdict only), no video. The robot is connected, sent home, and closed when the
    episode ends (also on an error); the camera is the caller's. RobotSetupError names
    what is missing."""
    t0 = time.perf_counter()
    spec, task, config, llm = parts.spec, parts.task, parts.spec.config, parts.llm
    segmenter, camera = _real_needs(parts, run.camera)
    assert llm is not None and parts.judge_llm is not None  # a model: assemble refuses stand-ins
    robot_host = spec.real.robot_host
    assert robot_host is not None  # check_robot refuses a real robot without a host
    motion_errors = real_build(config.robot, robot_host).motion_error_types()
    robot = build_real_robot(config.robot, robot_host)
    variant = parts.variant
    instruction = task.instruction
    real_aborted: EpisodeAbortedError | None = None
    with ExitStack() as owned:  # closed in reverse, the robot last, also on an error
        owned.callback(close_robot, robot)
        robot.home()
        env = RealEnvironment(robot, camera, segmenter, config)
        owned.callback(env.close)
        runner = SandboxRunner(
            bind(api_tools(variant), env),
            trajectory_handler=env.execute_trajectory,
            motion_errors=motion_errors,
        )
        owned.callback(runner.close)
        judge = SandboxJudge()
        owned.callback(judge.close)
        try:
            outcome = run_attempts(
                instruction=instruction,
                models=Models(llm, parts.judge_llm),
                stage=Stage(env, runner, judge),
                prompts=CappedFeedback(parts.method.prompts(variant, robot_facts(robot))),
                config=config,
                observer=run.observer,
            )
        except EpisodeAbortedError as stopped:
            real_aborted = stopped
    error = None
    if real_aborted is not None:
        outcome, error = _aborted(real_aborted.outcome, real_aborted.cause)
    record = episode_record(
        task, instruction, llm, outcome, spec, wall_s=time.perf_counter() - t0, error=error
    )
    if out_dir is not None:
        name = record_name(
            task.id, spec.goal.trial, spec.goal.seed, config.robot, run.run_id or new_run_id()
        )
        record.save(out_dir / f"{name}.json")
    if real_aborted is not None:
        raise real_aborted.cause
    return record


def _real_needs(parts: EpisodeParts, camera: FrameSource | None) -> tuple[Segmenter, FrameSource]:
    """The segmenter and camera of an episode on a real robot; RobotSetupError naming
    everything it lacks (a camera, a segmenter for camera images, the zero-shot method)
    or asks for that only simulation gives (a Rerun file, images for the model)."""
    config, segmenter = parts.spec.config, parts.segmenter
    missing = [
        what
        for what, given in (
            ("a camera (--camera recorded:DIR|realsense:CALIB)", camera),
            (
                "a segmenter for camera images (--detector; a real camera has no simulator labels)",
                segmenter,
            ),
        )
        if given is None
    ]
    if config.method != "zero_shot":
        missing.append(f"the zero_shot method (method {config.method!r} needs the simulator)")
    if missing or camera is None or segmenter is None:
        raise RobotSetupError(
            f"robot {config.robot!r} is a real robot: an episode on it needs " + "; ".join(missing)
        )
    if parts.spec.output.rerun is not None:
        raise RobotSetupError(
            f"robot {config.robot!r} is a real robot: --rerun records simulated episodes only "
            "(leave it off)"
        )
    if config.images_to_model:
        raise RobotSetupError(
            f"robot {config.robot!r}: images for the model (--vision, --judge frames) are "
            "sent in simulation only; use --vision none and --judge tracks"
        )
    return segmenter, camera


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
