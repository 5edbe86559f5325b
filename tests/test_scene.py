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


def test_the_sky_texture_changes_no_physics_and_no_visible_pixel():
    """The skybox's gradient is built at SKY_TEXTURE_PX per face (cheap to compile): the physics
    never reads it (the same steps, bit for bit) and a GL render is within 1/255 of a 256 px sky."""
    sc = scene.build_scene(objects.make_shape("box", {"x": 0.05, "y": 0.04, "z": 0.06}, np.random.default_rng(0)))
    big = sc.spec.copy()
    big.texture("sky").width = big.texture("sky").height = 256
    m_big = big.compile()
    assert sc.model.tex_width[0] == scene.SKY_TEXTURE_PX < m_big.tex_width[0] == 256
    d, d_big = sc.new_data(), mujoco.MjData(m_big)
    d_big.qpos[:], d_big.ctrl[:] = d.qpos, d.ctrl
    for _ in range(200):
        mujoco.mj_step(sc.model, d)
        mujoco.mj_step(m_big, d_big)
    assert d.qpos.tobytes() == d_big.qpos.tobytes() and d.qvel.tobytes() == d_big.qvel.tobytes()
    images = []
    for m, dd in ((sc.model, d), (m_big, d_big)):
        with mujoco.Renderer(m, 240, 320) as r:
            r.update_scene(dd, camera="side")
            images.append(r.render().astype(int))
    assert np.abs(images[0] - images[1]).max() <= 1


def test_mujoco_warnings_are_counted_and_logged_not_printed(capfd, caplog):
    """A MuJoCo warning (here a non-finite velocity) is counted in ``MjData.warning``, which the
    episode's honesty check reads, and its text goes to the package's logger, not to standard error
    where it would land in whichever report ran the worker."""
    import logging

    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body>"
                                       "</worldbody></mujoco>")
    d = mujoco.MjData(m)
    d.qvel[0] = np.inf
    with caplog.at_level(logging.INFO, logger=scene.MUJOCO_LOG.name):
        mujoco.mj_step(m, d)
    assert d.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number == 1
    assert any("QVEL" in r.getMessage() for r in caplog.records if r.name == scene.MUJOCO_LOG.name)
    assert "QVEL" not in capfd.readouterr().err
    assert mujoco.get_mju_user_warning() is scene.log_mujoco_warning
