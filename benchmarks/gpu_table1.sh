#!/usr/bin/env bash
# Table 1's report seeds on a GPU machine, several processes at once, over calls of a few minutes:
#   benchmarks/gpu_table1.sh MIN TASK/ALGO/SEED[/COUNT[/cpu|/one]] [...] run the jobs, wait, pack
#   DETACH=1 benchmarks/gpu_table1.sh MIN JOB [...]                   start them and return at once
#   benchmarks/gpu_table1.sh wait SECONDS                              wait for started jobs, then pack
#   benchmarks/gpu_table1.sh stop                                      end them now (no seed starts after;
#                                                                      ISL runs checkpoint), then pack
# A job: COUNT seeds from SEED (default 1) in turn, each a `python -m benchmarks.table1 --time-limit MIN` under CUDA
# MPS (/cpu: two cores; /one: all in one process, DDPG's vmapped); detached, it outlives its call while the machine is
# held (how a gradient seed, no checkpoint, gets past ten minutes). Records runs/gpu/table1/<device>/, state
# runs/gpu/state/, logs runs/gpu/logs/; OUT gets records.tgz, logs.tgz, state.tgz.part-aa, ... (15 MiB parts): carry
# them back in runs/gpu/carry/, and a fresh machine unpacks them. XLA_FLAGS pass through (records list GPU ones).
set -u
OUT=${OUT:-runs/gpu/out}
mkdir -p runs/gpu/table1 runs/gpu/logs "$OUT"
export CUDA_MPS_PIPE_DIRECTORY=/tmp/isl-mps-pipe CUDA_MPS_LOG_DIRECTORY=/tmp/isl-mps-log PYTHONUNBUFFERED=1
export JAX_COMPILATION_CACHE_DIR=$PWD/runs/gpu-cache  # kept on a warm machine between calls

pack() {
  tar czf "$OUT/records.tgz" -C runs/gpu table1
  tar czf "$OUT/logs.tgz" -C runs/gpu logs
  local skip=() d n
  for d in runs/gpu/state/*/; do  # ant--ARS--1001 and ant--ISL-recipe-seed-1001 are done at ant--*--seed-1001.json
    n=$(basename "$d")
    ls runs/gpu/table1/*/"$(echo "$n" | sed -E 's/--([0-9]+)$/--seed-\1/;t;s/-seed-([0-9]+)$/--seed-\1/')".json \
      > /dev/null 2>&1 && skip+=("--exclude=state/$n")
  done
  rm -f "$OUT"/state.tgz.part-*
  tar cz -C runs/gpu --exclude=tensorboard "${skip[@]}" state 2>/dev/null | split -b 15M - "$OUT/state.tgz.part-"
  for f in "$OUT"/*; do echo "$(du -h "$f")"; done
  find runs/gpu/table1 -name "*--seed-*.json" -newer runs/gpu/started | sed 's|.*/table1/||' | sort | tr '\n' ' '; echo
  for f in runs/gpu/logs/*.log; do echo "$(basename "$f"): $(tail -c 300 "$f" | tr '\r' '\n' | grep . | tail -1)$(tr '\r' '\n' \
    < "$f" | grep -E '[0-9] steps, eval' | tr -d , | awk '$4 != s2 {s1 = s2; t1 = t2; s2 = $4} {t2 = $(NF - 1)} END \
    {if (t1 != "" && t2 > t1) printf "  [now %d steps/s]", (s2 - s1) / (t2 - t1)}')"; done  # /one: seeds share steps
}
running() { pgrep -f "python3 -m benchmarks[.]table1" > /dev/null; }

if [ "$1" = stop ]; then  # SIGTERM: a cell's ISL run saves a checkpoint and exits
  pkill -f "bash -c .*python3 -m benchmarks[.]table1"  # the job loops first: no seed starts after
  pkill -TERM -f "python3 -m benchmarks[.]table1"
  end=$((SECONDS + 90)); while running && [ $SECONDS -lt $end ]; do sleep 2; done
  echo quit | nvidia-cuda-mps-control 2>/dev/null
  pack; exit 0
fi
if [ "$1" = wait ]; then
  end=$((SECONDS + $2)); while running && [ $SECONDS -lt $end ]; do sleep 5; done
  running || { echo quit | nvidia-cuda-mps-control 2>/dev/null; echo "all jobs done"; }
  pack; exit 0
fi
MIN=$1; shift
python3 -c "import mujoco, evosax, isl_jax" 2> /dev/null \
  || { echo "gpu_table1: error: mujoco, evosax or isl_jax not importable (install .whl, set PYTHONPATH)" >&2; exit 2; }
[ -d runs/gpu/state ] || { ls runs/gpu/carry/state.tgz.part-* > /dev/null 2>&1 \
  && mkdir -p runs/gpu && cat runs/gpu/carry/state.tgz.part-* | tar xz -C runs/gpu; }
# The seeds already committed count as done (their records are where the jobs look).
cp -rn benchmarks/results/table1/*/ runs/gpu/table1/ 2>/dev/null
touch runs/gpu/started
mkdir -p "$CUDA_MPS_PIPE_DIRECTORY" "$CUDA_MPS_LOG_DIRECTORY"
nvidia-cuda-mps-control -d 2>/dev/null && echo "MPS on"
ngpu=0; for job in "$@"; do [[ $job == */cpu ]] || ngpu=$((ngpu + 1)); done
export XLA_PYTHON_CLIENT_MEM_FRACTION=$(python3 -c "print(round(${MEM_TOTAL:-0.75} / max(1, $ngpu), 3))")
gpu_dir=$(python3 -c 'from isl_jax.train import device_slug; print(device_slug())')
ncores=$(nproc); core=$((ncores - 2)); pids=()
for job in "$@"; do
  IFS=/ read -r task algo seed count where <<< "$job"
  name=$(echo "$task-$algo-$seed" | tr -c 'A-Za-z0-9_.\n-' '_')
  pre=(); dir=$gpu_dir
  if [ "${where:-}" = cpu ]; then  # two cores from the top down, leaving the low ones to the GPU jobs
    pre=(env JAX_PLATFORMS=cpu taskset -c "$core-$((core + 1))"); core=$((core - 2)); [ $core -lt 0 ] && core=$((ncores - 2))
    dir=cpu
  fi
  cmd=""; n=1; [ "${where:-}" = one ] && n=${count:-1}  # /one: the COUNT seeds in one process (DDPG's vmapped)
  for ((s = seed; s < seed + ${count:-1}; s += n)); do
    cmd+="${pre[*]} timeout $((60 * MIN + 45)) python3 -m benchmarks.table1 --tasks '$task' --algos '$algo' \
      --seed $s --seeds $n --time-limit $MIN --runs runs/gpu/state --results runs/gpu/table1/$dir; "
  done
  if [ -n "${DETACH:-}" ]; then
    setsid nohup bash -c "$cmd" > "runs/gpu/logs/$name.log" 2>&1 < /dev/null &
  else
    bash -c "$cmd" > "runs/gpu/logs/$name.log" 2>&1 &
    pids+=($!)
  fi
done
if [ -n "${DETACH:-}" ]; then echo "started $# jobs"; exit 0; fi
wait "${pids[@]}"
echo quit | nvidia-cuda-mps-control 2>/dev/null
pack
