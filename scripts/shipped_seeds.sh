#!/usr/bin/env bash
# The shipped default's recipe over training seeds (docs/results.md, "The shipped default (issue
# 15 item 6)"): train each seed with scripts/train_shipped into runs/ship/s<S>, then evaluate it
# with the give-way rule on the union (i.i.d. and floor-plan maps, with and without one robot
# failing, 4 / 8 / 16 agents) on the held-out test maps (--seed 0, maps 1000-1004) and on
# validation maps (--seed 100, maps 1100-1104), where the shipped seed is chosen. The JSON goes
# to docs/data/shipped/seeds/{test,val}_s<S>_<maps>_f<K>.json; a seed whose weights exist is not
# trained again. Summaries: python -m hilbert_coverage_ros.rl.report goal (docs/results.md).
# Usage: scripts/shipped_seeds.sh SEED...   e.g. scripts/shipped_seeds.sh 1 2 3 4 5 6
#        (PYTHON, default .venv/bin/python)
set -euo pipefail
cd "$(dirname "$0")/.."
export PYTHON=${PYTHON:-.venv/bin/python} PYTHONPATH=.${PYTHONPATH:+:$PYTHONPATH}
export OMP_NUM_THREADS=1
out=docs/data/shipped/seeds
mkdir -p "$out" runs/ship
[ "$#" -gt 0 ] || { echo "usage: scripts/shipped_seeds.sh SEED..." >&2; exit 2; }
for seed in "$@"; do
  policy=runs/ship/s$seed/hppo_dir_give_way
  if [ ! -e "$policy.safetensors" ]; then
    start=$(date +%s)
    SEED=$seed scripts/train_shipped "runs/ship/s$seed" "runs/ship/log_s$seed" \
      > "runs/ship/train_s$seed.log" 2>&1
    echo "shipped_seeds: seed $seed trained in $(($(date +%s) - start)) s"
  fi
  for split in test:0 val:100; do
    for maps in iid rooms; do
      for failures in 0 1; do
        "$PYTHON" -m hilbert_coverage_ros.rl.evaluate --policy "$policy" --maps "$maps" \
          --grid 64 --agents 4,8,16 --episodes 5 --seed "${split#*:}" --failures "$failures" \
          --json "$out/${split%:*}_s${seed}_${maps}_f$failures.json" > /dev/null
      done
    done
  done
  echo "shipped_seeds: seed $seed evaluated"
done
