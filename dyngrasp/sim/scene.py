"""Scene assembly with ``mujoco.MjSpec``: table, overhead depth camera, hand, object.

World frame: the table top is the plane z = 0, its centre at the origin; +z up.
The overhead camera looks straight down at the table centre. The hand is carried
by the arm of :mod:`dyngrasp.sim.arm`: six force-limited, compliant servo joints that stand
in for the Kinova Gen3 at the wrist (see ``assets/hand/README.md``, section "Arm").
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from dyngrasp.sim import arm as arm_mod
from dyngrasp.sim import hand as hand_mod
from dyngrasp.sim.geometry import yaw_quat
from dyngrasp.sim.objects import ObjectModel
from dyngrasp.infra.paths import HAND_XML

MUJOCO_LOG = logging.getLogger("dyngrasp.mujoco")
"""Where MuJoCo's own warning texts go (level INFO). MuJoCo counts every warning in
``MjData.warning``; the episode's honesty check reads those counts and reports the episode as
``unstable_simulation`` with the warning's name (:mod:`dyngrasp.sim.episode.cpu`), and the stages
report how many episodes that was. Printed by MuJoCo to the process's standard error instead, the
text of the first warning of each data reaches whichever report runs the worker, without the
episode it belongs to."""


def log_mujoco_warning(text: str) -> None:
    """MuJoCo's warning handler of this package (:data:`MUJOCO_LOG`)."""
    MUJOCO_LOG.info("MuJoCo: %s", text.strip())


mujoco.set_mju_user_warning(log_mujoco_warning)  # every process that builds a scene imports this module

HAND_PARK_POS = np.array([-0.32, 0.0, 0.25])
"""Where the hand waits while the depth image is taken: outside the camera's view."""

SCENE_ARM_XML = HAND_XML.parent / "scene_arm.xml"
"""The exported scene as simulated, arm included (written by :func:`export_scene_xml`)."""

SKY_TEXTURE_PX = 32
"""Side of each face of the skybox's gradient texture [px]. Only GL renders show it (the depth
camera casts rays; the physics never reads a texture). MuJoCo builds the texture on every
compile: at 256 px a face that took 7 ms of each scene's 9 ms compile; the linear gradient
sampled at 32 px renders within 1/255 of it in every pixel (tests/test_scene.py)."""

# contype/conaffinity bits: the hand (2/1) collides with world and objects (1/3), not itself
WORLD_CONTYPE, WORLD_CONAFFINITY = 1, 3


@dataclass(frozen=True)
class CameraConfig:
    """The overhead depth camera (a pinhole looking straight down at the table centre)."""

    height: float = 0.5  # m above the table top
    fovy_deg: float = 27.0  # vertical field of view
    width: int = 320  # native resolution, pooled 10x to 32 x 24
    height_px: int = 240

    def __post_init__(self):
        if not (0.1 <= self.height <= 3.0):
            raise ValueError(f"camera height {self.height} m outside [0.1, 3] m")
        if not (5.0 <= self.fovy_deg <= 120.0):
            raise ValueError(f"camera fovy {self.fovy_deg} deg outside [5, 120] deg")
        if self.width <= 0 or self.height_px <= 0:
            raise ValueError("camera resolution must be positive")

    @property
    def focal_px(self) -> float:
        return (self.height_px / 2) / np.tan(np.deg2rad(self.fovy_deg) / 2)


@dataclass(frozen=True)
class SceneConfig:
    table_half_size: tuple[float, float] = (0.4, 0.4)
    table_friction: float = 0.5
    object_friction: float = 0.7
    camera: CameraConfig = field(default_factory=CameraConfig)
    timestep: float | None = None  # None: the hand model's
    arm: arm_mod.ArmConfig = field(default_factory=arm_mod.ArmConfig)

    @classmethod
    def from_params(cls, params: dict) -> "SceneConfig":
        """The scene of params ``scene`` (table and object friction, the overhead camera)."""
        sc = params["scene"]
        return cls(table_friction=float(sc["table_friction"]), object_friction=float(sc["object_friction"]),
                   camera=CameraConfig(height=float(sc["camera_height_m"]), fovy_deg=float(sc["camera_fovy_deg"])))


@dataclass
class Scene:
    """A compiled scene and the objects it holds."""

    model: mujoco.MjModel
    spec: mujoco.MjSpec
    config: SceneConfig
    obj: ObjectModel | None

    def new_data(self) -> mujoco.MjData:
        """Fresh data with the hand parked and the arm holding it there."""
        data = mujoco.MjData(self.model)
        arm_mod.Arm(self.model).hold(data)
        mujoco.mj_forward(self.model, data)
        return data


def _add_object(spec: mujoco.MjSpec, obj: ObjectModel, pos_xy, yaw: float, friction: float) -> None:
    body = spec.worldbody.add_body(name="object", pos=[float(pos_xy[0]), float(pos_xy[1]), 0.0],
                                   quat=yaw_quat(yaw))
    body.add_freejoint(name="object")
    body.explicitinertial = True
    body.mass = obj.mass
    body.ipos = obj.com
    I = obj.inertia
    body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
    # visual: the surface mesh (what the depth camera sees), group 2
    spec.add_mesh(name="object_visual", uservert=obj.mesh.vertices.astype(np.float32).ravel().tolist(),
                  userface=obj.mesh.faces.astype(np.int32).ravel().tolist())
    body.add_geom(name="object_visual", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="object_visual",
                  group=2, contype=0, conaffinity=0, density=0, rgba=[0.85, 0.45, 0.2, 1])
    types = {"box": mujoco.mjtGeom.mjGEOM_BOX, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
             "sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
             "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID}
    for i, g in enumerate(obj.geoms):
        kw = dict(name=f"object_collision_{i}", group=3, contype=WORLD_CONTYPE,
                  conaffinity=WORLD_CONAFFINITY, condim=6, friction=[friction, 0.005, 0.0002],
                  density=0, rgba=[0.2, 0.6, 0.9, 0.5], solref=[0.004, 1], solimp=[0.95, 0.99, 0.001, 0.5, 2])
        if g.kind == "mesh":
            mname = f"object_hull_{i}"
            spec.add_mesh(name=mname, uservert=g.vertices.astype(np.float32).ravel().tolist(),
                          userface=g.faces.astype(np.int32).ravel().tolist())
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mname, **kw)
        else:
            size = np.zeros(3)
            size[:len(g.size)] = g.size
            body.add_geom(type=types[g.kind], size=size, pos=g.pos, quat=g.quat, **kw)


def build_scene(obj: ObjectModel | None = None, pos_xy=(0.0, 0.0), yaw: float = 0.0,
                config: SceneConfig | None = None) -> Scene:
    """Assemble table, camera, light, the hand on its arm and optionally an object.

    The object is placed in its resting pose with its footprint centre at
    ``pos_xy`` (m, world) and rotated by ``yaw`` (rad) about the vertical.
    """
    config = config or SceneConfig()
    spec = hand_mod.hand_spec()
    spec.modelname = "dyngrasp_scene"
    if config.timestep is not None:
        if not (0 < config.timestep <= 0.01):
            raise ValueError(f"timestep {config.timestep} s outside (0, 0.01] s")
        spec.option.timestep = config.timestep
    spec.visual.global_.offwidth = max(640, config.camera.width)
    spec.visual.global_.offheight = max(480, config.camera.height_px)
    spec.visual.map.znear = 0.01
    spec.stat.extent = 1.0
    spec.stat.center = [0, 0, 0.1]

    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.75, 0.82, 0.9],
                     rgb2=[0.3, 0.35, 0.42], width=SKY_TEXTURE_PX, height=SKY_TEXTURE_PX)
    wb = spec.worldbody
    hx, hy = config.table_half_size
    wb.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, 0.02], pos=[0, 0, -0.02],
                contype=WORLD_CONTYPE, conaffinity=WORLD_CONAFFINITY, condim=3,
                friction=[config.table_friction, 0.005, 0.0001], rgba=[0.55, 0.5, 0.45, 1],
                solref=[0.004, 1], solimp=[0.95, 0.99, 0.001, 0.5, 2])
    wb.add_light(name="top", pos=[0, -0.3, 1.2], dir=[0, 0.25, -1], diffuse=[0.8, 0.8, 0.8])
    wb.add_light(name="fill", pos=[0.6, 0.6, 0.8], dir=[-0.5, -0.5, -0.6], diffuse=[0.3, 0.3, 0.3])
    cam = config.camera
    wb.add_camera(name="overhead", pos=[0, 0, cam.height], quat=[1, 0, 0, 0], fovy=cam.fovy_deg)
    wb.add_camera(name="side", pos=[0.45, -0.45, 0.35], xyaxes=[1, 1, 0, -0.35, 0.35, 0.87], fovy=45)

    # the arm carries the hand: six compliant, force-limited servo joints at the wrist
    arm_mod.add_arm(spec, HAND_PARK_POS, config.arm)

    if obj is not None:
        _add_object(spec, obj, pos_xy, yaw, config.object_friction)
    model = spec.compile()
    return Scene(model=model, spec=spec, config=config, obj=obj)


_EXPORT_COMMENT = (" The scene as simulated: hand (hand.xml), the arm added by dyngrasp.sim.arm.add_arm, table,"
                   " lights and cameras, exported from dyngrasp.sim.scene.build_scene. Generated: do not edit;"
                   " regenerate with `python -m dyngrasp.sim.scene`. ")


def scene_xml(obj: ObjectModel | None = None, pos_xy=(0.0, 0.0), yaw: float = 0.0,
              config: SceneConfig | None = None) -> str:
    """The MJCF text of the scene that :func:`build_scene` compiles with the same arguments.

    Args:
        obj: Object to place in the scene, or ``None`` (the default) for the bare scene.
        pos_xy: Footprint centre of the object (m, world), as in :func:`build_scene`.
        yaw: Object rotation about the vertical (rad), as in :func:`build_scene`.
        config: Scene configuration; ``None`` for the default :class:`SceneConfig`.

    Returns:
        The XML written by ``MjSpec.to_xml`` (MuJoCo's own float precision, about 6
        significant digits) with a header comment saying it is generated. The hand has no
        mesh files and an object's meshes are inline vertices, so the text references no
        file and loads from any folder.
    """
    spec = build_scene(obj, pos_xy, yaw, config).spec
    spec.comment = _EXPORT_COMMENT
    return spec.to_xml()


def export_scene_xml(path: str | Path | None = None, obj: ObjectModel | None = None,
                     config: SceneConfig | None = None) -> Path:
    """Write the simulated scene (hand on its arm, table, lights, cameras) as an MJCF file.

    The file can be opened with ``python -m mujoco.viewer --mjcf assets/hand/scene_arm.xml``;
    ``build_scene`` itself is unchanged (the pipeline still assembles its scenes in code).
    Regenerate the committed file with ``python -m dyngrasp.sim.scene``.

    Args:
        path: Where to write; ``None`` for :data:`SCENE_ARM_XML` (``assets/hand/scene_arm.xml``).
        obj: Object to include, or ``None`` (the default) for the scene without an object.
        config: Scene configuration; ``None`` for the default :class:`SceneConfig`.

    Returns:
        The path written.
    """
    path = Path(path) if path is not None else SCENE_ARM_XML
    path.write_text(scene_xml(obj, config=config), encoding="utf-8")
    return path


def set_wrist_pose(model: mujoco.MjModel, data: mujoco.MjData, pos, quat=(1.0, 0, 0, 0),
                   teleport: bool = False) -> None:
    """Command the wrist (the arm's servo targets) to ``pos`` (m) and ``quat`` (w, x, y, z).

    With ``teleport`` the hand itself is put there at once, at rest (no dynamics), e.g. to
    start an episode with the hand already in place.
    """
    arm = arm_mod.Arm(model)
    q = arm_mod.joint_values(pos, quat)
    if teleport:
        arm.teleport(data, q)
        mujoco.mj_forward(model, data)
    else:
        arm.command(data, q)


def random_placement(rng: np.random.Generator, workspace_half: float) -> tuple[np.ndarray, float]:
    """Footprint centre uniform in [-w, w]^2 (m) and yaw uniform in [-pi, pi) (rad)."""
    xy = rng.uniform(-workspace_half, workspace_half, size=2)
    yaw = float(rng.uniform(-np.pi, np.pi))
    return xy, yaw


def settle(scene: Scene, data: mujoco.MjData, seconds: float) -> None:
    """Let the object come to rest on the table (the hand stays parked)."""
    for _ in range(int(round(seconds / scene.model.opt.timestep))):
        mujoco.mj_step(scene.model, data)


if __name__ == "__main__":  # python -m dyngrasp.sim.scene: regenerate assets/hand/scene_arm.xml
    print(f"wrote {export_scene_xml()}")
