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

"""Tests for the give-way rule: walls masked, one robot of a head-on pair steps aside."""

import json
import shutil

from hilbert_coverage_ros import env
from hilbert_coverage_ros.core.grid import ACTION_DELTAS, STAY
from hilbert_coverage_ros.give_way import give_way, neighbour_columns
from hilbert_coverage_ros.policy import load_policy, resolve_policy
import numpy as np
import pytest

CONFIG = env.EnvConfig(hilbert_index_obs=True, curve_action_obs=True)  # hppo_dir's input
SPEC = CONFIG.observation_spec()
NORTH, SOUTH, EAST, WEST = 0, 1, 2, 3


def observe(free, cell, others=()):
    """One robot's observation on a [row, col] free mask, other robots at `others` (x, y)."""
    return env.build_observation(CONFIG, np.asarray(free, dtype=bool), np.zeros_like(free),
                                 cell, other_agents=np.array(others).reshape(-1, 2),
                                 hilbert_index=0.5, curve_action=STAY)


def scores(*order):
    """Logits ranking the actions in `order` first to last."""
    out = np.zeros((1, 5))
    out[0, list(order)] = np.arange(len(order), 0, -1)
    return out


def test_neighbour_columns_are_the_cells_each_move_enters():
    free = np.ones((5, 5), dtype=bool)
    for action in range(4):
        dx, dy = ACTION_DELTAS[action]
        obs = observe(free, (2, 2), others=[(2 + dx, 2 + dy)])
        hits = np.flatnonzero(obs[neighbour_columns(SPEC, 'agents')])
        assert hits.tolist() == [action]


def test_a_move_into_a_wall_is_never_chosen():
    free = np.ones((3, 3), dtype=bool)
    free[2, 1] = False  # north of the centre
    obs = observe(free, (1, 1))[None]
    assert give_way(scores(NORTH, EAST, STAY), obs, SPEC).tolist() == [EAST]
    # At the map's edge (outside is obstacle) with only stay left, it stays.
    corner = np.ones((1, 1), dtype=bool)
    assert give_way(scores(NORTH, EAST, SOUTH, WEST, STAY), observe(corner, (0, 0))[None],
                    SPEC).tolist() == [STAY]


def test_head_on_in_a_corridor_exactly_one_gives_way():
    free = np.zeros((3, 3), dtype=bool)
    free[:, 1] = True  # a north-south corridor of one cell
    free[1, 2] = True  # with a side cell east of the middle
    low = observe(free, (1, 1), others=[(1, 2)])  # heads north into the other robot
    high = observe(free, (1, 2), others=[(1, 1)])  # heads south into the first
    actions = give_way(np.vstack([scores(NORTH, EAST, SOUTH), scores(SOUTH, WEST)]),
                       np.stack([low, high]), SPEC)
    assert actions.tolist() == [EAST, SOUTH]


def test_a_robot_heading_south_or_west_keeps_its_move():
    free = np.ones((3, 3), dtype=bool)
    for action, other in ((SOUTH, (1, 0)), (WEST, (0, 1))):
        obs = observe(free, (1, 1), others=[other])[None]
        assert give_way(scores(action, EAST, NORTH), obs, SPEC).tolist() == [action]


def test_with_nowhere_to_step_it_keeps_its_move():
    free = np.zeros((3, 3), dtype=bool)
    free[:, 1] = True
    obs = observe(free, (1, 1), others=[(1, 2), (1, 0)])[None]
    assert give_way(scores(NORTH, SOUTH, STAY), obs, SPEC).tolist() == [NORTH]


def test_a_policy_file_with_act_rule_acts_by_it(tmp_path):
    stem = resolve_policy('hppo_dir')
    shutil.copy(stem.with_suffix('.safetensors'), tmp_path / 'rule.safetensors')
    metadata = json.loads(stem.with_suffix('.json').read_text(encoding='utf-8'))
    free = np.zeros((5, 5), dtype=bool)
    free[2, :] = True  # an east-west corridor: every other move runs into a wall
    obs = np.stack([observe(free, (x, 2)) for x in range(5)])
    plain = load_policy(stem)
    assert metadata.get('act_rule') is None
    metadata['act_rule'] = 'give_way'
    (tmp_path / 'rule.json').write_text(json.dumps(metadata), encoding='utf-8')
    ruled = load_policy(tmp_path / 'rule')
    expected = give_way(plain.logits(obs), obs, plain.observation_spec)
    assert (ruled.act(obs) == expected).all()
    assert np.isin(ruled.act(obs), [EAST, WEST, STAY]).all()
    metadata['act_rule'] = 'shove'
    (tmp_path / 'rule.json').write_text(json.dumps(metadata), encoding='utf-8')
    with pytest.raises(ValueError, match="act_rule 'shove'"):
        load_policy(tmp_path / 'rule')
