"""The assembly of an episode above the loop, the tasks and the baselines: robots built
from the catalogue, the environment, the sandbox, the backend (model or stand-in) and
the method; one episode, a session of commands, the first messages, provenance; a real
robot's camera by its --camera text. The CLI, the Python API, bench and chat each build
an EpisodeSpec and resolve it here, once (assemble), into the parts an episode runs
with (run_parts, Session.from_parts)."""

from trajgen.wiring.assemble import EpisodeParts, assemble, goal_task, real_task
from trajgen.wiring.backends import (
    FRAMES_JUDGE_REPLY,
    REFERENCE_JUDGE_REPLY,
    TABLE_JUDGE_LABEL,
    backend_line,
    control_llm,
    reference_llm,
    show_retries,
    spec_kind,
    table_judge_llm,
)
from trajgen.wiring.cameras import CAMERA_FORMS, CameraSetupError, open_camera, parse_camera
from trajgen.wiring.episode import (
    RunOptions,
    episode_id,
    episode_record,
    new_run_id,
    record_name,
    run_episode,
    run_parts,
    save_images,
    sim_environment,
    verdict_lines,
)
from trajgen.wiring.methods import METHODS, Method, ZeroShot, get_method
from trajgen.wiring.preview import PLACEHOLDER_INSTRUCTION, FirstMessages, first_messages
from trajgen.wiring.provenance import Provenance, provenance
from trajgen.wiring.robots import (
    RobotSetupError,
    build_real_robot,
    build_sim_robot,
    check_robot,
    robot_facts,
)
from trajgen.wiring.session import SessionRecord, SessionRunner, load_session

__all__ = [
    "CAMERA_FORMS",
    "FRAMES_JUDGE_REPLY",
    "METHODS",
    "PLACEHOLDER_INSTRUCTION",
    "REFERENCE_JUDGE_REPLY",
    "TABLE_JUDGE_LABEL",
    "CameraSetupError",
    "EpisodeParts",
    "FirstMessages",
    "Method",
    "Provenance",
    "RobotSetupError",
    "RunOptions",
    "SessionRecord",
    "SessionRunner",
    "ZeroShot",
    "assemble",
    "backend_line",
    "build_real_robot",
    "build_sim_robot",
    "check_robot",
    "control_llm",
    "episode_id",
    "episode_record",
    "first_messages",
    "get_method",
    "goal_task",
    "load_session",
    "new_run_id",
    "open_camera",
    "parse_camera",
    "provenance",
    "real_task",
    "record_name",
    "reference_llm",
    "robot_facts",
    "run_episode",
    "run_parts",
    "save_images",
    "show_retries",
    "sim_environment",
    "spec_kind",
    "table_judge_llm",
    "verdict_lines",
]
