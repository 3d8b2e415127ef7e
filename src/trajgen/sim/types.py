"""Values the simulator hands to the other packages: cameras, frames, labels.

Conventions (held everywhere): world frame x right, y away from the robot, z up,
metres and radians, table top at z = 0. Camera frames follow OpenCV (x right,
y down, z forward); pixel (0, 0) is centred at (0, 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class CameraInfo:
    """A pinhole camera as rendered.

    width, height: px. fx, fy, cx, cy: px (OpenCV convention, pixel centres at
    integer coordinates). world_from_camera: (4, 4) float64 homogeneous
    transform taking points in the OpenCV camera frame to world metres.
    """

    name: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    world_from_camera: NDArray[np.float64]


@dataclass(frozen=True)
class SegmentLabel:
    """What one segmentation id stands for.

    seg_id: the value in Frame.segmentation (0 = background/robot/table).
    object_name: the scene's unique object name, e.g. "can_1".
    category: what it is, e.g. "can", "bowl", "chip bag".
    part: None for the object itself, or a part name, e.g. "rim", "handle".
    synonyms: other words a person might use for it ("soda can", "tin").
    colour: a colour word ("red"), or "" when none is meaningful.
    """

    seg_id: int
    object_name: str
    category: str
    part: str | None = None
    synonyms: tuple[str, ...] = ()
    colour: str = ""


@dataclass(frozen=True)
class Frame:
    """One rendered view.

    rgb: (H, W, 3) uint8. depth: (H, W) float32 metres along the optical axis,
    NaN = invalid (no surface). segmentation: (H, W) int32 seg ids, 0 = none;
    labels maps each id present in the scene to its SegmentLabel.
    time: s of simulated time at which it was rendered.
    """

    camera: CameraInfo
    rgb: NDArray[np.uint8] | None
    depth: NDArray[np.float32] | None
    segmentation: NDArray[np.int32] | None
    labels: dict[int, SegmentLabel] = field(default_factory=dict)
    time: float = 0.0


@dataclass(frozen=True)
class ObjectSpec:
    """One object of a scene description.

    name: unique in the scene ("can_1"). kind: a key of the object library
    (trajgen.sim.objects), e.g. "can", "bowl", "chip_bag", "apple".
    x, y: m, where the object's footprint centre stands on the table (z = 0).
    yaw: rad, anticlockwise about +z. colour: a colour word from the library's
    palette, or "" for the kind's default. scale: uniform size factor (1 = the
    kind's default size). fixed: welded to the table (fixtures) instead of free.
    lying: laid on its side instead of standing: the kind's upright (body z)
    axis horizontal, pointing along yaw, the object resting on the table
    (e.g. a bottle for "align the bottle vertically").
    """

    name: str
    kind: str
    x: float
    y: float
    yaw: float = 0.0
    colour: str = ""
    scale: float = 1.0
    fixed: bool = False
    lying: bool = False


@dataclass(frozen=True)
class SceneSpec:
    """A whole scene: the objects on the table (the robot and table are implied)."""

    objects: tuple[ObjectSpec, ...]


@dataclass(frozen=True)
class Trace:
    """Ground truth recorded at every control step of an episode.

    T samples, N objects (in object_names order).
    time: (T,) s. pos: (T, N, 3) m, object body origin (for free objects the
    centre of mass frame). quat: (T, N, 4) w-x-y-z. tcp: (T, 4) the controlled
    point [x, y, z, yaw] (m, rad). gripper_width: (T,) m between the fingertips.
    gripper_closed: (T,) bool, the commanded state. touching_table: (T, N) bool,
    object within 1 mm of the table top. touching_robot: (T, N) bool, object
    within 1 mm of any robot geom. touching: (T, N, N) bool, symmetric, objects
    within 1 mm of each other. lowest_z: (T, N) m, the lowest point of each
    object's geometry. signals: what the scene's moving parts and mechanisms
    report, each (T, ...) float64 by name: "<object>/<link>" the position of a
    link's joint (rad or m), "<object>/<link>/pos" (T, 3) m the link body's
    origin, and the mechanisms' own ("bottle/locked" 1 or 0, "towel/vertices"
    (T, V, 3) m); empty for scenes without any.
    """

    object_names: tuple[str, ...]
    time: NDArray[np.float64]
    pos: NDArray[np.float64]
    quat: NDArray[np.float64]
    tcp: NDArray[np.float64]
    gripper_width: NDArray[np.float64]
    gripper_closed: NDArray[np.bool_]
    touching_table: NDArray[np.bool_]
    touching_robot: NDArray[np.bool_]
    touching: NDArray[np.bool_]
    lowest_z: NDArray[np.float64]
    signals: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    def signal(self, name: str) -> NDArray[np.float64]:
        """A recorded signal; raises KeyError naming the recorded ones."""
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(
                f"no signal {name!r} in the trace; signals: {sorted(self.signals)}"
            ) from None

    def index(self, name: str) -> int:
        """Column of an object; raises KeyError naming the valid names."""
        try:
            return self.object_names.index(name)
        except ValueError:
            raise KeyError(
                f"no object {name!r} in the trace; objects: {self.object_names}"
            ) from None
