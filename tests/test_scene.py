import mujoco
import numpy as np
import pytest

from dyngrasp.sim import arm, objects, scene


def test_scene_contents(rng):
    obj = objects.random_training_object(rng, kind="prism")
    sc = scene.build_scene(obj, pos_xy=(0.02, -0.03), yaw=0.5)
    m = sc.model
    for name in ("table",):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name) >= 0
    for name in ("overhead", "side"):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, name) >= 0
    for j in arm.ARM_JOINTS:  # the arm carries the hand: one servo per arm joint
        assert m.actuator(j).trnid[0] == m.joint(j).id
    d = sc.new_data()
    # the overhead camera looks straight down
    np.testing.assert_allclose(d.cam("overhead").xmat.reshape(3, 3)[:, 2], [0, 0, 1], atol=1e-12)
    # object resting on the table at the requested place
    assert d.body("object").xpos[:2] == pytest.approx([0.02, -0.03])
    # no collision geom is visible to the renderer's default groups
    for i in range(m.ngeom):
        if m.geom_contype[i] or m.geom_conaffinity[i]:
            assert m.geom_group[i] in (0, 3)


def test_wrist_follows_command():
    sc = scene.build_scene(None)
    m, d = sc.model, sc.new_data()
    scene.set_wrist_pose(m, d, [0.0, 0.0, 0.2], teleport=True)
    quat = np.array([np.cos(0.2), 0, np.sin(0.2), 0])
    scene.set_wrist_pose(m, d, [0.05, -0.02, 0.15], quat)
    for _ in range(500):
        mujoco.mj_step(m, d)
    np.testing.assert_allclose(d.body("hand").xpos, [0.05, -0.02, 0.15], atol=1e-3)
    assert abs(float(d.body("hand").xquat @ quat)) > 0.9999


def test_bad_timestep():
    with pytest.raises(ValueError, match="timestep"):
        scene.build_scene(None, config=scene.SceneConfig(timestep=0.1))
