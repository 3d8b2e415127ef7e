"""The pinhole camera model: intrinsics, extrinsics, deprojection and projection.

OpenCV convention throughout: camera x right, y down, z forward (the optical
axis); pixel (u, v) = (column, row) with pixel centres at integer coordinates,
so pixel (0, 0) is centred at (0, 0). Depth is metres along the optical axis
(not along the ray), float, NaN or <= 0 meaning invalid.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from trajgen.sim.types import CameraInfo

__all__ = ["Camera", "look_at"]


def _as_transform(matrix: ArrayLike, what: str) -> NDArray[np.float64]:
    arr = np.asarray(matrix, dtype=np.float64)
    if arr.shape != (4, 4):
        raise ValueError(f"{what} must be a (4, 4) homogeneous transform; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite; got {arr.tolist()}")
    if not np.allclose(arr[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"{what} must have last row [0, 0, 0, 1]; got {arr[3].tolist()}")
    rot = arr[:3, :3]
    if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
        raise ValueError(f"{what} must have a proper rotation (orthonormal, det +1) in [:3, :3]")
    out = arr.copy()
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Camera:
    """A calibrated pinhole camera.

    width, height: px. fx, fy: focal lengths in px. cx, cy: principal point in
    px (pixel centres at integer coordinates). world_from_camera: (4, 4)
    float64 transform taking OpenCV camera-frame points (m) to world points (m).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    world_from_camera: NDArray[np.float64]

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"image size must be positive; got {self.width}x{self.height}")
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths must be positive px; got fx={self.fx}, fy={self.fy}")
        object.__setattr__(
            self, "world_from_camera", _as_transform(self.world_from_camera, "world_from_camera")
        )

    @classmethod
    def from_info(cls, info: CameraInfo) -> Camera:
        """The camera the simulator rendered a Frame with. Every frame carries its own
        CameraInfo; frames of one calibration (a fixed camera, at one image size) get one
        Camera, validated once (the last _KEPT_CALIBRATIONS calibrations are kept)."""
        transform = np.asarray(info.world_from_camera, dtype=np.float64)
        args = (int(info.width), int(info.height), float(info.fx), float(info.fy))
        principal = (float(info.cx), float(info.cy))
        if cls is not Camera:
            return cls(*args, *principal, world_from_camera=transform)
        return _calibrated(*args, *principal, transform.shape, transform.tobytes())

    @classmethod
    def from_intrinsics(
        cls,
        K: ArrayLike,
        width: int,
        height: int,
        world_from_camera: ArrayLike,
    ) -> Camera:
        """A real camera: K is the (3, 3) OpenCV intrinsic matrix (px), e.g. from
        a RealSense's factory calibration or cv2.calibrateCamera, and
        world_from_camera its (4, 4) extrinsic pose (m). Lens distortion must
        already be removed (rectified images)."""
        k = np.asarray(K, dtype=np.float64)
        if k.shape != (3, 3):
            raise ValueError(f"K must be a (3, 3) intrinsic matrix; got shape {k.shape}")
        if abs(k[0, 1]) > 1e-9:
            raise ValueError(f"skewed intrinsics (K[0, 1] = {k[0, 1]}) are not supported")
        return cls(
            width=int(width),
            height=int(height),
            fx=float(k[0, 0]),
            fy=float(k[1, 1]),
            cx=float(k[0, 2]),
            cy=float(k[1, 2]),
            world_from_camera=np.asarray(world_from_camera, dtype=np.float64),
        )

    @classmethod
    def from_hand_eye(
        cls,
        K: ArrayLike,
        width: int,
        height: int,
        *,
        base_from_gripper: ArrayLike,
        gripper_from_camera: ArrayLike,
        world_from_base: ArrayLike | None = None,
    ) -> Camera:
        """A wrist-mounted (eye-in-hand) camera.

        gripper_from_camera: the hand-eye calibration result, e.g. the (R, t) of
        cv2.calibrateHandEye assembled into a (4, 4) transform (m).
        base_from_gripper: the robot's forward kinematics at the moment the image
        was taken. world_from_base: where the robot base stands in the world
        (identity when the world frame is the base frame). For a fixed
        (eye-to-hand) camera use from_intrinsics with the calibrated
        world_from_camera instead.
        """
        b_g = _as_transform(base_from_gripper, "base_from_gripper")
        g_c = _as_transform(gripper_from_camera, "gripper_from_camera")
        w_b = np.eye(4) if world_from_base is None else _as_transform(world_from_base, "base")
        return cls.from_intrinsics(K, width, height, w_b @ b_g @ g_c)

    @property
    def K(self) -> NDArray[np.float64]:  # noqa: N802 (the standard name of the matrix)
        """(3, 3) OpenCV intrinsic matrix, px."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def camera_from_world(self) -> NDArray[np.float64]:
        """(4, 4) inverse of world_from_camera."""
        rot = self.world_from_camera[:3, :3]
        t = self.world_from_camera[:3, 3]
        out = np.eye(4)
        out[:3, :3] = rot.T
        out[:3, 3] = -rot.T @ t
        return out

    @property
    def position(self) -> NDArray[np.float64]:
        """(3,) the optical centre in the world, m."""
        return self.world_from_camera[:3, 3].copy()

    def deproject_pixels(self, u: ArrayLike, v: ArrayLike, depth: ArrayLike) -> NDArray[np.float64]:
        """World points (N, 3) m of pixels (u = column, v = row, px) at depths (m
        along the optical axis); invalid depths (NaN, <= 0) give NaN rows."""
        xc, yc, z = self._camera_points(u, v, depth)
        out = np.empty((z.size, 3))
        for i in range(3):
            out[:, i] = self._world_axis(i, xc, yc, z)
        return out

    def deproject_heights(
        self, u: ArrayLike, v: ArrayLike, depth: ArrayLike
    ) -> NDArray[np.float64]:
        """World z (N,) m of pixels (u = column, v = row, px) at depths (m along the
        optical axis): deproject_pixels(u, v, depth)[:, 2], the same values, computed
        alone; NaN where the depth is invalid."""
        return self._world_axis(2, *self._camera_points(u, v, depth))

    def _camera_points(
        self, u: ArrayLike, v: ArrayLike, depth: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Camera-frame x, y, z (each (N,)) m of pixels at depths; NaN z where invalid."""
        uu = np.asarray(u, dtype=np.float64).ravel()
        vv = np.asarray(v, dtype=np.float64).ravel()
        z = np.asarray(depth, dtype=np.float64).ravel()
        if not (uu.shape == vv.shape == z.shape):
            raise ValueError(
                f"u, v and depth must have the same number of elements; got "
                f"{uu.size}, {vv.size}, {z.size}"
            )
        z = np.where(z > 0, z, np.nan)
        xc = (uu - self.cx) * (z / self.fx)
        yc = (vv - self.cy) * (z / self.fy)
        return xc, yc, z

    def _world_axis(
        self, i: int, xc: NDArray[np.float64], yc: NDArray[np.float64], z: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Row i of R @ [xc, yc, z] + t, written out (a (N, 3) @ (3, 3) matmul costs more
        for small N)."""
        rot = self.world_from_camera
        out: NDArray[np.float64] = rot[i, 0] * xc + rot[i, 1] * yc + rot[i, 2] * z + rot[i, 3]
        return out

    def deproject(self, depth: ArrayLike) -> NDArray[np.float64]:
        """World points (H, W, 3) m of every pixel of a depth image (H, W) m;
        NaN where the depth is invalid."""
        d = np.asarray(depth)
        if d.shape != (self.height, self.width):
            raise ValueError(
                f"depth image must be (height, width) = ({self.height}, {self.width}); "
                f"got {d.shape}"
            )
        v, u = np.indices(d.shape)
        return self.deproject_pixels(u, v, d).reshape(self.height, self.width, 3)

    def project(self, points: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Pixels of world points (N, 3) m: returns (uv (N, 2) px as (column,
        row), depth (N,) m along the optical axis). Points behind the camera get
        depth <= 0 and NaN pixels."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        cam = p @ self.camera_from_world[:3, :3].T + self.camera_from_world[:3, 3]
        z = cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            zz = np.where(z > 0, z, np.nan)
            uv = np.stack(
                [self.fx * cam[:, 0] / zz + self.cx, self.fy * cam[:, 1] / zz + self.cy], axis=1
            )
        return uv, z

    def ground_sample(self, depth: float) -> float:
        """The side of one pixel's footprint, m, on a surface facing the camera at
        `depth` m."""
        return float(depth) * 2.0 / (self.fx + self.fy)


_KEPT_CALIBRATIONS = 64
"""Distinct calibrations Camera.from_info keeps (a moving camera has one per pose)."""


@lru_cache(maxsize=_KEPT_CALIBRATIONS)
def _calibrated(
    width: int,
    height: int,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    shape: tuple[int, ...],
    transform: bytes,
) -> Camera:
    """The Camera of one calibration; transform: the float64 bytes of an array of shape."""
    world = np.frombuffer(transform, dtype=np.float64).reshape(shape)
    return Camera(width, height, fx, fy, cx, cy, world_from_camera=world)


def look_at(
    eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 1.0, 0.0)
) -> NDArray[np.float64]:
    """world_from_camera (4, 4) of an OpenCV camera at `eye` looking at `target`
    (m); `up` is the world direction that appears towards the top of the image
    (for a camera looking straight down, up = +y puts world +x to the right)."""
    e = np.asarray(eye, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - e
    norm = np.linalg.norm(z)
    if norm < 1e-12:
        raise ValueError("eye and target must differ")
    z = z / norm
    up_v = np.asarray(up, dtype=np.float64)
    x = np.cross(-up_v, z)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError(f"up {up_v.tolist()} is parallel to the viewing direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2], out[:3, 3] = x, y, z, e
    return out
