"""One typed settings object for a training run; the CLI, config files and config.json use it.

Every field has a one-line help string; ``python -m isl_jax.run --help`` is generated from it,
so help and defaults never drift. Per-env defaults (episode length, step budget) come from
``envs.SPECS`` when a field is left unset (``None``).
"""

from __future__ import annotations

import dataclasses
import math

from isl_jax import presets
from isl_jax.config import ISLConfig
from isl_jax.values import SettingsError, coerce, format_options, parse_options, positive


def _field(default, help: str, **meta):
    return dataclasses.field(default=default, metadata={"help": help, **meta})


@dataclasses.dataclass(frozen=True)
class Settings:
    env: str = _field("reacher", "task name (see --list-envs)")
    env_options: tuple = _field(
        (), "options of the task's constructor, KEY=VALUE;KEY=VALUE (values: numbers, comma lists of numbers, "
        "true/false or words), e.g. 'near1=0.02,0.02,0.02;obs=full' for ur3_pick_place", kind="options"
    )
    pop: int | None = _field(None, "population size P", kind="int")
    split: tuple | None = _field(
        None, "learn,imitate,self-study: counts summing to --pop, or fractions summing to 1",
        kind="split",
    )
    max_steps: int | None = _field(None, "env-step budget incl. test episodes (default: the paper's per env)")
    seeds: int = _field(1, "independent seeds, run together in one compiled program")
    seed: int = _field(0, "base random seed")
    episode_length: int | None = _field(None, "episode limit (default: 1000; 50 for reacher)")
    test_episodes: int | None = _field(None, "test episodes of each generation's best agent", kind="int")
    hidden: tuple | None = _field(
        None, "hidden layer widths of the MLP policy; linear (or none): no hidden layer", kind="hidden"
    )
    activation: str = _field("tanh", "hidden activation: tanh, relu or elu")
    alpha_max: float | None = _field(None, "largest Levy step size (Eq. 10)", kind="float")
    alpha_min: float = _field(0.01, "smallest Levy step size (Eq. 10)")
    alpha_schedule: str | None = _field(
        None, "Eq. 10 reading: cos_p2 = cos(pi/2 p^2), cos2 = cos(pi/2 p)^2 (unset: cos_p2 unless the task's entry "
        "sets it)", kind="str"
    )
    clip: float | None = _field(None, "clamp factor on best's per-layer bounds", kind="float")
    p_full: float | None = _field(
        None, "imitation: probability of perturbing every parameter", kind="float"
    )
    preset: str = _field(
        "default", "default (the per-task entries), recipe (one configuration for every task, with rules on the "
        "task's facts: docs/recipe.md) or paper (the literal reading): fills the options whose default names "
        "them, where left unset"
    )
    param: str | None = _field(
        None, "theta -> weights: plain (w = theta, the paper) or fan_in (w = gain * theta / sqrt(fan_in))", kind="str"
    )
    hidden_gain: float | None = _field(None, "fan_in: gain of the hidden layers", kind="float")
    output_gain: float | None = _field(None, "fan_in: gain of the output heads", kind="float")
    init_scale: float | None = _field(None, "std of the initial N(0, s^2) sampling of theta", kind="float")
    noise: str | None = _field(
        None, "training action noise: state (log-variance head), bounded (std in [0.01, 0.5]) or none", kind="str"
    )
    symmetry: str | None = _field(
        None, "the policy's symmetry (ant): mirror (the left legs act as the mirror image of the right ones, at "
        "the same time: f(x) and its mirror averaged), glide (the mirror half a clock period later: needs one "
        "clock of an even period) or none (unset: none, the paper's, unless the task's entry sets it)", kind="str"
    )
    normalize_obs: bool | None = _field(
        None, "normalise observations by running statistics of the training episodes (true/false)", kind="bool"
    )
    common_keys: bool | None = _field(
        None, "every agent of a generation meets the same start states and noise (true/false)", kind="bool"
    )
    episodes: int | None = _field(None, "training episodes per agent; its fitness is their mean", kind="int")
    retest: bool | None = _field(
        None, "re-test the archived best every generation; score it by all its tests (true/false)", kind="bool"
    )
    paired_tests: bool | None = _field(
        None, "with retest: the generation's best and the archived best are tested on the same start states, "
        "the newcomer scored by the best's score plus their paired difference (true/false; unset, false with "
        "test_overlap or retest false)", kind="bool"
    )
    paired_shift: bool | None = _field(
        None, "with paired_tests: a re-test moves every archive entry's score with the best's (true) or only the "
        "best's own (false)", kind="bool"
    )
    beta: float = _field(1.5, "Levy index of the learning style (Eq. 5-6), in (0, 2)")
    init_generations: int = _field(
        1, "generations of initial sampling (Alg. 1's sampling_num): every agent drawn afresh before the styles start"
    )
    imitate_low: float | None = _field(None, "imitation range a of U(a, b) (Eq. 11)", kind="float")
    imitate_high: float | None = _field(None, "imitation range b of U(a, b) (Eq. 11)", kind="float")
    imitate_schedule: str | None = _field(
        None, "imitation range over the run: constant (the paper) or alpha (U(a, b) scaled by alpha(t)/alpha_max)",
        kind="str",
    )
    imitate_noise: str | None = _field(
        None, "imitation change: relative (best * (1 + U(a, b)), the paper), layer (best + U(a, b) * the RMS "
        "of best's layer: elements may change sign) or absolute (best + U(a, b))", kind="str",
    )
    learners: str | None = _field(
        None,
        "the agents the learning style moves: own (each its own vector) or ranked (the last generation's fittest)",
        kind="str",
    )
    archive_size: int | None = _field(None, "agents kept in the archive R (top-k by test return)", kind="int")
    centre_step: float | None = _field(
        None, "the styles follow a centre that moves, after every generation, by this x the direction its "
        "antithetic imitation pairs measured (ARS's update) "
        "instead of jumping to the archive's best; it starts at the archive's best; 0: off (the paper); needs "
        "an even imitation count", kind="float",
    )
    pair_top: int | None = _field(
        None, "with centre_step: only the N pairs with the highest max(f+, f-) enter the "
        "estimate (ARS's top directions); 0: all", kind="int",
    )
    test_centre: bool | None = _field(
        None, "with centre_step: each generation tests the centre after its move (the policy ARS returns) for "
        "the archive instead of the generation's fittest by training fitness (true/false; unset: false, the "
        "paper's, unless the task's entry sets it)", kind="bool"
    )
    centre_strides: int | None = _field(
        None, "with centre_step: the first N learners test strides of 1/2 to 2 times the centre's last step (one "
        "start state), and the fittest of them sizes its next steps (the log multiplier moves by 0.25 x its log "
        "stride); 0: a fixed step (unset: the preset's; recipe: 5, else 0)", kind="int",
    )
    stride_test: float | None = _field(
        None, "with centre_strides: the learners test strides of X times the centre's last step, so that the "
        "centre steps 1/X times as far as the stride the one-generation test finds fittest (unset: 1)",
        kind="float",
    )
    pair_starts: bool | None = _field(
        None, "with centre_step and common keys: each antithetic imitation pair meets a start "
        "state of its own (its two agents the same one) instead of one start state for the whole generation "
        "(true/false; unset: false)", kind="bool"
    )
    pair_std: str | None = _field(
        None, "the fitness spread the pairs' estimate is divided by: all (the std of every pair's two fitnesses, "
        "ARS's), pairs (their std about each pair's own mean, which leaves out how the pairs' start states "
        "differ) or ranks (the fitnesses' centred ranks in their place, then as all: OpenES's shaping); "
        "unset: all", kind="str"
    )
    reward_shift: float | None = _field(
        None, "training fitness: subtract this from every step's reward of training and test episodes (ARS's "
        "shift; an alive bonus of this size no longer pays for standing); reported returns use the true reward",
        kind="float",
    )
    train_horizon: int | None = _field(
        None, "training and test episodes end after this many steps (0: the episode limit); the final evaluation, "
        "--final-select, --eval and every reported return run whole episodes", kind="int",
    )
    clock: tuple | None = _field(
        None, "the controller's clock: periods in steps, N,M,..; the policy observes sin and cos of 2 pi t / N "
        "for each (t the episode's step) beside the task's observation, so it can keep a rhythm (a gait); "
        "none: no clock (the paper)", kind="periods",
    )
    final_episodes: int = _field(100, "fresh episodes per seed of the final evaluation of the returned policy")
    final_select: int | None = _field(
        None, "a selection at the budget's end: every archived agent plays this many episodes (the task's own "
        "reward, the same start states for all, keys apart from training's and the final evaluation's) and the "
        "best mean is the returned policy; archive size x N x episode length steps are kept out of training's "
        "budget for it; 0: the archive's best by its tests (unset: the preset's, 0; the default preset's halfcheetah "
        "entry: 20)", kind="int"
    )
    solver_preset: str = _field("fast", "MJX solver preset: fast or brax")
    chunk: int | None = _field(None, "generations per jitted call (default: ~100 progress updates)")
    agent_chunk: int | None = _field(None, "agents per evaluation block (default: all at once)")
    exit_check: int = _field(
        50, "stop an episode batch once all agents are done, checking every N steps (0: never, one scan)"
    )
    unroll: int = _field(1, "time steps per iteration of the compiled time loop (lax.scan unroll)")
    test_overlap: bool = _field(
        False, "test each best in the next generation's rollout (one rollout per generation)", flag=True
    )
    time_limit: float | None = _field(
        None, "stop after the chunk that passes this many minutes of this call's run time (a resume counts afresh)",
        kind="float",
    )
    checkpoint_every: int = _field(10, "checkpoint every N chunks (and always at the end)")
    devices: int | None = _field(None, "devices to shard the population over (default: all local ones)")
    coordinator: str = _field("", "multi-host: coordinator address host:port (process 0's)")
    num_processes: int | None = _field(None, "multi-host: number of processes")
    process_id: int | None = _field(None, "multi-host: this process's index, 0 .. num_processes-1")
    out: str = _field("runs", "parent folder of the run folder <env>-<timestamp>")
    quiet: bool = _field(False, "one line per chunk instead of a progress bar", flag=True)
    no_compile_cache: bool = _field(
        False, "do not use JAX's persistent compilation cache ($JAX_COMPILATION_CACHE_DIR or "
        "~/.cache/isl_jax/jax_compilation_cache)", flag=True
    )

    def __post_init__(self):
        # KEY=VALUE text or a mapping, as the library or a config file gives it: one canonical form.
        object.__setattr__(self, "env_options", parse_options(self.env_options))
        for name in ("seeds", "checkpoint_every", "unroll", "final_episodes"):
            positive(name, getattr(self, name))
        if not isinstance(self.exit_check, int) or isinstance(self.exit_check, bool) or self.exit_check < 0:
            raise SettingsError(f"exit_check must be a non-negative integer (0: off), got {self.exit_check!r}")
        optional = ("max_steps", "episode_length", "chunk", "agent_chunk", "devices", "num_processes", "episodes",
                    "archive_size", "test_episodes", "pop")
        for name in optional:
            if getattr(self, name) is not None:
                positive(name, getattr(self, name))
        if self.process_id is not None and self.process_id < 0:
            raise SettingsError(f"process_id must be >= 0, got {self.process_id}")
        if self.seed < 0:
            raise SettingsError(f"seed must be >= 0, got {self.seed}")
        if self.time_limit is not None and not (math.isfinite(self.time_limit) and self.time_limit > 0):
            raise SettingsError(f"time_limit must be a positive number of minutes, got {self.time_limit}")
        for name in ("alpha_max", "alpha_min", "clip", "p_full", "init_scale", "hidden_gain", "output_gain", "beta",
                     "imitate_low", "imitate_high"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                raise SettingsError(f"{name} must be finite, got {value}")
        if self.final_select is not None and (not isinstance(self.final_select, int)
                                              or isinstance(self.final_select, bool) or self.final_select < 0):
            raise SettingsError(f"final_select must be a non-negative integer (0: off), got {self.final_select!r}")
        value = self.train_horizon
        if value is not None and (not isinstance(value, int) or isinstance(value, bool) or value < 0):
            raise SettingsError(f"train_horizon must be a non-negative integer (0: off), got {value!r}")
        if self.clock is not None and any(not isinstance(p, int) or isinstance(p, bool) or p < 2 for p in self.clock):
            raise SettingsError(f"clock periods must be integers >= 2 (steps), got {self.clock!r}")
        for name in ("hidden_gain", "output_gain", "init_scale"):
            if getattr(self, name) is not None and getattr(self, name) <= 0:
                raise SettingsError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.hidden is not None and any(not isinstance(h, int) or isinstance(h, bool) or h <= 0
                                           for h in self.hidden):
            raise SettingsError(f"hidden sizes must be positive integers, got {','.join(map(str, self.hidden))}")
        if self.solver_preset not in ("fast", "brax"):
            raise SettingsError(f"solver_preset must be fast or brax, got {self.solver_preset!r}")
        if self.preset not in presets.PRESETS:
            raise SettingsError(f"unknown preset {self.preset!r}; valid: {', '.join(presets.PRESETS)}")
        from isl_jax.policy import ACTIVATIONS, NOISES, PARAMS

        for name, valid in (("param", PARAMS), ("noise", NOISES), ("activation", ACTIVATIONS)):
            if getattr(self, name) is not None and getattr(self, name) not in valid:
                raise SettingsError(f"unknown {name} {getattr(self, name)!r}; valid: {', '.join(valid)}")
        from isl_jax.config import IMITATE_NOISES, IMITATE_SCHEDULES, LEARNERS

        if self.imitate_noise is not None and self.imitate_noise not in IMITATE_NOISES:
            raise SettingsError(f"unknown imitate_noise {self.imitate_noise!r}; valid: {', '.join(IMITATE_NOISES)}")
        if self.imitate_schedule is not None and self.imitate_schedule not in IMITATE_SCHEDULES:
            raise SettingsError(
                f"unknown imitate_schedule {self.imitate_schedule!r}; valid: {', '.join(IMITATE_SCHEDULES)}"
            )
        from isl_jax.config import PAIR_STDS

        if self.pair_std is not None and self.pair_std not in PAIR_STDS:
            raise SettingsError(f"unknown pair_std {self.pair_std!r}; valid: {', '.join(PAIR_STDS)}")
        object.__setattr__(self, "symmetry", _symmetry_name(self.symmetry))
        if self.learners is not None and self.learners not in LEARNERS:
            raise SettingsError(f"unknown learners {self.learners!r}; valid: {', '.join(LEARNERS)}")

    def resolved(self) -> Settings:
        """Fill per-env defaults (episode length, step budget) from ``envs.SPECS``."""
        import envs

        spec = envs.spec(self.env)
        episode_length = self.episode_length or spec.episode_length
        preset = {k: v for k, v in presets.preset_values(self.preset, self.env, episode_length).items()
                  if getattr(self, k) is None}
        if self.paired_tests is None and (self.test_overlap or not preset.get("retest", self.retest)):
            preset["paired_tests"] = False  # paired tests need re-testing and a test call of their own
            if self.paired_shift is None:
                preset["paired_shift"] = True  # a preset's choice for paired tests, which are off
        out = dataclasses.replace(self, max_steps=self.max_steps or spec.max_env_steps, episode_length=episode_length,
                                  **preset)
        if out.symmetry is None:  # neither the command line nor the preset sets one: none
            out = dataclasses.replace(out, symmetry="none")
        if out.train_horizon > out.episode_length:
            raise SettingsError(f"train_horizon {out.train_horizon} is longer than the episode limit "
                                f"{out.episode_length}")
        return out

    def isl_config(self) -> ISLConfig:
        """The optimiser's config: every ISLConfig field this run sets (``ISL_NAMES`` maps the
        CLI's names onto its own), per-env and preset defaults filled in."""
        s = self.resolved()
        cfg = _config(ISLConfig, s, ISL_NAMES)
        reserve = s.final_select_steps()
        if reserve:
            if reserve >= s.max_steps:
                raise SettingsError(f"final_select {s.final_select} keeps {reserve:,} steps for the selection, not "
                                    f"less than max_steps {s.max_steps:,}: fewer episodes or a larger budget")
            cfg = dataclasses.replace(cfg, train_env_steps=s.max_steps - reserve)
        return cfg

    def final_select_steps(self) -> int:
        """The env steps kept out of training's budget for ``--final-select`` (every episode at its limit)."""
        s = self.resolved()
        return s.archive_size * s.final_select * s.episode_length

    def rollout_config(self, deterministic: bool = False):
        """The episode settings of this run (per-env and preset defaults filled in)."""
        from isl_jax.rollout import RolloutConfig

        s = self.resolved()
        groups = ()
        if s.pair_starts:
            from isl_jax import centre

            cfg = s.isl_config()
            if not cfg.pairs:
                raise SettingsError("pair_starts gives each imitation pair its own start state: it needs "
                                    "centre_step (--search)")
            if not s.common_keys:
                raise SettingsError("pair_starts shares a start state within each pair: it needs common_keys true "
                                    "(--rollout)")
            groups = centre.pair_groups(cfg)
        tables = ()
        if s.symmetry not in (None, "none"):
            from envs import symmetry

            try:
                tables = symmetry.tables(s.env, s.symmetry, s.clock or ())
            except ValueError as err:
                raise SettingsError(str(err)) from None
        return _config(RolloutConfig, s, ROLLOUT_NAMES, deterministic=deterministic, exit_check=s.exit_check or None,
                       key_groups=groups, symmetry=tables)

    def make_env(self):
        """The task these settings name, built with their solver preset and ``env_options``;
        SettingsError (one line) for an option the task does not take or a value it refuses."""
        import envs

        try:
            clock = self.resolved().clock
            return envs.make(self.env, solver_preset=self.solver_preset, **({"clock": clock} if clock else {}),
                             **dict(self.env_options))
        except envs.UnknownEnvError as err:
            raise SettingsError(str(err)) from None
        except (TypeError, ValueError) as err:
            if not self.env_options:
                raise
            raise SettingsError(f"env_options {format_options(self.env_options)!r} for {self.env}: {err}") from None

    def to_json(self) -> dict:
        out = {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}
        out["env_options"] = {k: list(v) if isinstance(v, tuple) else v for k, v in self.env_options}
        return out

    @classmethod
    def from_run(cls, data: dict) -> Settings:
        """The settings a run folder's ``config.json`` saved. A setting added since the run was
        made takes the value that run used (``presets.RUN_FOLDER_DEFAULTS``), not today's preset; a setting
        removed since (``presets.RETIRED``) is dropped where the run left it off, and refused where it did not."""
        used = presets.retired_used(data)
        if used:
            raise SettingsError(f"this run folder used {', '.join(used)}, removed since (docs/ablation.md keeps "
                                "its studies): it cannot be resumed or re-evaluated by this version")
        data = {k: v for k, v in data.items() if k not in presets.RETIRED}
        return cls.from_dict({**presets.RUN_FOLDER_DEFAULTS, **data})

    @classmethod
    def from_dict(cls, data: dict) -> Settings:
        names = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise SettingsError(f"unknown setting(s): {', '.join(unknown)}")
        if "exit_check" in data and data["exit_check"] is None:  # run folders from before 0 meant off
            data = {**data, "exit_check": 0}
        return cls(**{k: coerce(names[k], v) for k, v in data.items()})


# The CLI's names of the configs' fields where they differ; every other field of ISLConfig and
# RolloutConfig that Settings has takes its value under the same name.
ISL_NAMES = {"pop_size": "pop", "max_env_steps": "max_steps"}
ROLLOUT_NAMES = {"chunk_size": "agent_chunk"}


def _config(cls, settings: Settings, names: dict, **fixed):
    """``cls`` from the fields of ``settings`` it shares (``names``: renamed ones) and ``fixed``."""
    have = {f.name for f in dataclasses.fields(Settings)}
    values = {}
    for f in dataclasses.fields(cls):
        source = names.get(f.name, f.name)
        if f.name in fixed:
            values[f.name] = fixed[f.name]
        elif source in have:
            values[f.name] = getattr(settings, source)
    return cls(**values)


def _symmetry_name(value):
    """A ``--symmetry`` value checked: None (unset), ``none`` (also as "", how the option's first run folders
    wrote it) or one of ``envs.symmetry.MODES``."""
    from envs.symmetry import MODES

    value = "none" if value == "" else value
    if value is not None and value not in (*MODES, "none"):
        raise SettingsError(f"unknown symmetry {value!r}; valid: {', '.join(MODES)}, none")
    return value
