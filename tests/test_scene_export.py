"""assets/hand/scene_arm.xml: the simulated scene (arm included) as a committed MJCF file."""
import re

import mujoco
import numpy as np

from dyngrasp.sim import arm, scene


def _names(model, objtype, n):
    return [mujoco.mj_id2name(model, objtype, i) for i in range(n)]


def test_exported_scene_compiles_like_build_scene():
    assert scene.SCENE_ARM_XML.is_file(), "regenerate with `python -m dyngrasp.sim.scene`"
    exported = mujoco.MjModel.from_xml_path(str(scene.SCENE_ARM_XML))
    built = scene.build_scene(None).model  # the export has no object either
    for size in ("nq", "nv", "nu", "na", "ngeom", "nbody", "njnt", "ntendon", "nsite", "ncam", "nlight",
                 "nmesh"):
        assert getattr(exported, size) == getattr(built, size), size
    for objtype, n in ((mujoco.mjtObj.mjOBJ_JOINT, built.njnt), (mujoco.mjtObj.mjOBJ_ACTUATOR, built.nu),
                       (mujoco.mjtObj.mjOBJ_BODY, built.nbody), (mujoco.mjtObj.mjOBJ_GEOM, built.ngeom),
                       (mujoco.mjtObj.mjOBJ_TENDON, built.ntendon), (mujoco.mjtObj.mjOBJ_CAMERA, built.ncam)):
        assert _names(exported, objtype, n) == _names(built, objtype, n), objtype
    assert set(arm.ARM_JOINTS) <= set(_names(exported, mujoco.mjtObj.mjOBJ_JOINT, exported.njnt))
    # the physics is the same up to the XML's float precision (about 6 significant digits)
    for field in ("qpos0", "body_mass", "body_inertia", "geom_size", "geom_friction", "jnt_stiffness",
                  "dof_armature", "actuator_gainprm", "actuator_biasprm", "actuator_forcerange",
                  "tendon_length0"):
        np.testing.assert_allclose(getattr(exported, field), getattr(built, field), rtol=1e-5, atol=1e-6,
                                   err_msg=field)
    assert exported.opt.timestep == built.opt.timestep
    assert exported.opt.integrator == built.opt.integrator
    assert exported.opt.cone == built.opt.cone


def test_exported_scene_references_no_missing_file():
    text = scene.SCENE_ARM_XML.read_text(encoding="utf-8")
    for ref in re.findall(r'\bfile="([^"]+)"', text):  # none today; any added must resolve from assets/hand/
        assert (scene.SCENE_ARM_XML.parent / ref).is_file(), ref


def test_committed_scene_is_current(tmp_path):
    fresh = scene.export_scene_xml(tmp_path / "scene_arm.xml")
    assert fresh.read_bytes() == scene.SCENE_ARM_XML.read_bytes(), (
        "assets/hand/scene_arm.xml is stale: regenerate with `python -m dyngrasp.sim.scene`")
