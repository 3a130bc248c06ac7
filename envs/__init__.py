"""Environment registry: ``make(name, **overrides)`` returns a brax ``Env`` on the MJX backend.

Names: the paper's six tasks (``halfcheetah``, ``swimmer``, ``hopper``, ``ant``, ``walker2d``,
``reacher``) plus ``ur3_pick_place`` (and ``ur3_pick_place_kinematic``, its kinematic-grasp
variant) and ``point`` (pure JAX, compiles in a second: for trying
the command line and for plumbing tests); any other name brax registers passes through.
Solver settings are a named preset (``"brax"``: as brax ships each env; ``"fast"``: Newton,
1 iteration, 4 line-search iterations, Euler damping off, as brax's ant) and each setting can
be overridden. The per-env defaults of the paper's protocol live in ``SPECS``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import io
import os
import warnings

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

from envs import xla_flags  # noqa: E402, F401  (XLA's CPU emitter choice, before JAX starts)

# mujoco.mjx prints a line on stdout for each optional MuJoCo-Warp module it cannot import (impl="warp" only), once,
# at its first import: here, so that neither the CLI nor a library user sees them.
with contextlib.redirect_stdout(io.StringIO()):
    from mujoco import mjx  # noqa: E402, F401

PAPER_TASKS = ("halfcheetah", "swimmer", "hopper", "ant", "walker2d", "reacher")
PURE_JAX = ("point",)  # no MuJoCo model: no solver settings, nothing to render
PRESETS = ("brax", "fast")
DEFAULT_PRESET = "fast"  # chosen by measurement: see docs/environments.md


@dataclasses.dataclass(frozen=True)
class EnvSpec:
    """Per-env defaults of the paper's protocol."""

    episode_length: int  # Alg. 2's episode limit
    max_env_steps: int  # the paper's step budget (Table 1)


SPECS = {
    "halfcheetah": EnvSpec(1000, 4_000_000),
    "swimmer": EnvSpec(1000, 2_000_000),
    "hopper": EnvSpec(1000, 4_000_000),
    "ant": EnvSpec(1000, 6_000_000),
    "walker2d": EnvSpec(1000, 4_000_000),
    "reacher": EnvSpec(50, 2_000_000),  # Gym's Reacher ends after 50 steps
    "ur3_pick_place": EnvSpec(500, 4_000_000),
    "ur3_pick_place_kinematic": EnvSpec(500, 4_000_000),  # UR3PickPlace(grasp="kinematic")
    "point": EnvSpec(100, 200_000),
}
_FALLBACK_SPEC = EnvSpec(1000, 1_000_000)

_FAST = {"solver": "newton", "iterations": 1, "ls_iterations": 4, "eulerdamp": False}
_SOLVERS = {"cg": mujoco.mjtSolver.mjSOL_CG, "newton": mujoco.mjtSolver.mjSOL_NEWTON}
_SOLVER_KEYS = ("solver", "iterations", "ls_iterations", "eulerdamp")


class UnknownEnvError(KeyError):
    """The env name is not registered."""

    def __str__(self):
        return str(self.args[0])


def _brax_envs():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from brax import envs as brax_envs
    return brax_envs


def _own():
    from envs.point import Point
    from envs.swimmer import Swimmer
    from envs.ur3_pick_place import UR3PickPlace

    kinematic = functools.partial(UR3PickPlace, grasp="kinematic")
    return {"swimmer": Swimmer, "ur3_pick_place": UR3PickPlace, "ur3_pick_place_kinematic": kinematic, "point": Point}


@contextlib.contextmanager
def _model_warnings():
    """A model load's MuJoCo warnings as Python warnings (``MuJoCoWarning``), but one: brax's halfcheetah asset
    sets ``settotalmass``, which MuJoCo 3 deprecates, so its compile warns on stderr about a model that is not
    ours. That message is dropped; MuJoCo's own handler is restored after."""
    previous = mujoco.get_mju_user_warning()

    def hook(message):
        if "settotalmass" not in message:
            warnings.warn(message, MuJoCoWarning, stacklevel=2)

    mujoco.set_mju_user_warning(hook)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


class MuJoCoWarning(UserWarning):
    """A warning MuJoCo raised while loading a task's model."""


def is_mjx(env) -> bool:
    """Whether ``env`` runs MuJoCo physics (``point`` is pure JAX: no solver, nothing to render)."""
    return hasattr(env.unwrapped if hasattr(env, "unwrapped") else env, "sys")


def names() -> list[str]:
    """Every name ``make`` accepts: the paper's tasks first, then the rest."""
    others = (set(_brax_envs()._envs) - {"fast"}) | set(_own())  # "fast" is brax's test stub
    return list(PAPER_TASKS) + sorted(others - set(PAPER_TASKS))


def spec(name: str) -> EnvSpec:
    """The protocol defaults of ``name`` (episode length, step budget)."""
    return SPECS.get(name, _FALLBACK_SPEC)


def observation_size(env) -> int:
    """The observation size without running the physics.

    brax's ``observation_size`` runs an eager ``reset`` on every access (seconds for an MJX
    model); this traces ``reset`` abstractly once and remembers the answer on the env.
    """
    cached = getattr(env, "_isl_observation_size", None)
    if cached is None:
        import jax

        obs = jax.eval_shape(env.reset, jax.random.key(0)).obs
        cached = int(obs.shape[-1])
        object.__setattr__(env, "_isl_observation_size", cached)
    return cached


def solver_settings(env) -> dict | None:
    """The solver settings an env runs with, in the names ``make`` takes (None: no physics)."""
    if not is_mjx(env):
        return None
    opt = env.unwrapped.sys.opt
    solver = {int(v): k for k, v in _SOLVERS.items()}.get(int(opt.solver), str(opt.solver))
    eulerdamp = not (int(opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP))
    return {
        "solver": solver,
        "iterations": int(opt.iterations),
        "ls_iterations": int(opt.ls_iterations),
        "eulerdamp": bool(eulerdamp),
    }


def apply_solver(env, preset: str = DEFAULT_PRESET, **overrides):
    """Set ``env``'s solver settings from a preset plus overrides, in place; returns ``env``."""
    if preset not in PRESETS:
        raise ValueError(f"unknown solver preset {preset!r}; valid: {', '.join(PRESETS)}")
    settings = dict(_FAST) if preset == "fast" else {}
    settings.update({k: v for k, v in overrides.items() if v is not None})
    if not settings or not is_mjx(env):
        return env
    base = env.unwrapped
    opt = base.sys.opt
    changes = {}
    if "solver" in settings:
        if settings["solver"] not in _SOLVERS:
            raise ValueError(f"unknown solver {settings['solver']!r}; valid: cg, newton")
        changes["opt.solver"] = _SOLVERS[settings["solver"]]
    for key in ("iterations", "ls_iterations"):
        if key in settings:
            value = settings[key]
            if not isinstance(value, int) or value <= 0:
                raise ValueError(f"{key} must be a positive integer, got {value!r}")
            changes[f"opt.{key}"] = value
    if "eulerdamp" in settings:
        flag = int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP)
        flags = int(opt.disableflags)
        flags = flags & ~flag if settings["eulerdamp"] else flags | flag
        changes["opt.disableflags"] = flags
    base.sys = base.sys.tree_replace(changes)
    return env


def _typed(constructor, kwargs: dict) -> dict:
    """``kwargs`` with an integer given for a float parameter made a float (``healthy_reward=0``):
    a task computes with the type it is given, and an int where it adds floats fails deep inside
    a traced loop."""
    import inspect

    try:
        params = inspect.signature(constructor).parameters
    except (TypeError, ValueError):
        return kwargs
    out = dict(kwargs)
    for key, value in kwargs.items():
        default = params[key].default if key in params else None
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            out[key] = float(value)
    return out


def make(name: str, solver_preset: str = DEFAULT_PRESET, clock: tuple = (), **kwargs):
    """A brax env on the MJX backend with the given solver preset.

    ``kwargs`` may hold the solver overrides ``solver`` ("newton" | "cg"), ``iterations``,
    ``ls_iterations``, ``eulerdamp``; the rest is passed to the env's constructor. ``clock``:
    periods in steps of the controller's clock joined to the observation (``envs.clock.Clock``).
    """
    solver = {k: kwargs.pop(k) for k in _SOLVER_KEYS if k in kwargs}
    own = _own()
    brax_envs = _brax_envs()
    if name not in own and name not in brax_envs._envs:
        raise UnknownEnvError(f"unknown env {name!r}; valid: {', '.join(names())}")
    # brax's model loader warns on every load that brax is not maintained (ours load through it too).
    with warnings.catch_warnings(), _model_warnings():
        warnings.simplefilter("ignore")
        warnings.simplefilter("default", MuJoCoWarning)
        if name in own:
            env = own[name](**_typed(own[name], kwargs))
        else:
            env = brax_envs.get_environment(name, backend="mjx", **_typed(brax_envs._envs[name], kwargs))
    env = apply_solver(env, solver_preset, **solver)
    if clock:
        from envs.clock import Clock

        env = Clock(env, tuple(clock))
    return env
