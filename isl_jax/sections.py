"""The settings a run takes by section (``--search``, ``--policy``, ``--rollout``, each ``KEY=VALUE;KEY=VALUE``;
a config file names them as any other setting): one frozen class per section, each validating its own fields.
``isl_jax.settings.Settings`` holds one of each beside the run's own settings. What each is for: the optimiser's
styles, archive and tests, and the centre its pairs move; the policy's parametrisation, noise, symmetry and
inputs; how episodes are played and compiled. A section built alone holds the default preset's values; one built
by ``Settings`` the run's preset's for its task."""

from __future__ import annotations

import dataclasses
import math

from isl_jax.presets import PRESETS
from isl_jax.values import SettingsError, positive

BASE = PRESETS["default"]  # the default preset's values: each setting's default where a preset fills it


def setting(default, help: str, **meta):
    """A settings field: its default and its one-line help (``--help`` is made from it), ``meta`` its kind
    (``mechanics=True``: how a run is carried out, not what it computes; a record of the run leaves it out)."""
    return dataclasses.field(default=default, metadata={"help": help, **meta})


def _one_of(owner, name: str, valid):
    value = getattr(owner, name)
    if value is not None and value not in valid:
        raise SettingsError(f"unknown {name} {value!r}; valid: {', '.join(valid)}")


def _finite(owner, *names):
    for name in names:
        value = getattr(owner, name)
        if value is not None and not math.isfinite(value):
            raise SettingsError(f"{name} must be finite, got {value}")


@dataclasses.dataclass(frozen=True)
class Search:
    """The optimiser's styles (Eqs. 5-11), its archive and tests, and the centre its antithetic pairs move."""

    alpha_min: float = setting(0.01, "smallest Levy step size (Eq. 10)")
    alpha_schedule: str = setting(
        BASE["alpha_schedule"],
        "Eq. 10 reading: cos_p2 = cos(pi/2 p^2), cos2 = cos(pi/2 p)^2 (unset: cos_p2 unless the task's entry "
        "sets it)", kind="str"
    )
    clip: float = setting(BASE["clip"], "clamp factor on best's per-layer bounds", kind="float")
    p_full: float = setting(
        BASE["p_full"], "imitation: probability of perturbing every parameter", kind="float"
    )
    beta: float = setting(1.5, "Levy index of the learning style (Eq. 5-6), in (0, 2)")
    init_generations: int = setting(
        1, "generations of initial sampling (Alg. 1's sampling_num): every agent drawn afresh before the styles start"
    )
    imitate_low: float = setting(BASE["imitate_low"], "imitation range a of U(a, b) (Eq. 11)", kind="float")
    imitate_high: float = setting(BASE["imitate_high"], "imitation range b of U(a, b) (Eq. 11)", kind="float")
    imitate_schedule: str = setting(
        BASE["imitate_schedule"],
        "imitation range over the run: constant (the paper) or alpha (U(a, b) scaled by alpha(t)/alpha_max)",
        kind="str",
    )
    imitate_noise: str = setting(
        BASE["imitate_noise"],
        "imitation change: relative (best * (1 + U(a, b)), the paper), layer (best + U(a, b) * the RMS "
        "of best's layer: elements may change sign) or absolute (best + U(a, b))", kind="str",
    )
    learners: str = setting(
        BASE["learners"],
        "the agents the learning style moves: own (each its own vector) or ranked (the last generation's fittest)",
        kind="str",
    )
    archive_size: int = setting(BASE["archive_size"], "agents kept in the archive R (top-k by test return)", kind="int")
    retest: bool = setting(
        BASE["retest"],
        "re-test the archived best every generation; score it by all its tests (true/false)", kind="bool"
    )
    paired_tests: bool = setting(
        BASE["paired_tests"],
        "with retest: the generation's best and the archived best are tested on the same start states, "
        "the newcomer scored by the best's score plus their paired difference (true/false; unset, false with "
        "test_overlap or retest false)", kind="bool"
    )
    paired_shift: bool = setting(
        BASE["paired_shift"],
        "with paired_tests: a re-test moves every archive entry's score with the best's (true) or only the "
        "best's own (false)", kind="bool"
    )
    centre_step: float = setting(
        BASE["centre_step"],
        "the styles follow a centre that moves, after every generation, by this x the direction its "
        "antithetic imitation pairs measured (ARS's update) "
        "instead of jumping to the archive's best; it starts at the archive's best; 0: off (the paper); needs "
        "an even imitation count", kind="float",
    )
    pair_top: int = setting(
        BASE["pair_top"], "with centre_step: only the N pairs with the highest max(f+, f-) enter the "
        "estimate (ARS's top directions); 0: all", kind="int",
    )
    test_centre: bool = setting(
        BASE["test_centre"],
        "with centre_step: each generation tests the centre after its move (the policy ARS returns) for "
        "the archive instead of the generation's fittest by training fitness (true/false; unset: false, the "
        "paper's, unless the task's entry sets it)", kind="bool"
    )
    pair_starts: bool = setting(
        BASE["pair_starts"], "with centre_step and common keys: each antithetic imitation pair meets a start "
        "state of its own (its two agents the same one) instead of one start state for the whole generation "
        "(true/false; unset: false)", kind="bool"
    )
    step_tests: int = setting(
        BASE["step_tests"],
        "with centre_step: the learners test N strides of 1/2 to 2 times the centre's last move (n_learn / N "
        "each, replicate j on pair j's start state with pair_starts), and the stride with the best mean sizes its "
        "next steps (the log multiplier moves by 0.25 x its log stride, within 1/8 to 8); 0: a fixed step",
        kind="int",
    )
    pair_std: str = setting(
        BASE["pair_std"],
        "the fitness spread the pairs' estimate is divided by: all (the std of every pair's two fitnesses, "
        "ARS's), pairs (their std about each pair's own mean, which leaves out how the pairs' start states "
        "differ) or ranks (the fitnesses' centred ranks in their place, then as all: OpenES's shaping); "
        "unset: all", kind="str"
    )

    def __post_init__(self):
        _finite(self, "alpha_min", "clip", "p_full", "beta", "imitate_low", "imitate_high")
        if self.archive_size is not None:
            positive("archive_size", self.archive_size)
        from isl_jax.config import IMITATE_NOISES, IMITATE_SCHEDULES, LEARNERS, PAIR_STDS

        _one_of(self, "imitate_noise", IMITATE_NOISES)
        _one_of(self, "imitate_schedule", IMITATE_SCHEDULES)
        _one_of(self, "pair_std", PAIR_STDS)
        _one_of(self, "learners", LEARNERS)


@dataclasses.dataclass(frozen=True)
class Policy:
    """The policy's parametrisation, training noise, symmetry and inputs."""

    param: str = setting(
        BASE["param"],
        "theta -> weights: plain (w = theta, the paper) or fan_in (w = gain * theta / sqrt(fan_in))", kind="str"
    )
    hidden_gain: float = setting(BASE["hidden_gain"], "fan_in: gain of the hidden layers", kind="float")
    output_gain: float = setting(BASE["output_gain"], "fan_in: gain of the output heads", kind="float")
    init_scale: float = setting(BASE["init_scale"], "std of the initial N(0, s^2) sampling of theta", kind="float")
    noise: str = setting(
        BASE["noise"],
        "training action noise: state (log-variance head), bounded (std in [0.01, 0.5]) or none", kind="str"
    )
    symmetry: str = setting(
        "none", "the policy's symmetry (ant): mirror (the left legs act as the mirror image of the right ones, at "
        "the same time: f(x) and its mirror averaged), glide (the mirror half a clock period later: needs one "
        "clock of an even period) or none (unset: none, the paper's, unless the task's entry sets it)", kind="str"
    )
    normalize_obs: bool = setting(
        BASE["normalize_obs"],
        "normalise observations by running statistics of the training episodes (true/false)", kind="bool"
    )
    clock: tuple = setting(
        BASE["clock"],
        "the controller's clock: periods in steps, N,M,..; the policy observes sin and cos of 2 pi t / N "
        "for each (t the episode's step) beside the task's observation, so it can keep a rhythm (a gait); "
        "none: no clock (the paper)", kind="periods",
    )

    def __post_init__(self):
        _finite(self, "hidden_gain", "output_gain", "init_scale")
        for name in ("hidden_gain", "output_gain", "init_scale"):
            if getattr(self, name) is not None and getattr(self, name) <= 0:
                raise SettingsError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.clock is not None and any(not isinstance(p, int) or isinstance(p, bool) or p < 2 for p in self.clock):
            raise SettingsError(f"clock periods must be integers >= 2 (steps), got {self.clock!r}")
        from isl_jax.policy import NOISES, PARAMS

        _one_of(self, "param", PARAMS)
        _one_of(self, "noise", NOISES)
        object.__setattr__(self, "symmetry", _symmetry_name(self.symmetry))


@dataclasses.dataclass(frozen=True)
class Rollout:
    """How episodes are played (the agents' start states and episodes) and compiled."""

    common_keys: bool = setting(
        BASE["common_keys"],
        "every agent of a generation meets the same start states and noise (true/false)", kind="bool"
    )
    episodes: int = setting(BASE["episodes"], "training episodes per agent; its fitness is their mean", kind="int")
    solver_preset: str = setting("fast", "MJX solver preset: fast or brax")
    chunk: int | None = setting(None, "generations per jitted call (default: ~100 progress updates)", mechanics=True)
    agent_chunk: int | None = setting(None, "agents per evaluation block (default: all at once)", mechanics=True)
    exit_check: int = setting(
        50, "stop an episode batch once all agents are done, checking every N steps (0: never, one scan)",
        mechanics=True,
    )
    unroll: int = setting(1, "time steps per iteration of the compiled time loop (lax.scan unroll)", mechanics=True)
    test_overlap: bool = setting(
        False, "test each best in the next generation's rollout (one rollout per generation)", flag=True
    )

    def __post_init__(self):
        positive("unroll", self.unroll)
        if not isinstance(self.exit_check, int) or isinstance(self.exit_check, bool) or self.exit_check < 0:
            raise SettingsError(f"exit_check must be a non-negative integer (0: off), got {self.exit_check!r}")
        for name in ("chunk", "agent_chunk", "episodes"):
            if getattr(self, name) is not None:
                positive(name, getattr(self, name))
        if self.solver_preset not in ("fast", "brax"):
            raise SettingsError(f"solver_preset must be fast or brax, got {self.solver_preset!r}")


def _symmetry_name(value):
    """A ``symmetry`` value checked: None (unset), ``none`` (also as "", how the option's first run folders
    wrote it) or one of ``envs.symmetry.MODES``."""
    from envs.symmetry import MODES

    value = "none" if value == "" else value
    if value is not None and value not in (*MODES, "none"):
        raise SettingsError(f"unknown symmetry {value!r}; valid: {', '.join(MODES)}, none")
    return value


CLASSES = {"search": Search, "policy": Policy, "rollout": Rollout}
SECTIONS = {name: tuple(f.name for f in dataclasses.fields(cls)) for name, cls in CLASSES.items()}
SECTION_OF = {name: section for section, names in SECTIONS.items() for name in names}


def section_values(section: str, text: str) -> dict:
    """``--<section> 'KEY=VALUE;KEY=VALUE'`` as settings (values as text, read by each field's kind)."""
    out = {}
    for item in filter(None, (part.strip() for part in text.split(";"))):
        key, eq, value = item.partition("=")
        key = key.strip().replace("-", "_")
        if not eq:
            raise SettingsError(f"--{section} {text!r}: expected KEY=VALUE, got {item!r}")
        if SECTION_OF.get(key) != section:
            where = f" (it is under --{SECTION_OF[key]})" if key in SECTION_OF else ""
            raise SettingsError(f"--{section}: unknown setting {key!r}{where}; valid: {', '.join(SECTIONS[section])}")
        out[key] = value.strip()
    return out


def section_options(values: dict) -> list[str]:
    """Command-line options that set ``values`` (setting -> value): an option of its own where the setting has
    one, else its section's ``KEY=VALUE`` list."""
    options, sections = [], {}
    for k, v in values.items():
        if k in SECTION_OF:
            sections.setdefault(SECTION_OF[k], []).append(f"{k}={v}")
        else:
            options += [f"--{k.replace('_', '-')}", str(v)]
    for section, items in sections.items():
        options += [f"--{section}", ";".join(items)]
    return options
