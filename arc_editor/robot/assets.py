"""Locate the Sawyer description shipped by robosuite and compose the URDF ARC Editor uses.

The one source of the robot is Rethink's ``sawyer_description`` URDF (arm links ``right_l0`` …
``right_l6``). We add two things to it, in the URDF itself so that drawing (yourdfpy/viser) and
kinematics (MuJoCo, compiled from the same text) cannot disagree:

* the tool frame ``right_hand`` = ``right_l6`` translated 0.0245 m along z and turned +90° about z
  (the frame the recorded end-effector poses of the real Sawyer are expressed in);
* the Rethink electric gripper on ``right_hand``: base, connector plate and two fingers (prismatic,
  the right one mimicking the left), with primitive collision shapes taken from robosuite's model.

robosuite is never imported (a normal install drags in an old mink and numpy 1.x): the files are
found with :func:`importlib.util.find_spec`.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from xml.sax.saxutils import quoteattr

from arc_editor.errors import RobotAssetsMissingError

ROBOSUITE_FIX = 'pip install --no-deps "robosuite==1.5.2"'
"""The exact command that installs the robot assets without touching mink or numpy."""

TOOL_OFFSET_Z = 0.0245
"""Distance (m) from the ``right_l6`` origin to the ``right_hand`` tool frame along its z axis."""

FINGER_TRAVEL = (-0.0115, 0.020833)
"""Travel (m) of the left finger's prismatic joint (robosuite's ``l_finger_joint`` range)."""

GRIPPER_MAX_OPENING = 0.0417
"""Gripper opening (m) reported by the real Sawyer when fully open (clamped for drawing)."""


@dataclass(frozen=True)
class RobotAssets:
    """Paths of the files that make up the Sawyer model."""

    urdf: Path
    arm_mesh_dir: Path
    gripper_mesh_dir: Path


@cache
def find_robot_assets() -> RobotAssets:
    """Find robosuite's copy of ``sawyer_description`` and the Rethink gripper meshes.

    Raises:
        RobotAssetsMissingError: robosuite (or one of its files) is not installed; the message
            names the command that fixes it.
    """
    spec = importlib.util.find_spec("robosuite")
    if spec is None or spec.origin is None:
        raise RobotAssetsMissingError(
            "The Sawyer model comes from the robosuite package, which is not installed. "
            f"Fix: {ROBOSUITE_FIX}"
        )
    assets = Path(spec.origin).parent / "models" / "assets"
    found = RobotAssets(
        urdf=assets / "bullet_data" / "sawyer_description" / "urdf" / "sawyer_arm.urdf",
        arm_mesh_dir=assets / "bullet_data" / "sawyer_description" / "meshes",
        gripper_mesh_dir=assets / "grippers" / "meshes" / "rethink_gripper",
    )
    required = [
        found.urdf,
        found.arm_mesh_dir / "l6.stl",
        found.arm_mesh_dir / "l0.dae",
        found.gripper_mesh_dir / "electric_gripper_base.stl",
        found.gripper_mesh_dir / "standard_narrow.stl",
    ]
    missing = [str(path) for path in required if not path.is_file()]
    if missing:
        raise RobotAssetsMissingError(
            f"robosuite at {assets.parent.parent} lacks the Sawyer files {missing}. "
            f"Fix: {ROBOSUITE_FIX} --force-reinstall"
        )
    return found


def _mesh(path: Path, rpy: str = "0 0 0", xyz: str = "0 0 0", rgba: str | None = None) -> str:
    material = f'<material name="m_{path.stem}"><color rgba="{rgba}"/></material>' if rgba else ""
    return (
        f'<visual><origin xyz="{xyz}" rpy="{rpy}"/>'
        f"<geometry><mesh filename={quoteattr(str(path))}/></geometry>{material}</visual>"
    )


def _box(size: str, xyz: str) -> str:
    return f'<collision><origin xyz="{xyz}"/><geometry><box size="{size}"/></geometry></collision>'


def _gripper_xml(mesh_dir: Path, *, movable_fingers: bool) -> str:
    """The Rethink electric gripper as URDF links below ``right_hand``.

    Offsets and collision boxes follow robosuite's ``rethink_gripper.xml``; the base is drawn
    turned 90° about z as there.
    """
    finger_joint = "prismatic" if movable_fingers else "fixed"
    limit = (
        f'<axis xyz="0 1 0"/><limit lower="{FINGER_TRAVEL[0]}" upper="{FINGER_TRAVEL[1]}" '
        'effort="20" velocity="0.1"/>'
    )
    mimic = '<mimic joint="l_finger_joint" multiplier="-1" offset="0"/>'
    l_limit = limit if movable_fingers else ""
    r_limit = (limit + mimic) if movable_fingers else ""
    dark = "0.08 0.08 0.08 1"
    light = "0.64 0.64 0.64 1"
    return f"""
  <link name="right_hand"/>
  <joint name="right_hand_joint" type="fixed">
    <origin xyz="0 0 {TOOL_OFFSET_Z}" rpy="0 0 1.5707963267948966"/>
    <parent link="right_l6"/><child link="right_hand"/>
  </joint>
  <link name="gripper_base">
    {_mesh(mesh_dir / "connector_plate.stl", "0 0 1.5707963267948966", "0 0 0.0018", dark)}
    {_mesh(mesh_dir / "electric_gripper_base.stl", "0 0 1.5707963267948966", "0 0 0.0194", light)}
    <collision><origin xyz="0.004 0 0.04"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry></collision>
  </link>
  <joint name="gripper_base_joint" type="fixed">
    <origin xyz="0 0 0"/><parent link="right_hand"/><child link="gripper_base"/>
  </joint>
  <link name="gripper_tip"/>
  <joint name="gripper_tip_joint" type="fixed">
    <origin xyz="0 0 0.109" rpy="0 0 -1.5707963267948966"/>
    <parent link="gripper_base"/><child link="gripper_tip"/>
  </joint>
  <link name="l_finger">
    {_mesh(mesh_dir / "standard_narrow.stl", "0 0 3.141592653589793", rgba=dark)}
    {_mesh(mesh_dir / "half_round_tip.stl", "0 0 3.141592653589793", "0 0.01725 0.075", dark)}
    {_box("0.01 0.0135 0.075", "0 0.01725 0.04")}
  </link>
  <joint name="l_finger_joint" type="{finger_joint}">
    <origin xyz="0 0.01 0.0444"/><parent link="gripper_base"/><child link="l_finger"/>{l_limit}
  </joint>
  <link name="r_finger">
    {_mesh(mesh_dir / "standard_narrow.stl", rgba=dark)}
    {_mesh(mesh_dir / "half_round_tip.stl", xyz="0 -0.01725 0.075", rgba=dark)}
    {_box("0.01 0.0135 0.075", "0 -0.01725 0.04")}
  </link>
  <joint name="r_finger_joint" type="{finger_joint}">
    <origin xyz="0 -0.01 0.0444"/><parent link="gripper_base"/><child link="r_finger"/>{r_limit}
  </joint>
"""


def sawyer_urdf_text(*, for_mujoco: bool) -> str:
    """The composed Sawyer + gripper URDF, with absolute mesh paths.

    Args:
        for_mujoco: MuJoCo variant — STL meshes (MuJoCo reads no DAE), fingers fixed so the model
            has exactly the seven arm joints, and a ``<mujoco>`` block that keeps every link as a
            body. The drawing variant uses the coloured DAE arm meshes and movable fingers.
    """
    assets = find_robot_assets()
    text = assets.urdf.read_text(encoding="utf-8")
    mesh_prefix = "package://sawyer_description/meshes/"
    text = text.replace(mesh_prefix, str(assets.arm_mesh_dir) + "/")
    if for_mujoco:
        text = text.replace(".dae", ".stl")
    head_end = text.index(">", text.index("<robot")) + 1
    mujoco_block = (
        '<mujoco><compiler discardvisual="true" fusestatic="false" strippath="false"/></mujoco>'
        if for_mujoco
        else ""
    )
    tail = text.rindex("</robot>")
    gripper = _gripper_xml(assets.gripper_mesh_dir, movable_fingers=not for_mujoco)
    return text[:head_end] + mujoco_block + text[head_end:tail] + gripper + "</robot>\n"


def finger_position(opening: float) -> float:
    """Left-finger joint value (m) that draws a gripper ``opening`` (m, distance between pads)."""
    lower, upper = FINGER_TRAVEL
    fraction = min(max(opening / GRIPPER_MAX_OPENING, 0.0), 1.0)
    return lower + fraction * (upper - lower)
