"""The task-agnostic main prompt as named data: sections made of ID-tagged parts.

Every part of MAIN_SECTIONS carries the IDs of the paper's instructions it states
(SPEC_IDS: R1..P7 with the sub-IDs ablations remove on their own, e.g. G2f, P5g); the
prompt for the paper's set-up holds each ID exactly once. A part's text is a
string.Template over the RobotFacts placeholders ($start_position, ...) and $api. A part
may apply to one output mode ("code" or "numbers") or one gripper mode ("functions" or
"binary") only; parts carrying the same ID are that instruction's wording for different
modes. `only_with` / `only_without` make a part depend on another ID being kept or
removed (how an ablation rewords what remains). `inline` parts continue the previous
line.

ADDITIONS are trajgen's own instructions, which the paper's prompt does not contain:
named sections outside the main prompt, each rendered after its `after` section when a
variant switches it on, so its effect can be measured.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = [
    "ADDITIONS",
    "MAIN_SECTIONS",
    "SPEC_IDS",
    "TASK_SECTION",
    "Addition",
    "GripperMode",
    "OutputMode",
    "Part",
    "Section",
]

OutputMode = Literal["code", "numbers"]
GripperMode = Literal["functions", "binary"]

SPEC_IDS: tuple[str, ...] = (
    "R1", "R2",
    "F1", "F2", "F3",
    "E1", "E2", "E3", "E4", "E5", "E6",
    "C1", "C2", "C2p",
    "V1", "V2",
    "G1", "G2", "G2f", "G2r", "G3", "G3x", "G4", "G5", "G6",
    "P1", "P2", "P2s", "P3", "P4", "P5", "P5g", "P6", "P6n", "P7",
)  # fmt: skip
"""Every instruction ID of the paper's main prompt (PROMPT-SPEC), in prompt order."""


@dataclass(frozen=True)
class Part:
    """One instruction.

    ids: the spec IDs it carries (empty only in an addition). output / gripper: the only
    mode it applies to (None = all). only_with / only_without: an ID that must be kept /
    removed for this wording to apply.
    """

    ids: tuple[str, ...]
    text: str
    output: OutputMode | None = None
    gripper: GripperMode | None = None
    inline: bool = False
    only_with: str | None = None
    only_without: str | None = None


@dataclass(frozen=True)
class Section:
    """A titled group of parts; heading is printed unless the variant drops headings
    (and not at all when none of its parts applies). numbers_heading: the heading in
    numbers output, when it differs."""

    name: str
    heading: str | None
    parts: tuple[Part, ...]
    numbers_heading: str | None = None

    def title(self, output: OutputMode) -> str | None:
        return (
            self.numbers_heading if output == "numbers" and self.numbers_heading else self.heading
        )


@dataclass(frozen=True)
class Addition:
    """One of trajgen's additions: a section outside the paper's prompt, placed right
    after the main section named `after` when a variant switches it on."""

    section: Section
    after: str
    description: str

    @property
    def name(self) -> str:
        return self.section.name


MAIN_SECTIONS: tuple[Section, ...] = (
    Section(
        "role",
        None,
        (
            Part(
                ("R1",),
                "You control a robot arm by writing Python code. What the code produces is "
                "the list of end-effector poses the arm then follows, so as to carry out "
                "the command the user gives you.",
                output="code",
            ),
            Part(
                ("R1",),
                "You control a robot arm by writing out, as numbers, the list of "
                "end-effector poses the arm then follows, so as to carry out the command "
                "the user gives you.",
                output="numbers",
            ),
            Part(
                ("R2",),
                "A pose is four numbers [x, y, z, yaw]: a position in three dimensions and "
                "one rotation.",
                gripper="functions",
            ),
            Part(
                ("R2",),
                "A pose is five numbers [x, y, z, yaw, gripper]: a position in three "
                "dimensions, one rotation, and the state of the gripper at that pose.",
                gripper="binary",
            ),
        ),
    ),
    Section(
        "functions",
        "FUNCTIONS",
        (
            Part(
                ("F1",),
                "You are talking to yourself: nobody will answer any question you ask. "
                "Reach the final result on your own, from the information given here, "
                "common sense and general knowledge.",
            ),
            Part(
                ("F2",),
                "You may call these Python functions, as many times as you need:\n$api",
                output="code",
            ),
            Part(
                ("F2",),
                "You do not call functions. You act by writing one of these tags in your "
                "reply:\n"
                "<detect>name</detect> prints the position, orientation and dimensions of "
                "every instance of the object or object part called name found in the "
                "scene, in metres and radians. When several objects or parts are needed, "
                "write one detect tag for each of them, all before any trajectory.\n"
                "<task_completed/> says that the task is done; write it only once the task "
                "has been carried out.",
                output="numbers",
                only_with="P1",
            ),
            Part(
                ("F2",),
                "You do not call functions. You act by writing one of these tags in your "
                "reply:\n"
                "<detect>name</detect> prints the position, orientation and dimensions of "
                "every instance of the object called name found in the scene, in metres and "
                "radians. When several objects are needed, write one detect tag for each of "
                "them, all before any trajectory.\n"
                "<task_completed/> says that the task is done; write it only once the task "
                "has been carried out.",
                output="numbers",
                only_without="P1",
            ),
            Part(
                ("F3",),
                "Each time you call a function, end your reply there and wait until it has "
                "run before going on.",
                output="code",
            ),
            Part(
                ("F3",),
                "Each time you write an action tag, end your reply there and wait until it "
                "has been carried out before going on.",
                output="numbers",
            ),
        ),
        numbers_heading="ACTIONS",
    ),
    Section(
        "environment",
        "ENVIRONMENT",
        (
            Part(
                ("E1",),
                "Axes: x is horizontal and grows to the right; y is depth and grows away "
                "from the robot; z is vertical and grows upwards.",
            ),
            Part(
                ("E2",),
                "At the start the end effector is at $start_position with yaw $start_yaw "
                "(its rotation), and the gripper is open.",
                gripper="functions",
            ),
            Part(
                ("E2",),
                "At the start the end effector is at $start_position with yaw $start_yaw "
                "(its rotation), and the gripper is open: gripper value 1 (0 is closed).",
                gripper="binary",
            ),
            Part(
                ("E3",),
                "The set-up is top-down: the end effector faces down onto a tabletop and "
                "turns about the z-axis only, from $yaw_min to $yaw_max.",
            ),
            Part(
                ("E4",),
                "The gripper has two fingers, which are now parallel to the $finger_axis.",
            ),
            Part(
                ("E5",),
                "An object can only be grasped across a side shorter than $max_opening m, "
                "the widest the fingers open.",
            ),
            Part(
                ("E6",),
                "Rotations are in radians: negative turns clockwise, positive anticlockwise.",
            ),
        ),
    ),
    Section(
        "collision",
        "COLLISION AVOIDANCE",
        (
            Part(
                ("C1",),
                "When there are several objects, use their widths, lengths and heights so "
                "that no object hits another or the tabletop, unless the task needs that "
                "contact.",
            ),
            Part(
                ("C2",),
                "Extra trajectories and waypoints worked out from the detected objects' "
                "values can help you avoid collisions.",
            ),
            Part(
                ("C2p",),
                "They can also help you clear objects and the tabletop.",
                inline=True,
            ),
        ),
    ),
    Section(
        "velocity",
        "VELOCITY",
        (
            Part(
                ("V1",),
                "At the default speed a trajectory has $points_per_trajectory points.",
                output="code",
            ),
            Part(
                ("V1",),
                "At the default speed consecutive points of a trajectory are "
                "$point_spacing m apart.",
                output="numbers",
            ),
            Part(
                ("V2",),
                "To move faster use fewer points; to move slower, use more.",
                output="code",
            ),
            Part(
                ("V2",),
                "To move faster space the points further apart; to move slower, closer together.",
                output="numbers",
            ),
        ),
    ),
    Section(
        "code_generation",
        "WHEN WRITING THE CODE",
        (
            Part(
                ("G1",),
                "Describe briefly the shape of the motion the task needs.",
            ),
            Part(
                ("G2",),
                "You may split the trajectory into steps; at the default speed each step "
                "has at least $points_per_trajectory points.",
                output="code",
            ),
            Part(
                ("G2",),
                "You may split the trajectory into steps.",
                output="numbers",
            ),
            Part(
                ("G2f",),
                "Define general functions and reuse them for several steps, and define a "
                "new one whenever a step needs a new kind of motion.",
                output="code",
                inline=True,
            ),
            Part(
                ("G2r",),
                "Reason step by step before you write any code.",
                output="code",
                inline=True,
            ),
            Part(
                ("G2r",),
                "Reason step by step before you write any trajectory.",
                output="numbers",
                inline=True,
            ),
            Part(
                ("G3",),
                "Chain the steps: each one starts where the one before it ended "
                "(trajectory_2 starts at the end of trajectory_1, and so on).",
                output="code",
                only_with="P6n",
            ),
            Part(
                ("G3",),
                "Chain the steps: each one starts where the one before it ended "
                "(trajectory 2 starts at the end of trajectory 1, and so on).",
                output="code",
                only_without="P6n",
            ),
            Part(
                ("G3",),
                "Chain the steps: each one starts where the one before it ended (step 2 "
                "starts at the end of step 1, and so on).",
                output="numbers",
            ),
            Part(
                ("G3x",),
                "Call execute_trajectory after each step.",
                output="code",
                inline=True,
            ),
            Part(
                ("G4",),
                "For every function you define, give its parameters, including the "
                "orientation, and document them.",
                output="code",
                gripper="functions",
            ),
            Part(
                ("G4",),
                "For every function you define, give its parameters, including the "
                "orientation and the gripper state, and document them.",
                output="code",
                gripper="binary",
            ),
            Part(
                ("G5",),
                "To see a value you computed, print it rounded to 3 decimal places; a bare "
                "variable name shows nothing. Never print a trajectory: it is too long.",
                output="code",
            ),
            Part(
                ("G6",),
                "Put code between ```python and ``` marks.",
                output="code",
            ),
            Part(
                ("G6",),
                "Write the final trajectory in full, as a Python list of poses between "
                "<trajectory> and </trajectory> tags: numbers only, no functions, and "
                "nothing commented out.",
                output="numbers",
            ),
        ),
        numbers_heading="WHEN WRITING THE TRAJECTORY",
    ),
    Section(
        "planning_1",
        "INITIAL PLANNING 1",
        (
            Part(
                ("P1",),
                "If the task concerns a part of an object, say which part the gripper "
                "would best interact with.",
            ),
            Part(
                ("P2",),
                "Then detect the objects you need.",
                only_with="P1",
            ),
            Part(
                ("P2",),
                "Detect the objects you need.",
                only_without="P1",
            ),
            Part(
                ("P2s",),
                "Stop there and wait for the printed detections.",
                inline=True,
            ),
        ),
    ),
    Section(
        "planning_2",
        "INITIAL PLANNING 2",
        (
            Part(
                ("P3",),
                "Then, if several instances of an object were found, write code that "
                "decides which one to use.",
                output="code",
            ),
            Part(
                ("P3",),
                "Then, if several instances of an object were found, decide in words which "
                "one to use.",
                output="numbers",
            ),
            Part(
                ("P4",),
                "Then, from the task and the object's dimensions, describe how best to "
                "approach the object (for example at its midpoint or at one of its edges).",
            ),
            Part(
                ("P5",),
                "Then write a detailed step-by-step plan of the trajectory.",
            ),
            Part(
                ("P5g",),
                "Include when to lower the gripper to make contact with the object, where "
                "the task needs it.",
                inline=True,
            ),
            Part(
                ("P6",),
                "Finally carry out the steps one at a time.",
                output="code",
            ),
            Part(
                ("P6",),
                "Finally write out the poses of all the steps, one step after the other.",
                output="numbers",
            ),
            Part(
                ("P6n",),
                "Name each step's trajectory variable with its number (trajectory_1, "
                "trajectory_2, ...).",
                output="code",
                inline=True,
            ),
            Part(
                ("P7",),
                "Stop after each code block and wait for it to run before going on.",
                output="code",
            ),
        ),
    ),
)


TASK_SECTION = Section("task", None, (Part((), 'The task: "$instruction"'),))
"""The user's command, quoted, where the authors' prompt has it: the last line of the
main prompt, in the same first message (rendered when an instruction is given)."""


ADDITIONS: tuple[Addition, ...] = (
    Addition(
        Section(
            "workspace",
            "WORKSPACE",
            (
                Part(
                    (),
                    "The table top is at z = $table_z. Every pose must stay within these "
                    "limits: $workspace. A trajectory that breaks one of them is refused "
                    "with an error naming the pose, and the robot stays still.",
                ),
            ),
        ),
        after="environment",
        description="the table height, the workspace limits and the safety layer's rules",
    ),
    Addition(
        Section(
            "fingers",
            "FINGERS",
            (
                Part(
                    (),
                    "A pose places the point midway between the fingertips. The fingers "
                    "are $finger_length m long: an object can reach at most that far up "
                    "between them before it touches the hand, so choose the height at which "
                    "the gripper is lowered onto an object with the finger length in mind.",
                ),
            ),
        ),
        after="environment",
        description="the finger length and how it bounds the grasp height",
    ),
    Addition(
        Section(
            "grasp_yaw",
            "GRASP ORIENTATION",
            (
                Part(
                    (),
                    "At yaw 0 the gripper closes along x. To grip across a side of an "
                    "object whose direction the detection prints as the angle theta, use "
                    "yaw theta.",
                ),
            ),
        ),
        after="environment",
        description="how to align the gripper's yaw with an object's side",
    ),
    Addition(
        Section(
            "gripper_plan",
            "GRIPPER ACTIONS",
            (
                Part(
                    (),
                    "In your plan, state at which steps the gripper opens or closes, and "
                    "call open_gripper() or close_gripper() between the trajectories at "
                    "those moments.",
                    gripper="functions",
                ),
                Part(
                    (),
                    "In your plan, state at which steps the gripper opens or closes, and "
                    "set the last value of every pose to match (1 open, 0 closed).",
                    gripper="binary",
                ),
            ),
        ),
        after="planning_2",
        description="when to state and command the gripper's opening and closing",
    ),
    Addition(
        Section(
            "vision",
            "IMAGES",
            (
                Part(
                    (),
                    "Some messages carry camera images beside their text. The top-down image "
                    "comes from a camera looking straight down at the table: the image's right "
                    "is +x and its top is +y, away from the robot; the arm is not drawn in it. "
                    "The front image looks at the table from beyond its far edge, back "
                    "towards the robot: there +x runs to the image's left and +z up. An image "
                    "that comes with a detection result is the frame the detection was "
                    "measured in, each detected box drawn on it with its printed name. The "
                    "printed numbers stay the measurements to plan poses with; the images "
                    "show the scene around them.",
                ),
            ),
        ),
        after="environment",
        description="what the attached camera images show and how they relate to the frame "
        "(switched on by any --vision other than none)",
    ),
)


def _check() -> None:
    """Fail at import if a part is tagged with an unknown ID, a main part is untagged or
    an addition part is tagged."""
    known = set(SPEC_IDS)
    for section in MAIN_SECTIONS:
        for part in section.parts:
            where = f"main prompt section {section.name!r}"
            if not part.ids:
                raise ValueError(f"{where}: a part carries no spec ID: {part.text[:40]!r}")
            for ref in (*part.ids, part.only_with, part.only_without):
                if ref is not None and ref not in known:
                    raise ValueError(f"{where}: unknown spec ID {ref!r}; valid: {SPEC_IDS}")
    names = {s.name for s in MAIN_SECTIONS}
    for addition in ADDITIONS:
        if addition.name in names:
            raise ValueError(f"addition {addition.name!r} has a main section's name")
        if addition.after not in names:
            raise ValueError(f"addition {addition.name!r} follows no section {addition.after!r}")
        if any(p.ids for p in addition.section.parts):
            raise ValueError(f"addition {addition.name!r} must not carry spec IDs")


_check()
