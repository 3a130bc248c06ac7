"""isl_jax: Intelligent Social Learning, a gradient-free population optimiser, in JAX.

Public API. ``init / ask / tell / step / evolve`` are pure and jittable (``cfg`` static),
vmappable over seeds and scannable over generations.
"""

from envs import xla_flags  # noqa: F401  (first: XLA reads its flags when JAX's backend starts)
from isl_jax.config import ConfigError, ISLConfig
from isl_jax.hybrid import followed
from isl_jax.isl import STYLE_NAMES, Archive, ISLState, alpha, leader, sanitize
from isl_jax.levy import alpha_schedule, levy, mantegna_sigma
from isl_jax.params import ParamSpec, flatten
from isl_jax.search import ask, evolve, init, step, tell
from isl_jax.styles import clamp, imitate, learn, self_study

__version__ = "0.1.0"

__all__ = [
    "Archive",
    "ConfigError",
    "ISLConfig",
    "ISLState",
    "ParamSpec",
    "STYLE_NAMES",
    "alpha",
    "alpha_schedule",
    "ask",
    "clamp",
    "evolve",
    "flatten",
    "imitate",
    "init",
    "followed",
    "leader",
    "learn",
    "levy",
    "mantegna_sigma",
    "sanitize",
    "self_study",
    "step",
    "tell",
]
