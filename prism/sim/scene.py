"""The PRISM scene as MJCF: the Franka Panda at a table, a 5 cm cube, a cupboard and a target pad.

A 7-DoF arm with the Franka Panda's kinematic chain and joint limits (the body offsets of the
published Panda model), a parallel-jaw gripper, a table, a 5 cm cube on a free joint, a cupboard with
its opening facing the robot, and a visual target pad.

Control is C-side: a mocap body (`tcp_target`) is welded to the gripper's tool-centre point, so the
arm's seven hinge joints are real, limited, damped state driven by MuJoCo's constraint solver. A weak
joint spring towards the home posture fixes the 7-DoF null space (the elbow). Arm links are
gravity-compensated, so the weld does not sag.

The default ``arm="capsules"`` draws the arm as grey capsules (visual only) and the hand as a box with
two pads: every headline result was measured on it. ``arm="panda"`` (``PRISM_ARM=panda``) dresses the
same chain in the Franka Panda's visual meshes from the installed gymnasium-robotics package
(prism/sim/panda_assets.py). There the hand and the fingers collide as boxes fitted to the package's
collision meshes, the fingertip pads grasp, and capsules fitted to the collision meshes on the arm
links collide with the table and the cupboard only (contype/conaffinity bits), so the forearm cannot
sweep through furniture while arm-cube and self contacts stay off.
"""
from __future__ import annotations

import copy
import functools
import math
import os
from dataclasses import dataclass

import numpy as np

from prism.errors import ConfigError
from prism.tasks.state_api import CUBE_HALF, TABLE_Z

# The arm's geometry ("panda", the default: the Franka Panda's meshes and collisions; "capsules": grey
# capsules along the same chain, visual only, a lighter scene). Chain and control are the same.
# PRISM_ARM=capsules makes every stage and every worker process build the capsule scene.
ARMS = ("panda", "capsules")
ARM_ENV = "PRISM_ARM"
DEFAULT_ARM = os.environ.get(ARM_ENV) or "panda"
# The cameras of each arm's scene, the first the default of renders and report videos: a three-quarter
# view that shows the grasp and the placement, and a close view of the target pad.
CAMERAS = {"panda": ("front34", "pad", "front", "side", "top"), "capsules": ("front", "side", "top")}

# Franka Panda joint limits (rad), from the manufacturer's datasheet.
JOINT_LIMITS = np.array([
    [-2.8973, 2.8973], [-1.7628, 1.7628], [-2.8973, 2.8973], [-3.0718, -0.0698],
    [-2.8973, 2.8973], [-0.0175, 3.7525], [-2.8973, 2.8973],
])
HOME_QPOS = np.array([0.0, 0.0, 0.0, -2.2, 0.0, 2.2, 0.7854])
FINGER_OPEN = 0.04          # per-finger travel (m); opening = 2 * finger joint
TCP_OFFSET = 0.1034         # hand origin -> point between the fingertip pads (m)
FINGER_PAD_HALF_HEIGHT = 0.0125  # the pads reach this far below (and above) the TCP (m)
CAPSULE_PALM_Z, CAPSULE_PALM_HALF_Z = 0.03, 0.025  # arm="capsules": the palm box's centre and half height

PHYSICS_DT = 0.005          # s
SUBSTEPS = 10               # physics steps per 20 Hz control step

# Cupboard: centre of its interior floor, yaw so that its opening faces the robot base.
CUPBOARD_POS = np.array([0.32, 0.50, TABLE_Z])
CUPBOARD_YAW = math.atan2(CUPBOARD_POS[1], CUPBOARD_POS[0])
CUPBOARD_HALF_DEPTH = 0.10      # interior, along the cupboard's local x (away from the robot)
CUPBOARD_HALF_WIDTH = 0.15      # interior, local y
CUPBOARD_HEIGHT = 0.30          # interior height (m)
CUPBOARD_LIP = 0.025            # front lip that keeps a tossed cube in
WALL = 0.01                     # wall half-thickness


@dataclass(frozen=True)
class SceneInfo:
    """Indices into qpos/qvel and the model, resolved once after compiling."""
    arm_qpos: slice
    finger_qpos: slice
    cube_qpos: slice
    arm_qvel: slice
    cube_qvel: slice


def _quat_z(yaw: float) -> str:
    return f"{math.cos(yaw / 2):.9f} 0 0 {math.sin(yaw / 2):.9f}"


def _arm_links(geoms: dict[str, str] | None = None) -> str:
    """The Panda chain (body offsets as in the published model); ``geoms``: per-link geoms (default:
    capsules for looks only)."""
    lims = JOINT_LIMITS
    vis = 'class="visual"'
    panda = geoms is not None
    g = geoms or {
        "link0": f'<geom {vis} type="cylinder" size="0.06 0.07" pos="0 0 0.07" rgba="0.9 0.9 0.9 1"/>',
        "link1": f'<geom {vis} type="capsule" fromto="0 0 -0.19 0 0 0" size="0.06"/>',
        "link2": f'<geom {vis} type="capsule" fromto="0 0 0 0 -0.20 0" size="0.06"/>',
        "link3": f'<geom {vis} type="capsule" fromto="0 0 -0.12 0.0825 0 0" size="0.055"/>',
        "link4": f'<geom {vis} type="capsule" fromto="0 0 0 -0.0825 0.12 0" size="0.055"/>',
        "link5": f'<geom {vis} type="capsule" fromto="0 0 -0.24 0 0 0" size="0.05"/>',
        "link6": f'<geom {vis} type="capsule" fromto="0 0 0 0.088 0 0" size="0.05"/>',
        "link7": f'<geom {vis} type="cylinder" size="0.045 0.03" pos="0 0 0.06"/>',
    }
    return f"""
    <body name="link0" pos="0 0 0">
      {g["link0"]}
      <body name="link1" pos="0 0 0.333" gravcomp="1">
        <inertial pos="0 0 -0.1" mass="4.97" diaginertia="0.7 0.7 0.01"/>
        <joint name="joint1" axis="0 0 1" range="{lims[0, 0]} {lims[0, 1]}" springref="{HOME_QPOS[0]}"/>
        {g["link1"]}
        <body name="link2" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
          <inertial pos="0 0 0" mass="0.646" diaginertia="0.008 0.03 0.03"/>
          <joint name="joint2" axis="0 0 1" range="{lims[1, 0]} {lims[1, 1]}" springref="{HOME_QPOS[1]}"/>
          {g["link2"]}
          <body name="link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
            <inertial pos="0.04 0.03 -0.06" mass="3.23" diaginertia="0.037 0.036 0.01"/>
            <joint name="joint3" axis="0 0 1" range="{lims[2, 0]} {lims[2, 1]}" springref="{HOME_QPOS[2]}"/>
            {g["link3"]}
            <body name="link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
              <inertial pos="-0.05 0.1 0.03" mass="3.59" diaginertia="0.03 0.03 0.01"/>
              <joint name="joint4" axis="0 0 1" range="{lims[3, 0]} {lims[3, 1]}" springref="{HOME_QPOS[3]}"/>
              {g["link4"]}
              <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
                <inertial pos="0 0.04 -0.1" mass="1.23" diaginertia="0.03 0.028 0.003"/>
                <joint name="joint5" axis="0 0 1" range="{lims[4, 0]} {lims[4, 1]}" springref="{HOME_QPOS[4]}"/>
                {g["link5"]}
                <body name="link6" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                  <inertial pos="0.06 -0.01 0.01" mass="1.67" diaginertia="0.004 0.004 0.005"/>
                  <joint name="joint6" axis="0 0 1" range="{lims[5, 0]} {lims[5, 1]}" springref="{HOME_QPOS[5]}"/>
                  {g["link6"]}
                  <body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                    <inertial pos="0 0 0.08" mass="0.735" diaginertia="0.01 0.01 0.005"/>
                    <joint name="joint7" axis="0 0 1" range="{lims[6, 0]} {lims[6, 1]}" springref="{HOME_QPOS[6]}"/>
                    {g["link7"]}
                    {_hand(g if panda else None)}
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>"""


def _hand(panda_geoms: dict[str, str] | None = None) -> str:
    # The hand's frame is yawed -45 deg about link7's z as on the real Panda; fingers slide along +-y.
    # panda_geoms: boxes fitted to the package's hand and finger collision meshes, its meshes for looks;
    # the pads stay the fingers' grasping surfaces.
    if panda_geoms:
        palm = panda_geoms["hand_col"]
        fvis = {1: f'<geom class="panda_visual" mesh="panda_finger"/>{panda_geoms["left_finger_col"]}',
                -1: f'<geom class="panda_visual" mesh="panda_finger" quat="0 0 0 1"/>{panda_geoms["right_finger_col"]}'}
    else:
        palm = (f'<geom name="hand_palm" type="box" size="0.02 0.09 {CAPSULE_PALM_HALF_Z}" pos="0 0 {CAPSULE_PALM_Z}" '
                'rgba="0.95 0.95 0.95 1"/>')
        fvis = {k: f'<geom class="visual" type="box" size="0.01 0.006 0.02" pos="0 {k * 0.012} 0.02" rgba="0.9 0.9 0.9 1"/>'
                for k in (1, -1)}
    pad = f'type="box" size="0.009 0.004 {FINGER_PAD_HALF_HEIGHT}" friction="1.5 0.02 0.001" condim="4" rgba="0.25 0.25 0.25 1"'
    return f"""
                    <body name="hand" pos="0 0 0.107" quat="0.92387953 0 0 -0.38268343" gravcomp="1">
                      <inertial pos="0 0 0.04" mass="0.73" diaginertia="0.001 0.0025 0.0017"/>
                      {palm}
                      <site name="tcp" pos="0 0 {TCP_OFFSET}" size="0.005" rgba="1 0 0 0.5"/>
                      <body name="left_finger" pos="0 0 0.0584" gravcomp="1">
                        <inertial pos="0 0.01 0.02" mass="0.015" diaginertia="2e-5 2e-5 1e-5"/>
                        <joint name="finger_left" type="slide" axis="0 1 0" range="0 {FINGER_OPEN}" damping="20" armature="0.05"/>
                        <geom name="left_pad" {pad} pos="0 0.004 0.045"/>
                        {fvis[1]}
                        <site name="left_touch" type="box" size="0.011 0.007 0.014" pos="0 0.004 0.045" rgba="0 0 0 0"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" gravcomp="1">
                        <inertial pos="0 -0.01 0.02" mass="0.015" diaginertia="2e-5 2e-5 1e-5"/>
                        <joint name="finger_right" type="slide" axis="0 -1 0" range="0 {FINGER_OPEN}" damping="20" armature="0.05"/>
                        <geom name="right_pad" {pad} pos="0 -0.004 0.045"/>
                        {fvis[-1]}
                        <site name="right_touch" type="box" size="0.011 0.007 0.014" pos="0 -0.004 0.045" rgba="0 0 0 0"/>
                      </body>
                    </body>"""


def _cupboard() -> str:
    d, w, h, t, lip = CUPBOARD_HALF_DEPTH, CUPBOARD_HALF_WIDTH, CUPBOARD_HEIGHT, WALL, CUPBOARD_LIP
    c = 'class="cupboard"'
    x, y, z = CUPBOARD_POS
    return f"""
    <body name="cupboard" pos="{x} {y} {z}" quat="{_quat_z(CUPBOARD_YAW)}">
      <geom name="cb_floor" {c} type="box" size="{d + t} {w + t} {t / 2}" pos="0 0 {t / 2}"/>
      <geom name="cb_back" {c} type="box" size="{t} {w + t} {h / 2}" pos="{d + t} 0 {h / 2}"/>
      <geom name="cb_left" {c} type="box" size="{d + t} {t} {h / 2}" pos="0 {w + t} {h / 2}"/>
      <geom name="cb_right" {c} type="box" size="{d + t} {t} {h / 2}" pos="0 {-(w + t)} {h / 2}"/>
      <geom name="cb_roof" {c} type="box" size="{d + t} {w + t} {t}" pos="0 0 {h + t}"/>
      <geom name="cb_lip" {c} type="box" size="{t} {w + t} {lip / 2}" pos="{-(d + t)} 0 {lip / 2}"/>
    </body>"""


def _aim(eye, target) -> str:
    """MJCF light direction from ``eye`` towards ``target``."""
    d = np.asarray(target, float) - np.asarray(eye, float)
    d /= np.linalg.norm(d)
    return f'dir="{d[0]:.4f} {d[1]:.4f} {d[2]:.4f}"'


def _look_at(eye, target) -> str:
    """MJCF camera attributes for a camera at ``eye`` looking at ``target`` (z up)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    fwd = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    vals = " ".join(f"{v:.4f}" for v in (*right, *up))
    return f'pos="{eye[0]} {eye[1]} {eye[2]}" xyaxes="{vals}"'


def scene_xml(arm: str = DEFAULT_ARM) -> str:
    """The scene's MJCF. ``arm``: "panda" (the default scene, see :func:`_panda_parts`) or "capsules"."""
    table_half = (0.45, 0.65, 0.02)
    x = _panda_parts() if _check_arm(arm) == "panda" else dict.fromkeys(
        ("model", "comment", "defaults", "assets", "collide", "cameras", "links", "light", "shadowsize",
         "headlight", "pad_rgba", "cupboard_rgba"), "")
    return f"""<mujoco model="prism_scene{x['model']}">{x['comment']}
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{PHYSICS_DT}" integrator="implicitfast" cone="elliptic" impratio="3"/>
  <size memory="2M"/>
  <visual><global offwidth="640" offheight="480"/><quality shadowsize="{x['shadowsize'] or 1024}"/>{x['headlight']}</visual>
  <default>
    <joint damping="8" armature="0.1" stiffness="5"/>
    <geom contype="1" conaffinity="1" friction="1.0 0.01 0.0005" solref="0.01 1"/>
    <default class="visual"><geom contype="0" conaffinity="0" group="1" rgba="0.92 0.92 0.95 1"/></default>
    <default class="cupboard"><geom rgba="{x['cupboard_rgba'] or '0.55 0.38 0.22 1'}"{x['collide']}/></default>{x['defaults']}
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="6 6"/>{x['assets']}
  </asset>
  <worldbody>
    {x['light'] or '<light pos="0.3 -0.6 1.6" dir="0 0.3 -1" directional="true"/>'}
    <geom name="floor" type="plane" size="3 3 0.1" pos="0 0 -0.75" material="grid" contype="0" conaffinity="0"/>
    <geom name="table" type="box" size="{table_half[0]} {table_half[1]} {table_half[2]}"
          pos="0.45 0 {TABLE_Z - table_half[2]}" rgba="0.75 0.7 0.62 1"{x['collide']}/>
    <camera name="front" {_look_at((0.15, -0.80, 0.80), (0.38, 0.20, 0.05))}/>
    <camera name="side" {_look_at((-0.35, -0.85, 0.75), (0.40, 0.20, 0.05))}/>
    <camera name="top" pos="0.45 0.1 1.6" xyaxes="1 0 0 0 1 0"/>{x['cameras']}
    {_arm_links(x['links'] or None)}
    {_cupboard()}
    <body name="cube" pos="0.5 -0.1 {TABLE_Z + CUBE_HALF}">
      <freejoint name="cube"/>
      <geom name="cube" type="box" size="{CUBE_HALF} {CUBE_HALF} {CUBE_HALF}" mass="0.1"
            friction="1.0 0.02 0.001" rgba="0.85 0.15 0.15 1"/>
      <geom class="visual" type="box" size="0.004 0.004 0.0005" pos="0 0 {CUBE_HALF}" rgba="1 1 1 1"/>
    </body>
    <body name="tcp_target" mocap="true" pos="0.5 0 0.3">
      <site name="tcp_target" size="0.004" rgba="0 1 0 0"/>
    </body>
    <body name="target_pad" mocap="true" pos="0.25 0.26 {TABLE_Z}">
      <geom class="visual" type="cylinder" size="0.03 0.0008" rgba="{x['pad_rgba'] or '0.1 0.75 0.2 1'}"/>
    </body>
  </worldbody>
  <equality>
    <weld site1="tcp_target" site2="tcp" solref="0.02 1"/>
  </equality>
  <contact>
    <exclude body1="hand" body2="left_finger"/>
    <exclude body1="hand" body2="right_finger"/>
    <exclude body1="left_finger" body2="right_finger"/>
  </contact>
  <actuator>
    <position name="finger_left" joint="finger_left" kp="300" ctrlrange="0 {FINGER_OPEN}" forcerange="-15 15"/>
    <position name="finger_right" joint="finger_right" kp="300" ctrlrange="0 {FINGER_OPEN}" forcerange="-15 15"/>
  </actuator>
  <sensor>
    <touch name="left_touch" site="left_touch"/>
    <touch name="right_touch" site="right_touch"/>
  </sensor>
</mujoco>"""


@functools.lru_cache(maxsize=None)
def palm_above_tcp(arm: str = DEFAULT_ARM) -> float:
    """How far the hand's underside (its lowest collision surface between the fingers) is above the
    TCP (m): 4.84 cm for the capsule hand, 3.74 cm for the Panda's (its collision mesh)."""
    if _check_arm(arm) == "panda":
        bottom = max(float(c[2] + h[2]) for c, h in panda_hand_boxes()["hand"])
    else:
        bottom = CAPSULE_PALM_Z + CAPSULE_PALM_HALF_Z
    return TCP_OFFSET - bottom


def build_model(arm: str = DEFAULT_ARM):
    """Compile the scene. Returns (MjModel, SceneInfo)."""
    import mujoco

    if _check_arm(arm) == "panda":
        model = copy.copy(_panda_model())
    else:
        model = mujoco.MjModel.from_xml_string(scene_xml(arm))
    jadr = lambda name: model.jnt_qposadr[model.joint(name).id]  # noqa: E731
    vadr = lambda name: model.jnt_dofadr[model.joint(name).id]  # noqa: E731
    info = SceneInfo(
        arm_qpos=slice(jadr("joint1"), jadr("joint1") + 7),
        finger_qpos=slice(jadr("finger_left"), jadr("finger_left") + 2),
        cube_qpos=slice(jadr("cube"), jadr("cube") + 7),
        arm_qvel=slice(vadr("joint1"), vadr("joint1") + 7),
        cube_qvel=slice(vadr("cube"), vadr("cube") + 6),
    )
    return model, info


# ------------------------------------------------------------------------------------------ arm="panda"
# Collision bits of arm="panda": arm links carry bit 2 (contype) and only the table and the cupboard
# accept it (conaffinity 3), so arm-cube, arm-hand and arm-arm contacts are never even tested.
ARM_CONTYPE, FURNITURE_CONAFFINITY = 2, 3
_Z, _Y = (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)
_DIAG = (0.70710678, 0.70710678, 0.0)
# Lines (point, direction) in each link's frame along which capsules are fitted to the package's
# collision meshes: the link's own joint axis and its child's, plus the forearm's upper tube (link5)
# and the flange's side housing (link7).
CAPSULE_AXES = {
    "link1": [((0, 0, 0), _Z), ((0, 0, 0), _Y)],
    "link2": [((0, 0, 0), _Z), ((0, -0.316, 0), _Y)],
    "link3": [((0, 0, 0), _Z), ((0.0825, 0, 0), _Y)],
    "link4": [((0, 0, 0), _Z), ((-0.0825, 0.384, 0), _Y)],
    "link5": [((0, 0, 0), _Z), ((0, 0.06, 0), _Z), ((0, 0, 0), _Y)],
    "link6": [((0, 0, 0), _Z), ((0.088, 0, 0), _Y)],
    "link7": [((0, 0, 0), _Z), ((0, 0, 0.07), _DIAG)],
}


def _check_arm(arm: str) -> str:
    if arm not in ARMS:
        where = f" (from the environment variable {ARM_ENV})" if arm == os.environ.get(ARM_ENV) else ""
        raise ConfigError(f"arm must be one of {', '.join(ARMS)}, got {arm!r}{where}")
    return arm


def panda_capsules(root=None) -> dict[str, list[tuple[np.ndarray, np.ndarray, float]]]:
    """{link: [(start, end, radius), ...]} fitted to the package's collision meshes (link frames)."""
    from prism.sim import panda_assets as pa

    root = pa.asset_dir(root)
    return {link: pa.fit_capsules(pa.read_stl(root / "meshes" / pa.COLLISION_MESHES[f"panda_{link}_col"]),
                                  [(np.array(p, float), np.array(u, float)) for p, u in axes])
            for link, axes in CAPSULE_AXES.items()}


@functools.lru_cache(maxsize=1)
def _panda_parts() -> dict[str, str]:
    """The XML pieces of arm="panda": the package's visual meshes on PRISM's chain (the package's
    link frames coincide with PRISM's up to joint-zero offsets, so each mesh keeps the package's
    identity pose), arm-link capsules that collide with the furniture only, and two more cameras."""
    from prism.sim import panda_assets as pa

    pa.asset_dir()  # a clear error before anything else when the package is missing
    f4 = lambda v: " ".join(f"{c:.4f}" for c in v)  # noqa: E731
    links = {}
    for link in ("link0", *CAPSULE_AXES):
        geoms = [f'<geom class="panda_visual" mesh="panda_{link}"/>']
        for k, (a, b, r) in enumerate(panda_capsules().get(link, [])):
            geoms.append(f'<geom name="{link}_col{k}" class="arm_col" fromto="{f4(a)} {f4(b)}" size="{r:.4f}"/>')
        links[link] = "\n        ".join(geoms)
    links.update(_panda_hand_geoms(f4))
    assets = "".join(f'\n    <mesh name="{name}" file="{pa.asset_file(f)}"/>' for name, f in pa.VISUAL_MESHES.items())
    assets += ('\n    <material name="panda_white" rgba="0.95 0.99 0.92 1" specular="0.4" shininess="0.4"/>')
    return {
        "model": "_panda",
        "comment": (f"\n  <!-- arm meshes: {pa.DIST}=={pa.PINNED_VERSION} ({pa.ASSET_SUBDIR}), visual meshes "
                    f"vertex-clustered to {pa.VISUAL_CELL * 1000:g} mm -->"),
        "defaults": ('\n    <default class="panda_visual"><geom type="mesh" contype="0" conaffinity="0" group="1" '
                     'material="panda_white"/></default>'
                     f'\n    <default class="arm_col"><geom type="capsule" contype="{ARM_CONTYPE}" conaffinity="0" '
                     'group="3" rgba="0.5 0.6 0.7 0.4"/></default>'
                     '\n    <default class="hand_col"><geom type="box" group="3" rgba="0.5 0.6 0.7 0.4"/></default>'),
        "assets": assets,
        "collide": f' conaffinity="{FURNITURE_CONAFFINITY}"',
        "cameras": (f'\n    <camera name="front34" {_look_at((1.35, -0.95, 1.05), (0.30, 0.12, 0.22))}/>'
                    f'\n    <camera name="pad" {_look_at((0.40, -0.02, 0.17), (0.25, 0.28, 0.02))}/>'),
        "links": links,
        # a spotlight high above the table's far corner: the arm's and the cupboard's shadows fall away
        # from the pad, and the shadow map covers the workspace only (sharp at 1024 texels); a headlight
        # fills what the spot leaves dark (the cupboard's inside)
        "light": (f'<light name="key" pos="{f4(KEY_LIGHT)}" {_aim(KEY_LIGHT, (0.35, 0.1, 0.0))} mode="fixed" '
                  'cutoff="40" exponent="2" diffuse="0.75 0.75 0.72" specular="0.2 0.2 0.2" castshadow="true"/>'),
        "shadowsize": "1024",
        "headlight": '<headlight ambient="0.25 0.25 0.25" diffuse="0.35 0.35 0.35" specular="0.05 0.05 0.05"/>',
        "pad_rgba": "0.05 0.85 0.25 1",
        "cupboard_rgba": "0.72 0.52 0.32 1",
    }


KEY_LIGHT = (1.0, 0.6, 2.4)

# The hand collides as two boxes fitted to its collision mesh above the flange (z >= 0; the flange
# sits in link7's capsules; the hand narrows towards the fingers), each finger as two boxes (its base
# and its tip) kept behind its pad (y >= the pad's outer face), so a grasped cube touches the pads only.
# The hand's boxes collide with everything the pads do; the fingers' with the furniture only (like the
# arm's capsules): the cube sits between the fingers in every grasp, and testing it against boxes it
# cannot reach past the pads would slow every physics step.
HAND_BANDS = ((0.0, 0.033), (0.033, 0.07))
PAD_OUTER_Y = 0.008
FINGER_BANDS = ((0.0, 0.03), (0.03, 0.06))


def panda_hand_boxes(root=None) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
    """{"hand": [(centre, half)], "finger": [...]} in the hand's / the left finger's frame."""
    from prism.sim import panda_assets as pa

    root = pa.asset_dir(root)
    hand = pa.surface_points(pa.read_stl(root / "meshes" / "collision" / "hand.stl"))
    finger = pa.surface_points(pa.read_stl(root / "meshes" / "collision" / "finger.stl"))
    inf = np.inf
    return {"hand": [pa.fit_box(hand, lo=(-inf, -inf, z0), hi=(inf, inf, z1)) for z0, z1 in HAND_BANDS],
            "finger": [pa.fit_box(finger, lo=(-inf, PAD_OUTER_Y, z0), hi=(inf, inf, z1)) for z0, z1 in FINGER_BANDS]}


def _panda_hand_geoms(f4) -> dict[str, str]:
    boxes = panda_hand_boxes()
    out = {"hand_col": '<geom class="panda_visual" mesh="panda_hand"/>' + "".join(
        f'\n                      <geom name="hand_col{k}" class="hand_col" pos="{f4(c)}" size="{f4(h)}"/>'
        for k, (c, h) in enumerate(boxes["hand"]))}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        mirror = np.array([sign, sign, 1.0])  # the right finger is the left one turned about z
        out[f"{side}_finger_col"] = "".join(
            f'\n                        <geom name="{side}_finger_col{k}" class="arm_col" type="box" pos="{f4(c * mirror)}" size="{f4(h)}"/>'
            for k, (c, h) in enumerate(boxes["finger"]))
    return out


@functools.lru_cache(maxsize=1)
def _panda_model():
    """The compiled arm="panda" scene, once per process (its meshes take seconds to compile)."""
    import mujoco

    from prism.sim import panda_assets as pa

    model = mujoco.MjModel.from_xml_string(scene_xml("panda"), pa.mesh_assets())
    pa.check_chain(model)
    return model
