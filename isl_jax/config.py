"""ISLConfig: every hyperparameter of Intelligent Social Learning, validated, paper defaults.

The config is frozen and hashable so it can be passed to jitted functions as a static argument.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

SCHEDULES = ("cos_p2", "cos2")
LEARNERS = ("own", "ranked")
IMITATE_SCHEDULES = ("constant", "alpha")
IMITATE_NOISES = ("relative", "layer", "absolute")
PAIR_STDS = ("all", "pairs", "ranks")
# ``step_tests``: how far one generation's fittest stride moves the log step multiplier, and its bounds.
STEP_RATE = 0.25
STEP_RANGE = (1 / 8, 8.0)


class ConfigError(ValueError):
    """A hyperparameter has a value ISL cannot run with."""


@dataclasses.dataclass(frozen=True)
class ISLConfig:
    """Hyperparameters of ISL (paper Alg. 1-3). Defaults are the paper's.

    ``split`` gives the sizes of the learning / imitation / self-study groups, as counts that
    sum to ``pop_size`` or as fractions that sum to 1 (rounded to counts at construction).
    """

    pop_size: int = 10
    split: tuple = (5, 3, 2)
    alpha_max: float = 0.1  # Eq. 10
    alpha_min: float = 0.01  # Eq. 10
    alpha_schedule: str = "cos_p2"  # Eq. 10, see levy.alpha_schedule
    beta: float = 1.5  # Eq. 5-6, Mantegna's power-law index
    imitate_low: float = -1.0  # Eq. 11, a
    imitate_high: float = 1.0  # Eq. 11, b
    p_full: float = 0.5  # Eq. 11, probability of perturbing every element
    clip: float = 1.5  # Alg. 3 line 10
    test_episodes: int = 5  # Alg. 1 lines 8-10 and 24-26
    init_generations: int = 1  # Alg. 1 "sampling_num"
    init_scale: float = 1.0  # std of the initial N(0, init_scale^2) sampling
    max_env_steps: int = 1_000_000  # the step budget; alpha's progress is env_steps / this
    # Training stops once this many are spent (None: at ``max_env_steps``); the rest of the budget is
    # the caller's, e.g. a final selection among the archive (``--final-select``). The schedules still
    # read progress against ``max_env_steps``, so training up to here is that of a run without a reserve.
    train_env_steps: int | None = None
    archive_size: int = 1  # top-k of the archive R by test fitness
    # Test each generation's best in the next generation's batched rollout instead of a rollout
    # of its own: one sequential episode per generation instead of two, at the cost of a
    # one-generation lag of the archive (see isl.step).
    test_overlap: bool = False
    # Test the archive's best again every generation (``test_episodes`` more episodes, in the
    # same call as the generation's best) and score it by the mean of all its test episodes, so
    # the archive does not keep a lucky draw (the maximum of noisy means).
    retest: bool = False
    # With ``retest``: the generation's best and the archive's best play their test episodes on the
    # same start states (episode i of both from one key), and the newcomer enters the archive at the
    # best's score plus their paired mean difference; a re-test moves every entry's score with the
    # best's, so the archive's order changes only through paired comparisons. (Most of a test
    # return's variance is the start state: on reacher the paired difference of two archived
    # policies has about 1/8 of one return's standard deviation.)
    paired_tests: bool = False
    # With ``paired_tests``: whether a re-test moves every archive entry's score with the best's
    # (True) or the best's own score only (False). Moving them all keeps the order set by paired
    # comparisons, and with it a bad entry that reached the top on one unlucky pairing (a newcomer
    # that fell a little later than the best, on a start state where the best fell): the entries
    # it displaced sink with it. Re-tested on its own, it sinks below them again.
    paired_shift: bool = True
    # Which agents the learning style moves (Eq. 8's theta_i(t)): "own", each learner its own
    # vector from generation to generation; "ranked", the n_learn fittest agents of the last
    # generation (by training fitness), whichever style produced them.
    learners: str = "own"
    # The imitation range over the run: "constant", U(a, b) throughout (the paper); "alpha", U(a, b)
    # scaled by alpha(t) / alpha_max, so imitation narrows with the learning step's schedule (Eq. 10).
    imitate_schedule: str = "constant"
    # The imitation change: "relative", best * (1 + U(a, b)) (Eq. 11; no element ever changes
    # sign for a >= -1, so the signs of the first good agent stay for the whole run); "layer",
    # best + U(a, b) * the RMS of best's layer, the same size of change spread over every element;
    # "absolute", best + U(a, b), one size for every element (ARS's fixed exploration noise).
    imitate_noise: str = "relative"
    # The styles follow a centre instead of the archive's best: the imitators are antithetic pairs about
    # it and, after every style generation, it moves by ``centre_step * g`` (g the pairs' estimate): ARS's update
    # (Mania et al. 2018) as the group's own move, so the agent everyone follows changes by what all pairs
    # measured, never by one lucky episode. It starts at the archive's best of the sampling generations; the
    # archive and the returned policy are as without it. Kept in ``ISLState.centre``. 0: off (the paper).
    centre_step: float = 0.0
    # With pairs: only the ``pair_top`` pairs with the highest max(f+, f-) enter the estimate (ARS's top
    # directions b); 0: all of them.
    pair_top: int = 0
    # With ``centre_step``: the agent each generation tests for the archive is the centre after its move (the
    # policy ARS returns) instead of the generation's fittest by training fitness (the largest of P one-episode
    # scores, the luckiest as much as the best). The sampling generations test their fittest as without it.
    test_centre: bool = False
    # The fitness spread the pairs' estimate is divided by (``ars.direction``): "all", the std of the
    # 2m fitnesses (ARS's sigma_R); "pairs", their std about each pair's own mean (the RMS of the half
    # differences), which leaves out how the pairs' start states differ (``Settings.pair_starts``): the step
    # is then the same whether the pairs share one start state or each meets its own.
    pair_std: str = "all"
    # With ``centre_step``: the learners size the centre's step, a line search by the learning style. Each of
    # ``step_tests`` strides s_k (geometric from 1/2 to 2) of the centre's last move, from where it stood, is
    # played by n_learn / step_tests learners (replicate j on pair j's start state with ``pair_starts``); the log
    # of the step's multiplier then moves by ``STEP_RATE * log s_k`` of the stride with the best mean (within
    # ``STEP_RANGE``), and the centre's next move is ``centre_step`` times the multiplier times the estimate.
    # Kept in ``ISLState.stride``. 0: off (a fixed step).
    step_tests: int = 0
    def __post_init__(self):
        counts = self._split_counts()
        object.__setattr__(self, "split", counts)
        for name in ("alpha_max", "alpha_min", "beta", "clip", "init_scale", "p_full"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"{name} must be a finite number, got {value!r}")
        self._check_pairs(counts)
        # (With a centre the imitators are its pairs, and most of the population is theirs by design.)
        if not counts[0] >= counts[1] >= counts[2] and not self.centre_step > 0:
            warnings.warn(
                f"split {counts}: the paper uses learn >= imitate >= self-study", stacklevel=3
            )
        if self.alpha_min < 0:
            raise ConfigError(f"alpha_min must be >= 0, got {self.alpha_min}")
        if self.alpha_min > self.alpha_max:
            raise ConfigError(
                f"alpha_min ({self.alpha_min}) must not exceed alpha_max ({self.alpha_max})"
            )
        if self.alpha_schedule not in SCHEDULES:
            raise ConfigError(
                f"alpha_schedule must be one of {SCHEDULES}, got {self.alpha_schedule!r}"
            )
        if not 0 < self.beta < 2:
            raise ConfigError(f"beta must lie in (0, 2) for a Levy-stable step, got {self.beta}")
        if not self.imitate_low < self.imitate_high:
            raise ConfigError(
                f"imitate_low (a={self.imitate_low}) must be < imitate_high (b={self.imitate_high})"
            )
        if not 0 <= self.p_full <= 1:
            raise ConfigError(f"p_full must lie in [0, 1], got {self.p_full}")
        if self.clip <= 0:
            raise ConfigError(f"clip must be > 0, got {self.clip}")
        if self.init_scale <= 0:
            raise ConfigError(f"init_scale must be > 0, got {self.init_scale}")
        if self.learners not in LEARNERS:
            raise ConfigError(f"learners must be one of {', '.join(LEARNERS)}, got {self.learners!r}")
        if self.imitate_schedule not in IMITATE_SCHEDULES:
            raise ConfigError(
                f"imitate_schedule must be one of {', '.join(IMITATE_SCHEDULES)}, got {self.imitate_schedule!r}"
            )
        if self.imitate_noise not in IMITATE_NOISES:
            raise ConfigError(
                f"imitate_noise must be one of {', '.join(IMITATE_NOISES)}, got {self.imitate_noise!r}"
            )
        for name in ("test_overlap", "retest", "paired_tests", "paired_shift", "test_centre"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.paired_tests and not self.retest:
            raise ConfigError("paired_tests compares the generation's best with the re-tested best: it needs retest")
        if not self.paired_shift and not self.paired_tests:
            raise ConfigError("paired_shift=False changes how paired tests re-score the archive: it needs paired_tests")
        if self.pair_std not in PAIR_STDS:
            raise ConfigError(f"pair_std must be one of {', '.join(PAIR_STDS)}, got {self.pair_std!r}")
        if self.test_centre and not self.centre_step:
            raise ConfigError("test_centre tests the centre that centre_step moves: it needs centre_step > 0")
        if self.test_centre and self.test_overlap:
            raise ConfigError("test_centre tests this generation's centre: it does not work with test_overlap")
        if self.paired_tests and self.test_overlap:
            raise ConfigError("paired_tests needs the tests in a call of their own: it does not work with test_overlap")
        for name in ("test_episodes", "init_generations", "max_env_steps", "archive_size"):
            value = getattr(self, name)
            if not _is_int(value) or value <= 0:
                raise ConfigError(f"{name} must be a positive integer, got {value!r}")
        if self.train_env_steps is not None and (not _is_int(self.train_env_steps)
                                                 or not 0 < self.train_env_steps <= self.max_env_steps):
            raise ConfigError(f"train_env_steps must be an integer in (0, max_env_steps], got {self.train_env_steps!r}")

    def _split_counts(self) -> tuple:
        """``split`` as three counts summing to ``pop_size`` (fractions summing to 1 rounded to counts)."""
        split = tuple(self.split)
        if len(split) != 3:
            raise ConfigError(f"split must have 3 entries (learn, imitate, self-study), got {split}")
        if not _is_int(self.pop_size) or self.pop_size <= 0:
            raise ConfigError(f"pop_size must be a positive integer, got {self.pop_size!r}")
        if all(_is_int(s) for s in split):
            counts = tuple(int(s) for s in split)
        elif all(isinstance(s, (int, float)) for s in split) and math.isclose(sum(split), 1.0):
            counts = _fractions_to_counts(split, self.pop_size)
        else:
            raise ConfigError(
                f"split must be 3 counts summing to pop_size or 3 fractions summing to 1, got {split}"
            )
        if any(c < 0 for c in counts):
            raise ConfigError(f"split counts must be >= 0, got {counts}")
        if sum(counts) != self.pop_size:
            raise ConfigError(
                f"split {counts} sums to {sum(counts)}, not pop_size {self.pop_size}"
            )
        return counts

    def _check_pairs(self, counts: tuple) -> None:
        """The centre's options: their ranges, and a split they can run with."""
        if not isinstance(self.centre_step, (int, float)) or isinstance(self.centre_step, bool) or not (
                math.isfinite(self.centre_step) and self.centre_step >= 0):
            raise ConfigError(f"centre_step must be a finite number >= 0, got {self.centre_step!r}")
        pairs = self.pairs
        if not _is_int(self.pair_top) or self.pair_top < 0:
            raise ConfigError(f"pair_top must be an integer >= 0, got {self.pair_top!r}")
        if self.pair_top and not pairs:
            raise ConfigError("pair_top picks among the imitation pairs: it needs centre_step > 0")
        if pairs and self.pair_top > counts[1] // 2:
            raise ConfigError(f"pair_top ({self.pair_top}) must be <= the pairs' count ({counts[1] // 2})")
        k = self.step_tests
        if not _is_int(k) or k < 0 or k == 1:
            raise ConfigError(f"step_tests must be 0 or an integer >= 2 (strides from 1/2 to 2), got {k!r}")
        if k and not (pairs and counts[0] >= k and counts[0] % k == 0):
            raise ConfigError(f"step_tests sizes the step of the centre that centre_step moves, with its learners: "
                              f"it needs centre_step > 0 and a multiple of {k} learners, got {counts[0]}")
        if pairs and (counts[1] < 2 or counts[1] % 2):
            raise ConfigError(f"centre_step draws the imitators in pairs: their count must be even and >= 2, "
                              f"got {counts[1]}")

    @property
    def pairs(self) -> bool:
        """Whether imitation draws antithetic pairs (``centre_step``)."""
        return self.centre_step > 0

    @property
    def training_steps(self) -> int:
        """Where training stops: ``train_env_steps``, or the whole budget."""
        return self.max_env_steps if self.train_env_steps is None else self.train_env_steps

    @property
    def n_learn(self) -> int:
        return self.split[0]

    @property
    def n_imitate(self) -> int:
        return self.split[1]

    @property
    def n_self_study(self) -> int:
        return self.split[2]

    def replace(self, **changes) -> ISLConfig:
        return dataclasses.replace(self, **changes)


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _fractions_to_counts(fractions, total: int) -> tuple:
    """Largest-remainder rounding of fractions to counts summing to ``total``."""
    raw = [f * total for f in fractions]
    counts = [math.floor(r) for r in raw]
    order = sorted(range(3), key=lambda i: raw[i] - counts[i], reverse=True)
    for i in order[: total - sum(counts)]:
        counts[i] += 1
    return tuple(counts)
