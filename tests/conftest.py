import os
from collections.abc import Iterator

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
