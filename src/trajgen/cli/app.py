"""The `trajgen` command."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import typer

from trajgen import __version__
from trajgen.cli.options import PANEL, BenchOptions, option_group, spec_options

if TYPE_CHECKING:
    from trajgen.agent.spec import EpisodeSpec

app = typer.Typer(
    help="Language models as zero-shot trajectory generators, in simulation.",
    no_args_is_help=True,
    add_completion=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _print_version(value: bool) -> None:
    if value:
        typer.echo(__version__)
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            help="Print the version and exit.",
            callback=_print_version,
            is_eager=True,
        ),
    ] = False,
) -> None:
    """Language models as zero-shot trajectory generators, in simulation."""


@app.command()
def version() -> None:
    """Print the trajgen version."""
    typer.echo(__version__)


_DEMO_OUT = Path("out")

_Timeout = Annotated[
    float | None,
    typer.Option("--timeout", help="s per model request (default: the backend's; 120 cloud)."),
]
_MaxConcurrent = Annotated[
    int | None,
    typer.Option(help="Model requests in flight at once, per backend (0 = no limit)."),
]
_Rpm = Annotated[
    float | None, typer.Option("--rpm", help="Model requests per minute, per backend (0 = none).")
]
_Tpm = Annotated[
    float | None, typer.Option("--tpm", help="Model tokens per minute, per backend (0 = none).")
]

_TasksFrom = Annotated[
    list[Path] | None,
    typer.Option(
        "--tasks-from", help="A Python file defining TASK or TASKS (repeatable).", metavar="PATH"
    ),
]
_Robot = Annotated[str, typer.Option("--robot", help="The robot, by name (see `trajgen robots`).")]
_Viewer = Annotated[
    bool,
    typer.Option("--viewer", help="Open MuJoCo's viewer following the robot (needs a display)."),
]
_ViewerSpeed = Annotated[
    float, typer.Option(help="With --viewer: simulated time per wall time (1 = real time).")
]
_RobotHost = Annotated[
    str | None,
    typer.Option("--robot-host", help="Address of a real robot's controller (with --robot)."),
]
_Camera = Annotated[
    str | None,
    typer.Option(
        "--camera",
        help="A real robot's camera: recorded:DIR (a recorded RGB-D sequence, its last frame "
        "held) or realsense:CALIB (a RealSense placed by a calibration JSON).",
        metavar="recorded:DIR|realsense:CALIB",
    ),
]
_Detector = Annotated[
    str,
    typer.Option(help="What detect_object segments with: sim, langsam, owlv2 or gdino-sam."),
]
_Vision = Annotated[
    str,
    typer.Option(
        help="Camera images for planning: none (numbers only, the paper's), start (the "
        "top-down image beside the instruction) or every-detect (each detection's image, "
        "boxes drawn)."
    ),
]
_Judge = Annotated[
    str,
    typer.Option(
        help="What the success judge sees: tracks (the track table, the paper's), frames "
        "(time-stamped top-down and front images instead) or both."
    ),
]
_Loop = Annotated[
    str, typer.Option(help="The loop: trajgen (this project's) or paper (the authors').")
]
_Track = Annotated[
    str, typer.Option(help="The judge's table: dense (this project's) or paper (the authors').")
]
_Between = Annotated[
    str,
    typer.Option(help="Before a re-plan: scene-reset, or arm-home (objects stay; the authors')."),
]
_Weights = Annotated[
    Path | None,
    typer.Option(help="Local weights directory for --detector (never downloaded)."),
]


def _load_tasks(files: list[Path] | None) -> None:
    """Register tasks from --tasks-from files, TRAJGEN_TASKS_FROM and entry points."""
    from trajgen.tasks import load_external_tasks
    from trajgen.tasks.external import TaskModuleError

    try:
        load_external_tasks(files or ())
    except (TaskModuleError, ValueError) as exc:
        raise typer.BadParameter(str(exc), param_hint="--tasks-from") from None


def _spec_of(
    fields: dict[str, Any], path: Path | None = None, *, no_video: bool = False
) -> EpisodeSpec:
    """The EpisodeSpec of a command's options (over the spec file at path, if given);
    BadParameter naming the field and the valid values."""
    from trajgen.agent.spec import EpisodeSpec, SpecError

    if no_video:
        if fields.get("video", "none") != "none":
            raise typer.BadParameter("--no-video and --video exclude each other")
        fields = {**fields, "video": "none"}
    try:
        base = None if path is None else _spec_file(path)
        if base is not None and ({"task", "instruction"} & set(fields)):
            fields = {"task": None, "instruction": None, "scene": None, "scene_from": None,
                      **fields}  # fmt: skip
        return EpisodeSpec.from_fields(base, **fields)
    except SpecError as exc:
        raise typer.BadParameter(str(exc), param_hint="--spec" if path else None) from None


def _bench_base(
    path: Path, fields: dict[str, Any], tasks: str, llms: list[str] | None
) -> tuple[dict[str, Any], str, list[str] | None]:
    """bench's options over the spec file at path: the fields it sets (other than the
    defaults) under those given, its task as --tasks and its backend as --llm unless they
    are given. BadParameter for what a sweep cannot take from it."""
    from trajgen.agent.spec import SpecError
    from trajgen.cli.options import NOT_APPLYING, OPTIONS

    try:
        base = _spec_file(path)
    except SpecError as exc:
        raise typer.BadParameter(str(exc), param_hint="--spec") from None
    defaults = {o.field: o.default for o in OPTIONS}
    own = {k: v for k, v in base.fields().items() if v != defaults[k]}
    refused = [k for k in ("instruction", "scene", "scene_from", "camera", "trial") if k in own]
    if refused:
        why = "; ".join(
            NOT_APPLYING["bench"].get(k, "bench runs trials 0 .. N-1 (--trials)") for k in refused
        )
        raise typer.BadParameter(f"the spec sets {', '.join(refused)}: {why}", param_hint="--spec")
    task, llm = own.pop("task", None), own.pop("llm", None)
    for place in ("out_dir", "keep_files"):  # bench stores episodes beside its database
        own.pop(place, None)
    if task is not None and tasks == "all":
        tasks = task
    if llm is not None and not llms:
        llms = [llm]
    return {**own, **fields}, tasks, llms


def _spec_file(path: Path) -> EpisodeSpec:
    """The spec in a spec file, or the spec an episode record stores."""
    from trajgen.agent.spec import EpisodeSpec, SpecError

    if path.suffix == ".json" and path.is_file():
        import json

        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise SpecError(f"{path} is not JSON: {exc}") from None
        if isinstance(data, dict) and "schema_version" in data and "attempts" in data:
            if data.get("spec") is None:
                raise SpecError(f"the record {path} stores no spec (written before version 4)")
            return EpisodeSpec.parse(data["spec"])
    return EpisodeSpec.load(path)


@app.command()
def demo(
    json_out: Annotated[
        bool, typer.Option("--json", help="Print one JSON line of results.")
    ] = False,
    out: Annotated[Path, typer.Option("--out", help="Directory for demo.mp4.")] = _DEMO_OUT,
) -> None:
    """A simulated Panda grasps a can among two distractors, lifts it 10 cm and holds it 1 s."""
    import json

    from trajgen.cli.demo import run_demo

    result = run_demo(out)
    if json_out:
        typer.echo(
            json.dumps(
                {
                    "lifted_m": round(result.lifted_m, 5),
                    "slip_m": round(result.slip_m, 5),
                    "video": str(result.video) if result.video else None,
                    "sim_time_s": round(result.sim_time_s, 3),
                    "wall_time_s": round(result.wall_time_s, 3),
                }
            )
        )
        return
    from rich.console import Console

    console = Console()
    for step in result.steps:
        console.print(f"[green]✓[/green] {step}")
    ok = result.lifted_m > 0.09
    verdict = "[bold green]lifted[/bold green]" if ok else "[bold red]not lifted[/bold red]"
    console.print(
        f"{verdict}: {result.lifted_m * 100:.2f} cm in {result.sim_time_s:.1f} s simulated, "
        f"{result.wall_time_s:.1f} s wall time"
    )


@app.command("tasks")
def tasks_command(
    tag: Annotated[str | None, typer.Option(help="Only tasks with this tag.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="One JSON line per task.")] = False,
    tasks_from: _TasksFrom = None,
) -> None:
    """List the benchmark tasks (and tasks from outside) with tags and success criteria."""
    import json

    from trajgen.tasks import TASKS

    _load_tasks(tasks_from)

    chosen = [t for t in TASKS.values() if tag is None or tag in t.tags]
    if tag is not None and not chosen:
        tags = sorted({g for t in TASKS.values() for g in t.tags})
        raise typer.BadParameter(f"no task has tag {tag!r}; tags: {', '.join(tags)}")
    if json_out:
        for t in chosen:
            row = {"id": t.id, "instruction": t.instruction, "tags": list(t.tags)}
            typer.echo(json.dumps({**row, "criterion": t.criterion}))
        return
    from rich.console import Console
    from rich.table import Table

    console = Console(highlight=False)
    if console.width < 110:  # a table this narrow would break words: one block per task
        console.print(f"{len(chosen)} tasks")
        for t in chosen:
            console.print(f"\n[bold]{t.id}[/bold]  ({', '.join(t.tags)})")
            console.print(f"  {t.instruction}\n  success: {t.criterion}")
        return
    table = Table(title=f"{len(chosen)} tasks", show_lines=False)
    table.add_column("id", no_wrap=True)
    table.add_column("instruction", ratio=3)
    table.add_column("tags", no_wrap=True)
    table.add_column("success criterion", ratio=3)
    for t in chosen:
        table.add_row(t.id, t.instruction, ", ".join(t.tags), t.criterion)
    console.print(table)


@app.command()
@spec_options("run")
def run(
    fields: dict[str, Any],
    spec: Annotated[
        Path | None,
        typer.Option(
            "--spec",
            help="An episode spec file (JSON, or TOML for .toml; a record's spec as well); "
            "the options given beside it replace its fields.",
            metavar="FILE",
        ),
    ] = None,
    no_video: Annotated[bool, typer.Option("--no-video", help="Same as --video none.")] = False,
    viewer: _Viewer = False,
    viewer_speed: _ViewerSpeed = 1.0,
    json_out: Annotated[bool, typer.Option("--json", help="Print a one-line summary.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="Do not show the conversation.")] = False,
    tasks_from: _TasksFrom = None,
) -> None:
    """Run one episode: the model (or the scripted reference) acts; both verdicts at the end.

    Exit codes: 0 ran (whatever the result), 2 bad usage, 3 the model could not be
    reached or refused after retries (end reason llm_error, record written), 4 harness
    error (end reason harness_error, record written), 130 Ctrl-C or SIGTERM (end reason
    interrupted, record written). A record is named by task, trial, seed, robot and a
    new run id: no run replaces another's.
    """
    from trajgen.cli.commands import run_command

    _load_tasks(tasks_from)
    episode = _spec_of(fields, spec, no_video=no_video)
    code = run_command(
        episode, json_out=json_out, quiet=quiet, viewer_speed=viewer_speed if viewer else None
    )
    raise typer.Exit(code)


@app.command()
def kinds(
    json_out: Annotated[bool, typer.Option("--json", help="One JSON line per kind.")] = False,
) -> None:
    """List the object kinds a scene can hold: size, parts, colours, what moves."""
    from trajgen.cli.catalogue import kinds_command

    kinds_command(json_out=json_out)


@app.command()
def checks(
    json_out: Annotated[bool, typer.Option("--json", help="One JSON line per check.")] = False,
) -> None:
    """List the ready-made success checks a task can use, each with its criterion."""
    from trajgen.cli.catalogue import checks_command

    checks_command(json_out=json_out)


@app.command()
@spec_options("chat")
def chat(
    fields: dict[str, Any],
    spec: Annotated[
        Path | None,
        typer.Option(
            "--spec",
            help="An episode spec file (JSON or TOML) whose scene and settings to use; the "
            "options given beside it replace its fields.",
            metavar="FILE",
        ),
    ] = None,
    fresh_context: Annotated[
        bool,
        typer.Option(
            "--fresh-context", help="Start every command from the main prompt (no history)."
        ),
    ] = False,
    no_video: Annotated[bool, typer.Option("--no-video", help="Same as --video none.")] = False,
    tasks_from: _TasksFrom = None,
    viewer: _Viewer = False,
    viewer_speed: _ViewerSpeed = 1.0,
) -> None:
    """Type commands for the robot, one after another, in one scene that is never reset.

    The scene: --task ID (that task's scene; typing its instruction gets its success
    check), --scene-from ID (the same scene) or --scene TEXT."""
    from trajgen.cli.chat import chat_command

    _load_tasks(tasks_from)
    episode = _spec_of(fields, spec, no_video=no_video)
    code = chat_command(
        episode, fresh_context=fresh_context, viewer_speed=viewer_speed if viewer else None
    )
    raise typer.Exit(code)


@app.command()
@spec_options("mcp")
def mcp(
    fields: dict[str, Any],
    transport: Annotated[
        str, typer.Option(help="stdio (the client starts the server) or http (streamable HTTP).")
    ] = "stdio",
    host: Annotated[
        str, typer.Option(help="With http: the loopback address to bind (127.0.0.1, ::1).")
    ] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="With http: the port (0 = a free one).")] = 8765,
    tasks_from: _TasksFrom = None,
) -> None:
    """Serve the robot to a Model Context Protocol client: the API functions as tools.

    Tools detect_object, execute_trajectory, open_gripper, close_gripper, task_completed,
    task_failed (the verdict), start_task, reset_scene, list_tasks; the top-down image
    and the track table as resources; the main prompt as the prompt system_prompt. Every
    episode is recorded in --out-dir. A task given here starts at once."""
    from trajgen.errors import TrajgenError
    from trajgen.mcpserver import serve

    _load_tasks(tasks_from)
    try:
        serve(fields, transport=transport, host=host, port=port)
    except (TrajgenError, KeyError) as exc:
        text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        raise typer.BadParameter(str(text)) from None


@app.command()
def robots(
    json_out: Annotated[bool, typer.Option("--json", help="One JSON line per robot.")] = False,
) -> None:
    """List the robots --robot takes: arm, gripper, opening, reach, where it runs, needs."""
    from trajgen.cli.catalogue import robots_command

    robots_command(json_out=json_out)


@app.command()
def prompt(
    variant: Annotated[str, typer.Option(help="Prompt variant (main, main+hints, ...).")] = "main",
    task: Annotated[str | None, typer.Option(help="Task id: its instruction and robot.")] = None,
    explain: Annotated[
        bool, typer.Option(help="Mark each line with its paper IDs or as an addition.")
    ] = False,
    robot: _Robot = "panda",
    loop: _Loop = "trajgen",
    track: _Track = "dense",
) -> None:
    """Print exactly what the model receives first: the system and first user message."""
    from trajgen.errors import UsageError
    from trajgen.exitcodes import exit_code_for
    from trajgen.wiring import first_messages

    try:
        shown = first_messages(variant, task, explain=explain, robot=robot, loop=loop, track=track)
    except UsageError as exc:  # an unknown variant, task, robot or mode, naming the valid ones
        typer.echo(f"trajgen prompt: {exc}", err=True)
        raise typer.Exit(exit_code_for(exc)) from None
    user = shown.user or "(none: this loop mode sends the task at the end of the system message)"
    typer.echo(f"=== system ===\n{shown.system}\n=== user ===\n{user}")
    if shown.modes:
        typer.echo(f"=== modes ===\n{shown.modes}")


@app.command()
def report(
    db: Annotated[
        Path,
        typer.Argument(help="The results database `trajgen bench` wrote, or a chat session file."),
    ],
    out: Annotated[
        Path | None, typer.Option("--out", help="Report directory (default: <db dir>/report).")
    ] = None,
    tasks_from: _TasksFrom = None,
) -> None:
    """Tables, plots and an HTML page (linking every number to its episodes) from a results db."""
    from trajgen.report import write_report

    _load_tasks(tasks_from)
    if db.suffix == ".json":
        from trajgen.cli.chat import report_session

        raise typer.Exit(report_session(db))

    try:
        written = write_report(db, out)
    except (FileNotFoundError, ValueError) as exc:
        typer.echo(f"trajgen report: {exc}", err=True)
        raise typer.Exit(2) from None
    typer.echo(
        f"{written.model_rows} model and {written.reference_rows} scripted-reference episodes: "
        f"{len(written.tables)} tables, {len(written.plots)} plots, "
        f"{len(written.episode_pages)} episode pages\n{written.index}"
    )


_BENCH_OPTIONS = {
    "tasks": typer.Option(help="all, tag:<tag> or comma-separated task ids."),
    "trials": typer.Option(help="Trials per task and variant (default 5)."),
    "llms": typer.Option(
        "--llm",
        help="Backend(s); repeat or comma-separate, one variant each; the controls null "
        "and near-miss too. Default: chosen from the environment as for run, which a "
        "sweep takes only when it is the scripted reference (a preset: its own).",
        rich_help_panel=PANEL,
    ),
    "preset": typer.Option(help="A paper experiment by name (see --list-presets)."),
    "db": typer.Option(help="Results database (SQLite)."),
    "workers": typer.Option(help="Worker processes (default: cores)."),
    "per_worker": typer.Option(help="Episodes each worker runs at once (they wait on the model)."),
    "executor": typer.Option(help="local or ray."),
    "ray_address": typer.Option(help="Ray cluster to join."),
    "experiment": typer.Option(help="Experiment name in the db (default: preset or 'sweep')."),
    "dry_run": typer.Option(
        "--dry-run",
        help="Print the variants (with --json: each with its spec) and estimates; run nothing.",
    ),
    "retry_errors": typer.Option(
        "--retry-errors", help="Run crashed and llm_error episodes again instead of skipping them."
    ),
    "list_presets": typer.Option("--list-presets", help="List the presets and exit."),
    "json_out": typer.Option("--json", help="Print one JSON summary line."),
}
"""How bench's own options (BenchOptions) are given on the command line."""


@app.command()
@spec_options("bench")
@option_group("options", BenchOptions, _BENCH_OPTIONS)
def bench(
    fields: dict[str, Any],
    options: BenchOptions,
    tasks_from: _TasksFrom = None,
    spec: Annotated[
        Path | None,
        typer.Option(
            "--spec",
            help="An episode spec file (JSON or TOML) as the sweep's base: its task and "
            "backend unless --tasks / --llm are given, its other settings under the options "
            "given beside it.",
            metavar="FILE",
        ),
    ] = None,
) -> None:
    """Run an experiment (tasks x trials x variants) into a results database; resumable.

    The episode options set every variant's spec: without a preset, attempts default to
    1 (first try), the robot to panda and the video to failures (a success's mp4 is
    dropped); a preset sets its own prompt, method, perception, images and protocol, and
    its attempts and robot unless given. Rate limits hold for all workers together. Exit
    codes: 0 every episode ran, 2 bad usage, 3 some episodes could not reach the model
    (llm_error rows; rerun with --retry-errors), 4 some episodes crashed (harness error),
    130 interrupted.
    """
    from trajgen.cli.bench import bench_command

    _load_tasks(tasks_from)
    if spec is not None:
        fields, tasks, llms = _bench_base(spec, fields, options.tasks, options.llms)
        options = replace(options, tasks=tasks, llms=llms)
    raise typer.Exit(bench_command(fields, options))


export_app = typer.Typer(
    help="Recorded episodes in the formats of other projects.", no_args_is_help=True
)
app.add_typer(export_app, name="export")


@export_app.command("lerobot")
def export_lerobot(
    db: Annotated[Path, typer.Option("--db", help="The results database `trajgen bench` wrote.")],
    out: Annotated[Path, typer.Option("--out", help="The dataset directory (new or empty).")],
    all_episodes: Annotated[
        bool, typer.Option("--all", help="Keep failed episodes too, labelled as failures.")
    ] = False,
    only_success: Annotated[
        bool, typer.Option("--only-success", help="Successful episodes only (the default).")
    ] = False,
    fps: Annotated[
        int, typer.Option(help="Frames per second: a divisor of the state log's 30 Hz.")
    ] = 10,
    tasks: Annotated[
        str | None, typer.Option(help="Only these task ids (comma-separated).")
    ] = None,
) -> None:
    """A LeRobot v3.0 dataset of the recorded episodes (images re-rendered from their states)."""
    if all_episodes and only_success:
        raise typer.BadParameter("--all and --only-success exclude each other")
    try:
        from trajgen.export.cli import export_lerobot_command
    except ModuleNotFoundError as exc:  # the export extra's pyarrow
        typer.echo(f"trajgen export: needs {exc.name}: pip install 'trajgen[export]'", err=True)
        raise typer.Exit(2) from None
    raise typer.Exit(
        export_lerobot_command(db, out, fps=fps, include_failures=all_episodes, tasks=tasks)
    )


@app.command("pack")
def pack(
    db: Annotated[Path, typer.Option(help="The results database to pack.")] = Path(
        "results/bench.db"
    ),
    out: Annotated[
        Path, typer.Option("--out", help="The pack to write, NAME.trajgen.tar.zst.")
    ] = Path("results.trajgen.tar.zst"),
    cache: Annotated[
        Path | None,
        typer.Option(help="The response cache the episodes ran with (default: their specs')."),
    ] = None,
) -> None:
    """Bundle a results database, its records and specs, the recorded replies, its report and
    the provenance into one file, with a manifest of every member's SHA-256."""
    from trajgen.packs.cli import pack_command

    raise typer.Exit(pack_command(db, out, cache))


@app.command()
def verify(
    pack: Annotated[Path, typer.Argument(help="A pack `trajgen pack` wrote.")],
) -> None:
    """Replay every episode of a pack offline on this machine: identical, different (the first
    divergence) or not replayable (what is missing). Exit codes: 0 all identical, 1 not all,
    2 an unsafe or damaged pack."""
    from trajgen.packs.cli import verify_command

    raise typer.Exit(verify_command(pack))


@app.command()
def leaderboard(
    packs: Annotated[list[Path], typer.Argument(help="Packs (or results databases) to merge.")],
    html: Annotated[
        Path | None, typer.Option("--html", help="Also write the leaderboard as an HTML page.")
    ] = None,
) -> None:
    """One table per experiment: success with Wilson 95% intervals, exact McNemar tests between
    any two models on the same tasks and seeds, the paper's reported result as a row."""
    from trajgen.packs.cli import leaderboard_command

    raise typer.Exit(leaderboard_command(packs, html))


def main() -> None:
    from trajgen.cli.help import tidy_command

    tidy_command(typer.main.get_command(app))(prog_name="trajgen")
