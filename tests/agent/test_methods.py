"""Methods bring their own scripted reference; the zero-shot one is the task's."""

import pytest

from trajgen.agent import EpisodeConfig
from trajgen.tasks import get_task
from trajgen.wiring import reference_llm, run_episode
from trajgen.wiring.methods import METHODS, get_method


def test_every_registered_method_is_found_and_an_unknown_one_names_them() -> None:
    assert {"zero_shot", "cap", "cap_10", "cap_20"} <= set(METHODS)
    with pytest.raises(KeyError, match="valid methods: zero_shot"):
        get_method("voxposer")


def test_the_cap_reference_is_the_tasks_cap_example_and_solves_it() -> None:
    config = EpisodeConfig(method="cap", video=False, max_attempts=1)
    record = run_episode("place_apple_in_bowl", config=config)
    assert record.scripted_reference and record.llm == "reference:place_apple_in_bowl/cap"
    first = record.attempts[0].turns[0].blocks[0]
    assert [c.name for c in first.calls][:2] == ["pick", "place"]
    assert record.success_ground_truth is True


def test_a_held_out_task_has_no_cap_reference() -> None:
    with pytest.raises(ValueError, match="no scripted reference for task 'pick_up_bowl'"):
        reference_llm(get_task("pick_up_bowl"), get_method("cap"))
