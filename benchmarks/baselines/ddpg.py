"""DDPG (Lillicrap et al. 2016) in JAX for the Table 1 benchmark: flax actor and critic, optax
Adam, a replay buffer that lives on the device, the whole training loop in jitted chunks.

Settings follow the "OurDDPG" baseline of Fujimoto et al. 2018 (TD3 paper): 256-256 ReLU
networks, Adam 3e-4, batch 256, gamma 0.99, tau 0.005, Gaussian exploration noise 0.1; with
``num_envs`` parallel envs and ``updates_per_iteration`` gradient steps per batch of env steps.
"""

from __future__ import annotations

import dataclasses
import time

import flax.linen as nn
import jax
import jax.numpy as jnp
import optax
from brax.envs.wrappers.training import wrap

from isl_jax import rollout


class Actor(nn.Module):
    action_size: int

    @nn.compact
    def __call__(self, obs):
        x = nn.relu(nn.Dense(256)(obs))
        x = nn.relu(nn.Dense(256)(x))
        return jnp.tanh(nn.Dense(self.action_size)(x))


class Critic(nn.Module):
    @nn.compact
    def __call__(self, obs, action):
        x = jnp.concatenate([obs, action], -1)
        x = nn.relu(nn.Dense(256)(x))
        x = nn.relu(nn.Dense(256)(x))
        return nn.Dense(1)(x)[..., 0]


@dataclasses.dataclass(frozen=True)
class DDPGConfig:
    num_envs: int = 32
    updates_per_iteration: int = 8
    batch_size: int = 256
    buffer_size: int = 1_000_000
    warmup_steps: int = 10_000
    gamma: float = 0.99
    tau: float = 0.005
    lr: float = 3e-4
    noise: float = 0.1


def train(env, num_timesteps, episode_length, seed, cfg: DDPGConfig, num_evals=20, eval_episodes=10, progress_fn=None):
    """Train DDPG; ``progress_fn(env_steps, {"eval/episode_reward": ...})`` after each chunk. ``seed`` a list:
    those seeds side by side in one program (vmapped; where one seed's small kernels leave a GPU idle, several
    cost about one), the actors and the rewards listed in its order."""
    obs_size, act_size = int(jax.eval_shape(env.reset, jax.random.key(0)).obs.shape[-1]), env.action_size
    train_env = wrap(env, episode_length=episode_length)
    actor, critic = Actor(act_size), Critic()
    a_opt, c_opt = optax.adam(cfg.lr), optax.adam(cfg.lr)
    size = min(cfg.buffer_size, num_timesteps)
    many = isinstance(seed, (list, tuple))
    over_seeds = jax.vmap if many else (lambda f: f)  # noqa: E731

    def init(seed):
        k_a, k_c, k_env, key = jax.random.split(jax.random.key(seed), 4)
        actor_p = actor.init(k_a, jnp.zeros(obs_size))
        critic_p = critic.init(k_c, jnp.zeros(obs_size), jnp.zeros(act_size))
        buffer = {"obs": jnp.zeros((size, obs_size)), "act": jnp.zeros((size, act_size)), "rew": jnp.zeros(size),
                  "next": jnp.zeros((size, obs_size)), "done": jnp.zeros(size)}
        zero = jnp.zeros((), jnp.int32)
        return key, {"actor": actor_p, "critic": critic_p, "actor_t": actor_p, "critic_t": critic_p,
                     "a_opt": a_opt.init(actor_p), "c_opt": c_opt.init(critic_p), "buffer": buffer, "ptr": zero,
                     "filled": zero, "env": train_env.reset(jax.random.split(jax.random.key_data(k_env), cfg.num_envs)),
                     "steps": zero, "key": key}

    inits = [init(s) for s in (seed if many else [seed])]
    keys, carry = [k for k, _ in inits], jax.tree.map(lambda *x: jnp.stack(x) if many else x[0], *[c for _, c in inits])

    def update(c, key):
        idx = jax.random.randint(key, (cfg.batch_size,), 0, jnp.maximum(c["filled"], 1))
        b = jax.tree.map(lambda x: x[idx], c["buffer"])
        next_a = actor.apply(c["actor_t"], b["next"])
        target = b["rew"] + cfg.gamma * (1 - b["done"]) * critic.apply(c["critic_t"], b["next"], next_a)

        def c_loss(p):
            return jnp.mean((critic.apply(p, b["obs"], b["act"]) - jax.lax.stop_gradient(target)) ** 2)

        def a_loss(p):
            return -jnp.mean(critic.apply(c["critic"], b["obs"], actor.apply(p, b["obs"])))

        cg = jax.grad(c_loss)(c["critic"])
        cu, c_state = c_opt.update(cg, c["c_opt"])
        critic_p = optax.apply_updates(c["critic"], cu)
        ag = jax.grad(a_loss)(c["actor"])
        au, a_state = a_opt.update(ag, c["a_opt"])
        actor_p = optax.apply_updates(c["actor"], au)
        soft = lambda t, s: (1 - cfg.tau) * t + cfg.tau * s  # noqa: E731
        return {**c, "actor": actor_p, "critic": critic_p, "a_opt": a_state, "c_opt": c_state,
                "actor_t": jax.tree.map(soft, c["actor_t"], actor_p),
                "critic_t": jax.tree.map(soft, c["critic_t"], critic_p)}

    def iteration(c, _):
        key, k_noise, k_rand, k_upd = jax.random.split(c["key"], 4)
        state = c["env"]
        act = actor.apply(c["actor"], state.obs)
        act = jnp.clip(act + cfg.noise * jax.random.normal(k_noise, act.shape), -1, 1)
        rand = jax.random.uniform(k_rand, act.shape, minval=-1, maxval=1)
        act = jnp.where(c["steps"] < cfg.warmup_steps, rand, act)
        nxt = train_env.step(state, act)
        # brax's auto-reset returns the reset observation at an episode end; its transition is
        # stored with done = 1 (no bootstrap) unless the end was the time limit, as brax's SAC does.
        next_obs = nxt.obs
        truncated = nxt.info.get("truncation", jnp.zeros_like(nxt.done))
        idx = (c["ptr"] + jnp.arange(cfg.num_envs)) % size
        new = {"obs": state.obs, "act": act, "rew": nxt.reward, "next": next_obs, "done": nxt.done * (1 - truncated)}
        buf = {k: c["buffer"][k].at[idx].set(v) for k, v in new.items()}
        c = {**c, "buffer": buf, "env": nxt, "ptr": (c["ptr"] + cfg.num_envs) % size,
             "filled": jnp.minimum(c["filled"] + cfg.num_envs, size), "steps": c["steps"] + cfg.num_envs, "key": key}
        ready = c["steps"] >= jnp.minimum(cfg.warmup_steps, num_timesteps // 10)
        keys = jax.random.split(k_upd, cfg.updates_per_iteration)
        updated, _ = jax.lax.scan(lambda c, k: (update(c, k), None), c, keys)
        return jax.tree.map(lambda u, o: jnp.where(ready, u, o), updated, c), None

    iters_per_chunk = max(1, num_timesteps // (num_evals * cfg.num_envs))

    chunk = jax.jit(over_seeds(lambda c: jax.lax.scan(iteration, c, None, iters_per_chunk)[0]))

    @jax.jit
    @over_seeds
    def evaluate(params, key):
        def one(key):  # rollout.play: the episode loop ISL's evaluations run
            return rollout.play(key, env, lambda _, obs: actor.apply(params, obs), episode_length).ret

        return jax.vmap(one)(jax.random.split(key, eval_episodes)).mean()

    t0 = time.time()
    steps = lambda: int(jnp.ravel(carry["steps"])[0])  # noqa: E731  (the same for every seed)
    while steps() < num_timesteps:
        carry = chunk(carry)
        at = [jax.random.fold_in(k, steps()) for k in keys]
        ret = evaluate(carry["actor"], jnp.stack(at) if many else at[0]).tolist()
        if progress_fn is not None:
            progress_fn(steps(), {"eval/episode_reward": ret, "time": time.time() - t0})
    return [jax.tree.map(lambda x, i=i: x[i], carry["actor"]) for i in range(len(seed))] if many else carry["actor"]
