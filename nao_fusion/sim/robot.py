"""NAO's head in pybullet: the HeadYaw and HeadPitch joints carrying the top camera.

Thesis Appendix B.2 (title only; Fig. B.2 "NAO and coordinate"): NAO moves (ALMotion) to
find the ball. Thesis: the motion parameters are not available. Our choice
(docs/design.md §4.34): the robot stands still and turns its head, because the head camera's
pose is then known exactly from the two joint angles, and a search by head motion is what
ALMotion's head joints give. The kinematic chain is NAO v4's (Aldebaran documentation,
docs/design.md §9, D4):

* ``HeadYaw`` — revolute about z, 126.5 mm above the torso frame, range ±119.5°;
* ``HeadPitch`` — revolute about y at the same point, range −38.5° (up) … +29.5° (down);
  positive pitch looks *down*, as on NAO;
* ``CameraTop`` — fixed, 58.71 mm forward and 63.64 mm up from the pitch axis, tilted 1.2°
  down.

The chain is a URDF loaded in a pybullet DIRECT client of its own (no renderer involved):
:meth:`NaoHead.camera` sets the joints with ``resetJointState`` and reads the camera link's
world pose by pybullet's forward kinematics (``getLinkState``). The torso stands so that the
lens is :data:`~nao_fusion.sim.cameras.NAO_LENS_HEIGHT_M` above the floor at zero pitch.
"""

from __future__ import annotations

import atexit
import os
from dataclasses import dataclass

import numpy as np

from nao_fusion.sim.cameras import NAO_LENS_HEIGHT_M, NAO_TOP, Camera, Pose
from nao_fusion.sim.scenes import _pybullet, _pybullet_banners_filtered, cache_dir

__all__ = [
    "HEAD_PITCH_RANGE_DEG",
    "HEAD_YAW_RANGE_DEG",
    "NaoHead",
    "SearchPattern",
    "default_search_pattern",
    "head_urdf",
]

#: HeadYaw limits (degrees), NAO v4.
HEAD_YAW_RANGE_DEG = (-119.5, 119.5)
#: HeadPitch limits (degrees; positive = down), NAO v4.
HEAD_PITCH_RANGE_DEG = (-38.5, 29.5)

_NECK_Z = 0.1265
_CAMERA_XYZ = (0.05871, 0.0, 0.06364)
_CAMERA_TILT_RAD = np.radians(1.2)

#: Every link needs inertial data, or pybullet's URDF importer warns on the terminal.
_INERTIAL = (
    '<inertial><mass value="0.1"/>'
    '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'
)

_URDF = f"""<?xml version="1.0"?>
<robot name="nao_head">
  <link name="torso">{_INERTIAL}</link>
  <joint name="HeadYaw" type="revolute">
    <parent link="torso"/><child link="neck"/>
    <origin xyz="0 0 {_NECK_Z}" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="{np.radians(HEAD_YAW_RANGE_DEG[0]):.5f}"
           upper="{np.radians(HEAD_YAW_RANGE_DEG[1]):.5f}" effort="1.5" velocity="8.27"/>
  </joint>
  <link name="neck">{_INERTIAL}</link>
  <joint name="HeadPitch" type="revolute">
    <parent link="neck"/><child link="head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="{np.radians(HEAD_PITCH_RANGE_DEG[0]):.5f}"
           upper="{np.radians(HEAD_PITCH_RANGE_DEG[1]):.5f}" effort="1.5" velocity="7.19"/>
  </joint>
  <link name="head">{_INERTIAL}</link>
  <joint name="CameraTop" type="fixed">
    <parent link="head"/><child link="camera_top"/>
    <origin xyz="{_CAMERA_XYZ[0]} {_CAMERA_XYZ[1]} {_CAMERA_XYZ[2]}"
            rpy="0 {_CAMERA_TILT_RAD:.6f} 0"/>
  </joint>
  <link name="camera_top">{_INERTIAL}</link>
</robot>
"""


def head_urdf():
    """Write (once) the head's URDF into the simulator's cache directory and return its path."""
    import hashlib

    key = hashlib.sha256(_URDF.encode()).hexdigest()[:12]
    path = cache_dir() / f"nao_head_{key}.urdf"
    if not path.exists():
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text(_URDF)
        os.replace(tmp, path)
    return path


class NaoHead:
    """NAO's head as a pybullet multibody with two revolute joints.

    Parameters
    ----------
    position : (x, y)
        Floor position of the robot (m, world frame).
    heading_deg : float
        Direction the torso faces (degrees from +x, counter-clockwise).
    camera : Camera
        The camera model carried (default :data:`~nao_fusion.sim.cameras.NAO_TOP`); only its
        pose is replaced.
    """

    def __init__(
        self, position=(0.0, 0.0), heading_deg: float = 0.0, camera: Camera = NAO_TOP
    ) -> None:
        pos = np.asarray(position, dtype=float)
        if pos.shape != (2,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"position: expected (x, y) in metres, got {position!r}")
        if not np.isfinite(heading_deg):
            raise ValueError(f"heading_deg: expected a finite angle, got {heading_deg!r}")
        if not isinstance(camera, Camera):
            raise TypeError(f"camera: expected Camera, got {type(camera).__name__}")
        self.position = (float(pos[0]), float(pos[1]))
        self.heading_deg = float(heading_deg)
        self.camera_model = camera
        self.torso_z = NAO_LENS_HEIGHT_M - _NECK_Z - _CAMERA_XYZ[2]
        self._pid: int | None = None
        self._client = None
        self._body = -1

    def _ensure(self):
        p = _pybullet()
        if self._pid != os.getpid():
            from pybullet_utils import bullet_client

            with _pybullet_banners_filtered():
                self._client = bullet_client.BulletClient(connection_mode=p.DIRECT)
            self._pid = os.getpid()
            quat = self._client.getQuaternionFromEuler((0, 0, np.radians(self.heading_deg)))
            self._body = self._client.loadURDF(
                str(head_urdf()), (*self.position, self.torso_z), quat, useFixedBase=True
            )
            names = [
                self._client.getJointInfo(self._body, j)[1].decode()
                for j in range(self._client.getNumJoints(self._body))
            ]
            self._joints = {name: j for j, name in enumerate(names)}
            atexit.register(self.close)
        return self._client

    def close(self) -> None:
        """Disconnect the head's pybullet client (also done at exit)."""
        p = _pybullet()
        client = self._client
        if client is not None and self._pid == os.getpid() and client._client >= 0:
            p.disconnect(physicsClientId=client._client)
            client._client = -1
        self._client, self._pid = None, None

    def camera_pose(self, yaw_deg: float, pitch_deg: float) -> Pose:
        """World pose of the top camera with the head at (yaw, pitch) degrees.

        Raises
        ------
        ValueError
            An angle outside the joint's range (:data:`HEAD_YAW_RANGE_DEG`,
            :data:`HEAD_PITCH_RANGE_DEG`).
        """
        for name, value, (lo, hi) in (
            ("yaw_deg", yaw_deg, HEAD_YAW_RANGE_DEG),
            ("pitch_deg", pitch_deg, HEAD_PITCH_RANGE_DEG),
        ):
            if not (np.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"{name}: expected degrees in [{lo}, {hi}], got {value!r}")
        client = self._ensure()
        client.resetJointState(self._body, self._joints["HeadYaw"], np.radians(yaw_deg))
        client.resetJointState(self._body, self._joints["HeadPitch"], np.radians(pitch_deg))
        state = client.getLinkState(
            self._body, self._joints["CameraTop"], computeForwardKinematics=True
        )
        position = np.asarray(state[4], dtype=float)
        rotation = np.asarray(client.getMatrixFromQuaternion(state[5]), dtype=float).reshape(3, 3)
        forward, up = rotation[:, 0], rotation[:, 2]
        return Pose(tuple(position), tuple(position + forward), tuple(up))

    def camera(self, yaw_deg: float, pitch_deg: float) -> Camera:
        """The head camera model placed at the pose of :meth:`camera_pose`."""
        from dataclasses import replace

        return replace(self.camera_model, pose=self.camera_pose(yaw_deg, pitch_deg))

    def look_at(self, point) -> tuple[float, float]:
        """Head (yaw, pitch) in degrees that put world ``point`` (x, y, z) on the optical axis.

        Solved from the chain's geometry (yaw: bearing of the point from the neck; pitch: its
        elevation from the pitch axis, corrected for the camera's offset and tilt), then
        clipped to the joint ranges.
        """
        try:
            pt = np.asarray(point, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"point: expected (x, y, z) in metres, got {point!r}") from None
        if pt.shape != (3,) or not np.all(np.isfinite(pt)):
            raise ValueError(f"point: expected (x, y, z) in metres, got {point!r}")
        neck = np.array([*self.position, self.torso_z + _NECK_Z])
        d = pt - neck
        yaw = np.degrees(np.arctan2(d[1], d[0])) - self.heading_deg
        yaw = (yaw + 180.0) % 360.0 - 180.0
        horizontal = float(np.hypot(d[0], d[1]))
        # the camera sits at (a, c) in the head's (forward, up) plane; the ray through it at
        # angle θ below the head's forward axis must pass through (horizontal, d_z)
        a, c = _CAMERA_XYZ[0], _CAMERA_XYZ[2]
        pitch = np.arctan2(-d[2], horizontal)
        for _ in range(20):  # fixed point: the offset changes the angle a little
            cam_x = a * np.cos(pitch) + c * np.sin(pitch)
            cam_z = -a * np.sin(pitch) + c * np.cos(pitch)
            pitch = np.arctan2(cam_z - d[2], horizontal - cam_x) - _CAMERA_TILT_RAD
        yaw = float(np.clip(yaw, *HEAD_YAW_RANGE_DEG))
        pitch = float(np.clip(np.degrees(pitch), *HEAD_PITCH_RANGE_DEG))
        return yaw, pitch


@dataclass(frozen=True)
class SearchPattern:
    """Head angles visited in order, and how fast the head moves between them.

    Parameters
    ----------
    angles_deg : tuple of (yaw, pitch)
        Degrees, in visiting order.
    speed_deg_s : float
        Head speed (degrees per second, on the larger of the two joint moves).
    dwell_s : float
        Time spent at each view (settle, capture, process), seconds.
    """

    angles_deg: tuple[tuple[float, float], ...]
    speed_deg_s: float = 60.0
    dwell_s: float = 0.4

    def __post_init__(self) -> None:
        angles = tuple((float(y), float(p)) for y, p in self.angles_deg)
        if not angles:
            raise ValueError("angles_deg: expected at least one (yaw, pitch) view")
        object.__setattr__(self, "angles_deg", angles)
        if not self.speed_deg_s > 0 or not self.dwell_s >= 0:
            raise ValueError("speed_deg_s, dwell_s: expected a positive speed and dwell ≥ 0")

    def __len__(self) -> int:
        return len(self.angles_deg)

    def times_s(self, start=(0.0, 0.0)) -> np.ndarray:
        """Time (s) at which each view is taken, the head starting at ``start`` (yaw, pitch)."""
        prev = np.asarray(start, dtype=float)
        t, out = 0.0, []
        for angles in self.angles_deg:
            t += float(np.max(np.abs(np.asarray(angles) - prev))) / self.speed_deg_s
            t += self.dwell_s
            out.append(t)
            prev = np.asarray(angles)
        return np.array(out)


def default_search_pattern() -> SearchPattern:
    """Our search pattern: two sweeps of the head, far row then near row (boustrophedon).

    Yaw +60° → −60° in 40° steps at pitch 10° (the far floor, to about 4 m), then −60° → +60°
    at pitch 24° (the near floor, from 0.5 m): 8 views. 40° steps are two thirds of NAO's
    60.9° horizontal field of view, so neighbouring views overlap by 21° and the rows cover
    bearings within ±90°. Head speed 60°/s and 0.4 s per view (settle, capture, process): our
    choice (thesis: not available).
    """
    yaws = (60.0, 20.0, -20.0, -60.0)
    far = tuple((y, 10.0) for y in yaws)
    near = tuple((y, 24.0) for y in reversed(yaws))
    return SearchPattern(far + near)
