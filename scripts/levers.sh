#!/usr/bin/env bash
# The paper's levers (issue 15 item 2; docs/results.md "The paper's levers"): train and evaluate
# one variant's seeds, one training at a time, with the protocol of the issue-4 seed tables
# (300,000 agent-transitions, 8 agents on 64x64 + 8 Spot-grid copies; evaluated at 4-16 agents,
# 5 held-out maps, seed 0). Writes runs/levers/pol/<variant>_s<S>.* and the per-seed evaluation
# docs/data/levers/<variant>_s<S>.json; a seed whose JSON exists is skipped.
# Usage: scripts/levers.sh VARIANT SEED...   e.g. scripts/levers.sh hppo_rh 1 2 3 4 5
#        (PYTHON, default python3; NICE, default 5)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
NICE=${NICE:-5}
R_H=0.05  # the binary r_h: the size of the new-cell reward, the largest per-step term

variant=${1:?usage: scripts/levers.sh VARIANT SEED...}
shift
case "$variant" in
  hppo) flags=(--algo hppo) ;;  # the issue-4 protocol, to check that it reproduces
  ppo) flags=(--algo ppo) ;;  # H-PPO's baseline, retrained with the same code
  hppo_rh) flags=(--algo hppo --curve-bonus "$R_H") ;;  # r_h beside Phi
  hppo_rh_nophi) flags=(--algo hppo --curve-bonus "$R_H" --no-shaping) ;;  # r_h instead of Phi
  hppo_bits) flags=(--algo hppo --hilbert-feature bits) ;;  # 12 index bits instead of the scalar
  hdqn) flags=(--algo hdqn) ;;  # the baseline of the H-DQN levers, trained the same way
  hdqn_rh) flags=(--algo hdqn --curve-bonus "$R_H") ;;
  hdqn_bits) flags=(--algo hdqn --hilbert-feature bits) ;;
  dqn_nonew | hdqn_nonew | ppo_nonew | hppo_nonew | hppo_dir_nonew)
    algo=${variant%_nonew}
    flags=(--algo "${algo%_dir}" --new-cell-reward 0)
    if [ "$algo" = hppo_dir ]; then flags+=(--hilbert-feature direction --gamma 0.99); fi ;;
  *) echo "scripts/levers.sh: unknown variant $variant" >&2; exit 2 ;;
esac

export PYTHONPATH=.${PYTHONPATH:+:$PYTHONPATH} OMP_NUM_THREADS=1
mkdir -p runs/levers/pol docs/data/levers
for seed in "$@"; do
  name=${variant}_s${seed}
  out=docs/data/levers/$name.json
  [ -e "$out" ] && { echo "levers: $out exists, skipped"; continue; }
  start=$(date +%s)
  nice -n "$NICE" "$PYTHON" -m hilbert_coverage_ros.rl.train "${flags[@]}" --agents 8 --grid 64 \
    --steps 300000 --small-envs 8 --seed "$seed" --name "$name" --out-dir runs/levers/pol \
    --log-dir "runs/levers/log/$name" --threads 1 --no-progress > "runs/levers/$name.train.log" 2>&1
  trained=$(date +%s)
  nice -n "$NICE" "$PYTHON" -m hilbert_coverage_ros.rl.evaluate --policy "runs/levers/pol/$name" \
    --agents 4,8,12,16 --grid 64 --episodes 5 --seed 0 --json "$out" > /dev/null
  echo "levers: $name trained in $((trained - start)) s, evaluated in $(($(date +%s) - trained)) s"
done
