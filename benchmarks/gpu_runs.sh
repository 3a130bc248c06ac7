#!/usr/bin/env bash
# The GPU measurements quoted in README, in the order they were run. Each part writes under
# OUT (default benchmarks/results) and merges into the results file of the device it runs on.
#   benchmarks/gpu_runs.sh ur3 [MIN] | sweep | protocol [MIN] | sweep2 | sweep3 | first [MIN] | p65536 | rest [MIN] | xla
# Run so far (H100): ur3 2, sweep (cut after P = 4,096 by the call's time limit); p65536; rest 0.5
# (its protocol step failed, the task processes had lost PYTHONPATH, since fixed); xla (its flagged
# step was cut by the time limit and ran again alone); protocol.py --minutes 0.75 [--mps]
# [--extra "--rollout test_overlap=true;exit_check=50"] by hand.
# The device returns at most 8 files, so run folders come back as one .tgz without checkpoints.
set -u
OUT=${OUT:-benchmarks/results}
DEV=$(python3 -c "from isl_jax.train import device_slug; print(device_slug())")
TP() {  # throughput.py, merging into this call's results file once there is one (else the committed one)
  local merge=benchmarks/results/throughput-$DEV.json
  [ -f "$OUT/throughput-$DEV.json" ] && merge=$OUT/throughput-$DEV.json
  python3 -m benchmarks.throughput --out "$OUT" --merge "$merge" "$@"
}
CB="--xla_gpu_enable_command_buffer=+WHILE,+CONDITIONAL"  # loops on the device, as CUDA graph nodes
pack() {  # pack NAME DIR PATH: DIR/PATH (without checkpoints) into OUT/NAME.tgz, then remove it
  tar czf "$OUT/$1.tgz" -C "$2" --exclude=checkpoints --exclude=tensorboard "$3" && rm -rf "${2:?}/$3"
}
rest() {  # rest MIN: the six tasks at once for MIN minutes, then Ant at P = 16,384
  python3 -m benchmarks.protocol --minutes "$1" --out "$OUT"
  pack protocol-runs "$OUT" protocol-runs
  TP --envs ant --pops 16384 --overlap --repeats 1
}
case "${1:-}" in
  ur3)  # ISL on the UR3 task, paper settings (P = 10, 5 seeds), test overlap, MIN minutes of run time
    mkdir -p "$OUT/runs"
    python3 -m isl_jax.run --env ur3_pick_place --seeds 5 --rollout test_overlap=true --time-limit "${2:-5}" --quiet \
      --out "$OUT/runs" > "$OUT/ur3_train.log" 2>&1
    grep -v "Warn\|warp" "$OUT/ur3_train.log" | tail -n 4
    R=$(ls -d "$OUT"/runs/ur3_pick_place-* | tail -1)
    python3 -m isl_jax.run --eval "$R" --eval-episodes 20 2>&1 | tail -n 1
    pack ur3-run "$OUT" runs ;;
  sweep)  # Ant: ISL vs the bare loop at P = 10 and 4,096, with and without test overlap (run)
    TP --envs ant --pops 10,4096 --overlap --repeats 3 ;;
  protocol)  # the paper protocol: 6 tasks x 5 seeds at once, MIN minutes each, Ant alone first, then under MPS
    python3 -m benchmarks.protocol --minutes "${2:-1}" --solo ant --mps --out "$OUT"
    pack protocol-runs "$OUT" protocol-runs ;;
  first)  # when one short call is all there is: P = 65,536 on Ant, all six tasks at once for MIN minutes, P = 16,384
    TP --envs ant --pops 65536 --overlap --repeats 1
    rest "${2:-0.75}"
    python3 -m benchmarks.memory_plan --env ant --pops 4096,65536 --chunk-size 16384 --out "$OUT" ;;
  rest)  # what "first" runs after its P = 65,536 row, for when p65536 has answered that one
    rest "${2:-0.75}" ;;
  sweep2)  # the rest of the Ant sweep: large P (with overlap) timed again; early exit and unroll 8 at P = 10
    TP --envs ant --pops 16384,65536 --overlap --repeats 1
    TP --envs ant --pops 10 --exit-check 50 --unroll 8 --repeats 3 ;;
  sweep3)  # each task's protocol program alone (the tasks in sequence), then other envs' ISL rows
    TP --envs "" --protocol-envs halfcheetah,swimmer,hopper,ant,walker2d,reacher --protocol-variants overlap
    TP --envs halfcheetah,hopper --pops 10,4096 --overlap --repeats 2 --budget-s 240 ;;
  xla)  # XLA flags at P = 10 (latency-bound): the baseline again, then loops kept on the device (CB)
    TP --envs ant --pops 10 --overlap --repeats 3
    XLA_FLAGS=$CB TP --envs ant --pops 10 --overlap --repeats 3 ;;
  p65536)  # the least that answers "P = 65,536 on Ant fits": one ISL generation (saved at once), then the bare loop
    python3 - "$OUT/p65536-$DEV.json" <<'PY'
import json, sys
from benchmarks import throughput as tp
from isl_jax.train import device_name
path, res = sys.argv[1], {"device": device_name()}
def save(**kw):
    res.update(kw)
    open(path, "w").write(json.dumps(res, indent=2))
    print(json.dumps(kw), flush=True)
save(isl=tp.measure_isl("ant", 65536, 1000, 1, None, "fast", warm=False))
save(bare=tp.measure_bare("ant", 65536, 1000, 1, "fast"))
save(isl_over_bare=res["isl"]["isl_sim_sps"] / res["bare"]["bare_sim_sps"])
PY
    ;;
  *) echo "usage: $0 ur3 [MIN] | sweep | protocol [MIN] | sweep2 | sweep3 | first | p65536 | rest [MIN] | xla" >&2; exit 2 ;;
esac
