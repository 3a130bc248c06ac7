import os

from isl_jax import xla_flags


def test_flags_are_appended_unless_the_user_set_them_or_opted_out():
    env = {"XLA_FLAGS": "--xla_force_host_platform_device_count=4"}
    assert xla_flags.apply(env) == "--xla_force_host_platform_device_count=4 --xla_cpu_use_fusion_emitters=false"
    assert xla_flags.apply(env) == env["XLA_FLAGS"]  # idempotent
    mine = {"XLA_FLAGS": "--xla_cpu_use_fusion_emitters=true"}
    assert xla_flags.apply(mine) == "--xla_cpu_use_fusion_emitters=true"
    off = {"ISL_JAX_XLA_DEFAULTS": "0"}
    assert xla_flags.apply(off) == "" and "XLA_FLAGS" not in off


def test_importing_the_package_set_them_for_this_process():
    assert "--xla_cpu_use_fusion_emitters" in os.environ["XLA_FLAGS"]
