"""Write robots/panda_mobile.urdf: pybullet_data's Franka Panda arm and hand on a holonomic base.

The base is three joints (x, y prismatic; yaw revolute) under a fixed world root, then a deck
(collision box + mount plate) carrying ``panda_link0``. Arm joint limits are Franka's datasheet
values from ``panda_mobile_limits.json``, not the pybullet_data URDF's wider ones. Meshes stay in
pybullet_data and are found through PyBullet's search path (``package://franka_panda/...``).
Run ``python -m robots.build_urdf`` after changing the limits or the base geometry.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pybullet_data

from robots.config import load_robot_config
from robots.kinematics import DECK_BOTTOM, DECK_SIZE, MOUNT_PLATE, MOUNT_XYZ
from robots.limits import JointLimits

ROBOTS_DIR = Path(__file__).resolve().parent
URDF_PATH = ROBOTS_DIR / "panda_mobile.urdf"



def _inertial(mass: float, inertia: float) -> str:
    return (
        f'<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass}"/>'
        f'<inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial>'
    )


def _base_xml(mount_z: float, base_limits: JointLimits) -> list[ET.Element]:
    dx, dy, dz = DECK_SIZE
    deck_z = DECK_BOTTOM + dz / 2
    plate_r, plate_h = MOUNT_PLATE
    plate_z = DECK_BOTTOM + dz + plate_h / 2
    mx, my, _ = MOUNT_XYZ
    pmin, pmax = base_limits.position_min.tolist(), base_limits.position_max.tolist()
    vel = base_limits.velocity.tolist()
    wheels = "".join(
        f'<visual><origin xyz="{sx * (dx / 2 - 0.08)} {sy * (dy / 2 + 0.005)} 0.07" rpy="1.5708 0 0"/>'
        f'<geometry><cylinder radius="0.07" length="0.04"/></geometry>'
        f'<material name="wheel"><color rgba="0.1 0.1 0.1 1"/></material></visual>'
        for sx in (-1, 1)
        for sy in (-1, 1)
    )
    text = f"""<root>
  <link name="world">{_inertial(0.0, 0.0)}</link>
  <link name="base_x_link">{_inertial(1.0, 0.01)}</link>
  <link name="base_y_link">{_inertial(1.0, 0.01)}</link>
  <link name="base_link">
    {_inertial(60.0, 3.0)}
    <visual><origin xyz="0 0 {deck_z}" rpy="0 0 0"/><geometry><box size="{dx} {dy} {dz}"/></geometry>
      <material name="deck"><color rgba="0.25 0.28 0.33 1"/></material></visual>
    <visual><origin xyz="{mx} {my} {plate_z}" rpy="0 0 0"/><geometry><cylinder radius="{plate_r}" length="{plate_h}"/></geometry>
      <material name="mount"><color rgba="0.6 0.6 0.6 1"/></material></visual>
    {wheels}
    <collision><origin xyz="0 0 {deck_z}" rpy="0 0 0"/><geometry><box size="{dx} {dy} {dz}"/></geometry></collision>
    <collision><origin xyz="{mx} {my} {plate_z}" rpy="0 0 0"/><geometry><cylinder radius="{plate_r}" length="{plate_h}"/></geometry></collision>
  </link>
  <joint name="base_x" type="prismatic"><parent link="world"/><child link="base_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="{pmin[0]}" upper="{pmax[0]}" effort="10000" velocity="{vel[0]}"/></joint>
  <joint name="base_y" type="prismatic"><parent link="base_x_link"/><child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="{pmin[1]}" upper="{pmax[1]}" effort="10000" velocity="{vel[1]}"/></joint>
  <joint name="base_yaw" type="revolute"><parent link="base_y_link"/><child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="{pmin[2]}" upper="{pmax[2]}" effort="10000" velocity="{vel[2]}"/></joint>
  <joint name="base_mount" type="fixed"><parent link="base_link"/><child link="panda_link0"/>
    <origin xyz="{mx} {my} {mount_z}" rpy="0 0 0"/></joint>
</root>"""
    return list(ET.fromstring(text))


def build_urdf() -> str:
    """The URDF text for the mobile Panda, built from pybullet_data's panda.urdf."""
    cfg = load_robot_config()
    arm = cfg.arm
    source = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
    panda = ET.parse(source).getroot()
    robot = ET.Element("robot", {"name": "panda_mobile"})
    mount_z = MOUNT_XYZ[2]
    for element in _base_xml(mount_z, cfg.base):
        robot.append(element)
    for element in panda:
        if element.tag == "joint":
            safety = element.find("safety_controller")
            if safety is not None:
                element.remove(safety)
            name = element.get("name")
            if name in arm.names:
                k = arm.names.index(name)
                lim = element.find("limit")
                lim.set("lower", repr(float(arm.position_min[k])))
                lim.set("upper", repr(float(arm.position_max[k])))
                lim.set("velocity", repr(float(arm.velocity[k])))
            if name.startswith("panda_finger_joint"):
                lim = element.find("limit")
                lim.set("upper", repr(cfg.gripper.max_width / 2))
                lim.set("velocity", repr(cfg.gripper.max_speed / 2))
        for mesh in element.iter("mesh"):
            mesh.set("filename", mesh.get("filename").replace("package://meshes/", "package://franka_panda/meshes/"))
        robot.append(element)
    ET.indent(robot, space="  ")
    header = (
        "<?xml version=\"1.0\" ?>\n"
        "<!-- Generated by robots/build_urdf.py from pybullet_data's franka_panda/panda.urdf\n"
        "     (Apache-2.0, Franka Emika); arm limits: Franka datasheet. Do not edit by hand. -->\n"
    )
    return header + ET.tostring(robot, encoding="unicode") + "\n"


if __name__ == "__main__":
    URDF_PATH.write_text(build_urdf())
    print(f"wrote {URDF_PATH}")
