# Copyright 2026 The hilbert_coverage_ros Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The paper's Spot experiment (Sec. VI, "Trial protocol") in simulation, scored from the bags.

One simulated Spot covers the scenario of a parameters file (params/spot_5x5.yaml: 10 m x 10 m as a
5 x 5 grid of 2 m cells, 30-degree heading steps, odometry noise and drift on) from a fixed start,
five runs per method (run k: the file's simulator seed + k); each run's bag is scored by
``fidelity`` and the table gives mean +- std of coverage time, redundancy and path fidelity.
``--linear-steps`` / ``--turn-steps`` run the paper's sensitivity study instead: the trial at
every pair of linear step (m) and turn step (degrees), one table row per setting and method.
"""

import dataclasses
from dataclasses import dataclass, field
import hashlib
import json
import logging
import math
from pathlib import Path
import sys
from typing import Any, Optional

from hilbert_coverage_ros.bags.analysis import analyse
from hilbert_coverage_ros.cli import OneLineErrorParser
from hilbert_coverage_ros.core.visits import DEFAULT_ENTRY_MARGIN_M
from hilbert_coverage_ros.graph import MONITOR, robot_namespace
from hilbert_coverage_ros.nodes.common import MapParams
from hilbert_coverage_ros.nodes.coverage_monitor import CoverageMonitorParams
from hilbert_coverage_ros.nodes.kinematic_sim import KinematicSimParams
from hilbert_coverage_ros.nodes.trajectory import TrajectoryParams
from hilbert_coverage_ros.planners.actions import BASELINE_PREFIX
from hilbert_coverage_ros.runtime.params_file import load_ros2_params_yaml
from hilbert_coverage_ros.swarm.config import (
    default_params_file, overrides_for, run_sections, swarm_map, SwarmConfig)
from hilbert_coverage_ros.swarm.sim_run import run_sim
import numpy as np

# Methods of the paper's Spot section: label -> planner `policy` parameter.
METHODS = {
    'DQN': 'dqn',
    'PPO': 'ppo',
    'H-DQN': 'hdqn',
    'H-PPO': 'hppo',
    'H-DQN + direction': 'hdqn_dir',
    'H-PPO + direction': 'hppo_dir',
    'Hilbert sweep': 'baseline:hilbert_sweep',
}
METRICS = ('coverage_time_s', 'redundancy', 'revisits_per_cell', 'mean_lateral_deviation_m',
           'ground_truth_mean_lateral_deviation_m')
ROBOT = robot_namespace(0)


def node_settings(params_file: Path, node: str, params_class: Any, namespace: str = ROBOT) -> Any:
    """Return the parameters dataclass a node (of robot 0) gets from the file (defaults else)."""
    values = load_ros2_params_yaml(params_file, f'{namespace}/{node}')
    names = {f.name for f in dataclasses.fields(params_class)}
    return params_class(**{k: v for k, v in values.items() if k in names})


def policy_digest(policy: str) -> Optional[str]:
    """Return the first 12 hex digits of a policy's weights' sha256 (None for a baseline)."""
    if policy.startswith(BASELINE_PREFIX):
        return None
    from hilbert_coverage_ros.policy import resolve_policy  # imports torch

    weights = resolve_policy(policy).with_suffix('.safetensors')
    return hashlib.sha256(weights.read_bytes()).hexdigest()[:12]


@dataclass
class SpotTrial:
    """
    The trial protocol (paper, Sec. VI) on the scenario of a ROS 2 parameters file.

    Every node setting (map, limits, heading steps, odometry noise and drift) is the file's; a
    run sets only the planner's policy and the simulator's seed (run k: the file's seed + k),
    and the orchestrator places the one robot on the first cell of the Hilbert order. The
    trajectory's linear and turn steps (the paper's Δs and Δθ) may be set instead of the file's.
    """

    params_file: Path = field(default_factory=lambda: default_params_file('spot_5x5.yaml'))
    runs: int = 5  # runs per method
    max_sim_time_s: float = 600.0  # s, a run stops here if not covered
    map_yaml: Optional[str] = None  # a nav2 map instead of the file's (coarsened if finer)
    keepout_mask: Optional[str] = None  # a nav2 keepout filter mask for every node
    linear_step_m: Optional[float] = None  # trajectory linear_step_m; None: the file's
    heading_step_deg: Optional[float] = None  # trajectory heading_step_deg; None: the file's

    def step_overrides(self) -> dict:
        """Return the trajectory parameters this trial sets instead of the file's."""
        return {name: float(value) for name, value in (
            ('linear_step_m', self.linear_step_m), ('heading_step_deg', self.heading_step_deg))
            if value is not None}

    def trajectory(self) -> TrajectoryParams:
        """Return robot 0's trajectory parameters (ValueError naming a bad step)."""
        values = dataclasses.asdict(node_settings(self.params_file, 'trajectory',
                                                  TrajectoryParams))
        return TrajectoryParams(**{**values, **self.step_overrides()})

    def entry_margin_m(self) -> float:
        """Return the coverage monitor's entry margin in the file: the bags count visits so."""
        return node_settings(self.params_file, MONITOR, CoverageMonitorParams, '').entry_margin_m

    def base_seed(self) -> int:
        """Return the simulator seed the file gives robot 0 (run k uses it + k)."""
        return int(node_settings(self.params_file, 'kinematic_sim', KinematicSimParams).seed)

    def config(self, policy: str, run: int, bag: Optional[Path]) -> SwarmConfig:
        """Return the orchestrator configuration of one run."""
        extra = {'/**/kinematic_sim': {'seed': self.base_seed() + run}}
        if self.step_overrides():
            extra['/**/trajectory'] = self.step_overrides()
        return SwarmConfig(
            robots=1, params_file=self.params_file, max_sim_time_s=self.max_sim_time_s, bag=bag,
            policy=policy, map_yaml=self.map_yaml, keepout_mask=self.keepout_mask,
            extra=extra)

    def description(self, steps: bool = True) -> str:
        """Describe the scenario as the runs see it (the file's values, the actual start)."""
        grid = node_settings(self.params_file, 'planner', MapParams)
        traj = self.trajectory()
        sim = node_settings(self.params_file, 'kinematic_sim', KinematicSimParams)
        start = overrides_for(
            run_sections(self.config(METHODS['H-PPO'], 0, None)),
            f'{ROBOT}/kinematic_sim')
        turns = (f'turns in place in {traj.heading_step_deg:g}-degree rest-to-rest steps'
                 if traj.heading_step_deg else 'continuous turns in place')
        linear = (f', {traj.linear_step_m:g} m rest-to-rest linear steps'
                  if traj.linear_step_m else '')
        if not steps:  # a sweep: the steps are the table's
            turns, linear = 'linear and turn steps (rest to rest) as in the table', ''
        seed = self.base_seed()
        where = (f'{grid.map_width_cells} x {grid.map_height_cells} grid of '
                 f'{grid.map_cell_size_m:g} m cells (`{self.params_file.name}`)')
        if self.map_yaml or self.keepout_mask:
            config = self.config(METHODS['H-PPO'], 0, None)
            cells = swarm_map(config, run_sections(config))
            where = (f'`{Path(self.map_yaml).name}`' if self.map_yaml else where) + (
                f' as {int(cells.free_mask.sum())} coverable {cells.resolution:g} m cells'
                + (f' outside the keep-out mask `{Path(self.keepout_mask).name}`'
                   if self.keepout_mask else '') + f' (`{self.params_file.name}`)')
        return (
            f'{where}, one simulated Spot '
            f'from ({start["start_x_m"]:g}, {start["start_y_m"]:g}) m, v_max '
            f'{traj.v_max_mps:g} m/s, a_max {traj.a_max_mps2:g} m/s², omega_max '
            f'{traj.omega_max_radps:g} rad/s, corners {traj.corner!r}, {turns}{linear}; '
            f'odometry noise {sim.odom_position_noise_m:g} m / {sim.odom_heading_noise_rad:g} '
            f'rad, scale drift {sim.odom_scale_drift:g}/sqrt(s), heading drift '
            f'{sim.odom_heading_drift:g} rad/s/sqrt(s); {self.runs} runs per method (simulator '
            f'seeds {seed}..{seed + self.runs - 1}), at most {self.max_sim_time_s:g} s each; '
            f'a visit counts once the robot is {self.entry_margin_m():g} m inside the new cell.')


def score_run(bag: Path, entry_margin_m: float = DEFAULT_ENTRY_MARGIN_M) -> dict:
    """Score one run's bag: the swarm's coverage figures and robot_0's path fidelity."""
    result = analyse(str(bag), entry_margin_m=entry_margin_m)
    robot = result.robots['robot_0']
    swarm = result.swarm
    return {
        'covered': swarm['coverage_ratio'] is not None and swarm['coverage_ratio'] >= 1.0,
        'coverage_ratio': swarm['coverage_ratio'], 'coverage_time_s': swarm['coverage_time_s'],
        'redundancy': swarm['redundancy'], 'revisits_per_cell': swarm['revisits_per_cell'],
        'mean_lateral_deviation_m': robot['mean_lateral_deviation_m'],
        'ground_truth_mean_lateral_deviation_m':
            robot.get('ground_truth_mean_lateral_deviation_m'),
        'path_length_m': robot['path_length_m'], 'partial': result.partial,
    }


def summarise(runs: list) -> dict:
    """
    Mean and sample std of each metric over the runs (None where no run has the value).

    Coverage time counts only the runs that covered every cell; the other metrics all runs.
    """
    out: dict = {'runs': len(runs), 'covered_runs': sum(1 for r in runs if r['covered'])}
    for metric in METRICS:
        values = [r[metric] for r in runs if r.get(metric) is not None
                  and (r['covered'] or metric != 'coverage_time_s')]
        out[metric] = float(np.mean(values)) if values else None
        out[metric + '_std'] = float(np.std(values, ddof=1)) if len(values) > 1 else None
    return out


def _cell(summary: dict, metric: str, digits: int) -> str:
    mean, std = summary.get(metric), summary.get(metric + '_std')
    if mean is None:
        return 'n/a'
    return f'{mean:.{digits}f}' + ('' if std is None else f' ± {std:.{digits}f}')


def markdown_table(summaries: dict, trial: SpotTrial) -> str:
    """Format the results as a Markdown table (mean ± std over the runs)."""
    lines = [
        '| method | runs covered | coverage time (s) | redundancy (visits / cell) | '
        'revisits per unique cell | path fidelity, odom (m) | path fidelity, ground truth (m) |',
        '|---|---|---|---|---|---|---|',
    ]
    for label, s in summaries.items():
        if 'error' in s:
            lines.append(f'| {label} | not run: {s["error"]} | | | | | |')
            continue
        lines.append(
            f'| {label} | {s["covered_runs"]}/{s["runs"]} | {_cell(s, "coverage_time_s", 1)} | '
            f'{_cell(s, "redundancy", 3)} | {_cell(s, "revisits_per_cell", 3)} | '
            f'{_cell(s, "mean_lateral_deviation_m", 4)} | '
            f'{_cell(s, "ground_truth_mean_lateral_deviation_m", 4)} |')
    digests = [f'{s["policy"]} {s["policy_sha256"]}' for s in summaries.values()
               if s.get('policy_sha256')]
    lines.append('')
    lines.append(
        trial.description() + ' Path fidelity: mean lateral distance of odometry (and of ground '
        'truth) from the plan in force; coverage time from the first step to the last first '
        'entry of a cell, over the runs that covered every cell.'
        + (f' Policies (sha256 of the weights, first 12 digits): {", ".join(digests)}.'
           if digests else ''))
    return '\n'.join(lines)


def run_trial(trial: SpotTrial, methods: dict, out_dir: Path) -> dict:
    """Run every method's runs; return {label: summary with its per-run rows}."""
    summaries: dict = {}
    for label, policy in methods.items():
        runs: list = []
        try:
            digest = policy_digest(policy)
            for run in range(trial.runs):
                bag = out_dir / policy.replace(':', '_') / f'run_{run}'
                result, _ = run_sim(trial.config(policy, run, bag))
                row = score_run(bag, trial.entry_margin_m())
                row.update({'run': run, 'wall_time_s': result.wall_time_s,
                            'sim_time_s': result.sim_time_s, 'bag': str(bag)})
                runs.append(row)
                print(f'{label} run {run}: covered {row["covered"]}, coverage time '
                      f'{row["coverage_time_s"]}, redundancy {row["redundancy"]}, '
                      f'fidelity {row["mean_lateral_deviation_m"]}', file=sys.stderr)
        except (ValueError, OSError) as err:
            summaries[label] = {'policy': policy, 'error': ' '.join(str(err).split())}
            continue
        summaries[label] = {'policy': policy, 'policy_sha256': digest, **summarise(runs),
                            'per_run': runs}
    return summaries


def step_grid(trial: SpotTrial, linear_steps: Optional[list],
              turn_steps: Optional[list]) -> dict:
    """
    Return {setting label: trial} for every (linear step m, turn step deg) pair, in order.

    A list left None keeps the file's value; 0 is a continuous motion, as in the file.
    """
    grid: dict = {}
    for step in linear_steps or [None]:
        for turn in turn_steps or [None]:
            setting = dataclasses.replace(trial, linear_step_m=step, heading_step_deg=turn)
            traj = setting.trajectory()  # refuses a bad step before any run
            grid[f'step {traj.linear_step_m:g} m, turn {traj.heading_step_deg:g} deg'] = setting
    return grid


def setting_dir(label: str) -> str:
    """Return the bag folder name of a step_grid setting label."""
    return label.replace(' ', '').replace(',', '_')


def sweep_table(results: dict, trials: dict) -> str:
    """Format a step_grid sweep as one Markdown table (mean ± std over the runs)."""
    lines = [
        '| Δs (m) | Δθ (deg) | method | runs covered | coverage time (s) | revisits per cell | '
        'redundancy | path fidelity, odom (m) | path fidelity, ground truth (m) |',
        '|---|---|---|---|---|---|---|---|---|',
    ]
    for label, summaries in results.items():
        traj = trials[label].trajectory()
        for method, s in summaries.items():
            head = f'| {traj.linear_step_m:g} | {traj.heading_step_deg:g} | {method} |'
            if 'error' in s:
                lines.append(f'{head} not run: {s["error"]} | | | | | |')
                continue
            lines.append(
                f'{head} {s["covered_runs"]}/{s["runs"]} | {_cell(s, "coverage_time_s", 1)} | '
                f'{_cell(s, "revisits_per_cell", 3)} | {_cell(s, "redundancy", 3)} | '
                f'{_cell(s, "mean_lateral_deviation_m", 4)} | '
                f'{_cell(s, "ground_truth_mean_lateral_deviation_m", 4)} |')
    return '\n'.join(lines)


def _steps(text: Optional[str], flag: str) -> Optional[list]:
    """Parse a comma-separated list of step sizes (>= 0); ValueError naming the flag."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise ValueError(f'{flag}: expected comma-separated numbers, got {text!r}') from None
    if not values or not all(math.isfinite(v) and v >= 0 for v in values):
        raise ValueError(f'{flag}: expected numbers >= 0, got {text!r}')
    return values


def _without_runs(value: Any) -> Any:
    """Return results (of one trial or, nested, of a sweep) without their per-run rows."""
    if isinstance(value, dict):
        return {k: _without_runs(v) for k, v in value.items() if k != 'per_run'}
    return value


def main(argv: Optional[list] = None) -> int:
    """Run the experiment; print the Markdown table and, last, one JSON line."""
    trial = SpotTrial()
    parser = OneLineErrorParser(
        prog='spot_experiment', description="The paper's Spot trial protocol in simulation.")
    parser.add_argument('--params', type=Path, default=trial.params_file,
                        help='ROS 2 parameters file of the scenario (default: %(default)s)')
    parser.add_argument('--out', type=Path, default=Path('runs/spot_experiment'),
                        help='directory for the bags (one per run)')
    parser.add_argument('--runs', type=int, default=trial.runs, help='runs per method')
    parser.add_argument('--max-sim-time', type=float, default=trial.max_sim_time_s,
                        help='s, simulated time limit of a run')
    parser.add_argument('--methods', default=','.join(METHODS),
                        help='comma-separated labels of ' + ', '.join(METHODS))
    parser.add_argument('--map', dest='map_yaml', default=None, metavar='YAML',
                        help="nav2 map_server map instead of the params file's (a finer one is "
                        'coarsened to its map_cell_size_m)')
    parser.add_argument('--keepout-mask', default=None, metavar='YAML',
                        help='nav2 keepout filter mask (occupied = keep out) for every node')
    parser.add_argument('--markdown', type=Path, help='also write the table to this file')
    parser.add_argument('--json', type=Path, help='also write the full results to this file')
    parser.add_argument('--linear-steps', metavar='M,M', help="sensitivity study: the paper's "
                        'linear steps in m (trajectory linear_step_m; 0: continuous), e.g. '
                        "0.25,0.35; with --turn-steps every pair (default: the file's)")
    parser.add_argument('--turn-steps', metavar='DEG,DEG', help='sensitivity study: turn '
                        'steps in degrees (trajectory heading_step_deg; 0: continuous), e.g. '
                        "15,30 (default: the file's)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    try:
        labels = [m.strip() for m in args.methods.split(',') if m.strip()]
        unknown = [m for m in labels if m not in METHODS]
        if unknown:
            raise ValueError(f'--methods: unknown {unknown}, expected some of {list(METHODS)}')
        if args.runs < 1 or not math.isfinite(args.max_sim_time) or args.max_sim_time <= 0:
            raise ValueError(f'--runs must be >= 1 and --max-sim-time > 0, got {args.runs}, '
                             f'{args.max_sim_time}')
        if args.out.exists() and any(args.out.iterdir()):
            raise ValueError(f'--out: {args.out} exists and is not empty')
        if not args.params.is_file():
            raise FileNotFoundError(f'--params {str(args.params)!r} not found')
        trial = SpotTrial(params_file=args.params, runs=args.runs,
                          max_sim_time_s=args.max_sim_time, map_yaml=args.map_yaml,
                          keepout_mask=args.keepout_mask)
        trial.config(METHODS['H-PPO'], 0, None)  # a bad --map or --keepout-mask: exit 2 now
        linear = _steps(args.linear_steps, '--linear-steps')
        turns = _steps(args.turn_steps, '--turn-steps')
        methods = {m: METHODS[m] for m in labels}
        if linear is None and turns is None:
            summaries = run_trial(trial, methods, args.out)
            table = markdown_table(summaries, trial)
        else:
            trials = step_grid(trial, linear, turns)
            summaries = {label: run_trial(setting, methods, args.out / setting_dir(label))
                         for label, setting in trials.items()}
            table = sweep_table(summaries, trials) + '\n\n' + trial.description(steps=False)
        if args.markdown:
            args.markdown.write_text(table + '\n', encoding='utf-8')
        if args.json:
            args.json.write_text(json.dumps(summaries, indent=1), encoding='utf-8')
    except (ValueError, OSError) as err:
        print(f'spot_experiment: error: {" ".join(str(err).split())}', file=sys.stderr)
        return 2
    print(table)
    print(json.dumps(_without_runs(summaries)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
