"""One typed settings object for a training run; the CLI, config files and config.json use it.

``Settings`` holds the run's own settings and one frozen section of each kind (``isl_jax.sections``: search,
policy, rollout), each validating its own fields; it is built and read flat (``Settings(env="ant",
centre_step=0.02).centre_step``), as the CLI and config.json name every setting. Every field has a one-line help
string; ``python -m isl_jax.run --help`` is generated from it, so help and defaults never drift. What a run does not
give is filled when the settings are built: the preset's values for its task and the task's episode limit and step
budget (``envs.SPECS``), so that what is built is what runs and a run folder's ``config.json`` holds all of it.
"""

from __future__ import annotations

import dataclasses
import math

from isl_jax import presets
from isl_jax.config import ISLConfig
from isl_jax.sections import BASE, CLASSES, SECTION_OF, Policy, Rollout, Search, setting
from isl_jax.values import SettingsError, coerce, format_options, parse_options, positive


@dataclasses.dataclass(frozen=True, init=False)
class Settings:
    env: str = setting("reacher", "task name (see --list-envs)")
    env_options: tuple = setting(
        (), "options of the task's constructor, KEY=VALUE;KEY=VALUE (values: numbers, comma lists of numbers, "
        "true/false or words), e.g. 'near1=0.02,0.02,0.02;obs=full' for ur3_pick_place", kind="options"
    )
    pop: int = setting(BASE["pop"], "population size P", kind="int")
    split: tuple = setting(
        BASE["split"], "learn,imitate,self-study: counts summing to --pop, or fractions summing to 1",
        kind="split",
    )
    max_steps: int | None = setting(None, "env-step budget incl. test episodes (default: the paper's per env)")
    seeds: int = setting(1, "independent seeds, run together in one compiled program")
    seed: int = setting(0, "base random seed")
    episode_length: int | None = setting(None, "episode limit (default: 1000; 50 for reacher)")
    test_episodes: int = setting(BASE["test_episodes"], "test episodes of each generation's best agent", kind="int")
    hidden: tuple = setting(
        BASE["hidden"], "hidden layer widths of the MLP policy; linear (or none): no hidden layer", kind="hidden"
    )
    activation: str = setting("tanh", "hidden activation: tanh, relu or elu")
    alpha_max: float = setting(BASE["alpha_max"], "largest Levy step size (Eq. 10)", kind="float")
    preset: str = setting(
        "default", "default (the per-task entries), recipe (one configuration for every task, with rules on the "
        "task's facts: docs/recipe.md) or paper (the literal reading): fills the options whose default names "
        "them, where left unset"
    )
    reward_shift: float = setting(
        BASE["reward_shift"],
        "training fitness: subtract this from every step's reward of training and test episodes (ARS's "
        "shift; an alive bonus of this size no longer pays for standing); reported returns use the true reward",
        kind="float",
    )
    train_horizon: int = setting(
        BASE["train_horizon"],
        "training and test episodes end after this many steps (0: the episode limit); the final evaluation, "
        "--final-select, --eval and every reported return run whole episodes", kind="int",
    )
    final_episodes: int = setting(100, "fresh episodes per seed of the final evaluation of the returned policy")
    final_select: int = setting(
        BASE["final_select"],
        "a selection at the budget's end: every archived agent plays this many episodes (the task's own "
        "reward, the same start states for all, keys apart from training's and the final evaluation's) and the "
        "best mean is the returned policy; archive size x N x episode length steps are kept out of training's "
        "budget for it; 0: the archive's best by its tests (unset: the preset's, 0; the default preset's halfcheetah "
        "entry: 20)", kind="int"
    )
    time_limit: float | None = setting(
        None, "stop after the chunk that passes this many minutes of this call's run time (a resume counts afresh)",
        kind="float",
        mechanics=True,
    )
    checkpoint_every: int = setting(10, "checkpoint every N chunks (and always at the end)", mechanics=True)
    devices: int | None = setting(
        None, "devices to shard the population over (default: all local ones)", mechanics=True
    )
    coordinator: str = setting("", "multi-host: coordinator address host:port (process 0's)", mechanics=True)
    num_processes: int | None = setting(None, "multi-host: number of processes", mechanics=True)
    process_id: int | None = setting(None, "multi-host: this process's index, 0 .. num_processes-1", mechanics=True)
    out: str = setting("runs", "parent folder of the run folder <env>-<timestamp>", mechanics=True)
    quiet: bool = setting(False, "one line per chunk instead of a progress bar", flag=True, mechanics=True)
    no_compile_cache: bool = setting(
        False, "do not use JAX's persistent compilation cache ($JAX_COMPILATION_CACHE_DIR or "
        "~/.cache/isl_jax/jax_compilation_cache)", flag=True,
        mechanics=True,
    )
    search: Search = dataclasses.field(default_factory=Search, metadata={"section": True})
    policy: Policy = dataclasses.field(default_factory=Policy, metadata={"section": True})
    rollout: Rollout = dataclasses.field(default_factory=Rollout, metadata={"section": True})

    def __init__(self, **values):
        """Settings from flat keywords (a section's own names, e.g. ``centre_step``, go to their section, over any
        section object given as ``search=``, ``policy=`` or ``rollout=``). A setting not given (or given as None)
        takes the preset's value for the task (``presets.preset_values``: the task's entry over the preset, the
        recipe's rules), the task's episode limit and step budget, or else its default: what is built is what
        runs."""
        for name in CLASSES:  # a section given: its settings, each as if given flat (a flat one over it)
            section = values.pop(name, None)
            values = {**({f.name: getattr(section, f.name) for f in dataclasses.fields(section)} if section else {}),
                      **values}
        values = {k: v for k, v in values.items() if v is not None}
        values = {**_filled(values), **values}
        for name, cls in CLASSES.items():
            object.__setattr__(self, name, cls(**{k: values.pop(k) for k in [k for k in values
                                                                               if SECTION_OF.get(k) == name]}))
        unknown = sorted(set(values) - set(OWN))
        if unknown:
            raise TypeError(f"Settings got unexpected keyword argument(s): {', '.join(unknown)}")
        for name, f in OWN.items():
            object.__setattr__(self, name, values[name] if name in values else f.default)
        self.__post_init__()

    def __getattr__(self, name):  # a section's setting, read flat
        section = SECTION_OF.get(name)
        if section is None:
            raise AttributeError(f"'Settings' object has no attribute {name!r}")
        return getattr(getattr(self, section), name)

    def __post_init__(self):
        # KEY=VALUE text or a mapping, as the library or a config file gives it: one canonical form.
        object.__setattr__(self, "env_options", parse_options(self.env_options))
        for name in ("seeds", "checkpoint_every", "final_episodes"):
            positive(name, getattr(self, name))
        for name in ("max_steps", "episode_length", "test_episodes", "pop"):
            positive(name, getattr(self, name))
        for name in ("devices", "num_processes"):  # None: all local devices, one process
            if getattr(self, name) is not None:
                positive(name, getattr(self, name))
        if self.process_id is not None and self.process_id < 0:
            raise SettingsError(f"process_id must be >= 0, got {self.process_id}")
        if self.seed < 0:
            raise SettingsError(f"seed must be >= 0, got {self.seed}")
        if self.time_limit is not None and not (math.isfinite(self.time_limit) and self.time_limit > 0):
            raise SettingsError(f"time_limit must be a positive number of minutes, got {self.time_limit}")
        if not math.isfinite(self.alpha_max):
            raise SettingsError(f"alpha_max must be finite, got {self.alpha_max}")
        if not isinstance(self.final_select, int) or isinstance(self.final_select, bool) or self.final_select < 0:
            raise SettingsError(f"final_select must be a non-negative integer (0: off), got {self.final_select!r}")
        value = self.train_horizon
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise SettingsError(f"train_horizon must be a non-negative integer (0: off), got {value!r}")
        if any(not isinstance(h, int) or isinstance(h, bool) or h <= 0 for h in self.hidden):
            raise SettingsError(f"hidden sizes must be positive integers, got {','.join(map(str, self.hidden))}")
        _check_preset(self.preset)
        from isl_jax.policy import ACTIVATIONS

        if self.activation not in ACTIVATIONS:
            raise SettingsError(f"unknown activation {self.activation!r}; valid: {', '.join(ACTIVATIONS)}")
        if self.train_horizon > self.episode_length:
            raise SettingsError(f"train_horizon {self.train_horizon} is longer than the episode limit "
                                f"{self.episode_length}")

    def isl_config(self) -> ISLConfig:
        """The optimiser's config: every ISLConfig field this run sets (``ISL_NAMES`` maps the
        CLI's names onto its own), per-env and preset defaults filled in."""
        cfg = _config(ISLConfig, self, ISL_NAMES)
        reserve = self.final_select_steps()
        if reserve:
            if reserve >= self.max_steps:
                raise SettingsError(f"final_select {self.final_select} keeps {reserve:,} steps for the selection, "
                                    f"not less than max_steps {self.max_steps:,}: fewer episodes or a larger budget")
            cfg = dataclasses.replace(cfg, train_env_steps=self.max_steps - reserve)
        return cfg

    def final_select_steps(self) -> int:
        """The env steps kept out of training's budget for ``--final-select`` (every episode at its limit)."""
        return self.archive_size * self.final_select * self.episode_length

    def rollout_config(self, deterministic: bool = False):
        """The episode settings of this run (per-env and preset defaults filled in)."""
        from isl_jax.rollout import RolloutConfig

        groups = ()
        if self.pair_starts:
            from isl_jax import hybrid

            cfg = self.isl_config()
            if not cfg.pairs:
                raise SettingsError("pair_starts gives each imitation pair its own start state: it needs "
                                    "centre_step (--search)")
            if not self.common_keys:
                raise SettingsError("pair_starts shares a start state within each pair: it needs common_keys true "
                                    "(--rollout)")
            groups = hybrid.pair_groups(cfg)
        tables = ()
        if self.symmetry != "none":
            from envs import symmetry

            try:
                tables = symmetry.tables(self.env, self.symmetry, self.clock)
            except ValueError as err:
                raise SettingsError(str(err)) from None
        return _config(RolloutConfig, self, ROLLOUT_NAMES, deterministic=deterministic,
                       exit_check=self.exit_check or None, key_groups=groups, symmetry=tables)

    def make_env(self):
        """The task these settings name, built with their solver preset and ``env_options``;
        SettingsError (one line) for an option the task does not take or a value it refuses."""
        import envs

        try:
            return envs.make(self.env, solver_preset=self.solver_preset,
                             **({"clock": self.clock} if self.clock else {}),
                             **dict(self.env_options))
        except envs.UnknownEnvError as err:
            raise SettingsError(str(err)) from None
        except (TypeError, ValueError) as err:
            if not self.env_options:
                raise
            raise SettingsError(f"env_options {format_options(self.env_options)!r} for {self.env}: {err}") from None

    def to_json(self) -> dict:
        out = {k: list(getattr(self, k)) if isinstance(getattr(self, k), tuple) else getattr(self, k) for k in FIELDS}
        out["env_options"] = {k: list(v) if isinstance(v, tuple) else v for k, v in self.env_options}
        return out

    @classmethod
    def from_config(cls, config: dict) -> Settings:
        """The settings of a run folder's ``config.json`` (``{"schema": N, "settings": {...}}``, the schema
        ``SCHEMA`` or, with none named, 1): a folder of schema 2 or later lists every setting of its schema (one
        missing: a damaged file), the settings later schemas added (``presets.ADDED_IN``) taking the value it ran
        with; schema 1's are read by ``from_run``."""
        schema, data = config.get("schema", 1), config["settings"]
        if not isinstance(schema, int) or not 1 <= schema <= SCHEMA:
            raise SettingsError(f"config.json of schema {schema!r}: this version reads schemas 1 to {SCHEMA}")
        later = {k for n, added in presets.ADDED_IN.items() if n > schema for k in added}
        missing = sorted(set(FIELDS) - set(data) - later)
        if schema > 1 and missing:
            raise SettingsError(f"config.json lacks {', '.join(missing)}: a damaged file")
        return cls.from_run(data)

    @classmethod
    def from_run(cls, data: dict) -> Settings:
        """The settings a run folder's ``config.json`` saved (or a record lists). A setting added since the run
        was made takes the value that run used (``presets.RUN_FOLDER_DEFAULTS``, ``ADDED_IN``), not today's preset;
        a setting removed since (``presets.RETIRED``) is dropped where the run left it off, and refused where it
        did not."""
        used = presets.retired_used(data)
        if used:
            raise SettingsError(f"this run folder used {', '.join(used)}, removed since (docs/ablation.md keeps "
                                "its studies): it cannot be resumed or re-evaluated by this version")
        data = {k: v for k, v in data.items() if k not in presets.RETIRED}
        added = {k: v for later in presets.ADDED_IN.values() for k, v in later.items()}
        return cls.from_dict({**presets.RUN_FOLDER_DEFAULTS, **added, **data})

    @classmethod
    def from_dict(cls, data: dict) -> Settings:
        names = FIELDS
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise SettingsError(f"unknown setting(s): {', '.join(unknown)}")
        if "exit_check" in data and data["exit_check"] is None:  # run folders from before 0 meant off
            data = {**data, "exit_check": 0}
        return cls(**{k: coerce(names[k], v) for k, v in data.items()})


def check_env(name: str):
    """SettingsError (one line) for a task name the registry does not hold."""
    import envs

    if name not in envs.names():
        raise SettingsError(f"unknown env {name!r}; valid: {', '.join(envs.names())}")


def _check_preset(name: str):
    if name not in presets.PRESETS:
        raise SettingsError(f"unknown preset {name!r}; valid: {', '.join(presets.PRESETS)}")


def _filled(given: dict) -> dict:
    """What a preset and the task fill of the settings ``given`` leaves out: the preset's values for the task, where
    paired tests cannot run (no re-test, or tests inside the next generation's rollout) paired tests off, and the
    task's episode limit and step budget. Nothing where everything is given (a run folder's settings)."""
    if FILLABLE <= set(given):
        return {}
    import envs

    env, preset = given.get("env", OWN["env"].default), given.get("preset", OWN["preset"].default)
    check_env(env)
    _check_preset(preset)
    spec = envs.spec(env)
    episode_length = given.get("episode_length", spec.episode_length)
    fill = {"episode_length": episode_length, "max_steps": spec.max_env_steps,
            **presets.preset_values(preset, env, episode_length)}
    retest = given.get("retest", fill.get("retest"))
    if "paired_tests" not in given and (given.get("test_overlap") or not retest):
        fill["paired_tests"] = False  # paired tests need re-testing and a test call of their own
        fill["paired_shift"] = True  # the preset's choice for paired tests, which are off
    return {k: v for k, v in fill.items() if k not in given}


# The run's own settings, and every setting by its flat name (the run's own and each section's).
OWN = {f.name: f for f in dataclasses.fields(Settings) if not f.metadata.get("section")}
FIELDS = {**OWN, **{f.name: f for cls in CLASSES.values() for f in dataclasses.fields(cls)}}
# What a run computes: every setting but those marked as how it is carried out (``mechanics``: where it writes,
# how often it checkpoints, how its loops are cut into compiled calls), which give the same numbers either way.
COMPUTED = tuple(name for name, f in FIELDS.items() if not f.metadata.get("mechanics"))
# config.json's layout: 2 names its schema and lists every setting; 1 (no "schema") left out the settings added
# after it was written (``presets.RUN_FOLDER_DEFAULTS``). A setting added later raises it, with the value older
# folders ran with (``presets.ADDED_IN``): 3 added step_tests.
SCHEMA = 3
# The settings a preset or the task fills where a run leaves them out.
FILLABLE = {"episode_length", "max_steps", "paired_tests", "paired_shift", *presets.RECIPE_RULES}.union(
    *presets.PRESETS.values(), *(entry for entries in presets.ENV_PRESETS.values() for entry in entries.values()))

# The CLI's names of the configs' fields where they differ; every other field of ISLConfig and
# RolloutConfig that Settings has takes its value under the same name.
ISL_NAMES = {"pop_size": "pop", "max_env_steps": "max_steps"}
ROLLOUT_NAMES = {"chunk_size": "agent_chunk"}


def _config(cls, settings: Settings, names: dict, **fixed):
    """``cls`` from the fields of ``settings`` it shares (``names``: renamed ones) and ``fixed``."""
    have = set(FIELDS)
    values = {}
    for f in dataclasses.fields(cls):
        source = names.get(f.name, f.name)
        if f.name in fixed:
            values[f.name] = fixed[f.name]
        elif source in have:
            values[f.name] = getattr(settings, source)
    return cls(**values)
