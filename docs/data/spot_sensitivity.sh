#!/usr/bin/env bash
# The paper's Spot sensitivity study (issue 15 item 5), as run for docs/results.md: every
# (linear step, turn step, method) of spot_experiment, 5 runs each, as one spot_experiment call
# per step pair and method (JOBS at a time), merged into one sweep: docs/data/spot_sensitivity.json
# (spot_experiment --json layout) and .md (its table). Usage: docs/data/spot_sensitivity.sh OUT_DIR
set -euo pipefail
out=${1:?usage: $0 OUT_DIR}
jobs=${JOBS:-6}
py=${PYTHON:-python}
mkdir -p "$out/json"
methods=('Hilbert sweep' 'H-PPO + direction' 'H-DQN' 'H-PPO' 'DQN' 'PPO' 'H-DQN + direction')
for method in "${methods[@]}"; do
  for step in 0.25 0.35; do
    for turn in 15 30; do
      printf '%s\t%s\t%s\n' "$step" "$turn" "$method"
    done
  done
done | OUT="$out" PY="$py" xargs -P "$jobs" -d '\n' -n 1 bash -c '
  IFS=$'"'"'\t'"'"' read -r step turn method <<< "$0"
  name="s${step}_t${turn}_${method//[^A-Za-z]/}"
  OMP_NUM_THREADS=1 nice -n 5 $PY -m hilbert_coverage_ros.spot_experiment \
    --params params/spot_5x5.yaml --runs 5 --methods "$method" \
    --linear-steps "$step" --turn-steps "$turn" --out "$OUT/bags/$name" \
    --json "$OUT/json/$name.json" > "$OUT/json/$name.log" 2>&1'
$py - "$out/json" <<'PY'
import json, sys
from pathlib import Path
from hilbert_coverage_ros import spot_experiment as se

trials = se.step_grid(se.SpotTrial(), [0.25, 0.35], [15.0, 30.0])
merged = {label: {} for label in trials}
for path in sorted(Path(sys.argv[1]).glob('*.json')):
    for label, summaries in json.loads(path.read_text(encoding='utf-8')).items():
        merged[label].update(summaries)
merged = {label: {m: merged[label][m] for m in se.METHODS if m in merged[label]}
          for label in trials}
Path('docs/data/spot_sensitivity.json').write_text(json.dumps(merged, indent=1), encoding='utf-8')
table = se.sweep_table(merged, trials) + '\n\n' + se.SpotTrial().description(steps=False)
Path('docs/data/spot_sensitivity.md').write_text(table + '\n', encoding='utf-8')
print(table)
PY
