"""One error tree: every exception class trajgen defines derives from TrajgenError through
one branch, and a command's exit code follows from the branch."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import trajgen
from trajgen.errors import (
    HarnessError,
    InvalidValueError,
    ModelCodeError,
    ModelEndpointError,
    SandboxError,
    SceneError,
    TrajgenError,
    UnknownNameError,
    UsageError,
)
from trajgen.exitcodes import (
    EXIT_HARNESS_ERROR,
    EXIT_INTERRUPTED,
    EXIT_MODEL_FAILED,
    EXIT_USAGE,
    exit_code_for,
)
from trajgen.llm import LLMConfigError, LLMUnavailableError

BRANCHES = (UsageError, ModelEndpointError, SandboxError, ModelCodeError, HarnessError)

MODEL_SIDE = {"trajgen.sandbox.worker.ApiError"}
"""Classes of the model's world, not trajgen's: model code catches them, so they must
not lead it to trajgen's classes (and through them to trajgen's modules)."""
INTERRUPTS = {"trajgen.gym.handover.EpisodeInterrupted"}
"""Classes that stand for Ctrl-C (a KeyboardInterrupt, recorded as "interrupted"): no
`except Exception` may catch them, so they cannot derive from TrajgenError."""


def _exception_classes() -> dict[str, type[BaseException]]:
    found: dict[str, type[BaseException]] = {}
    for info in pkgutil.walk_packages(trajgen.__path__, "trajgen."):
        module = importlib.import_module(info.name)
        for obj in vars(module).values():
            if (
                inspect.isclass(obj)
                and issubclass(obj, BaseException)
                and obj.__module__.startswith("trajgen")
            ):
                found[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return found


def test_every_exception_class_has_the_base_and_a_branch() -> None:
    classes = _exception_classes()
    assert len(classes) > 40  # the walk reached the package's modules
    without = sorted(n for n, c in classes.items() if not issubclass(c, TrajgenError))
    assert without == sorted(MODEL_SIDE | INTERRUPTS)
    assert all(issubclass(classes[n], KeyboardInterrupt) for n in INTERRUPTS)
    no_branch = [
        n
        for n, c in classes.items()
        if issubclass(c, TrajgenError) and c is not TrajgenError and not issubclass(c, BRANCHES)
    ]
    assert not no_branch, no_branch


def test_a_model_side_error_leads_nowhere_into_trajgen() -> None:
    from trajgen.sandbox.worker import ApiError

    assert not any(b.__module__.startswith("trajgen.errors") for b in ApiError.__mro__)


def test_one_class_per_name() -> None:
    by_name: dict[str, list[str]] = {}
    for name in _exception_classes():
        by_name.setdefault(name.rsplit(".", 1)[1], []).append(name)
    twins = {k: v for k, v in by_name.items() if len(v) > 1}
    assert not twins, twins


@pytest.mark.parametrize(
    ("exc", "code"),
    [
        (KeyboardInterrupt(), EXIT_INTERRUPTED),
        (UnknownNameError("unknown task 'x'; valid: a, b"), EXIT_USAGE),
        (InvalidValueError("--attempts must be 1 or more"), EXIT_USAGE),
        (SceneError("object 'a' is off the table"), EXIT_USAGE),  # a usage error of its own
        (LLMConfigError("no key: set OPENAI_API_KEY"), EXIT_USAGE),  # usage and model endpoint
        (LLMUnavailableError("HTTP 503 past 4 retries"), EXIT_MODEL_FAILED),
        (SandboxError("the worker did not start"), EXIT_HARNESS_ERROR),
        (ModelCodeError("pose 3 is below the table"), EXIT_HARNESS_ERROR),
        (HarnessError("a bug"), EXIT_HARNESS_ERROR),
        (ZeroDivisionError(), EXIT_HARNESS_ERROR),  # not ours: a bug too
    ],
)
def test_the_exit_code_follows_from_the_branch(exc: BaseException, code: int) -> None:
    assert exit_code_for(exc) == code


def test_an_unknown_name_reads_as_its_message() -> None:
    exc = UnknownNameError("unknown robot 'ur9'; valid robots: panda, sawyer")
    assert isinstance(exc, KeyError)
    assert str(exc) == "unknown robot 'ur9'; valid robots: panda, sawyer"  # not KeyError's repr
