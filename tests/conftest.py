import os
import re
import tomllib
from collections.abc import Generator, Iterator
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from trajgen.tasks import TASKS
from trajgen.tasks.external import TASKS_FROM_ENV


@pytest.fixture(autouse=True)
def _tasks_from_outside_do_not_leak() -> Iterator[None]:
    """A test that loads tasks from outside the package leaves neither the registry nor
    TRAJGEN_TASKS_FROM (which every subprocess inherits) changed for the next test."""
    env = os.environ.get(TASKS_FROM_ENV)
    yield
    if env is None:
        os.environ.pop(TASKS_FROM_ENV, None)
    else:
        os.environ[TASKS_FROM_ENV] = env
    for task_id in [i for i, t in TASKS.items() if t.source != "trajgen"]:
        del TASKS[task_id]


def _optional_pieces() -> tuple[str, ...]:
    """What a test may skip for: the project's optional extras (their names and packages,
    from pyproject.toml; not "dev", which the tests need) and the optional system pieces
    scripts/system-deps.sh names (Chromium, Xvfb/xwd) or a kernel feature (Landlock)."""
    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]
    names = {"chromium", "xvfb", "xwd", "landlock"}
    for extra, requirements in project.get("optional-dependencies", {}).items():
        if extra != "dev":
            names.add(extra)
            names |= {re.split(r"[<>=!~\[; ]", r, maxsplit=1)[0] for r in requirements}
    return tuple(sorted(n.lower() for n in names))


OPTIONAL_PIECES = _optional_pieces()


def _refuse_skips_of_required_pieces(report: pytest.TestReport | pytest.CollectReport) -> None:
    """A skip whose reason names no optional piece becomes a failure: a missing required
    dependency, or an exception caught and turned into a skip, must not pass unseen."""
    if not report.skipped or hasattr(report, "wasxfail"):
        return
    longrepr = report.longrepr
    reason = str(longrepr[2] if isinstance(longrepr, tuple) else longrepr)
    if not any(re.search(rf"\b{re.escape(p)}\b", reason, re.IGNORECASE) for p in OPTIONAL_PIECES):
        report.outcome = "failed"
        report.longrepr = (
            f"skipped for a reason that names no optional piece ({', '.join(OPTIONAL_PIECES)}): "
            f"{reason}"
        )


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(
    item: pytest.Item, call: pytest.CallInfo[None]
) -> Generator[None, pytest.TestReport, pytest.TestReport]:
    report = yield
    _refuse_skips_of_required_pieces(report)
    return report


@pytest.hookimpl(wrapper=True)
def pytest_make_collect_report(
    collector: pytest.Collector,
) -> Generator[None, pytest.CollectReport, pytest.CollectReport]:
    report = yield
    _refuse_skips_of_required_pieces(report)
    return report


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Files with slow-tier tests first, each file's tests kept together and in order: the
    long episodes start early and the short tests fill the workers' last minutes."""
    slow_files = {item.path for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.path not in slow_files)
