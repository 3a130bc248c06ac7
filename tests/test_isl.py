"""The ISL optimiser: determinism, jit/vmap/scan, improvement on pure-JAX objectives, NaNs, config."""

import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import isl_jax as isl
from isl_jax import ars, hybrid
from isl_jax import rollout as isl_rollout
from isl_jax.count import Count

D = 1000
TARGET = jax.random.uniform(jax.random.key(123), (D,), minval=-1.0, maxval=1.0)


def sphere(key, theta):
    """Negative squared distance to a fixed random target: max 0."""
    return -jnp.sum((theta - TARGET) ** 2, axis=1), jnp.ones(theta.shape[0], jnp.int32)


def _cfg(**kw):
    return isl.ISLConfig(**{"max_env_steps": 3000, **kw})


def _run(seed, cfg, generations, fitness_fn=sphere, template=D):
    state = isl.init(jax.random.key(seed), template, cfg)
    return isl.evolve(jax.random.key(seed + 1), state, fitness_fn, cfg, generations)


run_jit = jax.jit(_run, static_argnums=(1, 2, 3, 4))


def random_search_best(fitness_fn, n, dim, key=7):
    theta = jax.random.normal(jax.random.key(key), (n, dim))
    return float(jnp.max(fitness_fn(None, theta)[0]))


def test_same_key_same_result_and_different_keys_differ():
    cfg = _cfg()
    a, _ = run_jit(0, cfg, 20)
    # Another program (one generation per call, state carried on the host) from the same keys.
    state = isl.init(jax.random.key(0), D, cfg)
    one = jax.jit(lambda k, s: isl.step(k, s, sphere, cfg))
    for key in jax.random.split(jax.random.key(1), 20):
        state, _ = one(key, state)
    c, _ = run_jit(5, cfg, 20)
    np.testing.assert_allclose(a.archive.theta, state.archive.theta, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(a.archive.test_fitness, state.archive.test_fitness, rtol=1e-6)
    assert not np.allclose(a.archive.theta, c.archive.theta, atol=1e-3)


def test_jit_vmap_and_plain_call_agree():
    cfg = _cfg()
    plain, m_plain = _run(3, cfg, 5)
    jitted, _ = run_jit(3, cfg, 5)
    seeds = jnp.array([3, 4])

    def by_seed(seed):
        state = isl.init(jax.random.key(seed), D, cfg)
        return isl.evolve(jax.random.key(seed + 1), state, sphere, cfg, 5)

    vmapped, m_vmap = jax.jit(jax.vmap(by_seed))(seeds)
    np.testing.assert_allclose(plain.archive.theta, jitted.archive.theta, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(plain.archive.theta, vmapped.archive.theta[0], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(m_plain["best_test_fitness"], m_vmap["best_test_fitness"][0], rtol=1e-5)
    assert not np.allclose(vmapped.archive.theta[0], vmapped.archive.theta[1])


def test_step_counts_include_test_episodes():
    cfg = _cfg()
    state, metrics = run_jit(0, cfg, 4)
    per_gen = cfg.pop_size + cfg.test_episodes
    np.testing.assert_array_equal(metrics["env_steps"], per_gen * np.arange(1, 5))
    np.testing.assert_array_equal(metrics["train_steps"], cfg.pop_size * np.arange(1, 5))
    assert int(state.env_steps) == 4 * per_gen and int(state.generation) == 4


def test_isl_beats_random_search_on_a_1000_d_sphere():
    cfg = _cfg()
    generations = 200
    state, metrics = run_jit(0, cfg, generations)
    budget = generations * (cfg.pop_size + cfg.test_episodes)
    random_best = random_search_best(sphere, budget, D)
    isl_best = float(sphere(None, state.archive.theta)[0][0])
    # Random search stays near -D * 4/3; ISL must at least halve its squared error.
    assert isl_best > 0.5 * random_best
    # The best-so-far curve never goes down.
    assert np.all(np.diff(np.asarray(metrics["best_test_fitness"])) >= 0)


X = jnp.linspace(-2.0, 2.0, 64)[:, None]
Y = jnp.sin(2.0 * X)
MLP_TEMPLATE = {
    "w1": jnp.zeros((1, 16)),
    "b1": jnp.zeros(16),
    "w2": jnp.zeros((16, 1)),
    "b2": jnp.zeros(1),
}
_, MLP_SPEC = isl.flatten(MLP_TEMPLATE)


def mlp_regression(key, theta):
    def loss(flat):
        p = MLP_SPEC.unravel(flat)
        pred = jnp.tanh(X @ p["w1"] + p["b1"]) @ p["w2"] + p["b2"]
        return -jnp.mean((pred - Y) ** 2)

    return jax.vmap(loss)(theta), jnp.ones(theta.shape[0], jnp.int32)


def test_isl_fits_a_small_mlp_regression_better_than_random_search():
    cfg = _cfg(test_episodes=1)
    generations = 300
    state, _ = jax.jit(lambda: _run(0, cfg, generations, mlp_regression, MLP_TEMPLATE))()
    budget = generations * (cfg.pop_size + cfg.test_episodes)
    random_best = random_search_best(mlp_regression, budget, MLP_SPEC.dim)
    isl_best = float(state.archive.best_test_fitness)
    baseline = -float(jnp.mean(Y**2))  # predicting zero
    assert isl_best > random_best
    assert isl_best > 0.5 * baseline  # explains at least half of the variance


def test_nan_fitness_is_never_selected_and_is_counted():
    cfg = _cfg()

    def poisoned(key, theta):
        # Agents whose first parameter is high score NaN, low ones +inf: both would win an
        # unguarded argmax (NaN propagates through max, +inf is the largest float).
        f, s = sphere(key, theta)
        f = jnp.where(theta[:, 0] > 0.5, jnp.nan, f)
        return jnp.where(theta[:, 0] < -0.5, jnp.inf, f), s

    state, metrics = jax.jit(lambda: _run(0, cfg, 10, poisoned))()
    nan_count = np.asarray(metrics["nan_count"])
    assert nan_count.sum() > 0 and np.all(nan_count <= cfg.pop_size)
    assert -0.5 <= float(state.archive.best[0]) <= 0.5
    assert np.isfinite(float(state.archive.best_test_fitness))
    assert np.all(np.isfinite(np.asarray(metrics["mean_fitness"])))
    # The final population's recorded fitness agrees with the poison rule.
    poisoned_now = np.abs(np.asarray(state.theta[:, 0])) > 0.5
    assert nan_count[-1] == poisoned_now.sum()


def test_all_nan_generation_keeps_archive_finite_or_empty():
    cfg = _cfg()

    def all_nan(key, theta):
        return jnp.full(theta.shape[0], jnp.nan), jnp.ones(theta.shape[0], jnp.int32)

    state, metrics = jax.jit(lambda: _run(0, cfg, 3, all_nan))()
    assert np.all(np.asarray(metrics["best_test_fitness"]) == -np.inf)
    assert np.all(np.asarray(metrics["nan_count"]) == cfg.pop_size)
    # Nothing entered the archive: its entries are still the empty ones (zeros, -inf, no tests).
    np.testing.assert_array_equal(state.archive.theta, np.zeros((cfg.archive_size, D)))
    assert np.all(np.asarray(state.archive.test_count) == 0)
    assert np.all(np.isfinite(np.asarray(state.theta)))  # the styles never produced NaN weights


def test_a_learner_equal_to_best_is_reseeded_by_imitation():
    """Eq. 9 gives a learner that is the best a zero step; ISL moves it with the imitation rule."""
    cfg = _cfg(pop_size=4, split=(2, 1, 1), learners="own", imitate_low=-0.1, imitate_high=0.1, p_full=1.0)
    state = isl.init(jax.random.key(0), 16, cfg)
    best = jax.random.uniform(jax.random.key(1), (16,), minval=1.0, maxval=2.0)
    other = best + 0.5
    archive = state.archive.replace(theta=best[None], test_fitness=jnp.zeros(1), test_count=jnp.ones(1))
    state = state.replace(theta=jnp.stack([best, other, other, other]), archive=archive, generation=jnp.int32(1))
    new, _ = isl.ask(jax.random.key(2), state, cfg)
    new = np.asarray(new)
    ratio = new[0] / np.asarray(best)  # best * (1 + U(-0.1, 0.1)) on every element (p_full = 1)
    assert not np.allclose(new[0], best) and np.all((ratio >= 0.9 - 1e-6) & (ratio <= 1.1 + 1e-6))
    # The other learner takes its Levy step from its own vector: not an imitation of best.
    assert not np.all((new[1] / np.asarray(best) >= 0.9) & (new[1] / np.asarray(best) <= 1.1))


def test_initial_sampling_phase_then_styles():
    cfg = _cfg(init_generations=2)
    _, metrics = run_jit(0, cfg, 6)
    styles = np.asarray(metrics["best_style"])
    assert list(styles[:2]) == [isl.isl.STYLE_INIT] * 2
    assert np.all(styles[2:] >= 0)


def test_archive_keeps_top_k_sorted():
    cfg = _cfg(archive_size=4)
    state, metrics = run_jit(0, cfg, 30)
    scores = np.asarray(state.archive.test_fitness)
    assert np.all(np.diff(scores) <= 0)
    assert scores[0] == np.max(np.asarray(metrics["test_fitness"]))


def test_split_as_fractions():
    cfg = isl.ISLConfig(pop_size=100, split=(0.5, 0.3, 0.2))
    assert cfg.split == (50, 30, 20)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"split": (5, 3, 3)}, "sums to 11"),
        ({"pop_size": 0}, "pop_size"),
        ({"pop_size": -3}, "pop_size"),
        ({"split": (5, 5)}, "3 entries"),
        ({"alpha_min": 0.2, "alpha_max": 0.1}, "alpha_min"),
        ({"imitate_low": 1.0, "imitate_high": 1.0}, "imitate_low"),
        ({"clip": 0.0}, "clip"),
        ({"clip": -1.0}, "clip"),
        ({"test_episodes": 0}, "test_episodes"),
        ({"p_full": 1.5}, "p_full"),
        ({"beta": 2.5}, "beta"),
        ({"alpha_schedule": "linear"}, "alpha_schedule"),
        ({"max_env_steps": 0}, "max_env_steps"),
        ({"alpha_max": float("nan")}, "alpha_max"),
    ],
)
def test_bad_config_is_refused_with_a_clear_message(kwargs, message):
    with pytest.raises(isl.ConfigError, match=message):
        isl.ISLConfig(**kwargs)


def test_split_against_the_paper_rule_warns():
    with pytest.warns(UserWarning, match="learn >= imitate"):
        isl.ISLConfig(split=(2, 3, 5))
    with warnings.catch_warnings():  # a centre's pairs are most of the population by design: no warning
        warnings.simplefilter("error")
        isl.ISLConfig(split=(1, 8, 1), centre_step=1.0)


def test_test_overlap_batches_the_last_best_with_the_population():
    """One fitness call per generation of P + T rows; the tests belong to the last generation's
    best, whose mean reaches the archive one generation late; the first generation's tests
    (there is no last best yet) add no steps and no archive entry."""
    cfg = _cfg(test_overlap=True)
    calls = []

    def fitness(key, theta, test_mask=None):
        calls.append((theta.shape, None if test_mask is None else np.asarray(test_mask)))
        value = -jnp.sum((theta - TARGET) ** 2, axis=1)
        return jnp.where(test_mask, value + 1.0, value), jnp.ones(theta.shape[0], jnp.int32)

    state = isl.init(jax.random.key(0), D, cfg)
    s1, m1 = isl.step(jax.random.key(1), state, fitness, cfg)
    P, T = cfg.pop_size, cfg.test_episodes
    (shape, mask), = calls
    assert shape == (P + T, D) and mask.tolist() == [False] * P + [True] * T
    assert int(m1["env_steps"]) == P and int(m1["train_steps"]) == P
    assert not np.isfinite(float(s1.archive.best_test_fitness))
    best1 = s1.theta[int(jnp.argmax(s1.fitness))]
    np.testing.assert_array_equal(s1.pending, best1)
    s2, m2 = isl.step(jax.random.key(2), s1, fitness, cfg)
    assert int(m2["env_steps"]) == 2 * P + T
    np.testing.assert_array_equal(s2.archive.best, best1)
    expected = float(fitness(None, best1[None], jnp.ones(1, bool))[0][0])
    assert float(s2.archive.best_test_fitness) == pytest.approx(expected, rel=1e-6)


def test_test_overlap_still_optimises_the_sphere():
    cfg = _cfg(test_overlap=True)

    def fitness(key, theta, test_mask=None):
        return sphere(key, theta)

    state = isl.init(jax.random.key(0), D, cfg)
    state, metrics = jax.jit(lambda s: isl.evolve(jax.random.key(1), s, fitness, cfg, 200))(state)
    budget = 200 * (cfg.pop_size + cfg.test_episodes)
    assert float(sphere(None, state.archive.theta)[0][0]) > 0.5 * random_search_best(sphere, budget, D)
    best = np.asarray(metrics["best_test_fitness"])[1:]
    assert np.all(np.isfinite(best)) and np.all(np.diff(best) >= 0)


@pytest.mark.filterwarnings("ignore:split")
def test_styles_follow_the_last_best_while_the_archive_is_empty():
    """Generation 1 with test_overlap: nothing tested yet, so the style phase builds on the
    last generation's best by training fitness (not on the archive's empty zero row)."""
    cfg = _cfg(test_overlap=True, split=(0, 10, 0), p_full=1.0, imitate_low=-1e-3, imitate_high=1e-3)
    state = isl.init(jax.random.key(0), D, cfg)
    state, _ = isl.step(jax.random.key(1), state, lambda k, th, test_mask=None: sphere(k, th), cfg)
    theta, _ = isl.ask(jax.random.key(2), state, cfg)
    assert float(jnp.max(jnp.abs(theta - state.pending))) < 0.05
    assert float(jnp.min(jnp.abs(theta).mean(axis=1))) > 0.1  # not the zero row


@pytest.mark.filterwarnings("ignore:split")
@pytest.mark.parametrize("n_finite", [5, 0])
def test_styles_follow_the_archives_best_or_before_any_test_the_last_fittest(n_finite):
    """Imitation within +-0.1% of whom the styles follow shows who that is: the archive's best, or with nothing
    tested yet the last generation's best by training fitness."""
    cfg = _cfg(split=(0, 10, 0), p_full=1.0, imitate_low=-1e-3, imitate_high=1e-3, archive_size=5)
    state = isl.init(jax.random.key(0), D, cfg)
    rows = jax.random.normal(jax.random.key(5), (5, D))
    scores = jnp.where(jnp.arange(5) < n_finite, 5.0 - jnp.arange(5), -jnp.inf)
    rows = jnp.where(jnp.isfinite(scores)[:, None], rows, 0.0)  # never-filled entries are zero rows
    pending = jax.random.normal(jax.random.key(6), (D,))
    state = state.replace(archive=state.archive.replace(theta=rows, test_fitness=scores),
                          generation=jnp.ones((), jnp.int32), pending=pending, has_pending=jnp.ones((), bool))
    theta, _ = isl.ask(jax.random.key(2), state, cfg)
    expected = pending if n_finite == 0 else rows[0]
    np.testing.assert_allclose(isl.leader(state, cfg), expected, rtol=1e-6, atol=1e-6)
    assert float(jnp.max(jnp.abs(theta - expected))) < 1e-2


@pytest.mark.filterwarnings("ignore:split")
@pytest.mark.parametrize("learners", ["own", "ranked"])
def test_learners_own_keep_their_rows_ranked_take_the_fittest(learners, monkeypatch):
    """With the Levy step switched off, the learning group is exactly the agents it moves:
    rows 0..n-1 of the last population ("own") or its n fittest, fittest first ("ranked")."""
    cfg = _cfg(pop_size=6, split=(2, 2, 2), learners=learners, clip=100.0)
    state = isl.init(jax.random.key(0), D, cfg)
    state, _ = isl.step(jax.random.key(1), state, sphere, cfg)
    # A best that is none of the agents (a learner equal to best would be re-seeded).
    archive = state.archive.replace(theta=state.archive.theta.at[0].multiply(0.5))
    state = state.replace(archive=archive)
    monkeypatch.setattr(isl.styles, "learn", lambda key, theta, best, alpha, beta: theta)
    theta, _ = isl.ask(jax.random.key(2), state, cfg)
    rows = np.argsort(-np.asarray(state.fitness), kind="stable")[:2] if learners == "ranked" else [0, 1]
    np.testing.assert_array_equal(theta[:2], state.theta[np.asarray(rows)])
    assert list(rows) != [0, 1] or learners == "own"  # the case tells the two apart


def test_unknown_learners_is_refused():
    with pytest.raises(isl.ConfigError, match="learners"):
        isl.ISLConfig(learners="best")


@pytest.mark.filterwarnings("ignore:split")
@pytest.mark.parametrize("schedule", ["constant", "alpha"])
def test_imitation_range_narrows_with_alpha_only_when_asked(schedule):
    """The imitation group's relative change from best stays within U(a, b), scaled by
    alpha(t) / alpha_max under the "alpha" schedule (here alpha is at its minimum, 0.1 x max)."""
    cfg = _cfg(pop_size=3, split=(0, 3, 0), imitate_low=-0.5, imitate_high=0.5, p_full=1.0,
               imitate_schedule=schedule, alpha_min=0.01, alpha_max=0.1, clip=100.0, max_env_steps=10)
    state = isl.init(jax.random.key(0), D, cfg)
    state, _ = isl.step(jax.random.key(1), state, sphere, cfg)
    state = state.replace(env_steps=Count.of(10))  # the whole budget spent: alpha = alpha_min
    np.testing.assert_allclose(float(isl.alpha(state, cfg)), 0.01, rtol=1e-5)
    theta, _ = isl.ask(jax.random.key(2), state, cfg)
    best = np.asarray(state.archive.best)
    ratio = np.abs(np.asarray(theta) / best - 1)
    width = 0.05 if schedule == "alpha" else 0.5
    assert ratio.max() <= width * (1 + 1e-4)
    assert ratio.max() > 0.8 * width  # D x 3 draws fill the range


def test_unknown_imitate_schedule_is_refused():
    with pytest.raises(isl.ConfigError, match="imitate_schedule"):
        isl.ISLConfig(imitate_schedule="linear")


@pytest.mark.filterwarnings("ignore:split")
@pytest.mark.parametrize("noise", ["relative", "layer"])
def test_imitation_noise_relative_keeps_signs_layer_changes_them(noise):
    """Relative imitation (Eq. 11, a >= -1) never changes an element's sign; the layer noise
    ``best + U(a, b) * rms(layer)`` does for small elements, and moves each by at most
    max(|a|, |b|) times the layer's RMS."""
    cfg = _cfg(pop_size=4, split=(0, 4, 0), imitate_low=-0.5, imitate_high=0.5, p_full=1.0,
               imitate_noise=noise, clip=100.0)
    state = isl.init(jax.random.key(0), D, cfg)
    state, _ = isl.step(jax.random.key(1), state, sphere, cfg)
    theta, _ = isl.ask(jax.random.key(2), state, cfg)
    best, theta = np.asarray(state.archive.best), np.asarray(theta)
    flipped = np.sign(theta) != np.sign(best)
    if noise == "relative":
        assert not flipped.any()
    else:
        rms = np.sqrt(np.mean(best**2))
        assert flipped.any()
        assert np.abs(theta - best).max() <= 0.5 * rms * (1 + 1e-5)
        assert np.abs(theta - best).max() > 0.4 * rms


def test_unknown_imitate_noise_is_refused():
    with pytest.raises(isl.ConfigError, match="imitate_noise"):
        isl.ISLConfig(imitate_noise="gaussian")


@pytest.mark.parametrize("scale", [None, "layer"])
def test_antithetic_imitators_mirror_each_other_about_best(scale):
    """Rows i and i + n/2 change the same elements by opposite amounts (Eq. 11's and the additive rule)."""
    best = jax.random.normal(jax.random.key(0), (D,))
    s = None if scale is None else jnp.full((D,), 0.7)
    rows = isl.styles.imitate(jax.random.key(1), best, 6, -0.3, 0.3, p_full=0.5, scale=s, antithetic=True)
    np.testing.assert_allclose((rows[:3] + rows[3:]) / 2, np.broadcast_to(best, (3, D)), rtol=1e-6, atol=1e-6)
    changed = np.asarray(rows[:3] != best)
    np.testing.assert_array_equal(changed, np.asarray(rows[3:] != best))
    assert 0 < changed.mean() < 1  # some rows perturb a range only, and the pairs differ from each other
    assert float(jnp.min(jnp.abs(rows[0] - rows[1]).max())) > 0


def test_pair_direction_is_ars_estimate_and_ignores_broken_pairs():
    theta = jnp.array([[1.0, 0.0], [0.0, 2.0], [-1.0, 0.0], [0.0, -2.0]])  # pairs (0, 2), (1, 3)
    fitness = jnp.array([3.0, 1.0, -1.0, 1.0])
    # ARS: sum_i (f+ - f-) delta_i / (m std f): deltas (1, 0) and (0, 2), differences 4 and 0.
    np.testing.assert_allclose(ars.direction(theta, fitness), [4 / (2 * float(jnp.std(fitness))), 0.0],
                               rtol=1e-6)
    # A pair with a non-finite fitness counts zero; the std is the finite pairs'.
    broken = fitness.at[3].set(-jnp.inf)
    np.testing.assert_allclose(ars.direction(theta, broken), [4 / (2 * 2.0), 0.0], rtol=1e-6)
    np.testing.assert_array_equal(ars.direction(theta, jnp.ones(4)), [0.0, 0.0])
    # On a linear fitness with many pairs the estimate points along its gradient.
    w = jax.random.normal(jax.random.key(3), (20,))
    rows = isl.styles.imitate(jax.random.key(4), jnp.ones(20), 400, -0.3, 0.3, p_full=1.0, antithetic=True)
    g = ars.direction(rows, rows @ w)
    assert float(g @ w / (jnp.linalg.norm(g) * jnp.linalg.norm(w))) > 0.9


def test_pair_top_keeps_the_pairs_with_the_highest_return():
    theta = jnp.array([[1.0, 0.0], [0.0, 2.0], [-1.0, 0.0], [0.0, -2.0]])  # pairs (0, 2), (1, 3)
    fitness = jnp.array([3.0, 0.0, 1.0, 5.0])  # max of pair 0: 3, of pair 1: 5
    top = fitness[jnp.array([1, 3])]
    np.testing.assert_allclose(ars.direction(theta, fitness, top=1),
                               [0.0, (0.0 - 5.0) * 2.0 / float(jnp.std(top))], rtol=1e-6)
    np.testing.assert_allclose(ars.direction(theta, fitness, top=2),
                               ars.direction(theta, fitness))


def test_absolute_imitation_adds_the_same_range_to_every_element():
    best = jnp.linspace(-100.0, 100.0, D)
    rows = isl.styles.imitate(jax.random.key(0), best, 6, low=-0.05, high=0.05, p_full=1.0, scale=1.0)
    change = rows - best
    assert float(jnp.abs(change).max()) <= 0.05 + 1e-4 and float(jnp.abs(change).mean()) > 0.02
    # Unlike the relative rule, an element's change does not grow with the element.
    assert abs(float(jnp.abs(change[:, :100]).mean() - jnp.abs(change[:, -100:]).mean())) < 0.01
    cfg = _cfg(split=(4, 4, 2), imitate_noise="absolute", imitate_low=-0.05, imitate_high=0.05, p_full=1.0,
               clip=100.0)
    state, _ = isl.step(jax.random.key(1), isl.init(jax.random.key(0), D, cfg), sphere, cfg)
    theta, _ = isl.ask(jax.random.key(2), state, cfg)
    assert float(jnp.abs(theta[4:8] - isl.leader(state, cfg)).max()) <= 0.05 + 1e-4


def test_centre_step_moves_the_followed_centre_by_the_pairs_estimate():
    """The styles follow a centre: it starts at the leader, each style generation's imitators are pairs about
    it, and it moves by centre_step x their estimate (top pairs only with pair_top), whatever the archive does."""
    cfg = _cfg(split=(2, 6, 2), centre_step=0.7, pair_top=2, imitate_noise="absolute", imitate_low=-0.1,
               imitate_high=0.1, p_full=1.0, clip=100.0)
    assert isl.init(jax.random.key(0), D, cfg.replace(centre_step=0.0, pair_top=0)).centre is None  # no leaf when off
    state = isl.init(jax.random.key(0), D, cfg)
    state, _ = isl.step(jax.random.key(1), state, sphere, cfg)  # initial sampling: the centre is not set yet
    np.testing.assert_array_equal(state.centre, np.zeros(D))
    for key in (2, 3, 4):
        followed = isl.followed(state, cfg)
        if key == 2:  # the first style generation follows the leader, where the centre starts
            np.testing.assert_array_equal(followed, isl.leader(state, cfg))
        else:
            np.testing.assert_array_equal(followed, state.centre)
        state, _ = isl.step(jax.random.key(key), state, sphere, cfg)
        imitators = state.theta[2:8]
        np.testing.assert_allclose(imitators[:3] + imitators[3:], 2 * jnp.broadcast_to(followed, (3, D)), atol=1e-5)
        estimate = ars.direction(imitators, state.fitness[2:8], top=2)
        assert float(jnp.abs(estimate).max()) > 0
        np.testing.assert_allclose(state.centre, followed + 0.7 * estimate, rtol=1e-5, atol=1e-6)
    assert not np.allclose(state.centre, isl.leader(state, cfg))  # the archive's best is not what moves it
    # On the sphere the centre climbs: 300 generations later it is far above where it started.
    jitted = jax.jit(_run, static_argnums=(1, 2))
    climbing = cfg.replace(imitate_low=-0.05, imitate_high=0.05, centre_step=0.5, max_env_steps=10**6)
    start, _ = jitted(5, climbing, 2)
    end, _ = jitted(5, climbing, 300)
    value = lambda s: float(sphere(None, s.centre[None])[0][0])  # noqa: E731
    assert value(end) > value(start) + 300  # (about -1,270 to -790)


def test_test_centre_archives_the_centre_after_its_move():
    """With test_centre each style generation tests the centre as it moved after it (not the fittest agent);
    the sampling generation tests its fittest, as without it."""
    cfg = _cfg(split=(2, 6, 2), centre_step=0.7, imitate_noise="absolute", imitate_low=-0.1, imitate_high=0.1,
               p_full=1.0, clip=100.0, archive_size=5, test_centre=True)
    holds = lambda state, row: bool(np.any(np.all(np.asarray(state.archive.theta) == np.asarray(row), axis=1)))  # noqa: E731
    state = isl.step(jax.random.key(1), isl.init(jax.random.key(0), D, cfg), sphere, cfg)[0]
    assert holds(state, state.theta[int(jnp.argmax(state.fitness))])
    plain = state
    for key in (2, 3, 4):
        state, metrics = isl.step(jax.random.key(key), state, sphere, cfg)
        assert holds(state, state.centre) and not holds(state, state.theta[int(jnp.argmax(state.fitness))])
        assert float(metrics["test_fitness"]) == pytest.approx(float(sphere(None, state.centre[None])[0][0]))
        plain = isl.step(jax.random.key(key), plain, sphere, cfg.replace(test_centre=False))[0]
        assert holds(plain, plain.theta[int(jnp.argmax(plain.fitness))]) and not holds(plain, plain.centre)


def test_step_tests_learners_size_the_centres_step_by_its_last_move():
    """With step_tests the learners play strides 1/2..2 of the centre's last move from where it stood (stride r %
    K in row r), from its second move on; the log multiplier moves by STEP_RATE x the log of the stride whose
    learners' mean is the best, within STEP_RANGE, and scales the next move; replicate j shares pair j's start."""
    cfg = _cfg(pop_size=12, split=(6, 4, 2), centre_step=0.7, step_tests=3, imitate_noise="absolute",
               imitate_low=-0.1, imitate_high=0.1, p_full=1.0, clip=100.0)
    np.testing.assert_allclose(hybrid.strides(cfg), [0.5, 1.0, 2.0])
    assert hybrid.pair_groups(cfg) == (1, 1, 1, 2, 2, 2, 1, 2, 1, 2, 0, 0)
    assert isl.init(jax.random.key(0), D, cfg.replace(step_tests=0)).stride is None  # no leaf when off
    state = isl.init(jax.random.key(0), D, cfg)
    for key in (1, 2):  # sampling, then the centre's first move (its multiplier 1: no strides tested yet)
        before = isl.followed(state, cfg)
        state, metrics = isl.step(jax.random.key(key), state, sphere, cfg)
        assert float(metrics["step_multiplier"]) == 1.0
    np.testing.assert_allclose(state.stride[1], state.centre - before, atol=1e-6)
    last, start = state.stride[1], state.centre - state.stride[1]
    theta, _ = isl.ask(jax.random.key(3), state, cfg)
    for r in range(6):
        np.testing.assert_allclose(theta[r], start + [0.5, 1.0, 2.0][r % 3] * last, rtol=1e-5, atol=1e-6)
    # Stride 2's learners have the best mean (one of stride 1/2's alone is higher): the multiplier goes up.
    fitness = jnp.array([5.0, 0.0, 3.0, -9.0, 0.0, 3.0, 0, 0, 0, 0, 0, 0])
    log_m = hybrid.multiplier(state, fitness, cfg)
    assert float(log_m) == pytest.approx(0.25 * np.log(2.0))
    top = state.replace(stride=(jnp.log(jnp.float32(8.0)), last))
    assert float(hybrid.multiplier(top, fitness, cfg)) == pytest.approx(np.log(8.0))  # at STEP_RANGE's top
    moved, stride = hybrid.after(state, theta, fitness, cfg)
    plain, _ = hybrid.after(state, theta, fitness, cfg.replace(step_tests=0))
    np.testing.assert_allclose(moved - state.centre, 2**0.25 * (plain - state.centre), rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(stride[1], moved - state.centre, atol=1e-6)


def test_step_tests_grow_a_step_too_short_and_shrink_one_too_long():
    """On a sphere the learners' strides size the centre's step: from a step far too short the multiplier grows
    (to STEP_RANGE's top), from one far too long it shrinks."""
    ends = []
    for step in (0.01, 50.0):
        cfg = _cfg(pop_size=44, split=(8, 32, 4), centre_step=step, step_tests=4, imitate_noise="absolute",
                   imitate_low=-0.1, imitate_high=0.1, p_full=1.0, clip=100.0, max_env_steps=10**6)
        state = isl.init(jax.random.key(0), D, cfg)
        run = jax.jit(lambda k, s, cfg=cfg: isl.step(k, s, sphere, cfg))
        for g in range(30):
            state, metrics = run(jax.random.key(g + 1), state)
        ends.append(float(metrics["step_multiplier"]))
    assert ends[0] > 4.0 and ends[1] < 0.25


@pytest.mark.parametrize(("kw", "match"), [
    ({"centre_step": 1.0, "split": (4, 4, 2), "step_tests": 1}, "step_tests must be 0 or an integer >= 2"),
    ({"step_tests": 2}, "step_tests sizes the step of the centre that centre_step moves"),
    ({"centre_step": 1.0, "split": (3, 4, 3), "step_tests": 2}, "a multiple of 2 learners, got 3"),
])
def test_step_tests_config_errors(kw, match):
    with pytest.raises(isl.ConfigError, match=match):
        _cfg(**kw)


@pytest.mark.parametrize(("kw", "match"), [
    ({"centre_step": -1.0}, "centre_step must be a finite number >= 0"),
    ({"centre_step": float("inf")}, "centre_step must be a finite number >= 0"),
    ({"centre_step": 1.0}, "centre_step draws the imitators in pairs: their count must be even"),
    ({"pair_top": 1}, "pair_top picks among the imitation pairs: it needs centre_step"),
    ({"pair_top": -1}, "pair_top must be an integer >= 0"),
    ({"centre_step": 1.0, "split": (4, 4, 2), "pair_top": 3}, r"pair_top \(3\) must be <= the pairs' count \(2\)"),
    ({"test_centre": True}, "test_centre tests the centre that centre_step moves: it needs centre_step > 0"),
    ({"centre_step": 1.0, "split": (4, 4, 2), "test_centre": True, "test_overlap": True},
     "test_centre tests this generation's centre: it does not work with test_overlap"),
    ({"test_centre": 1}, "test_centre must be True or False"),
])
def test_centre_step_config_errors(kw, match):
    with pytest.raises(isl.ConfigError, match=match):
        _cfg(**kw)


def test_pair_std_pairs_divides_by_the_spread_about_each_pairs_mean():
    theta = jnp.array([[1.0, 0.0], [0.0, 2.0], [-1.0, 0.0], [0.0, -2.0]])  # pairs (0, 2), (1, 3)
    fitness = jnp.array([3.0, 1.0, -1.0, 2.0])  # differences 4 and -1: half differences 2 and -0.5
    spread = float(np.sqrt((2.0**2 + 0.5**2) / 2))
    np.testing.assert_allclose(ars.direction(theta, fitness, spread="pairs"),
                               [4 / (2 * spread), -1 * 2 / (2 * spread)], rtol=1e-6)
    # A start state of its own for each pair moves both its fitnesses alike: the "pairs" estimate does not
    # change; the std of all four ("all", ARS's) counts the offset and shrinks the step.
    offset = fitness + jnp.array([100.0, -50.0, 100.0, -50.0])
    np.testing.assert_allclose(ars.direction(theta, offset, spread="pairs"),
                               ars.direction(theta, fitness, spread="pairs"), rtol=1e-6)
    assert float(jnp.linalg.norm(ars.direction(theta, offset))) < 0.1 * float(
        jnp.linalg.norm(ars.direction(theta, fitness)))
    np.testing.assert_array_equal(ars.direction(theta, jnp.ones(4), spread="pairs"), [0.0, 0.0])
    # The config carries it to the centre's estimate; an unknown name is refused.
    cfg = _cfg(pop_size=8, split=(2, 4, 2), centre_step=1.0, clip=100.0, pair_std="pairs")
    rows = jnp.concatenate([jnp.zeros((2, 2)), theta, jnp.zeros((2, 2))])
    estimate = hybrid.pair_estimate(rows, jnp.concatenate([jnp.zeros(2), offset, jnp.zeros(2)]), cfg)
    np.testing.assert_allclose(estimate, ars.direction(theta, fitness, spread="pairs"), rtol=1e-6)
    with pytest.raises(isl.ConfigError, match="pair_std must be one of all, pairs, ranks"):
        _cfg(pair_std="mean")


def test_pair_std_ranks_takes_the_fitnesses_centred_ranks():
    theta = jnp.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0], [-1.0, 0.0], [0.0, -2.0], [0.0, 0.0]])  # pairs (i, i + 3)
    fitness = jnp.array([3.0, 1.0, 2.0, -1.0, 2.0, 2.0])
    ranks = ars.centred_ranks(fitness, jnp.ones(6, bool))
    np.testing.assert_allclose(ranks, [0.5, -0.3, 0.1, -0.5, 0.1, 0.1], rtol=1e-6)  # the three 2s share rank 2
    direction = ars.direction(theta, fitness, spread="ranks")
    np.testing.assert_allclose(direction, ars.direction(theta, ranks), rtol=1e-6)
    # Any increasing transform of the fitnesses leaves it unchanged (the raw estimate follows the largest gap).
    np.testing.assert_allclose(ars.direction(theta, jnp.exp(fitness), spread="ranks"), direction,
                               rtol=1e-6)
    raw = ars.direction(theta, fitness)
    assert not np.allclose(ars.direction(theta, jnp.exp(fitness)), raw)
    # One pair whose agent falls (-1000) weighs as one rank step, not the whole estimate.
    fell = fitness.at[4].set(-1000.0)
    raw, ranked = (ars.direction(theta, fell, spread=s) for s in ("all", "ranks"))
    assert abs(float(raw[1])) > 10 * abs(float(raw[0])) and abs(float(ranked[1])) < 3 * abs(float(ranked[0]))
    # A pair left out (non-finite) gets no rank and counts zero; all equal: zero.
    np.testing.assert_array_equal(ars.centred_ranks(fitness, jnp.array([1, 0, 0, 0, 0, 0], bool)),
                                  jnp.zeros(6))
    np.testing.assert_array_equal(ars.direction(theta, jnp.ones(6), spread="ranks"), [0.0, 0.0])
    assert _cfg(pop_size=8, split=(1, 6, 1), centre_step=1.0, clip=100.0, pair_std="ranks").pair_std == "ranks"


def test_pair_groups_give_each_antithetic_pair_a_start_state_of_its_own():
    cfg = _cfg(pop_size=8, split=(1, 6, 1), centre_step=1.0, clip=100.0)
    assert hybrid.pair_groups(cfg) == (0, 1, 2, 3, 1, 2, 3, 0)  # imitators: rows 1..3 and their partners 4..6
    with pytest.raises(isl.ConfigError, match="need antithetic imitation pairs"):
        hybrid.pair_groups(_cfg(pop_size=10, split=(4, 4, 2)))
    rcfg = isl_rollout.RolloutConfig(common_keys=True, key_groups=hybrid.pair_groups(cfg))
    mask = jnp.arange(10) >= 8  # two test rows appended
    drawn = isl_rollout.agent_keys(jax.random.key(0), 10, rcfg, mask)
    keys = [tuple(k) for k in np.asarray(jax.random.key_data(drawn))]
    assert keys[1] == keys[4] and keys[2] == keys[5] and keys[3] == keys[6]  # a pair shares its start state
    assert len({keys[0], keys[1], keys[2], keys[3]}) == 4  # pairs and the other rows each their own
    assert keys[0] == keys[7]  # the learner and the self-study agent share group 0's
    assert len(set(keys[8:]) | {keys[0]}) == 3  # test rows keep distinct keys
    # The same groups without common keys, or in a test call, leave every row its own key.
    plain = isl_rollout.agent_keys(jax.random.key(0), 8, rcfg.replace(common_keys=False))
    assert len({tuple(k) for k in np.asarray(jax.random.key_data(plain))}) == 8


def test_ars_is_a_strategy_of_its_own_with_v2ts_update():
    """``ars.ask`` draws N antithetic rows about the mean; ``ars.tell`` moves it by alpha / (b sigma_R) sum
    (r+ - r-) delta over the b pairs with the highest max(r+, r-) (the ARS paper's V2-t, computed here by hand);
    on a linear fitness it climbs."""
    state = ars.init(jnp.zeros(3))
    theta = ars.ask(jax.random.key(0), state, 4, 0.1)
    delta = (theta[:4] - state.mean) / 0.1
    np.testing.assert_allclose(theta[4:], state.mean - 0.1 * delta, atol=1e-6)
    w = jnp.array([1.0, -2.0, 0.5])
    f = theta @ w + jnp.array([0.0, 3.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0])
    new = ars.tell(state, theta, f, step_size=0.02, noise=0.1, top=2)
    rp, rm = np.asarray(f[:4]), np.asarray(f[4:])
    keep = np.argsort(-np.maximum(rp, rm))[:2]
    sigma = np.std(np.concatenate([rp[keep], rm[keep]]))
    np.testing.assert_allclose(new.mean, 0.02 / (2 * sigma) * ((rp - rm)[keep] @ np.asarray(delta)[keep]),
                               rtol=1e-5, atol=1e-7)
    assert int(new.generation) == 1

    def generation(s, key):
        rows = ars.ask(key, s, 8, 0.05)
        return ars.tell(s, rows, rows @ w, 0.05, 0.05), None

    end, _ = jax.lax.scan(generation, state, jax.random.split(jax.random.key(1), 50))
    assert float(end.mean @ w) > 1.0
