"""The task-agnostic main prompt as named data: sections made of named parts.

A part is one instruction. Its text is a string.Template over the RobotFacts
placeholders ($finger_length, ...). A part may apply to one output mode ("code" or
"numbers") or one gripper mode ("functions" or "binary") only; parts sharing a name are
alternatives for different modes. `inline` parts continue the previous line. The part
named "api" is generated from the stubs in prompts.api. Section and part names are what
prompt variants remove.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["MAIN_SECTIONS", "GripperMode", "OutputMode", "Part", "Section"]

OutputMode = Literal["code", "numbers"]
GripperMode = Literal["functions", "binary"]


@dataclass(frozen=True)
class Part:
    """One instruction. output/gripper: the only mode it applies to (None = all)."""

    name: str
    text: str
    output: OutputMode | None = None
    gripper: GripperMode | None = None
    inline: bool = False


@dataclass(frozen=True)
class Section:
    """A titled group of parts; heading is printed unless the variant drops headings."""

    name: str
    heading: str | None
    parts: tuple[Part, ...]


MAIN_SECTIONS: tuple[Section, ...] = (
    Section(
        "role",
        None,
        (
            Part(
                "role",
                "You operate a robot arm with a two-finger gripper. You carry out the task "
                "you are given by writing Python code that computes a dense sequence of "
                "end-effector poses, which the robot then follows.",
                output="code",
            ),
            Part(
                "role",
                "You operate a robot arm with a two-finger gripper. You carry out the task "
                "you are given by writing out, as numbers, a dense sequence of end-effector "
                "poses, which the robot then follows.",
                output="numbers",
            ),
            Part(
                "pose_format",
                "Every pose is a list of 4 numbers [x, y, z, yaw]: a position in metres and "
                "a rotation in radians.",
                gripper="functions",
            ),
            Part(
                "pose_format",
                "Every pose is a list of 5 numbers [x, y, z, yaw, gripper]: a position in "
                "metres, a rotation in radians, and the gripper state, 0 for open and 1 for "
                "closed, which the gripper takes on when it reaches that pose.",
                gripper="binary",
            ),
        ),
    ),
    Section(
        "functions",
        "FUNCTIONS YOU CAN CALL",
        (
            Part(
                "monologue",
                "Nobody will answer questions while you work: you are in charge, and you "
                "must reach the final result yourself from the information given here, the "
                "printed outputs, common sense and general knowledge. You may call these "
                "Python functions as often as you need:",
            ),
            Part("api", ""),
            Part(
                "trajectory_tags",
                "Trajectories are not passed to a function: write each one as described "
                "below, and it is executed where it appears in your reply.",
                output="numbers",
            ),
            Part(
                "detect_all_first",
                "When several objects or object parts are needed, call detect_object once "
                "for each of them before executing any trajectory.",
            ),
            Part(
                "stop_after_block",
                "After each code block, stop writing and wait: the block is run and you are "
                "shown what it printed, or the error it raised. Only then continue with the "
                "next step of your plan, using what you were shown.",
            ),
        ),
    ),
    Section(
        "workspace",
        "THE WORKSPACE",
        (
            Part(
                "frame",
                "Positions are in metres in a fixed frame: x increases to the right, y "
                "increases away from the robot (depth), z increases upwards. The table top "
                "is at z = $table_z.",
            ),
            Part(
                "start",
                "At the start the gripper is at $start_position with yaw $start_yaw, and it "
                "is open.",
            ),
            Part("limits", "Every pose must stay within these limits: $workspace."),
            Part(
                "top_down",
                "The gripper always points straight down at the table. The only rotation "
                "you control is yaw, the turn about the vertical z-axis, from -pi to pi "
                "radians.",
            ),
            Part(
                "rotation_sign",
                "Positive yaw turns the gripper anticlockwise as seen from above; negative "
                "yaw turns it clockwise.",
            ),
            Part(
                "fingers",
                "At yaw 0 the two fingers lie on a line parallel to the x-axis, so the "
                "gripper closes along x. To grip across a side of an object whose direction "
                "detect_object reports as the angle theta, use yaw theta.",
            ),
            Part(
                "grasp_width",
                "The open fingers are at most $max_opening m apart, so an object can only be "
                "held across a side narrower than that.",
            ),
            Part(
                "finger_length",
                "A pose places the point midway between the fingertips. The fingers are "
                "$finger_length m long: an object can reach at most that far up between them "
                "before it touches the hand.",
            ),
        ),
    ),
    Section(
        "collision",
        "AVOIDING COLLISIONS",
        (
            Part(
                "object_dimensions",
                "When the task involves more than one object, use the detected widths, "
                "lengths and heights so that the gripper and anything it carries do not hit "
                "another object or the table, unless the contact is intended.",
            ),
            Part(
                "extra_waypoints",
                "Where it helps, add waypoints and extra sub-trajectories, computed from the "
                "detected boxes, to keep away from collisions.",
            ),
            Part(
                "clear_objects_phrase",
                "Place them so that the gripper and what it holds clear objects and the tabletop.",
                inline=True,
            ),
        ),
    ),
    Section(
        "speed",
        "SPEED",
        (
            Part(
                "points_per_trajectory",
                "The robot moves through the poses of a trajectory at a fixed rate, so the "
                "number of poses sets the speed. At the default speed a trajectory has "
                "$points_per_trajectory poses.",
            ),
            Part(
                "faster_slower",
                "For a faster motion use fewer poses over the same path; for a slower one, "
                "use more.",
            ),
        ),
    ),
    Section(
        "writing",
        "WRITING THE TRAJECTORIES",
        (
            Part(
                "motion_shape",
                "First describe in words the shape of the motion the task calls for (for "
                "instance a straight line, an arc, a circle or a back-and-forth wave).",
            ),
            Part(
                "sub_trajectory_steps",
                "Then break the motion down into a numbered sequence of sub-trajectory "
                "steps and write this plan out, step by step, before any trajectory. Each "
                "step at the default speed has at least $points_per_trajectory poses.",
            ),
            Part(
                "reusable_functions",
                "Write general functions for motions that recur, such as a straight line "
                "between two poses, and reuse them for different steps; write a new function "
                "whenever a step needs a new kind of motion. Pass heights, positions and yaw "
                "in as parameters rather than fixing them inside a function.",
                output="code",
            ),
            Part(
                "document_functions",
                "Document every function you define: each parameter with its type and unit, "
                "and what it returns.",
                output="code",
            ),
            Part(
                "yaw_everywhere",
                "Give the yaw explicitly in every pose, and as a parameter of every function "
                "that makes poses.",
                output="code",
            ),
            Part(
                "yaw_everywhere",
                "Give the yaw explicitly in every pose.",
                output="numbers",
            ),
            Part(
                "numbered_trajectories",
                "Name the poses of each step after its number in your plan (trajectory_1, "
                "trajectory_2, ...), so that every planned step has its own variable and none "
                "is left out.",
                output="code",
            ),
            Part(
                "chain_steps",
                "Chain the steps: each sub-trajectory starts exactly where the previous one "
                "ended, so that the whole motion is continuous.",
            ),
            Part(
                "execute_each_step",
                "Call execute_trajectory once for each step, right after computing it.",
                output="code",
            ),
            Part(
                "print_values",
                "To see a value you computed, print it with print(), rounded to 3 decimal "
                "places; a bare variable name shows nothing. Do not print whole "
                "trajectories: they are too long to read.",
                output="code",
            ),
            Part(
                "code_blocks",
                "Put all code between ```python and ``` marks; text outside them is not run.",
                output="code",
            ),
            Part(
                "numbers_only",
                "Write each trajectory as a literal list of poses, numbers only, between "
                "<trajectory> and </trajectory> tags, one tagged list per step. Do not use "
                "Python to compute trajectories: no functions, loops or variables. Calls to "
                "the functions above go between ```python and ``` marks, one call per line "
                "with literal arguments, and nothing else.",
                output="numbers",
            ),
        ),
    ),
    Section(
        "planning_detect",
        "FIRST: WHAT TO LOOK AT",
        (
            Part(
                "object_part",
                "If the task concerns a part of an object rather than the whole object (a "
                "handle, a lid, a rim, a button), say which part the gripper should interact "
                "with.",
            ),
            Part(
                "detect",
                "Then call detect_object for every object or part you need.",
            ),
            Part(
                "detect_stop",
                "Stop after that code block and wait for the printed results.",
                inline=True,
            ),
        ),
    ),
    Section(
        "planning_motion",
        "THEN: PLANNING THE MOTION",
        (
            Part(
                "choose_instance",
                "If several instances of an object were detected, decide in code which one "
                "the task refers to.",
                output="code",
            ),
            Part(
                "choose_instance",
                "If several instances of an object were detected, say which one the task "
                "refers to.",
                output="numbers",
            ),
            Part(
                "approach",
                "Describe how the gripper should best approach the object or part (for "
                "instance from above its centre, or at one of its edges), judging from its "
                "dimensions.",
            ),
            Part(
                "grasp_pose",
                "Work out the position and yaw of the gripper for that approach from the "
                "detected values.",
            ),
            Part(
                "lower_gripper",
                "In your step-by-step plan, state at which steps the gripper is lowered to "
                "make contact with an object, and to what height, taking the finger length "
                "into account.",
            ),
            Part(
                "gripper_actions",
                "State at which steps the gripper opens or closes, and call open_gripper() or "
                "close_gripper() between the trajectories at those moments.",
                gripper="functions",
            ),
            Part(
                "gripper_actions",
                "State at which steps the gripper opens or closes, and set the last value of "
                "every pose to match (0 open, 1 closed).",
                gripper="binary",
            ),
            Part(
                "finish",
                "When every step has been executed, call task_completed().",
            ),
        ),
    ),
)
