"""The registry, seeded scenes and the reference policy's conversation handling."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace

import pytest

from trajgen.llm.types import Message
from trajgen.perception import format_box, parse_printout
from trajgen.perception.box import Box3D
from trajgen.sim.objects import OBJECT_KINDS
from trajgen.sim.scene import TABLE
from trajgen.tasks import REFERENCE_LABEL, TAGS, TASKS, episode_rng, get_task, tasks_with_tag
from trajgen.tasks.kinds import footprint_radius
from trajgen.tasks.layout import reachable

SEEDS = range(5)
CONTAINERS = {k for k, spec in OBJECT_KINDS.items() if spec.container is not None}


def test_ids_and_unknown_task() -> None:
    assert len(TASKS) == 30
    for task_id, task in TASKS.items():
        assert task.id == task_id and task_id.isidentifier() and task_id.islower()
        assert task.tags and task.criterion and task.instruction
    with pytest.raises(KeyError, match="valid tasks: pick_left_chip_bag"):
        get_task("pick_the_moon")


def test_tags_are_a_closed_set_named_in_errors() -> None:
    used = {tag for task in TASKS.values() for tag in task.tags}
    assert used <= set(TAGS) and "push" in used
    pushes = [t.id for t in TASKS.values() if "push" in t.tags]
    assert [t.id for t in tasks_with_tag("push")] == pushes
    with pytest.raises(KeyError, match="unknown tag 'shove'; valid tags: pick, place, push"):
        tasks_with_tag("shove")
    with pytest.raises(ValueError, match="unknown tags \\['shove'\\]; valid tags: pick"):
        replace(get_task("push_can_right"), tags=("push", "shove"))  # type: ignore[arg-type]


NESTED = {
    frozenset(pair)
    for pair in (
        ("extension_plug", "charger"),
        ("tissue_dispenser", "tissue"),
        ("lamp", "dimmer"),
        # a long thin bar: its footprint circle overstates it (the towel lies in front)
        ("towel_rack", "towel"),
    )
}


@pytest.mark.parametrize("task_id", list(TASKS))
def test_scene_reachable_non_overlapping_and_seeded(task_id: str) -> None:
    task = get_task(task_id)
    scenes = [task.build_scene(episode_rng(task_id, trial, 0)) for trial in SEEDS]
    for scene in scenes:
        names = [o.name for o in scene.objects]
        assert len(set(names)) == len(names)
        for o in scene.objects:
            assert reachable(o.x, o.y), o
            r = footprint_radius(o.kind, o.scale, lying=o.lying)
            assert TABLE.contains(o.x, o.y, margin=min(r, 0.1)), o
            assert -math.pi <= o.yaw <= math.pi
        for i, a in enumerate(scene.objects):
            for b in scene.objects[i + 1 :]:
                if {a.kind, b.kind} & CONTAINERS and (a.x, a.y) == (b.x, b.y):
                    continue  # deliberately inside a container
                if frozenset((a.kind, b.kind)) in NESTED:
                    continue  # standing in or on its fixture, or beside a long one
                gap = (
                    math.hypot(a.x - b.x, a.y - b.y)
                    - footprint_radius(a.kind, a.scale, lying=a.lying)
                    - footprint_radius(b.kind, b.scale, lying=b.lying)
                )
                assert gap > 0.03, (a, b)
    again = task.build_scene(episode_rng(task_id, 0, 0))
    assert again == scenes[0]
    assert len({s for s in scenes}) > 1, "every trial gave the same scene"


def test_episode_rng_is_stable_across_processes() -> None:
    code = (
        "from trajgen.tasks import episode_rng; "
        "print(episode_rng('pick_rightmost_can', 3, 7).random())"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert float(out.stdout) == episode_rng("pick_rightmost_can", 3, 7).random()
    assert episode_rng("a", 0, 0).random() != episode_rng("a", 1, 0).random()
    assert episode_rng("a", 0, 0).random() != episode_rng("b", 0, 0).random()


def _printout(query: str, boxes: list[tuple[str, float, float]]) -> str:
    lines = [f'detect_object("{query}"): {len(boxes)} found, left to right (m, rad)']
    for name, x, y in boxes:
        box = Box3D((x, y, 0.061), 0.066, 0.067, 0.122, 0.1, 0.1 - math.pi / 2, n_points=400)
        lines.append(format_box(name, box))
    return "\n".join(lines)


def test_reference_reads_the_printout_and_picks_the_rightmost_can() -> None:
    task = get_task("pick_rightmost_can")
    convo = [Message("system", "You control a robot."), Message("user", task.instruction)]
    first = task.reference(convo)
    assert first.startswith(REFERENCE_LABEL)
    assert 'detect_object("can")' in first and "def linear(" in first
    out = _printout("can", [("can 1", -0.2, 0.4), ("can 2", 0.05, 0.5), ("can 3", 0.21, 0.45)])
    assert [d.x for d in parse_printout(out)[0].detections] == [-0.2, 0.05, 0.21]
    second = task.reference([*convo, Message("assistant", first), Message("user", out)])
    assert "[0.210, 0.450," in second and "close_gripper()" in second
    assert "def linear(" not in second  # defined in the first reply already
    assert second.count("task_completed()") == 1
    judged = task.reference(
        [
            *convo,
            Message("assistant", first),
            Message("user", out),
            Message("assistant", second),
            Message("user", "Tracks: ... Answer with task_completed() or task_failed()."),
        ]
    )
    assert "task_completed()" in judged and REFERENCE_LABEL in judged


def test_reference_reads_the_start_pose_from_the_prompt() -> None:
    from trajgen.tasks.reference import _start_pose

    prompt = "At the start the gripper is at [0.100, 0.300, 0.450] with yaw 0.250, and it is open."
    assert _start_pose([Message("system", prompt)]) == (0.1, 0.3, 0.45, 0.25)
    assert _start_pose([Message("system", "start pose [0.1, 0.2, 0.3, -0.5]")]) == (
        0.1,
        0.2,
        0.3,
        -0.5,
    )


@pytest.mark.parametrize("yaw", [-3.0, -1.571, -0.4, 0.0, 1.2, 1.571, 3.1])
def test_easy_yaw_is_the_same_grasp(yaw: float) -> None:
    from trajgen.tasks.motions import easy_yaw

    for x, y in [(-0.3, 0.45), (0.0, 0.5), (0.3, 0.6), (-0.6, 0.2), (0.6, 0.2)]:
        e = easy_yaw(yaw, x, y)
        assert abs(math.remainder(e - yaw, math.pi)) < 1e-9  # yaw or yaw + pi
        assert -math.pi <= e <= math.pi
