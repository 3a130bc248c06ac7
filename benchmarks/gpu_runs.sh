#!/usr/bin/env bash
# The GPU measurements quoted in README, in the order they were run. Each part writes under
# OUT (default benchmarks/results) and merges into the results file of the device it runs on.
#   benchmarks/gpu_runs.sh ur3 | throughput | protocol
set -u
OUT=${OUT:-benchmarks/results}
DEV=$(python3 -c "from isl_jax.train import device_name; print(device_name().split(':')[-1].replace(' ', '-'))")
MERGE=benchmarks/results/throughput-$DEV.json
case "${1:-}" in
  ur3)  # ISL on the UR3 task, paper settings (P = 10, 5 seeds), test overlap, 5 minutes of run time
    mkdir -p "$OUT/runs"
    python3 -m isl_jax.run --env ur3_pick_place --seeds 5 --test-overlap --time-limit 5 --quiet --out "$OUT/runs"
    R=$(ls -d "$OUT"/runs/ur3_pick_place-* | tail -1)
    python3 -m isl_jax.run --eval "$R" --eval-episodes 20 ;;
  throughput)  # ISL vs the bare loop over P; early exit and test overlap at small P
    python3 benchmarks/throughput.py --envs ant --pops 10 --exit-check 50 --overlap --repeats 3 \
      --merge "$MERGE" --out "$OUT"
    python3 benchmarks/throughput.py --envs ant --pops 1024,4096,16384,65536 --overlap --repeats 1 \
      --variant-max-pop 16384 --merge "$OUT/throughput-$DEV.json" --out "$OUT" ;;
  protocol)  # the paper protocol's program (5 seeds x P = 10) per task; halfcheetah over P
    python3 benchmarks/throughput.py --envs halfcheetah --pops 10 --overlap --repeats 2 --budget-s 450 \
      --protocol-envs halfcheetah,swimmer,hopper,ant,walker2d,reacher --protocol-variants overlap,base \
      --merge "$MERGE" --out "$OUT" ;;
  *) echo "usage: $0 ur3|throughput|protocol" >&2; exit 2 ;;
esac
