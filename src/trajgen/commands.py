"""What the `trajgen run` command does, apart from parsing its options."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console

from trajgen.agent import ConsoleObserver, EpisodeConfig, EpisodeRecord, episode_id, run_episode
from trajgen.agent.config import PERCEPTION_MODES
from trajgen.llm import LLM, LLMError, ResponseCache, choose_default_llm, make_llm, parse_spec
from trajgen.prompts import PromptError
from trajgen.tasks import get_task

__all__ = ["resolve_llm", "run_command", "summary_line"]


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
    task: str,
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
    perception: str = "camera",
) -> int:
    """Run one episode as `trajgen run` does; returns the exit code (0 = ran, not = succeeded)."""
    console = Console(stderr=json_out, highlight=False)
    try:
        the_task = get_task(task)
        if perception not in PERCEPTION_MODES:
            raise ValueError(
                f"unknown perception mode {perception!r}; valid: {', '.join(PERCEPTION_MODES)}"
            )
        config = EpisodeConfig(
            prompt_variant=variant, max_attempts=attempts, video=video, perception=perception
        )
        model = resolve_llm(
            llm, base_url=base_url, cache_dir=cache_dir, cache_mode=cache_mode, console=console
        )
    except (KeyError, PromptError, LLMError, ValueError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        raise typer.BadParameter(str(message)) from None
    if model is None:
        console.print(
            "[yellow]running the task's scripted reference policy: it is not a language "
            "model, and its results never count as one's[/yellow]"
        )
    observer = None if quiet or json_out else ConsoleObserver(console)
    record = run_episode(
        the_task, model, trial=trial, seed=seed, config=config, out_dir=record_dir,
        observer=observer,
    )  # fmt: skip
    path = record_dir / f"{episode_id(the_task.id, trial, seed)}.json"
    if json_out:
        typer.echo(json.dumps(summary_line(record, path)))
        return 0
    truth = record.attempts[-1].ground_truth
    gt = "[green]success[/green]" if record.success_ground_truth else "[red]failure[/red]"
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
