#!/usr/bin/env bash
# Ablation cells on a GPU, several at once under CUDA MPS, resumable over calls of a few minutes:
#   benchmarks/gpu_ablation.sh MIN TASK/VARIANT [TASK/VARIANT ...]
# Each cell runs `python -m benchmarks.ablation` with its own results file and run folder under
# runs/gpu (git-ignored). The folder travels between calls as runs/gpu/state.tgz: the next call
# unpacks it and resumes every unfinished cell. OUT gets the logs and the tgz (results files inside).
# Cells run the default's paired tests (their own batched test call: two sequential rollouts per
# generation; test_overlap (--rollout), one, would turn pairing off). ABL_ARGS: more options of every cell's
# benchmarks.ablation call, e.g. ABL_ARGS="--budget 1e6 --seeds 3" for a screen.
set -u
MIN=$1; shift
OUT=${OUT:-runs/gpu/out}
mkdir -p runs/gpu "$OUT"
[ -f runs/gpu/state.tgz ] && tar xzf runs/gpu/state.tgz -C runs/gpu
export CUDA_MPS_PIPE_DIRECTORY=/tmp/isl-mps-pipe CUDA_MPS_LOG_DIRECTORY=/tmp/isl-mps-log
mkdir -p "$CUDA_MPS_PIPE_DIRECTORY" "$CUDA_MPS_LOG_DIRECTORY"
nvidia-cuda-mps-control -d 2>/dev/null && echo "MPS on"
n=$#
export XLA_PYTHON_CLIENT_MEM_FRACTION=$(python3 -c "print(round(${MEM_TOTAL:-0.9} / $n, 3))")
pids=()
for cell in "$@"; do
  task=${cell%%/*}; variant=${cell#*/}
  timeout $(python3 -c "print(int(60 * $MIN + 100))") python3 -m benchmarks.ablation --tasks "$task" \
    --variants "$variant" --time-limit "$MIN" ${ABL_ARGS:-} \
    --runs runs/gpu/cells --results "runs/gpu/ablation-$task-$variant.json" > "$OUT/$task-$variant.log" 2>&1 &
  pids+=($!)
done
wait "${pids[@]}"
echo quit | nvidia-cuda-mps-control 2>/dev/null
tar czf "$OUT/state.tgz" -C runs/gpu --exclude=out --exclude=state.tgz --exclude=tensorboard . 
for cell in "$@"; do
  task=${cell%%/*}; variant=${cell#*/}
  grep -v -i "warp" "$OUT/$task-$variant.log" | tail -n 3
done
ls -la "$OUT"
