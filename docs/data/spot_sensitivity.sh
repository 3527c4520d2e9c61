#!/usr/bin/env bash
# The paper's Spot sensitivity study (issue 15 item 5), as run for docs/results.md: each
# (linear step, turn step, method) of spot_experiment in its own call (JOBS at a time), then
# merged into one sweep: docs/data/spot_sensitivity.json (the spot_experiment --json layout) and
# .md (its table). Every cell gets 5 runs (simulator seeds 0..4). A job whose bag folder exists
# is skipped, so a second call resumes and re-merges.
# Then the checks of docs/results.md, into the .md: the Hilbert sweep at every pair with the
# planner's replan_period_s 60 s instead of 5 s (one run each); the entry margin against the
# odometry flicker on the Hilbert sweep's bags; the trajectory node's duration of its plan.
# Usage (repository root): docs/data/spot_sensitivity.sh OUT_DIR
set -euo pipefail
out=${1:?usage: $0 OUT_DIR}
mkdir -p "$out/json"
jobs() {  # step turn runs method, one job a line, in the order they are started
  local step turn method
  for method in 'Hilbert sweep' 'H-PPO + direction' 'H-DQN' 'H-PPO' 'DQN' 'PPO' \
      'H-DQN + direction'; do
    for step in 0.25 0.35; do for turn in 15 30; do
      printf '%s\t%s\t5\t%s\n' "$step" "$turn" "$method"
    done; done
  done
}
jobs | OUT="$out" PY="${PYTHON:-python}" xargs -P "${JOBS:-6}" -d '\n' -n 1 bash -c '
  IFS=$'"'"'\t'"'"' read -r step turn runs method <<< "$0"
  name="s${step}_t${turn}_${method//[^A-Za-z]/}"
  [ -e "$OUT/bags/$name" ] && exit 0
  OMP_NUM_THREADS=1 nice -n 5 $PY -m hilbert_coverage_ros.spot_experiment \
    --params params/spot_5x5.yaml --runs "$runs" --methods "$method" \
    --linear-steps "$step" --turn-steps "$turn" --out "$OUT/bags/$name" \
    --json "$OUT/json/$name.json" > "$OUT/json/$name.log" 2>&1'
sed 's/replan_period_s: 5.0/replan_period_s: 60.0/' params/spot_5x5.yaml \
  > "$out/spot_5x5_replan60.yaml"
[ -e "$out/replan60" ] || OMP_NUM_THREADS=1 nice -n 5 "${PYTHON:-python}" \
  -m hilbert_coverage_ros.spot_experiment --params "$out/spot_5x5_replan60.yaml" --runs 1 \
  --methods 'Hilbert sweep' --linear-steps 0.25,0.35 --turn-steps 15,30 \
  --out "$out/replan60" --markdown "$out/replan60.md" > "$out/replan60.log" 2>&1
"${PYTHON:-python}" - "$out" <<'PY'
import json, sys
from pathlib import Path
from hilbert_coverage_ros import spot_experiment as se
from hilbert_coverage_ros.bags import analysis, decode
from hilbert_coverage_ros.bags.reader import BagStream
from hilbert_coverage_ros.core import grid, visits
import numpy as np


def flicker(bag, margin=0.1, size=2.0):
    """Return (deepest m, count) of the odometry excursions into a cell that do not count."""
    raws = [raw for _, _, _, raw in BagStream(Path(bag)).messages(
        lambda topic, _: topic == '/robot_0/odom')]
    xy, _ = decode.odometry_xy_batch(raws)
    free = np.ones((5, 5), dtype=bool)
    raw_keys, _ = visits.point_keys(xy, free, size)
    keys, inside = visits.point_keys(xy, free, size, entry_margin_m=margin)
    held = keys[np.maximum.accumulate(np.where(inside, np.arange(len(keys)), 0))]
    low = xy - grid.point_to_cell(xy, size, (0.0, 0.0)) * size
    depth = np.minimum(low, size - low).min(axis=1)
    edges = np.flatnonzero(np.diff(np.r_[0, (raw_keys != held).astype(int), 0]))
    runs = [(a, b) for a, b in zip(edges[::2], edges[1::2])
            if b < len(held) and held[b] == held[a] and not inside[a:b].any()]
    return max((depth[a:b].max() for a, b in runs), default=0.0), len(runs)


trials = se.step_grid(se.SpotTrial(), [0.25, 0.35], [15.0, 30.0])
merged = {label: {} for label in trials}
out = Path(sys.argv[1])
for path in sorted((out / 'json').glob('*.json')):
    for label, summaries in json.loads(path.read_text(encoding='utf-8')).items():
        merged[label].update(summaries)
merged = {label: {m: merged[label][m] for m in se.METHODS if m in merged[label]}
          for label in trials}
Path('docs/data/spot_sensitivity.json').write_text(json.dumps(merged, indent=1), encoding='utf-8')
runs = '5 runs per method (simulator seeds 0..4)'
description = se.SpotTrial().description(steps=False)
assert runs in description
table = se.sweep_table(merged, trials) + '\n\n' + description.replace(
    runs, '5 runs per row (run k: simulator seed k)')
checks = ['', 'With replan_period_s 60 s (the Hilbert sweep, one run per pair):', '',
          (out / 'replan60.md').read_text(encoding='utf-8').split('\n\n')[0], '']
margins = (0.0, 0.005, 0.01, 0.02, 0.1)
checks += ['Redundancy of the Hilbert sweep\'s bags at 0.25 m, 30 deg by entry margin (m):', '',
           '| run | ' + ' | '.join(f'{m:g}' for m in margins) + ' |',
           '|---' * (len(margins) + 1) + '|']
for row in merged['step 0.25 m, turn 30 deg']['Hilbert sweep']['per_run']:
    cells = [analysis.analyse(row['bag'], entry_margin_m=m).swarm['redundancy'] for m in margins]
    checks.append(f'| {row["run"]} | ' + ' | '.join(f'{c:.2f}' for c in cells) + ' |')
checks += ['', 'Deepest odometry excursion into a neighbouring cell that returned without '
           'counting (margin 0.1 m), and the trajectory node\'s duration of the first plan '
           '(the whole tour):', '']
for label, trial in trials.items():
    bag = merged[label]['Hilbert sweep']['per_run'][0]['bag']
    deepest, flickers = flicker(bag)
    plans = [raw for _, _, _, raw in BagStream(Path(bag)).messages(
        lambda topic, _: topic == '/robot_0/waypoints')]
    duration = trial.trajectory().parameterize(decode.path_points(plans[0])).t[-1]
    checks.append(f'- {label}: {flickers} excursions, deepest {deepest:.4f} m; first plan '
                  f'{duration:.1f} s as one trajectory; {len(plans)} plans published')
Path('docs/data/spot_sensitivity.md').write_text('\n'.join([table] + checks) + '\n',
                                                 encoding='utf-8')
print('\n'.join([table] + checks))
PY
