"""Writes ``ur3_pick_place.xml``: a UR3 (CB3) arm from Universal Robots' DH parameters, a
two-finger parallel gripper, a table, three cubes and a target dot, for MJX.

Run ``python -m envs.ur3.build_xml`` after changing a number here; the XML is committed.

Sources:
- Universal Robots, "DH parameters for calculations of kinematics and dynamics" (support
  article): UR3 d1 0.1519, a2 -0.24365, a3 -0.21325, d4 0.11235, d5 0.08535, d6 0.0819 m;
  alpha pi/2, 0, 0, pi/2, -pi/2, 0; link masses 2.0, 3.42, 1.26, 0.8, 0.8, 0.35 kg; centres of
  mass [0, -0.02, 0], [0.13, 0, 0.1157], [0.05, 0, 0.0238], [0, 0, 0.01], [0, 0, 0.01],
  [0, 0, -0.02] m, each in its link's DH frame.
- ROS-Industrial ``ur_description`` (config/ur3/joint_limits.yaml, physical_parameters.yaml):
  position limits +-360 deg (elbow capped at +-180 deg), velocity limits 180 deg/s for base,
  shoulder and elbow and 360 deg/s for the wrists, effort limits 56, 56, 28, 12, 12, 12 N m.
Link inertias are not published as tensors; each link gets the inertia of a solid cylinder of
its mass and drawn size (an approximation, stated here).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

D = [0.1519, 0.0, 0.0, 0.11235, 0.08535, 0.0819]
A = [0.0, -0.24365, -0.21325, 0.0, 0.0, 0.0]
ALPHA = [math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0]
MASS = [2.0, 3.42, 1.26, 0.8, 0.8, 0.35]
COM = [[0, -0.02, 0], [0.13, 0, 0.1157], [0.05, 0, 0.0238], [0, 0, 0.01], [0, 0, 0.01], [0, 0, -0.02]]
RANGE_DEG = [360, 360, 180, 360, 360, 360]
VEL_DEG = [180, 180, 180, 360, 360, 360]
TORQUE = [56, 56, 28, 12, 12, 12]
KP = [800, 800, 400, 150, 150, 150]  # position-servo gains, N m / rad
DAMPING = [10, 10, 5, 1, 1, 1]  # N m s / rad
# Rotor inertia. With Euler damping off (MJX-friendly), damping is explicit and stays stable
# only while damping * timestep / (link inertia + armature) < 2; these keep it under 0.5.
ARMATURE = [0.1, 0.1, 0.05, 0.02, 0.02, 0.02]
RADIUS = [0.045, 0.04, 0.035, 0.03, 0.03, 0.03]  # drawn link radius (capsules)
CUBE_HALF = 0.02  # 4 cm cubes
CUBE_MASS = 0.05
FINGER_OPEN = 0.032  # the open command: each finger's distance from the centre, m
FINGER_TRAVEL = 0.036  # the finger joints' range, a little beyond the open command

OUT = Path(__file__).with_name("ur3_pick_place.xml")
# The kinematic-grasp variant: the same arm and gripper, cubes as mocap bodies the env moves
# (with the gripper while grasped), and no contacts at all.
OUT_KINEMATIC = Path(__file__).with_name("ur3_pick_place_kinematic.xml")


def _rx(alpha):
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _quat_rx(alpha):
    return (math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0)


def _fmt(v):
    return " ".join(f"{x:.6g}" for x in v)


def _cyl_inertia(mass, radius, length):
    ixx = mass * (3 * radius**2 + length**2) / 12
    izz = mass * radius**2 / 2
    return (ixx, ixx, izz)


def link_geom(i):
    """A capsule from this body's origin (frame i-1 rotated by q_i) to the next frame's origin."""
    end = np.array([A[i], 0.0, D[i]])
    length = float(np.linalg.norm(end))
    if length < 1e-9:
        return "", 0.06
    return (
        f'<geom type="capsule" fromto="0 0 0 {_fmt(end)}" size="{RADIUS[i]}" '
        f'contype="0" conaffinity="0" rgba="0.6 0.65 0.7 1" mass="0"/>',
        length,
    )


def build(kinematic: bool = False) -> str:
    """The model's XML; ``kinematic``: the kinematic-grasp variant (see ``OUT_KINEMATIC``)."""
    touch = 0 if kinematic else 1
    lines = []
    indent = "    "
    body_open = []
    for i in range(6):
        name = [
            "shoulder_link",
            "upper_arm_link",
            "forearm_link",
            "wrist_1_link",
            "wrist_2_link",
            "wrist_3_link",
        ][i]
        jname = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"][i]
        if i == 0:
            pos, quat = (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
        else:
            pos, quat = (A[i - 1], 0.0, D[i - 1]), _quat_rx(ALPHA[i - 1])
        # The COM is given in frame i = (this body) * Tz(d_i) Tx(a_i) Rx(alpha_i).
        com = np.array([A[i], 0.0, D[i]]) + _rx(ALPHA[i]) @ np.array(COM[i], float)
        geom, length = link_geom(i)
        inertia = _cyl_inertia(MASS[i], RADIUS[i], max(length, 0.06))
        rng = math.radians(RANGE_DEG[i])
        pad = indent * (2 + i)
        lines.append(f'{pad}<body name="{name}" pos="{_fmt(pos)}" quat="{_fmt(quat)}" gravcomp="1">')
        lines.append(f'{pad}  <inertial pos="{_fmt(com)}" mass="{MASS[i]}" diaginertia="{_fmt(inertia)}"/>')
        lines.append(
            f'{pad}  <joint name="{jname}" axis="0 0 1" range="{-rng:.6g} {rng:.6g}" '
            f'damping="{DAMPING[i]}" armature="{ARMATURE[i]}"/>'
        )
        if geom:
            lines.append(f"{pad}  {geom}")
        body_open.append(pad)
    # Frame 6 (the tool flange) and the gripper, pointing along the flange's +z.
    pad = indent * 8
    half_open = FINGER_TRAVEL
    lines += [
        f'{pad}<body name="flange" pos="{_fmt((A[5], 0, D[5]))}" quat="{_fmt(_quat_rx(ALPHA[5]))}" gravcomp="1">',
        f'{pad}  <site name="flange" size="0.005" rgba="1 0 0 1"/>',
        f'{pad}  <geom name="palm" type="box" pos="0 0 0.02" size="0.045 0.02 0.015" mass="0.3" '
        f'contype="{touch}" conaffinity="0" rgba="0.2 0.2 0.2 1"/>',
        f'{pad}  <site name="grip" pos="0 0 0.08" size="0.006" rgba="0 1 0 1"/>',
        f'{pad}  <body name="finger_left" pos="0 0 0.035" gravcomp="1">',
        f'{pad}    <joint name="finger_left" type="slide" axis="1 0 0" range="0 {half_open}" damping="2" armature="0.005"/>',
        f'{pad}    <geom name="finger_left" type="box" pos="0.003 0 0.03" size="0.003 0.012 0.03" mass="0.05" '
        f'contype="{touch}" conaffinity="0" friction="2 0.02 0.001" rgba="0.3 0.3 0.3 1"/>',
        f"{pad}  </body>",
        f'{pad}  <body name="finger_right" pos="0 0 0.035" gravcomp="1">',
        f'{pad}    <joint name="finger_right" type="slide" axis="-1 0 0" range="0 {half_open}" damping="2" armature="0.005"/>',
        f'{pad}    <geom name="finger_right" type="box" pos="-0.003 0 0.03" size="0.003 0.012 0.03" mass="0.05" '
        f'contype="{touch}" conaffinity="0" friction="2 0.02 0.001" rgba="0.3 0.3 0.3 1"/>',
        f"{pad}  </body>",
        f"{pad}</body>",
    ]
    for pad in reversed(body_open):
        lines.append(f"{pad}</body>")
    arm = "\n".join(lines)

    cubes = []
    colors = ["0.9 0.2 0.2 1", "0.2 0.7 0.2 1", "0.2 0.3 0.9 1"]
    for k in range(3):
        body = f'<body name="cube{k}" pos="0.3 {-0.12 - 0.07 * k:.3f} {CUBE_HALF}"'
        joint = f'      <freejoint name="cube{k}"/>\n'
        flags = 'contype="1" conaffinity="1"'
        if kinematic:
            body, joint, flags = body + ' mocap="true"', "", 'contype="0" conaffinity="0"'
        cubes.append(
            f"    {body}>\n{joint}"
            f'      <geom name="cube{k}" type="box" size="{CUBE_HALF} {CUBE_HALF} {CUBE_HALF}" '
            f'mass="{CUBE_MASS}" {flags} friction="1.5 0.02 0.001" rgba="{colors[k]}"/>\n'
            f"    </body>"
        )
    actuators = []
    for i, j in enumerate(["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"]):
        rng = math.radians(RANGE_DEG[i])
        actuators.append(
            f'    <position name="{j}" joint="{j}" kp="{KP[i]}" ctrlrange="{-rng:.6g} {rng:.6g}" '
            f'forcerange="{-TORQUE[i]} {TORQUE[i]}"/>'
        )
    actuators.append(
        f'    <position name="gripper" joint="finger_left" kp="300" ctrlrange="0 {half_open}" '
        f'forcerange="-15 15"/>'
    )
    vel = " ".join(f"{math.radians(v):.6g}" for v in VEL_DEG)
    contacts = (
        "kinematic grasp: no contacts; the cubes are mocap bodies the env moves."
        if kinematic
        else "contacts only\n     between the gripper (palm, fingers), the cubes and the table."
    )
    table = 0 if kinematic else 1
    return f"""<!-- Generated by envs/ur3/build_xml.py; edit that file, not this one.
     UR3 (CB3) from Universal Robots' published DH parameters, masses and centres of mass
     ("DH parameters for calculations of kinematics and dynamics"), joint position, velocity and
     effort limits from ROS-Industrial ur_description (ur3 joint_limits.yaml,
     physical_parameters.yaml). Primitive geoms only; arm links do not collide; {contacts} -->
<mujoco model="ur3_pick_place{'_kinematic' if kinematic else ''}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="Euler" solver="Newton" iterations="4" ls_iterations="8"
          cone="pyramidal">
    <flag eulerdamp="disable"/>
  </option>
  <custom>
    <numeric name="max_contact_points" data="16"/>
    <numeric name="max_geom_pairs" data="12"/>
    <!-- joint velocity limits, rad/s, enforced by the env on the commanded targets -->
    <numeric name="ur3_velocity_limits" data="{vel}"/>
    <numeric name="cube_half_size" data="{CUBE_HALF}"/>
    <numeric name="finger_open" data="{FINGER_OPEN}"/>
  </custom>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true"/>
    <camera name="overview" pos="0.85 0 0.55" xyaxes="0 1 0 -0.55 0 0.83"/>
    <geom name="table" type="plane" size="1 1 0.02" contype="0" conaffinity="{table}" rgba="0.85 0.8 0.7 1"/>
    <site name="dot" pos="0.3 0.18 0.001" size="0.02 0.001" type="cylinder" rgba="1 0.9 0 1"/>
    <body name="base_link" pos="0 0 0">
      <geom type="cylinder" size="0.064 0.04" pos="0 0 0.04" contype="0" conaffinity="0" rgba="0.3 0.35 0.4 1"/>
{arm}
    </body>
{chr(10).join(cubes)}
  </worldbody>
  <equality>
    <joint joint1="finger_right" joint2="finger_left" polycoef="0 1 0 0 0"/>
  </equality>
  <actuator>
{chr(10).join(actuators)}
  </actuator>
</mujoco>
"""


if __name__ == "__main__":
    OUT.write_text(build())
    OUT_KINEMATIC.write_text(build(kinematic=True))
    print(f"wrote {OUT} and {OUT_KINEMATIC}")
