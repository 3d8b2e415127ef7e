"""The options of `run`, `chat` and `bench` that set EpisodeSpec fields, generated from
the spec: one option per leaf field, named after it (`--max-attempts`; the older short
names such as `--attempts` stay as aliases), with the field's one line of help
(trajgen.agent.spec.FIELD_HELP) and its default from the spec, in one help panel.

A field that a command does not offer is in NOT_APPLYING with the reason; one it reaches
through an option of its own (bench's `--tasks` selects many tasks) is in OWN_OPTIONS.
Every option's value is None unless given, so the command knows what was given (a bench
preset refuses settings it makes itself) and the spec's default applies otherwise.

bench's own options (what to sweep, where and how, what to print) arrive as one value
too, BenchOptions, through option_group.
"""

from __future__ import annotations

import dataclasses
import inspect
import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, Union, get_args, get_origin, get_type_hints

import typer

from trajgen.agent.spec import ALIASES, FIELD_HELP, PARTS, ModelSpec, field_names

__all__ = [
    "DOORS",
    "NOT_APPLYING",
    "OPTIONS",
    "OWN_OPTIONS",
    "PANEL",
    "BenchOptions",
    "SpecOption",
    "flags",
    "option_group",
    "spec_options",
]

DOORS = ("run", "chat", "bench", "mcp")
"""The commands whose options are generated from the spec."""

PANEL = "Episode (trajgen.EpisodeSpec)"
"""The help panel the spec's options are listed in."""


@dataclass(frozen=True)
class SpecOption:
    """How one spec field is given on the command line. kind: the option's type (a
    tuple field is a comma list); aliases: older names kept; bounds: click's min/max."""

    field: str
    kind: type
    default: Any
    aliases: tuple[str, ...] = ()
    bounds: tuple[tuple[str, float], ...] = ()


_ALIASES: dict[str, tuple[str, ...]] = {f: (f"--{a}",) for a, f in ALIASES.items()}

_BOUNDS: dict[str, tuple[tuple[str, float], ...]] = {
    "trial": (("min", 0),),
    "max_attempts": (("min", 1), ("max", 20)),
    "vision_size": (("min", 16), ("max", 8192)),
    "judge_frames": (("min", 1), ("max", 32)),
}

_MODEL_FIELDS = (*ModelSpec.model_fields, "temperature", "max_reply_tokens")
"""The fields of who answers and how it is called."""

NOT_APPLYING: dict[str, dict[str, str]] = {
    "run": {},
    "chat": {
        "instruction": "a chat's commands are typed at its prompt, one after another",
        "robot_host": "a chat session resets and stops a simulated world: simulated robots only",
        "camera": "a chat session runs on simulated robots only, which use the scene's cameras",
        "keep_files": "a chat always writes its session record",
        "rerun": "a Rerun recording is one episode's; a chat runs a session of commands",
    },
    "bench": {
        "instruction": "bench scores registered tasks by their success checks",
        "scene": "bench runs each task on its own scene",
        "scene_from": "bench runs each task on its own scene",
        "camera": "bench sweeps simulated robots only (the tasks' ground-truth checks)",
        "out_dir": "bench stores every episode beside its results database (--db)",
        "keep_files": "bench stores every episode beside its results database (--db)",
        "rerun": "a Rerun recording is one episode's; bench keeps each episode's stills instead",
    },
    "mcp": {
        **dict.fromkeys(
            _MODEL_FIELDS,
            "the MCP client answers through its tool calls: the server calls no model",
        ),
        "max_attempts": "an MCP episode is one attempt; reset_scene starts another",
        **dict.fromkeys(
            ("max_turns", "max_corrections", "max_tokens", "max_model_s"),
            "the client paces its calls; each is bounded by the simulator's budget per block",
        ),
        **dict.fromkeys(
            ("judge", "judge_frames", "judge_size"),
            "the client judges from the track table (task_completed's result and a resource)",
        ),
        "robot_host": "the MCP server resets and builds simulated scenes: simulated robots only",
        "camera": "the MCP server runs simulated robots only, which use the scene's cameras",
    },
}
"""Per command: the spec fields it does not offer, each with the reason."""

OWN_OPTIONS: dict[str, dict[str, str]] = {
    "run": {},
    "chat": {},
    "mcp": {},
    "bench": {
        "task": "--tasks (all, tag:<tag> or task ids: one episode per task)",
        "trial": "--trials (trials 0 .. N-1 of each task and variant)",
        "llm": "--llm (repeatable: one variant per backend)",
    },
}
"""Per command: the spec fields it reaches through an option of its own, and which."""


@dataclass(frozen=True)
class BenchOptions:
    """bench's own options, beside the episode's (the spec fields).

    What to sweep: tasks (all, tag:<tag> or task ids), trials per task and variant (None:
    5), llms (backend specs, comma lists too), preset, experiment (its name in the db).
    Where and how: db, workers (None: one per core), per_worker (episodes each runs at
    once), executor (local or ray), ray_address, retry_errors (run llm_error and crashed
    episodes again). What to print instead of running: list_presets, dry_run. json_out:
    one JSON summary line.
    """

    tasks: str = "all"
    trials: int | None = None
    llms: list[str] | None = None
    preset: str | None = None
    db: Path = Path("results/bench.db")
    workers: int | None = None
    per_worker: int = 1
    executor: str = "local"
    ray_address: str | None = None
    experiment: str | None = None
    dry_run: bool = False
    retry_errors: bool = False
    list_presets: bool = False
    json_out: bool = False


def _kind(annotation: Any) -> type:
    """The option type of a field's annotation (None removed; a tuple is a comma list)."""
    if get_origin(annotation) in (Union, types.UnionType):
        (annotation,) = [a for a in get_args(annotation) if a is not type(None)]
    if get_origin(annotation) is tuple:
        return str
    if annotation in (str, int, float, bool, Path):
        return annotation  # type: ignore[no-any-return]
    raise TypeError(f"no command-line form for {annotation!r}")


def _options() -> tuple[SpecOption, ...]:
    return tuple(
        SpecOption(n, _kind(i.annotation), i.default, _ALIASES.get(n, ()), _BOUNDS.get(n, ()))
        for _, part in PARTS
        for n, i in part.model_fields.items()
    )


OPTIONS: tuple[SpecOption, ...] = _options()
"""One option per leaf field of the spec, in the spec's order."""


def flags(option: SpecOption) -> tuple[str, ...]:
    """The option's names: --field-name first, then its aliases."""
    return (f"--{option.field.replace('_', '-')}", *option.aliases)


def _shown_default(option: SpecOption) -> str:
    value = option.default
    if value is None:
        return ""
    if isinstance(value, tuple):
        value = ",".join(value) or "none"
    if isinstance(value, bool):
        return f" (default: {'on' if value else 'off'})"
    return f" (default: {value})"


def _parameter(option: SpecOption) -> inspect.Parameter:
    names = flags(option)
    if option.kind is bool:
        base = option.field.replace("_", "-")
        names = (f"--{base}/--no-{base}",)
    bounds = dict(option.bounds)
    info = typer.Option(
        *names,
        help=FIELD_HELP[option.field] + _shown_default(option),
        rich_help_panel=PANEL,
        show_default=False,
        min=bounds.get("min"),
        max=bounds.get("max"),
    )
    annotation = Annotated[option.kind | None, info]  # type: ignore[name-defined]
    return inspect.Parameter(
        option.field, inspect.Parameter.KEYWORD_ONLY, default=None, annotation=annotation
    )


def spec_options(door: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """A decorator for the command `door`: its function takes `fields` (the spec fields
    given on the command line, by leaf name, tuples as comma lists) and its own options;
    the spec's options are added to its signature for typer."""
    skip = set(NOT_APPLYING[door]) | set(OWN_OPTIONS[door])
    chosen = [o for o in OPTIONS if o.field not in skip]
    names = {o.field for o in chosen}
    lists = {o.field for o in chosen if isinstance(o.default, tuple)}

    def wrap(func: Callable[..., Any]) -> Callable[..., Any]:
        own = [p for p in inspect.signature(func, eval_str=True).parameters.values()]
        own = [p for p in own if p.name != "fields"]
        params = [*own, *(_parameter(o) for o in chosen)]

        @wraps(func)
        def command(**values: Any) -> Any:
            given = {k: values.pop(k) for k in list(values) if k in names}
            fields = {k: v for k, v in given.items() if v is not None}
            for k in lists & set(fields):
                fields[k] = tuple(p.strip() for p in fields[k].split(","))
            return func(fields=fields, **values)

        command.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
        command.__annotations__ = {p.name: p.annotation for p in params}
        del command.__wrapped__  # typer reads the signature above, not func's
        return command

    return wrap


def option_group(
    name: str, cls: type[Any], infos: Mapping[str, Any]
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """A decorator for a command whose parameter `name` takes one cls (a dataclass): the
    command line offers one option per field of cls, its type and default from the field,
    its names and help from infos[field] (a typer.Option), and the command receives them
    as one value. The options stand where the parameter stood."""
    hints = get_type_hints(cls)
    group = [
        inspect.Parameter(
            f.name,
            inspect.Parameter.KEYWORD_ONLY,
            default=f.default,
            annotation=Annotated[hints[f.name], infos[f.name]],
        )
        for f in dataclasses.fields(cls)
    ]
    if missing := set(infos) - {p.name for p in group}:  # pragma: no cover - a typo
        raise TypeError(f"{cls.__name__} has no fields {sorted(missing)}")

    def wrap(func: Callable[..., Any]) -> Callable[..., Any]:
        own = list(inspect.signature(func, eval_str=True).parameters.values())
        at = [p.name for p in own].index(name)
        rest = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in own[at + 1 :]]
        params = [*own[:at], *group, *rest]

        @wraps(func)
        def command(**values: Any) -> Any:
            value = cls(**{p.name: values.pop(p.name) for p in group})
            return func(**{name: value}, **values)

        command.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
        command.__annotations__ = {p.name: p.annotation for p in params}
        del command.__wrapped__  # typer reads the signature above, not func's
        return command

    return wrap


def _check_tables() -> None:
    every = set(field_names())
    for door in DOORS:
        listed = set(NOT_APPLYING[door]) | set(OWN_OPTIONS[door])
        if not listed <= every:  # pragma: no cover - a typo in the tables above
            raise TypeError(f"{door}: not spec fields: {sorted(listed - every)}")


_check_tables()
