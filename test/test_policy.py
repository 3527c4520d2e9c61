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

"""Tests for the inference loader: round trip, and refusal of broken or mismatched files."""

import json

from hilbert_coverage_ros.policy import load_policy, policy_dirs, resolve_policy
from hilbert_coverage_ros.rl.checkpoint import save_policy
from hilbert_coverage_ros.rl.networks import ActionHead, NetworkSpec, QNetwork
import numpy as np
import pytest
from safetensors.torch import save_file
import torch

SPEC = NetworkSpec(extra_features=1, hidden=32, conv_channels=8)
OBS = {'grid_channels': 4, 'grid_size': 5, 'channels': ['obstacle', 'visited', 'agents', 'reward'],
       'features': ['hilbert_index'], 'width': SPEC.observation_width}
META = {'name': 'tiny', 'algorithm': 'hppo', 'observation': OBS, 'training': {'seed': 0},
        'evaluation': {}, 'steps_definition': 'agent-transitions', 'version': '0.1.0'}


def write(tmp_path, kind='policy', net=None):
    torch.manual_seed(0)
    net = net or (ActionHead(SPEC) if kind == 'policy' else QNetwork(SPEC))
    save_policy(tmp_path / 'tiny', net, kind, SPEC.to_dict(), META)
    return net


@pytest.mark.parametrize('kind', ['policy', 'q'])
def test_round_trip_reproduces_actions(tmp_path, kind):
    net = write(tmp_path, kind)
    obs = np.random.default_rng(1).random((16, SPEC.observation_width), dtype=np.float32)
    with torch.no_grad():
        expected = net.greedy_logits(torch.from_numpy(obs)).argmax(1).numpy()
    policy = load_policy(tmp_path / 'tiny.safetensors')
    assert (policy.act(obs) == expected).all()
    assert policy.act(obs[0]).shape == (1,)
    assert policy.observation_spec == OBS and policy.metadata['algorithm'] == 'hppo'
    assert resolve_policy(str(tmp_path / 'tiny')) == tmp_path / 'tiny'


def test_truncated_file_is_refused(tmp_path):
    write(tmp_path)
    weights = tmp_path / 'tiny.safetensors'
    weights.write_bytes(weights.read_bytes()[:-100])
    with pytest.raises(ValueError, match='unreadable or truncated'):
        load_policy(tmp_path / 'tiny')


def test_missing_tensors_are_refused(tmp_path):
    write(tmp_path)
    net = ActionHead(SPEC)
    tensors = {k: v.contiguous() for k, v in net.state_dict().items() if k != 'head.bias'}
    save_file(tensors, str(tmp_path / 'tiny.safetensors'))
    with pytest.raises(ValueError, match='do not match'):
        load_policy(tmp_path / 'tiny')


def test_wrong_tensor_shapes_are_refused(tmp_path):
    write(tmp_path)
    other = ActionHead(NetworkSpec(extra_features=1, hidden=16, conv_channels=8))
    save_file({k: v.contiguous() for k, v in other.state_dict().items()},
              str(tmp_path / 'tiny.safetensors'))
    with pytest.raises(ValueError, match='has shape'):
        load_policy(tmp_path / 'tiny')


def test_wrong_or_missing_metadata_is_refused(tmp_path):
    write(tmp_path)
    path = tmp_path / 'tiny.json'
    meta = json.loads(path.read_text())
    del meta['observation']
    path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match='missing keys'):
        load_policy(tmp_path / 'tiny')
    meta['observation'] = dict(OBS, width=OBS['width'] + 5)
    path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match='observation width'):
        load_policy(tmp_path / 'tiny')
    meta['observation'] = OBS
    meta['network']['kind'] = 'transformer'
    path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match='network kind'):
        load_policy(tmp_path / 'tiny')
    path.write_text('{"format": ')
    with pytest.raises(ValueError, match='not valid JSON'):
        load_policy(tmp_path / 'tiny')


@pytest.mark.parametrize('key, value', [('hidden', 10 ** 12), ('conv_channels', 2 ** 40),
                                        ('grid_size', -1), ('hidden', True)])
def test_a_network_spec_no_machine_could_build_is_refused_before_allocating(
        tmp_path, key, value):
    write(tmp_path)
    path = tmp_path / 'tiny.json'
    meta = json.loads(path.read_text())
    meta['network']['spec'][key] = value
    path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=f'network spec: {key} must be an int in'):
        load_policy(tmp_path / 'tiny')


def test_metadata_nested_or_grown_beyond_a_policy_description_is_refused(tmp_path):
    write(tmp_path)
    path = tmp_path / 'tiny.json'
    path.write_text('{"a": ' * 200_000 + '1' + '}' * 200_000)
    with pytest.raises(ValueError, match='nested too deeply'):
        load_policy(tmp_path / 'tiny')
    path.write_text(' ' * 10_000_001)
    with pytest.raises(ValueError, match='more than the 10000000'):
        load_policy(tmp_path / 'tiny')


def test_observation_of_wrong_width_or_layout_is_refused(tmp_path):
    write(tmp_path)
    policy = load_policy(tmp_path / 'tiny')
    with pytest.raises(ValueError, match=r'shape \(B, 101\)'):
        policy.act(np.zeros((2, 100), np.float32))


def test_missing_policy_names_the_search_path(tmp_path, monkeypatch):
    # No ROS environment sourced: the ament index is skipped, not an error.
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    with pytest.raises(FileNotFoundError, match='no-such-policy') as error:
        load_policy('no-such-policy')
    for directory in policy_dirs():
        assert str(directory) in str(error.value)
    with pytest.raises(FileNotFoundError, match='does not exist'):
        load_policy(tmp_path / 'absent')
