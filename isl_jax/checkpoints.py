"""A run's orbax checkpoints: the training carry and its meta saved every chunk, and read back on resume,
including checkpoints of earlier versions (state fields added or removed since) and damaged ones (the newest
readable wins)."""

from __future__ import annotations

import sys

import jax
import jax.numpy as jnp

from isl_jax.count import Count


def checkpoint_manager(run_dir):
    import orbax.checkpoint as ocp

    options = ocp.CheckpointManagerOptions(max_to_keep=2, enable_async_checkpointing=False)
    return ocp.CheckpointManager((run_dir / "checkpoints").absolute(), options=options)


def save_checkpoint(manager, chunk_index: int, carry, meta: dict):
    import orbax.checkpoint as ocp

    if manager.latest_step() == chunk_index:
        return  # already saved at this chunk
    manager.save(
        chunk_index,
        args=ocp.args.Composite(state=ocp.args.StandardSave(carry), meta=ocp.args.JsonSave(meta)),
        force=True,
    )


def _without_none(tree):
    """``tree``'s flax state dict with every None entry dropped."""
    from flax import serialization

    def strip(d):
        return {k: strip(v) for k, v in d.items() if v is not None} if isinstance(d, dict) else d

    return strip(serialization.to_state_dict(tree))


# State fields removed since checkpoints recorded them (always None there: their options are retired, see
# ``presets.RETIRED``), as paths in the carry's state dict.
RETIRED_STATE = (("isl", "direction"),)


def _none_variants(tree):
    """``tree``'s flax state dict with every combination of None entries a checkpoint may hold: each of the
    tree's own None fields and of ``RETIRED_STATE``, present or not (the tree's own entries first)."""
    import itertools

    from flax import serialization

    def paths(d, prefix=()):
        for k, v in d.items():
            if v is None:
                yield (*prefix, k)
            elif isinstance(v, dict):
                yield from paths(v, (*prefix, k))

    base = _without_none(tree)
    optional = list(dict.fromkeys([*paths(serialization.to_state_dict(tree)), *RETIRED_STATE]))
    for n in range(len(optional), -1, -1):
        for chosen in itertools.combinations(optional, n):
            out = jax.tree.map(lambda x: x, base)  # a copy of the dicts
            for *parents, name in chosen:
                node = out
                for key in parents:
                    node = node.setdefault(key, {})
                node[name] = None
            yield out


def _with_none(template, restored: dict):
    """``template``'s pytree from a state dict read without its None entries (``_without_none``)."""
    from flax import serialization

    def fill(t, r):
        return {k: None if v is None else fill(v, r[k]) for k, v in t.items()} if isinstance(t, dict) else r

    return serialization.from_state_dict(template, fill(serialization.to_state_dict(template), restored))


def restore_checkpoint(manager, template):
    """The newest readable checkpoint as (carry, meta, damaged): ``damaged`` lists the newer
    steps that could not be read (each with its first error line). ValueError if there is no
    checkpoint or none is readable. Checkpoints from before the 64-bit step counts (int32
    ``env_steps`` / ``train_steps``) are read too."""
    import orbax.checkpoint as ocp

    steps = sorted(manager.all_steps(), reverse=True)
    if not steps:
        raise ValueError(f"no checkpoint in {manager.directory}")
    # Each leaf restored onto the template's own devices (its sharding), whatever devices wrote it: a run saved
    # on a GPU resumes or is evaluated on a CPU.
    abstract = jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=getattr(x, "sharding", None)),
                            template)
    is_count = lambda x: isinstance(x, Count)  # noqa: E731
    legacy = jax.tree.map(
        lambda x: jax.ShapeDtypeStruct(x.lo.shape, jnp.int32, sharding=x.lo.sharding) if is_count(x) else x,
        abstract, is_leaf=is_count)

    def read(step, tree):
        args = ocp.args.Composite(state=ocp.args.StandardRestore(tree), meta=ocp.args.JsonRestore())
        restored = manager.restore(step, args=args)
        return restored["state"], restored["meta"]

    def restore(step, tree):
        try:
            return read(step, tree)
        except Exception as err:  # noqa: BLE001
            # A checkpoint records each field a run leaves None (e.g. ISLState.centre with centre_step 0) as a
            # None entry: one from before such a field existed has no entry for it, and one from before a field was
            # removed (``RETIRED_STATE``) has that one's. Read it with the None entries it has.
            for other in _none_variants(tree):
                try:
                    state, meta = read(step, other)
                except Exception:  # noqa: BLE001 - the first error is the one to report
                    continue
                return _with_none(tree, state), meta
            raise err from None

    _quiet_abandoned_reads()  # before the first read: a failing one's siblings report at once
    damaged = []
    for step in steps:
        try:
            state, meta = restore(step, abstract)
            return state, meta, damaged
        except Exception as err:  # noqa: BLE001 - orbax raises many types for a damaged checkpoint
            try:
                state, meta = restore(step, legacy)
            except Exception:  # noqa: BLE001
                first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
                damaged.append((step, first))
                continue
            state = jax.tree.map(lambda t, r: Count.of(r) if is_count(t) else r, abstract, state,
                                 is_leaf=is_count)
            return state, meta, damaged
    step, first = damaged[0]
    if "not compatible with the stored shape" in first:
        first = f"{first.split('. ')[0]}: the run's settings do not make the arrays its checkpoint holds"
    raise ValueError(f"cannot restore checkpoint {step} in {manager.directory}: {first}")


def _quiet_abandoned_reads():
    """A failed orbax restore leaves reads in flight whose callbacks then find their event loop
    closed; their tracebacks (logged by concurrent.futures, raised in a thread, or printed from
    a native callback) say nothing the one-line error has not said. Keep them off stderr."""
    import logging
    import threading

    logging.getLogger("concurrent.futures").setLevel(logging.CRITICAL)
    logging.getLogger("asyncio").setLevel(logging.CRITICAL)

    def closed_loop(exc) -> bool:
        return isinstance(exc, RuntimeError) and "Event loop is closed" in str(exc)

    if getattr(threading.excepthook, "_isl_quiet", False):
        return
    thread_hook, sys_hook, unraisable_hook = threading.excepthook, sys.excepthook, sys.unraisablehook

    def on_thread(args):
        if not closed_loop(args.exc_value):
            thread_hook(args)

    def on_error(kind, value, tb):
        if not closed_loop(value):
            sys_hook(kind, value, tb)

    def on_unraisable(args):  # also an abandoned read's coroutine, collected with its error unseen
        code = getattr(args.object, "cr_code", None)
        if not closed_loop(args.exc_value) and "orbax" not in getattr(code, "co_filename", ""):
            unraisable_hook(args)

    on_thread._isl_quiet = True
    threading.excepthook, sys.excepthook, sys.unraisablehook = on_thread, on_error, on_unraisable
