import os

from envs import xla_flags


def test_flags_are_appended_unless_the_user_set_them_or_opted_out():
    env = {"XLA_FLAGS": "--xla_force_host_platform_device_count=4"}
    assert xla_flags.apply(env) == "--xla_force_host_platform_device_count=4 --xla_cpu_use_fusion_emitters=false"
    assert xla_flags.apply(env) == env["XLA_FLAGS"]  # idempotent
    mine = {"XLA_FLAGS": "--xla_cpu_use_fusion_emitters=true"}
    assert xla_flags.apply(mine) == "--xla_cpu_use_fusion_emitters=true"
    off = {"ISL_JAX_XLA_DEFAULTS": "0"}
    assert xla_flags.apply(off) == "" and "XLA_FLAGS" not in off


def test_a_jaxlib_whose_xla_does_not_know_the_flags_gets_none():
    # XLA aborts on an unknown flag: jaxlib 0.11 (the GPU image's) would not start at all.
    env = {"XLA_FLAGS": "--xla_force_host_platform_device_count=4"}
    assert xla_flags.apply(dict(env), jaxlib=(0, 11)) == env["XLA_FLAGS"]
    assert xla_flags.apply({}, jaxlib=(1, 2)) == ""
    assert xla_flags.apply({}, jaxlib=(0, 10)) == "--xla_cpu_use_fusion_emitters=false"


def test_importing_the_package_set_them_for_this_process():
    assert xla_flags.jaxlib_version() < xla_flags.FLAGS_UNTIL  # the version this project pins
    assert "--xla_cpu_use_fusion_emitters" in os.environ["XLA_FLAGS"]
