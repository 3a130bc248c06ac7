#!/usr/bin/env bash
# Table 1's report seeds on a GPU machine, several processes at once, over calls of a few minutes:
#   benchmarks/gpu_table1.sh MIN TASK/ALGO/SEED[/COUNT[/cpu]] [...]
# Each job is one `python -m benchmarks.table1` process (COUNT seeds from SEED, default 1), cut by
# --time-limit MIN. GPU jobs share the card under CUDA MPS; a job ending in /cpu runs on two of the
# machine's CPU cores instead (JAX_PLATFORMS=cpu, taskset): small-P cells (ISL (paper), ARS) are
# latency-bound on a GPU. Finished seeds' records go to runs/gpu/table1/<device>/, resumable state
# (evosax carries, ISL run folders) to runs/gpu/state/. OUT gets records.tgz (the records alone, small),
# state.tgz (what the next call resumes from; unpack it into runs/gpu) and logs.tgz.
# A gradient seed (PPO, SAC, DDPG) has no checkpoint: it must finish inside one call.
set -u
MIN=$1; shift
OUT=${OUT:-runs/gpu/out}
mkdir -p runs/gpu/table1 "$OUT"
[ -f runs/gpu/state.tgz ] && tar xzf runs/gpu/state.tgz -C runs/gpu
# The seeds already committed count as done (their records are where the jobs look).
cp -rn benchmarks/results/table1/*/ runs/gpu/table1/ 2>/dev/null
export CUDA_MPS_PIPE_DIRECTORY=/tmp/isl-mps-pipe CUDA_MPS_LOG_DIRECTORY=/tmp/isl-mps-log PYTHONUNBUFFERED=1
export JAX_COMPILATION_CACHE_DIR=$PWD/runs/gpu-cache  # kept on a warm machine between calls
mkdir -p "$CUDA_MPS_PIPE_DIRECTORY" "$CUDA_MPS_LOG_DIRECTORY"
nvidia-cuda-mps-control -d 2>/dev/null && echo "MPS on"
ngpu=0; for job in "$@"; do [[ $job == */cpu ]] || ngpu=$((ngpu + 1)); done
export XLA_PYTHON_CLIENT_MEM_FRACTION=$(python3 -c "print(round(${MEM_TOTAL:-0.9} / max(1, $ngpu), 3))")
ncores=$(nproc); core=$((ncores - 2)); pids=()
for job in "$@"; do
  IFS=/ read -r task algo seed count where <<< "$job"
  name=$(echo "$task-$algo-$seed" | tr -c 'A-Za-z0-9_.\n-' '_')
  pre=()
  if [ "${where:-}" = cpu ]; then  # two cores from the top down, leaving the low ones to the GPU jobs
    pre=(env JAX_PLATFORMS=cpu taskset -c "$core-$((core + 1))"); core=$((core - 2)); [ $core -lt 0 ] && core=$((ncores - 2))
  fi
  "${pre[@]}" timeout $(python3 -c "print(int(60 * $MIN + 45))") python3 -m benchmarks.table1 --tasks "$task" \
    --algos "$algo" --seed "$seed" --seeds "${count:-1}" --time-limit "$MIN" --runs runs/gpu/state \
    --results "runs/gpu/table1/$([ "${where:-}" = cpu ] && echo cpu || python3 -c 'from isl_jax.train import device_slug; print(device_slug())')" \
    > "$OUT/$name.log" 2>&1 &
  pids+=($!)
done
wait "${pids[@]}"
echo quit | nvidia-cuda-mps-control 2>/dev/null
tar czf "$OUT/records.tgz" -C runs/gpu table1
( cd "$OUT" && tar czf logs.tgz ./*.log && rm -f ./*.log )
tar czf "$OUT/state.tgz" -C runs/gpu --exclude=out --exclude=state.tgz --exclude=tensorboard --exclude=table1 state
for f in "$OUT"/*.tgz; do echo "$(du -h "$f")"; done
find runs/gpu/table1 -name "*--seed-*.json" | sed 's|.*/table1/||' | sort | tr '\n' ' '; echo
