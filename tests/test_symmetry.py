"""The policy's symmetry (``--symmetry``): ant's mirror tables, the equivariant policy, the settings."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs
from envs import symmetry
from isl_jax.policy import Policy
from isl_jax.settings import Settings, SettingsError


def _apply(tables, x, which):
    perm, sign = (np.asarray(t) for t in tables[2 * which: 2 * which + 2])
    return sign * x[..., perm]


@pytest.mark.parametrize("mode", symmetry.MODES)
def test_the_mirror_tables_are_involutions(mode):
    tables = symmetry.tables("ant", mode, (10,))
    assert len(tables[0]) == 29 and len(tables[2]) == 8
    x, a = np.random.default_rng(0).normal(size=(2, 29)), np.random.default_rng(1).normal(size=(2, 8))
    np.testing.assert_allclose(_apply(tables, _apply(tables, x, 0), 0), x)
    np.testing.assert_allclose(_apply(tables, _apply(tables, a, 1), 1), a)
    clock = np.asarray(tables[1][-2:])
    np.testing.assert_array_equal(clock, [-1.0, -1.0] if mode == "glide" else [1.0, 1.0])
    with pytest.raises(ValueError, match="ant only"):
        symmetry.tables("hopper", mode)
    with pytest.raises(ValueError, match="even period"):
        symmetry.tables("ant", "glide", (7,))


def test_the_mirror_tables_map_ant_onto_its_mirror_image():
    """A mirrored state stepped with the mirrored action is the mirror of the state stepped with the action."""
    env = envs.make("ant")
    inner = env
    while hasattr(inner, "env"):
        inner = inner.env
    op, osg, ap, asg = (jnp.asarray(t) for t in symmetry.tables("ant", "mirror"))
    # q = (x, y, z, quaternion, 8 joints), qd = (v, w, 8 joints): the obs tables with x, y put back.
    joints = np.asarray(op[5:13]) - 5
    qperm = jnp.asarray([0, 1, 2, 3, 4, 5, 6, *(7 + joints)])
    qsign = jnp.concatenate([jnp.array([1.0, -1.0]), osg[:13]])
    dperm, dsign = jnp.asarray([0, 1, 2, 3, 4, 5, *(6 + joints)]), osg[13:27]
    state = env.reset(jax.random.key(3))
    ps = state.pipeline_state
    qd = 0.5 * jax.random.normal(jax.random.key(4), ps.qd.shape)
    state = state.replace(pipeline_state=inner.pipeline_init(ps.q, qd))
    mirrored = state.replace(pipeline_state=inner.pipeline_init(qsign * ps.q[qperm], dsign * qd[dperm]))
    actions = jax.random.uniform(jax.random.key(5), (3, 8), minval=-1.0, maxval=1.0)

    def both(action):
        return env.step(state, action).obs, env.step(mirrored, asg * action[ap]).obs

    obs, obs_mirrored = jax.jit(jax.vmap(both))(actions)
    np.testing.assert_allclose(np.asarray(obs_mirrored), np.asarray(osg * obs[:, op]), atol=2e-3)
    assert float(jnp.abs(obs_mirrored - obs).max()) > 0.01  # the mirror is not the identity


def test_a_symmetric_policy_acts_on_the_mirrored_state_as_the_mirror_of_its_action():
    tables = symmetry.tables("ant", "glide", (10,))
    plain = Policy.create(29, 8, hidden=(16,), noise="none")
    mirrored = Policy.create(29, 8, hidden=(16,), noise="none", symmetry=tables)
    assert mirrored.dim == plain.dim
    params = mirrored.params(0.3 * jax.random.normal(jax.random.key(0), (mirrored.dim,)))
    x = 0.5 * jax.random.normal(jax.random.key(1), (29,))
    act = lambda policy, obs: np.asarray(policy.act(None, params, obs, True))  # noqa: E731
    np.testing.assert_allclose(act(mirrored, _apply(tables, np.asarray(x), 0)), _apply(tables, act(mirrored, x), 1),
                               rtol=1e-5, atol=1e-6)
    assert np.abs(act(plain, _apply(tables, np.asarray(x), 0)) - _apply(tables, act(plain, x), 1)).max() > 1e-3
    with pytest.raises(ValueError, match="symmetry tables must be"):
        Policy.create(11, 3, hidden=(), noise="none", symmetry=tables)


def test_symmetry_settings_reach_the_rollout_and_refuse_what_has_none():
    cfg = Settings(env="ant", symmetry="glide").rollout_config()
    assert cfg.symmetry == symmetry.tables("ant", "glide", (10,))
    assert Settings(env="ant", symmetry="none").rollout_config().symmetry == ()
    assert Settings(env="ant", symmetry="").symmetry == "none"  # how the first run folders wrote none
    assert Settings(env="ant", preset="paper").symmetry == "none"
    with pytest.raises(SettingsError, match="unknown symmetry 'left'"):
        Settings(env="ant", symmetry="left")
    with pytest.raises(SettingsError, match="ant only"):
        Settings(env="hopper", symmetry="mirror").rollout_config()
    with pytest.raises(SettingsError, match="even period"):
        Settings(env="ant", symmetry="glide", clock=(7,)).rollout_config()


def test_the_env_policy_keeps_the_symmetry_and_normalises_the_mirrored_observation():
    """``rollout.policy_for`` (what training and evaluation build) keeps the tables, and with observation
    statistics that are not themselves symmetric the policy is still equivariant: it normalises the mirrored
    observation rather than mirroring the normalised one."""
    from isl_jax import normalizer, rollout

    tables = symmetry.tables("ant", "glide", (10,))
    env = envs.make("ant", clock=(10,))
    cfg = rollout.RolloutConfig(hidden=(16,), noise="none", param="plain", symmetry=tables)
    policy = rollout.policy_for(env, cfg)
    assert policy.symmetry == tables
    size = env.observation_size
    params = policy.params(0.3 * jax.random.normal(jax.random.key(0), (policy.dim,)))
    k1, k2, k3 = jax.random.split(jax.random.key(1), 3)
    stats = normalizer.ObsStats(count=jnp.asarray(50.0), mean=jax.random.normal(k1, (size,)),
                                m2=50.0 * jnp.exp(jax.random.normal(k2, (size,))))
    x = 0.5 * jax.random.normal(k3, (size,))
    act = lambda obs: np.asarray(policy.act(None, params, obs, True, obs_stats=stats))  # noqa: E731
    np.testing.assert_allclose(act(_apply(tables, np.asarray(x), 0)), _apply(tables, act(x), 1),
                               rtol=1e-4, atol=1e-5)
