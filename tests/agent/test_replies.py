import pytest

from trajgen.agent.replies import (
    ReplyLimits,
    TrajectoryParseError,
    cap_reply,
    parse_number_trajectory,
    split_reply,
)

REPLY = """Step 1: find the can.
```python
detect_object("can")
```
Then move:
```
x = 1
print(x)
```
A bare block of prose:
```
not python at all ::
```
<trajectory>[[0.1, 0.4, 0.2, 0.0]]</trajectory>
"""


def test_code_blocks_in_order_and_bare_blocks_only_when_python() -> None:
    parts = split_reply(REPLY)
    assert [p.text for p in parts] == ['detect_object("can")', "x = 1\nprint(x)"]
    assert all(p.kind == "code" for p in parts)


def test_trajectory_blocks_interleave_with_code_by_position() -> None:
    parts = split_reply(REPLY, trajectories=True)
    assert [p.kind for p in parts] == ["code", "code", "trajectory"]
    assert parse_number_trajectory(parts[2].text) == [[0.1, 0.4, 0.2, 0.0]]


def test_trajectory_tags_inside_code_are_not_trajectories() -> None:
    reply = "```python\ns = '<trajectory>[[0,0,0,0]]</trajectory>'\n```"
    assert [p.kind for p in split_reply(reply, trajectories=True)] == ["code"]


def test_unterminated_code_block_still_runs() -> None:
    parts = split_reply("```python\nprint(1)\n")
    assert [p.text for p in parts] == ["print(1)"]


def test_one_pose_per_line_is_accepted() -> None:
    text = "[0.1, 0.4, 0.2, 0.0],\n[0.1, 0.4, 0.1, 0.5]\n"
    assert parse_number_trajectory(text) == [[0.1, 0.4, 0.2, 0.0], [0.1, 0.4, 0.1, 0.5]]


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("", "empty"),
        ("[[0.1, 0.4, 0.2]]", "pose 0"),
        ("[[0.1, 0.4, 0.2, 'a']]", "not a number"),
        ("[[0.1, 0.4, 0.2, True]]", "not a number"),
        ("np.linspace(0, 1, 5)", "could not read"),
        ("[[0.1, 0.4, 0.2, 0.0], 7]", "pose 1"),
    ],
)
def test_bad_number_blocks_say_what_the_format_is(text: str, fragment: str) -> None:
    with pytest.raises(TrajectoryParseError) as err:
        parse_number_trajectory(text)
    assert fragment in str(err.value)
    assert "[x, y, z, yaw]" in str(err.value)


def test_gripper_width_five() -> None:
    assert parse_number_trajectory("[[0, 0.4, 0.2, 0, 1]]", width=5) == [[0.0, 0.4, 0.2, 0.0, 1.0]]
    with pytest.raises(TrajectoryParseError, match="gripper"):
        parse_number_trajectory("[[0, 0.4, 0.2, 0]]", width=5)


NUMBERS_REPLY = """I need the can and the bowl.
<detect>can</detect> <detect>"blue bowl"</detect>
```python
s = "<detect>inside code</detect> <task_completed/>"
```
<trajectory>
```python
[[0.1, 0.4, 0.2, 0.0, 1], [0.1, 0.4, 0.1, 0.0, 0]]
```
</trajectory>
<detect>plate
Done: <task_completed></task_completed>
"""


def test_action_tags_and_trajectories_in_reply_order() -> None:
    parts = split_reply(NUMBERS_REPLY, trajectories=True, actions=True)
    assert [(p.kind, p.text) for p in parts if p.kind != "trajectory"] == [
        ("detect", "can"),
        ("detect", "blue bowl"),
        ("code", 's = "<detect>inside code</detect> <task_completed/>"'),
        ("detect", "plate"),  # an unclosed tag ends at the line's end
        ("task_completed", ""),
    ]
    (traj,) = [p for p in parts if p.kind == "trajectory"]
    assert parse_number_trajectory(traj.text, width=5)[1] == [0.1, 0.4, 0.1, 0.0, 0.0]
    assert [p.kind for p in parts] == [
        "detect", "detect", "code", "trajectory", "detect", "task_completed",
    ]  # fmt: skip


@pytest.mark.parametrize("tag", ["<task_completed/>", "<task_completed />", "<TASK_COMPLETED>"])
def test_task_completed_tag_forms(tag: str) -> None:
    assert [p.kind for p in split_reply(f"ok {tag}", actions=True)] == ["task_completed"]


def test_tags_are_plain_text_where_the_mode_has_none() -> None:
    # in code output the tags are text and the fenced list is a code block
    assert [p.kind for p in split_reply(NUMBERS_REPLY)] == ["code", "code"]


def test_a_block_fenced_as_another_language_is_skipped_whole() -> None:
    reply = "```bash\nls\n```\nthen\n```python\nprint(2)\n```"
    assert [p.text for p in split_reply(reply)] == ["print(2)"]


def test_every_cap_names_its_limit() -> None:
    limits = ReplyLimits(poses=3, digits=5, reply_chars=10)
    pose = "[0.1, 0.4, 0.2, 0.0]"
    with pytest.raises(TrajectoryParseError, match="more than 3 poses; at most 3 are read"):
        parse_number_trajectory(f"[{', '.join([pose] * 4)}]", limits=limits)
    with pytest.raises(TrajectoryParseError, match="lists 4 poses; at most 3 are read"):
        parse_number_trajectory("\n".join([pose] * 4), limits=limits)
    with pytest.raises(TrajectoryParseError, match="has 6 digits; at most 5 are read"):
        parse_number_trajectory("[[123456, 0.4, 0.2, 0.0]]", limits=limits)
    cut = cap_reply("r" * 25, limits)
    assert cut.startswith("r" * 10) and "15 characters cut here" in cut
    assert "a reply is read up to 10 characters" in cut


def test_huge_numbers_and_deep_nesting_are_parse_errors_not_crashes() -> None:
    for text in ["[[" + "9" * 400 + ", 0.4, 0.2, 0.0]]", "[" * 100_000, "(" * 5 + ")" * 5]:
        with pytest.raises(TrajectoryParseError):
            parse_number_trajectory(text)
    assert parse_number_trajectory("[[1e999, 0.4, 0.2, 0.0]]") == [[float("inf"), 0.4, 0.2, 0.0]]
