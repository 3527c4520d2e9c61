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

"""Tests of map_files.py: nav2 map_server YAML/PGM maps saved and loaded."""

from hilbert_coverage_ros.core import map_files
from hilbert_coverage_ros.core.grid import GridMap
import numpy as np
import pytest


def test_save_and_load_round_trip_keeps_orientation(tmp_path):
    free = np.ones((3, 5), dtype=bool)
    free[0, 4] = False  # bottom-right corner (x=4, y=0)
    reward = np.zeros_like(free)
    reward[2, 1] = True
    m = GridMap(free_mask=free, reward_mask=reward, resolution=0.5, origin=(-1.0, 2.0))
    map_files.save_map(m, tmp_path / 'map.yaml')
    loaded = map_files.load_map(tmp_path / 'map.yaml')
    assert (loaded.free_mask == free).all() and (loaded.reward_mask == reward).all()
    assert loaded.resolution == 0.5 and loaded.origin == (-1.0, 2.0)
    raw = (tmp_path / 'map.pgm').read_bytes()
    pixels = np.frombuffer(raw[-15:], dtype=np.uint8).reshape(3, 5)
    assert pixels[2, 4] == map_files.PGM_OCCUPIED  # the image's last row is our row 0
    assert (pixels[0] == map_files.PGM_FREE).all()


def write_ascii_map(tmp_path, pixels, **meta):
    rows = '\n'.join(' '.join(str(v) for v in row) for row in pixels)
    header = f'P2\n# comment\n{len(pixels[0])} {len(pixels)}\n255\n'
    (tmp_path / 'm.pgm').write_text(header + rows + '\n')
    lines = ['image: m.pgm', 'resolution: 0.1', 'origin: [0.0, 0.0, 0.0]']
    lines += [f'{k}: {v}' for k, v in meta.items()]
    (tmp_path / 'm.yaml').write_text('\n'.join(lines) + '\n')
    return tmp_path / 'm.yaml'


def test_load_applies_nav2_thresholds_and_negate(tmp_path):
    # Top image row first: 254 free, 0 occupied, 128 unknown (between the thresholds: not free).
    path = write_ascii_map(tmp_path, [[254, 0, 128], [254, 254, 254]])
    m = map_files.load_map(path)
    assert m.free_mask.tolist() == [[True, True, True], [True, False, False]]
    negated = write_ascii_map(tmp_path, [[0, 254, 128], [0, 0, 0]], negate=1)
    assert map_files.load_map(negated).free_mask.tolist() == [[True, True, True],
                                                              [True, False, False]]


def test_load_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match='missing.yaml'):
        map_files.load_map(tmp_path / 'missing.yaml')
    with pytest.raises(ValueError, match='does not exist'):  # also a configuration error
        map_files.load_map(tmp_path / 'missing.yaml')
    (tmp_path / 'bad.yaml').write_text('image: bad.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n')
    with pytest.raises(FileNotFoundError):
        map_files.load_map(tmp_path / 'bad.yaml')
    (tmp_path / 'bad.pgm').write_bytes(b'P5\n4 4\n255\n\x00')
    with pytest.raises(ValueError, match='pixels'):
        map_files.load_map(tmp_path / 'bad.yaml')
    (tmp_path / 'bad.pgm').write_bytes(b'GIF89a')
    with pytest.raises(ValueError):
        map_files.load_map(tmp_path / 'bad.yaml')
    with pytest.raises(ValueError, match='no free cell'):
        map_files.load_map(write_ascii_map(tmp_path, [[0, 0], [0, 0]]))
    (tmp_path / 'nokey.yaml').write_text('resolution: 0.1\n')
    with pytest.raises(ValueError, match='image'):
        map_files.load_map(tmp_path / 'nokey.yaml')
    with pytest.raises(ValueError, match='yaw'):
        map_files.load_map(_yaw_map(tmp_path))


def _yaw_map(tmp_path):
    path = write_ascii_map(tmp_path, [[254]])
    path.write_text(path.read_text().replace('[0.0, 0.0, 0.0]', '[0.0, 0.0, 0.5]'))
    return path


def test_a_cell_geometry_that_would_overflow_the_cell_index_is_refused(tmp_path):
    free = np.ones((2, 2), dtype=bool)
    with pytest.raises(ValueError, match='resolution must be a cell side'):
        GridMap(free_mask=free, reward_mask=free, resolution=1e-300)
    path = write_ascii_map(tmp_path, [[254]])
    path.write_text(path.read_text().replace('resolution: 0.1', 'resolution: 1e-300'))
    with pytest.raises(ValueError, match=r'm\.yaml: resolution must be a cell side'):
        map_files.load_map(path)
    path.write_text(path.read_text().replace('resolution: 1e-300', 'resolution: [1]'))
    with pytest.raises(ValueError, match='resolution'):
        map_files.load_map(path)
    path.write_text(path.read_text().replace('resolution: [1]', 'resolution: 0.1')
                    .replace('[0.0, 0.0, 0.0]', '[1.0e+308, 0.0, 0.0]'))
    with pytest.raises(ValueError, match='origin x'):
        map_files.load_map(path)


def test_occupancy_keeps_unknown_and_round_trips(tmp_path):
    # 0 free, 1 occupied, 2 unknown; map_saver's 205 must read back as unknown, not free.
    codes = np.random.default_rng(3).integers(0, 3, size=(9, 6))
    image = map_files.OccupancyImage(free=codes == 0, occupied=codes == 1, resolution=0.05,
                                     origin=(-1.5, 2.0))
    map_files.save_occupancy(image, tmp_path / 'fine.yaml')
    back = map_files.load_occupancy(tmp_path / 'fine.yaml')
    assert np.array_equal(back.free, codes == 0)
    assert np.array_equal(back.occupied, codes == 1)
    assert np.array_equal(back.unknown, codes == 2)
    assert back.resolution == 0.05 and back.origin == (-1.5, 2.0)
    assert np.array_equal(map_files.load_map(tmp_path / 'fine.yaml').free_mask, codes == 0)


def test_unknown_pixels_of_a_nav2_file_are_not_free(tmp_path):
    # map_saver writes unknown as 205; with free_thresh 0.196 it stays unknown.
    path = write_ascii_map(tmp_path, [[254, 205, 0]], free_thresh=0.196)
    image = map_files.load_occupancy(path)
    assert image.free.tolist() == [[True, False, False]]
    assert image.occupied.tolist() == [[False, False, True]]
