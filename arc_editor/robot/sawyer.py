"""The Sawyer arm: forward kinematics, world-frame Jacobians and limits — pure kinematics.

MuJoCo is compiled from the composed URDF (:func:`arc_editor.robot.assets.sawyer_urdf_text`), so
the model drawn in the browser and the model used for kinematics are the same text. The world
frame is the robot base frame ``right_arm_base_link``; the tool frame is the site ``right_hand``.
Collision checks live in :mod:`arc_editor.robot.collision` (a world per scene, owned by the
caller), which builds on :meth:`Sawyer.build_spec`; this module does not import it.
"""

from __future__ import annotations

import threading
from functools import cached_property
from typing import TYPE_CHECKING, NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.geometry import matrix_to_quat
from arc_editor.robot.assets import sawyer_urdf_text

if TYPE_CHECKING:
    import yourdfpy

JOINT_NAMES: tuple[str, ...] = tuple(f"right_j{i}" for i in range(7))
TOOL_FRAME = "right_hand"
BASE_FRAME = "right_arm_base_link"


class JointLimits(NamedTuple):
    """Position limits (rad) and speed limits (rad/s) of the seven arm joints, from the URDF."""

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    velocity: NDArray[np.float64]

    def contains(self, q: ArrayLike, tolerance: float = 0.0) -> NDArray[np.bool_]:
        """Whether each configuration of ``q`` (7,) or (N, 7) lies within the limits."""
        q = np.asarray(q, dtype=float)
        inside = (q >= self.lower - tolerance) & (q <= self.upper + tolerance)
        return np.all(inside, axis=-1)

    def clip(self, q: ArrayLike) -> NDArray[np.float64]:
        """``q`` clamped into the limits."""
        return np.clip(np.asarray(q, dtype=float), self.lower, self.upper)


class Sawyer:
    """Kinematic model of the Rethink Sawyer with its electric gripper.

    Thread-safe: each thread gets its own ``MjData``.
    """

    dof = 7

    def __init__(self) -> None:
        self.model = self.build_spec().compile()
        self._tool_site = self.model.site(TOOL_FRAME).id
        self._local = threading.local()
        lower, upper = self.model.jnt_range[: self.dof].T.copy()
        self.joint_limits = JointLimits(lower, upper, self._velocity_limits())

    @staticmethod
    def build_spec() -> mujoco.MjSpec:
        """A fresh MuJoCo spec of the robot, with the ``right_hand`` tool site.

        Other modules (collision worlds, the teleoperation IK) extend this spec rather than
        re-describing the robot.
        """
        spec = mujoco.MjSpec.from_string(sawyer_urdf_text(for_mujoco=True))
        hand = spec.body(TOOL_FRAME)
        site = hand.add_site()
        site.name = TOOL_FRAME
        return spec

    @staticmethod
    def _velocity_limits() -> NDArray[np.float64]:
        import xml.etree.ElementTree as ElementTree

        root = ElementTree.fromstring(sawyer_urdf_text(for_mujoco=True))
        by_name = {
            joint.get("name"): float(joint.find("limit").get("velocity"))  # type: ignore[union-attr]
            for joint in root.iter("joint")
            if joint.find("limit") is not None
        }
        return np.array([by_name[name] for name in JOINT_NAMES])

    @property
    def _data(self) -> mujoco.MjData:
        data = getattr(self._local, "data", None)
        if data is None:
            data = mujoco.MjData(self.model)
            self._local.data = data
        return data

    def _check_q(self, q: ArrayLike) -> NDArray[np.float64]:
        array = np.asarray(q, dtype=float)
        if array.shape[-1:] != (self.dof,):
            raise ValueError(f"joint configuration must have {self.dof} values, got {array.shape}")
        return array

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """Pose of ``right_hand`` in the base frame: (7,) → (4, 4) or (N, 7) → (N, 4, 4)."""
        q = self._check_q(q)
        flat = q.reshape(-1, self.dof)
        data = self._data
        out = np.empty((flat.shape[0], 4, 4))
        out[:, 3, :] = (0.0, 0.0, 0.0, 1.0)
        for index, config in enumerate(flat):
            data.qpos[: self.dof] = config
            mujoco.mj_kinematics(self.model, data)
            out[index, :3, :3] = data.site_xmat[self._tool_site].reshape(3, 3)
            out[index, :3, 3] = data.site_xpos[self._tool_site]
        return out.reshape(*q.shape[:-1], 4, 4)

    def fk_pose(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Tool position (…, 3) and quaternion (…, 4) in (w, x, y, z) order, hemisphere w ≥ 0."""
        transforms = self.fk(q)
        return transforms[..., :3, 3], matrix_to_quat(transforms[..., :3, :3])

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """World-aligned geometric Jacobian (6, 7) of ``right_hand``: rows (v_x, v_y, v_z, ω).

        ``v`` is the velocity of the tool-frame origin and ``ω`` the angular velocity, both
        expressed in the base frame (``mujoco.mj_jacSite``, not mink's body-frame Jacobian).
        """
        q = self._check_q(q)
        if q.ndim != 1:
            raise ValueError("jacobian takes one configuration of shape (7,)")
        data = self._data
        data.qpos[: self.dof] = q
        mujoco.mj_kinematics(self.model, data)
        return self._site_jacobian(data)

    def _site_jacobian(self, data: mujoco.MjData) -> NDArray[np.float64]:
        """The (6, 7) world Jacobian of ``right_hand`` in ``data`` after ``mj_kinematics``."""
        mujoco.mj_comPos(self.model, data)
        jacobian = np.zeros((6, self.model.nv))
        mujoco.mj_jacSite(self.model, data, jacobian[:3], jacobian[3:], self._tool_site)
        return jacobian[:, : self.dof]

    def fk_pose_jacobian(
        self, q: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`fk_pose` and :meth:`jacobian` of one configuration (7,) from one forward
        kinematics pass (the same numbers as the two calls): a projection step needs both."""
        q = self._check_q(q)
        if q.ndim != 1:
            raise ValueError("fk_pose_jacobian takes one configuration of shape (7,)")
        data = self._data
        data.qpos[: self.dof] = q
        mujoco.mj_kinematics(self.model, data)
        position = data.site_xpos[self._tool_site].copy()
        quaternion = matrix_to_quat(data.site_xmat[self._tool_site].reshape(3, 3))
        return position, quaternion, self._site_jacobian(data)

    @cached_property
    def urdf(self) -> yourdfpy.URDF:
        """The drawing model (coloured decimated meshes, movable fingers) as yourdfpy ``URDF``."""
        import io

        import yourdfpy

        from arc_editor.robot.display import decimate_scene

        text = sawyer_urdf_text(for_mujoco=False)
        urdf = yourdfpy.URDF.load(io.StringIO(text), load_meshes=True, build_scene_graph=True)
        decimate_scene(urdf.scene)
        return urdf
