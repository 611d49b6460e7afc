"""The Rethink Sawyer model: assets, kinematics and the collision worlds built on it."""

from arc_editor.robot.assets import find_robot_assets, sawyer_urdf_text
from arc_editor.robot.collision import CollisionWorld, Contact
from arc_editor.robot.sawyer import BASE_FRAME, JOINT_NAMES, TOOL_FRAME, JointLimits, Sawyer

__all__ = [
    "BASE_FRAME",
    "JOINT_NAMES",
    "TOOL_FRAME",
    "CollisionWorld",
    "Contact",
    "JointLimits",
    "Sawyer",
    "find_robot_assets",
    "sawyer_urdf_text",
]
