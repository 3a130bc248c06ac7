"""Command line: ``python -m isl_jax.run --env ant`` trains, logs, checkpoints and plots.

Bad input is refused before anything compiles, with a one-line reason and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from isl_jax.config import ConfigError
from isl_jax.presets import ENV_PRESETS, PRESETS, RECIPE_RULES
from isl_jax.sections import SECTION_OF, SECTIONS, section_values
from isl_jax.settings import FIELDS, Settings, SettingsError, check_env
from isl_jax.values import kind, load_file, parse_int

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class UsageError(Exception):
    """Bad input: reported as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(message)


# Settings that may differ between a run and its resumption without changing the trajectory.
RESUME_FREE = (
    "out", "quiet", "time_limit", "no_compile_cache", "checkpoint_every",
    "devices", "coordinator", "num_processes", "process_id",
)


def differences(a: Settings, b: Settings) -> list[str]:
    """Human-readable ``name: a != b`` for every trajectory-relevant setting that differs."""
    out = []
    for f in FIELDS.values():
        if f.name in RESUME_FREE:
            continue
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if va != vb:
            out.append(f"{f.name}: {va!r} != {vb!r}")
    return out


def _shown(value, name: str = "hidden") -> str:
    """A preset's value as the flag takes it (hidden widths: 64,64 or linear; clock periods: 20 or none)."""
    empty = "linear" if name == "hidden" else "none"
    return (",".join(map(str, value)) or empty) if isinstance(value, tuple) else str(value)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="python -m isl_jax.run",
        description="Train MLP controllers on MJX tasks with Intelligent Social Learning (ISL).",
        argument_default=argparse.SUPPRESS,
    )
    for f in FIELDS.values():
        if f.name in SECTION_OF:
            continue
        flag = "--" + f.name.replace("_", "-")
        help_text = f"{f.metadata['help']} (default: {_default(f)})"
        if kind(f) == "flag":
            parser.add_argument(flag, dest=f.name, action="store_true", help=help_text)
        else:
            parser.add_argument(flag, dest=f.name, metavar=kind(f).upper(), help=help_text)
    what = {"search": "the optimiser's styles, archive and tests, and the centre its pairs move",
            "policy": "the policy's parametrisation, noise, symmetry and inputs",
            "rollout": "how episodes are played and compiled"}
    for section, names in SECTIONS.items():
        parser.add_argument(f"--{section}", metavar="KEY=VALUE;...", action="append",
                            help=f"settings of {what[section]}: {', '.join(names)} (--list-settings describes each)")
    parser.add_argument("--config", metavar="FILE", help="JSON or YAML file of settings overrides")
    parser.add_argument("--resume", metavar="RUN_DIR", help="continue the run in RUN_DIR")
    parser.add_argument("--eval", metavar="RUN_DIR", help="replay RUN_DIR's best policy and exit")
    parser.add_argument(
        "--eval-episodes", metavar="INT", help="episodes for --eval, with the final evaluation's keys (default: 100)"
    )
    parser.add_argument(
        "--eval-stochastic", action="store_true", help="--eval samples actions instead of the mean"
    )
    parser.add_argument(
        "--render", metavar="RUN_DIR", help="write RUN_DIR/render.png, a frame strip of one episode"
    )
    parser.add_argument("--render-frames", metavar="INT", help="frames in the strip (default: 8)")
    parser.add_argument(
        "--render-key", metavar="INT",
        help="the episode's key for --render/--export-trajectory: jax.random.key(INT) (default: the run's seed)",
    )
    parser.add_argument(
        "--export-trajectory",
        nargs=2,
        metavar=("RUN_DIR", "FILE"),
        help="write one episode's joint-angle trajectory to FILE.csv and FILE.json",
    )
    parser.add_argument("--list-envs", action="store_true", help="print the env names and exit")
    parser.add_argument("--list-settings", action="store_true",
                        help="describe the settings of --search, --policy and --rollout, with their defaults, and exit")
    return parser


def _default(f) -> str:
    """A setting's default as the help shows it: its value, or each preset's (and where an entry differs)."""
    if f.name not in PRESETS["default"]:
        return f.default if not isinstance(f.default, tuple) else ",".join(map(str, f.default)) or "none"
    parts = []
    for name, values in PRESETS.items():
        per_env = [f"{env}: {_shown(v[f.name], f.name)}" for env, v in ENV_PRESETS[name].items()
                   if f.name in v and v[f.name] != values[f.name]]
        value = _shown(values[f.name], f.name) if f.name in values else RECIPE_RULES[f.name]
        parts.append(f"{name}: {value}" + (f" ({', '.join(per_env)})" if per_env else ""))
    return ", ".join(parts)


def list_settings() -> str:
    """``--list-settings``: each section's settings, their help and defaults."""
    import textwrap

    fields = FIELDS
    out = []
    for section, names in SECTIONS.items():
        out.append(f"--{section} KEY=VALUE;...")
        for name in names:
            f = fields[name]
            text = f"{f.metadata['help']} (default: {_default(f)})"
            out.append(textwrap.fill(text, 100, initial_indent=f"  {name}  ", subsequent_indent="      "))
    return "\n".join(out)


def settings_from_args(ns: dict, base: dict | None = None) -> Settings:
    """Defaults (or ``base``, a resumed run's settings) < --config file < command-line options."""
    fields = FIELDS
    values = dict(base or {})
    if "config" in ns:
        values.update(load_file(ns["config"]))
        unknown = sorted(set(values) - set(fields))
        if unknown:
            raise SettingsError(f"unknown setting(s) in {ns['config']}: {', '.join(unknown)}")
    values.update({k: v for k, v in ns.items() if k in fields})
    for section in SECTIONS:
        for text in ns.get(section, ()):
            values.update(section_values(section, text))
    return Settings.from_dict(values)


def main(argv=None) -> int:
    try:
        return _main(sys.argv[1:] if argv is None else argv)
    except UsageError as err:
        print(f"isl_jax.run: error: {err}", file=sys.stderr)
        return EXIT_USAGE


def _main(argv) -> int:
    parser = build_parser()
    ns = vars(parser.parse_args(argv))
    if ns.get("list_envs"):
        import envs

        print("\n".join(envs.names()))
        return 0
    if ns.get("list_settings"):
        print(list_settings())
        return 0
    from isl_jax import cache
    from isl_jax.outputs import RunFolderError

    if ns.get("no_compile_cache"):
        cache.disable()
    else:
        cache.enable()
    try:
        if "eval" in ns:
            return evaluate_run(ns)
        if "render" in ns or "export_trajectory" in ns:
            return replay_run(ns)
        if "resume" in ns:
            run_dir = Path(ns["resume"])
            saved = load_run_settings(run_dir)
            given = {k: v for k, v in ns.items() if k != "resume"}
            # The time limit is the call's: a bare --resume runs to the end of the budget.
            requested = settings_from_args(given, base={**saved.to_json(), "time_limit": None})
            diff = differences(saved, requested)
            if diff:
                raise SettingsError(f"{run_dir} was run with other settings: {'; '.join(diff)}")
            settings = requested
        else:
            settings = settings_from_args(ns)
            run_dir = None
        check_env(settings.env)
        settings = settings
        settings.isl_config()  # its own validation, before anything compiles
        settings.rollout_config()
        # Built here when options are given, so that one the task refuses is a one-line error.
        env = settings.make_env() if settings.env_options else None
        from isl_jax import sharding

        sharding.initialize_distributed(settings.coordinator, settings.num_processes, settings.process_id)
        import jax

        if settings.devices is not None and settings.devices > jax.device_count():
            raise SettingsError(f"--devices {settings.devices}: only {jax.device_count()} device(s) here")
        if run_dir is None:
            try:
                Path(settings.out).mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise SettingsError(f"--out {settings.out}: cannot create it ({err.strerror or err})") from None
    except (SettingsError, ConfigError, RunFolderError) as err:  # the settings' own validation, nothing deeper
        raise UsageError(str(err).splitlines()[0]) from None
    return train(settings, run_dir, env)


def train(settings, run_dir, env) -> int:
    """The training job, its messages and its exit code: 0 done (or cut by --time-limit, every
    output written), 2 a run folder with no readable checkpoint, 130 Ctrl-C or SIGTERM."""
    from isl_jax import job
    from isl_jax.train import describe_terms

    def warn(message):
        print(f"isl_jax.run: warning: {message}", file=sys.stderr)

    try:
        result = job.train_run(settings, run_dir, env, say=print, warn=warn)
    except job.ResumeError as err:
        print(f"isl_jax.run: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except job.Interrupted as err:
        print(str(err), file=sys.stderr)
        return EXIT_INTERRUPTED
    if result is None:  # a process other than 0 of a multi-host job
        return 0
    summary, run_dir = result
    final, terms = summary["final_eval"], describe_terms(summary["final_eval"])
    if summary["stopped"] == "time_limit":
        print(f"time limit of {settings.time_limit} min reached; continue with --resume {run_dir} --time-limit MIN")
    shaped = " (shaped)" if settings.reward_shift else ""
    score = f"archived best test return{shaped}"
    if "final_select" in summary:
        score = f"final selection's best mean ({summary['final_select']['episodes']} episodes)"
    print(
        f"done: final evaluation {final['mean']:.2f} +- {final['std']:.2f} "
        f"({final['episodes']} fresh episodes per seed, mean +- std over {settings.seeds} seed(s)"
        f"{'; ' + terms if terms else ''}); {score} "
        f"{np.mean(summary['best_test_return']):.2f}; {summary['run_seconds']:.1f} s run + "
        f"{summary['jit_seconds']:.1f} s compile; {run_dir}"
    )
    return 0


def load_run_settings(run_dir: Path) -> Settings:
    config = run_dir / "config.json"
    if not run_dir.is_dir():
        raise SettingsError(f"run folder not found: {run_dir}")
    if not config.is_file():
        raise SettingsError(f"{run_dir} is not a run folder (no config.json)")
    try:
        data = json.loads(config.read_text())
        data["settings"]  # noqa: B018  (a config.json without its settings cannot be read)
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise SettingsError(f"cannot read {config}: {err}") from None
    return Settings.from_config(data)


def evaluate_run(ns: dict) -> int:
    """``--eval RUN_DIR``: N episodes of the saved best policy; prints mean +- std."""
    run_dir = Path(ns["eval"])
    settings = load_run_settings(run_dir)
    policy_file = run_dir / "best_policy.msgpack"
    if not policy_file.is_file():
        raise SettingsError(f"{run_dir} has no best_policy.msgpack")
    try:
        episodes = parse_int(ns.get("eval_episodes", 100))
    except SettingsError as err:
        raise SettingsError(f"eval-episodes: {err}") from None
    if episodes <= 0:
        raise SettingsError(f"eval-episodes must be positive, got {episodes}")
    check_env(settings.env)
    import numpy as np

    from isl_jax.replay import evaluate_policy

    result = evaluate_policy(run_dir, settings, episodes, stochastic=bool(ns.get("eval_stochastic")))
    (run_dir / "eval.json").write_text(json.dumps(result, indent=2))
    returns = np.asarray(result["returns"])
    parts = [f"return {returns.mean():.2f} +- {returns.std():.2f}", f"length {np.mean(result['steps']):.0f}"]
    parts += [f"{name} {np.mean(values):.2f}" for name, values in result["terms"].items()]
    for name in result["report_metrics"]:
        values = np.asarray(result["metrics"][name])
        parts.append(f"{name} {values.mean():.2f} (max {values.max():g})")
    print(f"{settings.env}: {', '.join(parts)} over {episodes} episodes; wrote {run_dir / 'eval.json'}")
    return 0


def replay_run(ns: dict) -> int:
    """``--render RUN_DIR`` and ``--export-trajectory RUN_DIR FILE``."""
    run_dir = Path(ns["render"] if "render" in ns else ns["export_trajectory"][0])
    settings = load_run_settings(run_dir)
    if not (run_dir / "best_policy.msgpack").is_file():
        raise SettingsError(f"{run_dir} has no best_policy.msgpack")
    frames = parse_int(ns.get("render_frames", 8))
    if frames <= 0:
        raise SettingsError(f"render-frames must be positive, got {frames}")
    key = parse_int(ns.get("render_key", settings.seed))
    if key < 0:
        raise SettingsError(f"render-key must be >= 0, got {key}")
    check_env(settings.env)
    import envs

    if settings.env in envs.PURE_JAX:
        raise SettingsError(f"--render and --export-trajectory need a MuJoCo task; {settings.env} has no model")
    from isl_jax import replay

    episode = replay.record_episode(run_dir, settings, seed=key)
    if "render" in ns:
        path = run_dir / "render.png"
        replay.render_strip(episode, path, frames)
        shown = "".join(f", {k} {v:.4g}" for k, v in episode["metrics"].items())
        print(f"wrote {path} ({frames} frames, key {key}, return {episode['return']:.2f}{shown})")
    if "export_trajectory" in ns:
        stem = Path(ns["export_trajectory"][1])
        csv_path, json_path = replay.export_trajectory(episode, stem)
        print(f"wrote {csv_path} and {json_path} ({len(episode['actions'])} steps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
