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

"""Tests of core.structured_maps (the floor-plan generator) and the maps CLI."""

from hilbert_coverage_ros import maps as cli
from hilbert_coverage_ros.core import map_files, structured_maps
from hilbert_coverage_ros.core.grid import free_components, generate_map
from hilbert_coverage_ros.env.config import EnvConfig, generated_map
import numpy as np
import pytest
from scipy import ndimage


@pytest.mark.parametrize('width, height', [(1, 1), (5, 5), (16, 16), (33, 20), (64, 64)])
@pytest.mark.parametrize('seed', range(6))
def test_free_space_is_one_component_of_any_size(width, height, seed):
    m = structured_maps.generate_rooms(width, height, reward_zones=1, seed=seed)
    assert m.free_mask.shape == (height, width)
    assert free_components(m.free_mask)[1] == 1
    assert m.reward_mask.sum() == 1 and (m.free_mask | ~m.reward_mask).all()


def test_same_seed_same_map_other_seed_other_map():
    a, b, c = (structured_maps.generate_rooms(32, 32, seed=s) for s in (3, 3, 4))
    assert (a.free_mask == b.free_mask).all() and (a.reward_mask == b.reward_mask).all()
    assert (a.free_mask != c.free_mask).any()


@pytest.mark.parametrize('size, rooms', [(16, 1), (32, 3), (64, 12)])  # 16: may be one hall
def test_doors_of_one_or_two_cells_join_two_rooms_each(size, rooms):
    for seed in range(5):
        plan = structured_maps.room_layout(size, size, np.random.default_rng(seed))
        assert plan.free[plan.door].all()
        # Without its doors the free space falls apart into rooms (halls, corridors).
        room_of, count = ndimage.label(plan.free & ~plan.door)
        assert count >= rooms
        doors, door_count = ndimage.label(plan.door)
        assert door_count >= count - 1  # a tree of rooms needs count - 1 doors at least
        for k in range(1, door_count + 1):
            cells = np.argwhere(doors == k)
            assert 1 <= len(cells) <= 2
            ys, xs = cells[:, 0], cells[:, 1]
            assert len(set(ys)) == 1 or len(set(xs)) == 1  # a gap in one straight wall
            grown = ndimage.binary_dilation(doors == k) & ~(doors == k)
            assert len(set(room_of[grown].tolist()) - {0}) == 2


def test_floor_plans_have_walls_rooms_and_halls_at_64():
    fractions, largest = [], []
    for seed in range(8):
        m = structured_maps.generate_rooms(64, 64, seed=seed)
        fractions.append(1.0 - m.free_mask.mean())
        plan = structured_maps.room_layout(64, 64, np.random.default_rng(seed))
        sizes = np.bincount(ndimage.label(plan.free & ~plan.door)[0].ravel())[1:]
        largest.append(sizes.max())
    assert 0.1 < np.mean(fractions) < 0.3  # walls, not i.i.d. clutter (0.1 by default)
    assert max(largest) >= 150  # an open hall of more than 12 x 12 cells in some plan


def test_map_kinds_choose_the_generator():
    assert structured_maps.parse_map_kinds('iid,rooms') == ('iid', 'rooms')
    for bad in ('', 'rooms,rooms', 'iid,halls'):
        with pytest.raises(ValueError, match='maps must be'):
            structured_maps.parse_map_kinds(bad)
    config = EnvConfig(width=16, height=16, map_kinds='rooms,iid')
    rooms, iid = generated_map(config, 0, 7), generated_map(config, 1, 7)
    assert (rooms.free_mask == structured_maps.generate_rooms(16, 16, 20, seed=7).free_mask).all()
    assert (iid.free_mask == generate_map(16, 16, 0.1, 20, seed=7).free_mask).all()
    with pytest.raises(ValueError, match='map_kinds'):
        EnvConfig(map_kinds='halls')


def test_cli_writes_nav2_files_that_load_back(tmp_path, capsys):
    out = tmp_path / 'maps'
    assert cli.main(['--kind', 'rooms', '--seed', '1000', '--size', '24', '--height', '16',
                     '--count', '2', '--reward-zones', '3', '--out', str(out)]) == 0
    paths = capsys.readouterr().out.split()
    assert [p.rsplit('/', 1)[1] for p in paths] == ['rooms_24x16_s1000.yaml',
                                                    'rooms_24x16_s1001.yaml']
    loaded = map_files.load_map(paths[0])
    made = structured_maps.generate_rooms(24, 16, 3, seed=1000)
    assert (loaded.free_mask == made.free_mask).all()
    assert (loaded.reward_mask == made.reward_mask).all() and loaded.resolution == 2.0
    assert (out / 'rooms_24x16_s1001.pgm').is_file()


def exit_code(argv) -> int:
    """Return the CLI's exit code, usage errors (argparse's SystemExit) included."""
    try:
        return cli.main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize('argv', [
    ['--size', '0'], ['--kind', 'halls'], ['--count', '0'], ['--resolution', '-1'],
    ['--reward-zones', '100000'], ['--kind', 'iid', '--obstacle-density', '1.5'],
])
def test_cli_errors_are_one_line_and_exit_2(argv, tmp_path, capsys):
    assert exit_code([*argv, '--out', str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'error:' in err
