"""What the `trajgen run` command does, apart from parsing its options."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console

from trajgen.agent import ConsoleObserver, EpisodeConfig, EpisodeRecord, episode_id, run_episode
from trajgen.agent.nomodel import no_model_help
from trajgen.llm import LLM, LLMError, ResponseCache, choose_default_llm, make_llm, parse_spec
from trajgen.perception import Segmenter
from trajgen.perception.detectors import DetectorSetupError, make_segmenter
from trajgen.prompts import PromptError
from trajgen.tasks import Task, get_task
from trajgen.tasks.scenes import SceneError

__all__ = [
    "backend_line",
    "choose_segmenter",
    "resolve_llm",
    "resolve_task",
    "run_command",
    "summary_line",
]


def resolve_task(
    task: str | None, instruction: str | None, scene: str | None, scene_from: str | None
) -> Task:
    """The task the options name: a registered one (--task), or a free-form instruction on
    a scene text (--scene) or a task's scene (--scene-from). BadParameter when unclear."""
    from trajgen.tasks.freeform import freeform_task

    if instruction is None:
        if scene is not None or scene_from is not None:
            raise typer.BadParameter("--scene and --scene-from go with --instruction")
        if task is None:
            raise typer.BadParameter(
                "give --task ID (see `trajgen tasks`) or --instruction TEXT with --scene or "
                "--scene-from"
            )
        return get_task(task)
    if task is not None:
        raise typer.BadParameter("--task and --instruction exclude each other; for a task's "
                                 "scene with your own instruction use --scene-from ID")  # fmt: skip
    if (scene is None) == (scene_from is None):
        raise typer.BadParameter(
            '--instruction needs exactly one of --scene "red apple, bowl" (see `trajgen kinds`) '
            "or --scene-from TASK"
        )
    where: str | Task = get_task(scene_from) if scene_from is not None else str(scene)
    return freeform_task(instruction, where)


def choose_segmenter(detector: str, weights: Path | None) -> Segmenter | None:
    """The segmenter of --detector (None = the default simulated one); BadParameter naming
    what to install or where weights go."""
    if detector == "sim":
        return None
    try:
        return make_segmenter(detector, weights)
    except (DetectorSetupError, ImportError, FileNotFoundError) as exc:
        raise typer.BadParameter(str(exc), param_hint="--detector") from None


def backend_line(model: LLM | None) -> str:
    """Which backend, model and endpoint an episode talks to, in one line."""
    if model is None:
        return "backend: scripted reference policy (not a language model; no endpoint)"
    url = getattr(model, "base_url", None) or getattr(
        getattr(model, "inner", None), "base_url", None
    )
    where = f", endpoint: {url}" if url else ""
    return f"backend: {model.provider}, model: {model.model}{where}"


def resolve_llm(
    spec: str | None,
    *,
    base_url: str | None = None,
    cache_dir: Path | None = None,
    cache_mode: str = "record",
    console: Console | None = None,
) -> LLM | None:
    """The backend for spec (None = chosen from the environment, saying why).

    Returns None for the task's scripted reference policy.
    """
    if spec is None:
        choice = choose_default_llm()
        if console is not None:
            console.print(f"[yellow]model:[/yellow] {choice.spec} ({choice.reason})")
        spec = choice.spec
    if parse_spec(spec).provider == "reference":
        return None
    cache = ResponseCache(cache_dir, cache_mode) if cache_dir is not None else None  # type: ignore[arg-type]
    return make_llm(spec, cache=cache, base_url=base_url)


def summary_line(record: EpisodeRecord, path: Path | None) -> dict[str, object]:
    """The one-line JSON summary of an episode."""
    return {
        "task": record.task_id,
        "task_source": record.task_source,
        "instruction": record.instruction,
        "llm": record.llm,
        "scripted_reference": record.scripted_reference,
        "success_ground_truth": record.success_ground_truth,
        "success_model": record.success_model,
        "end_reason": record.end_reason,
        "attempts": len(record.attempts),
        "turns": record.turns,
        "tokens": record.tokens.model_dump(),
        "wall_s": round(record.wall_s, 3),
        "record": None if path is None else str(path),
        "video": None if record.video is None or path is None else str(path.parent / record.video),
    }


def run_command(
    *,
    task: str | None,
    llm: str | None,
    base_url: str | None,
    record_dir: Path,
    cache_dir: Path | None,
    cache_mode: str,
    trial: int,
    seed: int,
    variant: str,
    attempts: int,
    video: bool,
    json_out: bool,
    quiet: bool,
    instruction: str | None = None,
    scene: str | None = None,
    scene_from: str | None = None,
    detector: str = "sim",
    weights: Path | None = None,
) -> int:
    """Run one episode as `trajgen run` does; returns the exit code (0 = ran, not = succeeded)."""
    console = Console(stderr=json_out, highlight=False)
    try:
        the_task = resolve_task(task, instruction, scene, scene_from)
        config = EpisodeConfig(prompt_variant=variant, max_attempts=attempts, video=video)
        model = resolve_llm(
            llm, base_url=base_url, cache_dir=cache_dir, cache_mode=cache_mode, console=console
        )
    except (KeyError, PromptError, LLMError, ValueError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        raise typer.BadParameter(str(message)) from None
    if model is None and the_task.reference is None:
        raise typer.BadParameter(no_model_help(the_task.instruction), param_hint="--llm")
    segmenter = choose_segmenter(detector, weights)
    console.print(f"[dim]{backend_line(model)}[/dim]")
    if model is None:
        console.print(
            "[yellow]running the task's scripted reference policy: it is not a language "
            "model, and its results never count as one's[/yellow]"
        )
    observer = None if quiet or json_out else ConsoleObserver(console)
    try:
        record = run_episode(
            the_task, model, trial=trial, seed=seed, config=config, out_dir=record_dir,
            observer=observer, segmenter=segmenter,
        )  # fmt: skip
    except SceneError as exc:
        raise typer.BadParameter(str(exc), param_hint="--scene") from None
    path = record_dir / f"{episode_id(the_task.id, trial, seed)}.json"
    if json_out:
        typer.echo(json.dumps(summary_line(record, path)))
        return 0
    truth = record.attempts[-1].ground_truth
    gt_words: dict[bool | None, str] = {
        True: "[green]success[/green]",
        False: "[red]failure[/red]",
        None: "none (no success check: the model's verdict only)",
    }
    gt = gt_words[record.success_ground_truth]
    judged = {True: "success", False: "failure", None: "no verdict"}[record.success_model]
    console.rule("result")
    console.print(f"task: {the_task.instruction}  ({the_task.id}, trial {trial}, seed {seed})")
    console.print(f"ground truth: {gt}" + (f" ({truth.reason})" if truth else ""))
    if record.scripted_reference:
        console.print(
            f"verdict of the scripted reference (it always reports completion): {judged}; "
            f"episode ended: {record.end_reason}"
        )
    else:
        console.print(f"the model's verdict: {judged}; episode ended: {record.end_reason}")
    console.print(
        f"{len(record.attempts)} attempt(s), {record.turns} turns, {record.tokens.total} tokens, "
        f"{record.wall_s:.1f} s"
    )
    console.print(f"record: {path}")
    if record.video:
        console.print(f"video: {record_dir / record.video}")
    return 0
