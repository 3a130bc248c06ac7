"""What ``--render`` draws: a walker stays in every frame of the strip."""

import numpy as np

import envs  # first: it picks MuJoCo's headless GL backend before mujoco loads one
from isl_jax import replay


def test_the_camera_follows_a_walker_out_of_its_start():
    import mujoco

    env = envs.make("hopper")
    model = env.sys.mj_model
    qpos = np.tile(model.qpos0, (4, 1))
    qpos[:, 0] = [0.0, 5.0, 15.0, 30.0]  # rootx: 30 m down the track by the last frame
    episode = {"env": env, "qpos": qpos, "dt": env.dt}
    images = replay.render_frames(episode, range(4), 64, 48, segmentation=True)
    robot = model.geom_bodyid > 0  # the floor is the world body's
    for img in images:
        ids, types = img[..., 0], img[..., 1]
        seen = ids[(types == mujoco.mjtObj.mjOBJ_GEOM) & (ids >= 0)]
        assert robot[seen].sum() > 20  # some of the hopper's pixels in each frame
