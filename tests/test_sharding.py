"""The population sharded over devices: same numbers on 1 and 4 devices, padding, two processes."""

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np

SCRIPT = str(Path(__file__).parent / "scripts" / "sharded_isl.py")


def _env(devices: int):
    env = dict(os.environ)
    env["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count={devices}"
    env["JAX_PLATFORMS"] = "cpu"
    return env


def _result(proc):
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _run_together(arg_lists, devices, timeout):
    """The script once per argument list, all at once; their results in order."""
    procs = [
        subprocess.Popen([sys.executable, SCRIPT, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=_env(devices))
        for args in arg_lists
    ]
    outs = [p.communicate(timeout=timeout) for p in procs]
    return [_result(subprocess.CompletedProcess(p.args, p.returncode, *o)) for p, o in zip(procs, outs, strict=True)]


def test_same_seed_gives_the_same_result_on_1_and_4_devices_with_padding():
    # P = 10 on 4 devices is padded to 12; the padding agents are evaluated and dropped. On point
    # (pure JAX: the sharding's plumbing; the CLI's 4-device test runs it end to end too).
    one, four = _run_together([["env", "point", "1"], ["env", "point", "4"]], 4, 900)  # side by side
    assert (one["devices"], four["devices"]) == (1, 4)
    # Every agent is rolled out by the same per-agent program with the same key, so the only
    # possible difference is float reassociation in XLA's partitioned code: tolerance 1e-5.
    np.testing.assert_allclose(four["best_test_fitness"], one["best_test_fitness"], rtol=1e-5)
    np.testing.assert_allclose(four["best_theta_head"], one["best_theta_head"], rtol=1e-5, atol=1e-6)


def test_two_processes_with_jax_distributed_agree_on_the_best_agent():
    with socket.socket() as s:
        s.bind(("localhost", 0))
        port = s.getsockname()[1]
    outs = _run_together([["sphere", str(i), str(port)] for i in range(2)], 2, 600)
    assert all(o["processes"] == 2 and o["devices"] == 4 for o in outs)
    assert outs[0]["best_test_fitness"] == outs[1]["best_test_fitness"]
    assert outs[0]["best_theta_head"] == outs[1]["best_theta_head"]
    # The run the two processes made together is the run one process makes on as many devices:
    # each process evaluated its half of the population, and the halves met again.
    (one,) = _run_together([["sphere-one", "4"]], 4, 600)
    assert (one["processes"], one["devices"]) == (1, 4)
    np.testing.assert_allclose(outs[0]["best_test_fitness"], one["best_test_fitness"], rtol=1e-5)
    np.testing.assert_allclose(outs[0]["best_theta_head"], one["best_theta_head"], rtol=1e-5, atol=1e-6)
    # ISL improved on the initial sampling in those 20 generations.
    assert outs[0]["best_test_fitness"][-1] > outs[0]["best_test_fitness"][0]


def test_a_test_mask_travels_with_its_agents_through_the_sharded_call():
    out = _result(subprocess.run([sys.executable, SCRIPT, "mask", "4"], capture_output=True, text=True,
                                 env=_env(4), timeout=600))
    assert out["devices"] == 4
    np.testing.assert_allclose(out["sharded"], out["plain"], rtol=1e-6)
    assert min(out["sharded"][10:]) > 50 > max(out["sharded"][:10])


def test_observation_statistics_of_a_sharded_padded_call_equal_numpy():
    out = _result(subprocess.run([sys.executable, SCRIPT, "obsnorm", "4"], capture_output=True, text=True,
                                 env=_env(4), timeout=600))
    assert out["devices"] == 4
    # The padding row and the test rows add nothing; every training step counts once.
    assert out["count"] == out["n"] == out["train_steps"]
    np.testing.assert_allclose(out["mean"], out["np_mean"], rtol=1e-5)
    np.testing.assert_allclose(out["var"], out["np_var"], rtol=1e-4)
