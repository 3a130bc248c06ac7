#!/usr/bin/env bash
# Table 1's report seeds on a GPU, several processes at once under CUDA MPS, over calls of a few minutes:
#   benchmarks/gpu_table1.sh MIN TASK/ALGO/SEED[/COUNT] [...]
# Each job is one `python -m benchmarks.table1` process (COUNT seeds from SEED, default 1), cut by
# --time-limit MIN; its finished seeds' records go to runs/gpu/table1/<device>/, its resumable state
# (evosax carries, ISL run folders) to runs/gpu/state/. runs/gpu travels between calls as
# runs/gpu/state.tgz: the next call unpacks it and resumes. OUT gets the logs and the tgz.
# A gradient seed (PPO, SAC, DDPG) has no checkpoint: it must finish inside one call.
set -u
MIN=$1; shift
OUT=${OUT:-runs/gpu/out}
mkdir -p runs/gpu "$OUT"
[ -f runs/gpu/state.tgz ] && tar xzf runs/gpu/state.tgz -C runs/gpu
DEV=$(python3 -c "from isl_jax.train import device_slug; print(device_slug())")
# The seeds already committed count as done (their records are where the jobs look).
mkdir -p "runs/gpu/table1/$DEV" && cp -n benchmarks/results/table1/"$DEV"/*.json "runs/gpu/table1/$DEV/" 2>/dev/null
export CUDA_MPS_PIPE_DIRECTORY=/tmp/isl-mps-pipe CUDA_MPS_LOG_DIRECTORY=/tmp/isl-mps-log PYTHONUNBUFFERED=1
export JAX_COMPILATION_CACHE_DIR=$PWD/runs/gpu-cache  # kept on a warm machine between calls
mkdir -p "$CUDA_MPS_PIPE_DIRECTORY" "$CUDA_MPS_LOG_DIRECTORY"
nvidia-cuda-mps-control -d 2>/dev/null && echo "MPS on"
export XLA_PYTHON_CLIENT_MEM_FRACTION=$(python3 -c "print(round(${MEM_TOTAL:-0.9} / $#, 3))")
pids=()
for job in "$@"; do
  IFS=/ read -r task algo seed count <<< "$job"
  name=$(echo "$task-$algo-$seed" | tr -c 'A-Za-z0-9_.\n-' '_')
  timeout $(python3 -c "print(int(60 * $MIN + 45))") python3 -m benchmarks.table1 --tasks "$task" --algos "$algo" \
    --seed "$seed" --seeds "${count:-1}" --time-limit "$MIN" --runs runs/gpu/state \
    --results "runs/gpu/table1/$DEV" > "$OUT/$name.log" 2>&1 &
  pids+=($!)
done
wait "${pids[@]}"
echo quit | nvidia-cuda-mps-control 2>/dev/null
( cd "$OUT" && tar czf logs.tgz ./*.log && rm -f ./*.log )
tar czf "$OUT/state.tgz" -C runs/gpu --exclude=out --exclude=state.tgz --exclude=tensorboard --exclude=checkpoints.old .
ls runs/gpu/table1/"$DEV" 2>/dev/null
nvidia-smi --query-gpu=name,memory.used,memory.total --format=csv
