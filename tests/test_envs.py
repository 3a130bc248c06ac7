"""The env registry and the MJX evaluation engine on every paper task."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

import envs
import isl_jax as isl
from envs.swimmer import XML as SWIMMER_XML
from isl_jax import rollout

# The paper's table of observation / action sizes.
SIZES = {
    "halfcheetah": (17, 6),
    "swimmer": (8, 2),
    "hopper": (11, 3),
    "ant": (27, 8),
    "walker2d": (17, 6),
    "reacher": (11, 2),
}


@pytest.mark.parametrize("name", list(SIZES))
def test_every_task_evaluates_a_population_through_one_code_path(name, evaluator):
    evaluate, policy, env = evaluator(name)
    assert (envs.observation_size(env), env.action_size) == SIZES[name]
    theta = jax.random.normal(jax.random.key(0), (4, policy.dim))
    returns, steps = evaluate(jax.random.key(1), theta)
    assert returns.shape == (4,) and steps.shape == (4,)
    assert np.all(np.isfinite(np.asarray(returns)))
    assert np.all((np.asarray(steps) >= 1) & (np.asarray(steps) <= 50))


def test_unknown_env_names_the_valid_ones():
    with pytest.raises(envs.UnknownEnvError, match="valid: halfcheetah, swimmer, hopper"):
        envs.make("cheetah")


def test_names_start_with_the_paper_tasks():
    names = envs.names()
    assert names[:6] == ["halfcheetah", "swimmer", "hopper", "ant", "walker2d", "reacher"]
    # Then everything else make() accepts, once each and sorted: brax's tasks and ours.
    assert len(set(names)) == len(names) and names[6:] == sorted(names[6:])
    assert {"humanoid", "point", "ur3_pick_place", "ur3_pick_place_kinematic"} <= set(names[6:])
    assert "fast" not in names  # brax's test stub


def test_solver_presets_and_overrides():
    fast = envs.solver_settings(envs.make("halfcheetah", solver_preset="fast"))
    assert fast == {"solver": "newton", "iterations": 1, "ls_iterations": 4, "eulerdamp": False}
    shipped = envs.solver_settings(envs.make("halfcheetah", solver_preset="brax"))
    assert shipped["iterations"] == 4 and shipped["ls_iterations"] == 50
    assert envs.solver_settings(envs.make("reacher", solver_preset="brax"))["iterations"] == 100
    custom = envs.solver_settings(envs.make("hopper", iterations=3, eulerdamp=True))
    assert custom["iterations"] == 3 and custom["eulerdamp"] and custom["ls_iterations"] == 4
    with pytest.raises(ValueError, match="preset"):
        envs.make("hopper", solver_preset="quick")
    with pytest.raises(ValueError, match="iterations"):
        envs.make("hopper", iterations=0)


def test_done_agents_add_no_reward_and_no_steps(evaluator):
    # The engine's masking on point (pure JAX; its episodes end when the point leaves its square):
    # if nothing is added after done, an agent that is done within 50 steps has the same return
    # and step count for horizons 50 and 100.
    short, policy, _ = evaluator("point")
    long, _, _ = evaluator("point", episode_length=100)
    theta = jax.random.normal(jax.random.key(4), (6, policy.dim))
    r50, s50 = (np.asarray(x) for x in short(jax.random.key(5), theta))
    r100, s100 = (np.asarray(x) for x in long(jax.random.key(5), theta))
    fell = s50 < 50
    assert fell.any() and not fell.all(), s50
    np.testing.assert_array_equal(s100[fell], s50[fell])
    np.testing.assert_allclose(r100[fell], r50[fell], rtol=1e-6)
    assert np.all(s100[~fell] >= 50) and (s100[~fell] > 50).any()


@pytest.mark.parametrize(
    "variant, rtol",
    # 7-step blocks overrun T = 50: masked; an unroll of 4 leaves a remainder of T = 50 too.
    [({"chunk_size": 2}, 1e-5), ({"exit_check": 7}, 1e-6), ({"unroll": 4}, 1e-5)],
    ids=["chunked", "early_exit", "unrolled"],
)
def test_chunked_early_exit_and_unrolled_evaluation_equal_the_plain_one(evaluator, variant, rtol):
    """The rollout engine's plumbing on point (pure JAX, whose episodes end when the point leaves
    its square): agent blocks, early exit and unrolled time loops change nothing."""
    whole, policy, _ = evaluator("point")
    other, _, _ = evaluator("point", **variant)
    theta = jax.random.normal(jax.random.key(4), (6, policy.dim))
    r1, s1 = whole(jax.random.key(5), theta)
    r2, s2 = other(jax.random.key(5), theta)
    s1 = np.asarray(s1)
    assert (s1 < 50).any() and (s1 == 50).any(), s1  # episodes of different lengths
    np.testing.assert_array_equal(s1, s2)
    np.testing.assert_allclose(r1, r2, rtol=rtol, atol=rtol)


def test_early_exit_blocks_the_time_loop_only_when_a_block_is_shorter_than_the_episode(evaluator):
    # A block as long as the episode could only stop at its end: it is the plain scan.
    _, _, env = evaluator("reacher")
    T = 50

    def time_loops(exit_check):
        cfg = rollout.RolloutConfig(episode_length=T, exit_check=exit_check)
        policy = rollout.policy_for(env, cfg)
        jaxpr = jax.make_jaxpr(lambda k, th: rollout.episode(k, th, env, policy, cfg))(
            jax.random.key(0), jnp.zeros(policy.dim)
        )
        return [e.primitive.name for e in jaxpr.jaxpr.eqns if e.primitive.name in ("scan", "while")]

    assert "while" in time_loops(7)
    assert time_loops(T) == time_loops(T + 10) == time_loops(None)
    assert "while" not in time_loops(None)


def test_test_mask_rows_act_like_test_episodes_and_the_rest_like_training(evaluator):
    """Batched test episodes (``test_mask``, ISLConfig.test_overlap): masked rows equal the
    deterministic evaluator's, the others the stochastic one's, for the same keys."""
    stochastic, policy, env = evaluator("point")
    deterministic, _, _ = evaluator("point", deterministic=True)
    mixed = jax.jit(rollout.fitness_fn(env, rollout.RolloutConfig(episode_length=50)))
    theta = 0.3 * jax.random.normal(jax.random.key(8), (6, policy.dim))
    mask = jnp.array([False, True, False, False, True, True])
    r_mixed, _ = mixed(jax.random.key(9), theta, test_mask=mask)
    r_stoch, _ = stochastic(jax.random.key(9), theta)
    r_det, _ = deterministic(jax.random.key(9), theta)
    np.testing.assert_allclose(r_mixed, np.where(mask, r_det, r_stoch), rtol=1e-5, atol=1e-5)
    assert not np.allclose(r_det, r_stoch, rtol=1e-3)  # the mask matters


def test_evaluate_refuses_a_wrong_parameter_count():
    env = envs.make("reacher")
    with pytest.raises(ValueError, match="parameters per agent"):
        rollout.evaluate(jax.random.key(0), jnp.zeros((2, 3)), env, rollout.RolloutConfig(10))


def _wave(t):
    """A travelling-wave gait: the rear joint lags the front one."""
    return np.stack([np.sin(0.2 * t), np.sin(0.2 * t - 1.0)], axis=-1)


def test_swimmer_mjx_matches_mujoco_c_on_a_travelling_wave():
    steps = 200
    model = mujoco.MjModel.from_xml_path(str(SWIMMER_XML))
    data = mujoco.MjData(model)
    expected = 0.0
    for t in range(steps):
        action, x0 = _wave(t), data.qpos[0]
        data.ctrl[:] = action
        for _ in range(4):
            mujoco.mj_step(model, data)
        expected += (data.qpos[0] - x0) / (4 * model.opt.timestep) - 1e-4 * np.sum(action**2)

    # The same solver settings on both sides (the XML's): the wave drives the joints into
    # their +-100 degree limits, so the constraint solver matters.
    env = envs.make("swimmer", solver_preset="brax")
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4

    def mjx_return():
        pipeline = env.pipeline_init(env.sys.qpos0, jnp.zeros(env.sys.nv))
        state = env.reset(jax.random.key(0)).replace(pipeline_state=pipeline)

        def body(state, action):
            state = env.step(state, action)
            return state, state.reward

        return jax.lax.scan(body, state, jnp.asarray(_wave(np.arange(steps)), jnp.float32))[1].sum()

    got = float(jax.jit(mjx_return)())
    assert expected > 20.0  # the gait really swims forward
    assert got == pytest.approx(expected, rel=1e-3)


def test_swimmer_random_policy_earns_about_zero():
    env = envs.make("swimmer")

    def random_return(key):
        k_reset, k_act = jax.random.split(key)
        state = env.reset(k_reset)
        actions = jax.random.uniform(k_act, (300, 2), minval=-1.0, maxval=1.0)

        def body(state, action):
            state = env.step(state, action)
            return state, state.reward

        return jax.lax.scan(body, state, actions)[1].sum()

    keys = jax.random.split(jax.random.key(6), 32)
    returns = np.asarray(jax.jit(jax.vmap(random_return))(keys))
    # MuJoCo C gives a random policy 0.0 +- 7 over 300 steps (reset noise makes it glide a
    # little either way); the travelling wave above earns > 20 in 200 steps.
    assert np.all(np.isfinite(returns))
    assert abs(returns.mean()) < 4.0
    assert returns.std() < 15.0


def test_isl_improves_reacher_over_its_initial_best():
    env = envs.make("reacher")
    rcfg = rollout.RolloutConfig(episode_length=50)
    policy = rollout.policy_for(env, rcfg)
    cfg = isl.ISLConfig(pop_size=10, max_env_steps=30 * 800, test_episodes=5)
    state = isl.init(jax.random.key(0), policy.template, cfg)
    run = jax.jit(
        lambda key, state: isl.evolve(
            key, state, rollout.fitness_fn(env, rcfg), cfg, 30, rollout.test_fn(env, rcfg)
        )
    )
    state, metrics = run(jax.random.key(1), state)
    best = np.asarray(metrics["best_test_fitness"])
    assert best[-1] > best[0] + 1.0, best
    assert int(state.generation) == 30



def test_making_tasks_in_a_fresh_process_prints_nothing():
    """A library user's ``envs.make`` prints neither mujoco.mjx's optional Warp import messages nor MuJoCo's
    deprecation warning for brax's halfcheetah asset; MuJoCo's warning handler is left as it was."""
    import subprocess
    import sys

    code = ("import mujoco, envs; envs.make('hopper'); envs.make('halfcheetah'); envs.make('ur3_pick_place'); "
            "assert mujoco.get_mju_user_warning() is None")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""
