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
Load a shipped policy (``<name>.safetensors`` weights + ``<name>.json`` metadata) for inference.

Only safetensors is read, never pickle. The JSON says which network to build and which
observation it expects; the loader checks every tensor name and shape against that network and
refuses observations of another layout. No training code is imported. A policy file whose
JSON has ``"act_rule": "give_way"`` takes its greedy actions by that rule (`give_way`).
"""

import json
from pathlib import Path
from typing import Optional, Union

from hilbert_coverage_ros.give_way import GIVE_WAY, give_way, neighbour_columns
from hilbert_coverage_ros.package_files import share_dirs
from hilbert_coverage_ros.rl.networks import build_network, NetworkSpec
import numpy as np
from safetensors import SafetensorError
from safetensors.torch import load_file
import torch

POLICY_FORMAT = 'hilbert_coverage_ros.policy/1'
REQUIRED_KEYS = ('format', 'name', 'algorithm', 'network', 'observation', 'training',
                 'evaluation', 'steps_definition', 'version')
OBSERVATION_KEYS = ('grid_channels', 'grid_size', 'channels', 'features', 'width')


def policy_dirs() -> list:
    """Directories searched for a policy given by name (package_files.share_dirs order)."""
    return [directory / 'policies' for directory in share_dirs()]


def resolve_policy(name_or_path: Union[str, Path]) -> Path:
    """Path stem (without suffix) of a policy given by name or by a path to either file."""
    text = str(name_or_path)
    path = Path(text)
    if path.suffix in ('.safetensors', '.json'):
        path = path.with_suffix('')
    if path.with_suffix('.json').exists() or '/' in text or path.is_absolute():
        return path
    for directory in policy_dirs():
        if (directory / (text + '.json')).exists():
            return directory / text
    raise FileNotFoundError(f'policy {text!r}: no {text}.json in '
                            f'{", ".join(str(d) for d in policy_dirs())}')


def validate_observation_spec(spec: dict) -> dict:
    """Check an observation spec's keys and types; return it."""
    if not isinstance(spec, dict) or any(k not in spec for k in OBSERVATION_KEYS):
        raise ValueError(f'observation spec: expected keys {list(OBSERVATION_KEYS)}, got {spec!r}')
    for key in ('grid_channels', 'grid_size', 'width'):
        if not isinstance(spec[key], int) or spec[key] < 0:
            raise ValueError(f'observation spec: {key} must be a non-negative int, '
                             f'got {spec[key]!r}')
    if not isinstance(spec['channels'], list) or len(spec['channels']) != spec['grid_channels']:
        raise ValueError(f'observation spec: channels must list {spec["grid_channels"]} names, '
                         f'got {spec["channels"]!r}')
    if not isinstance(spec['features'], list):
        raise ValueError(f'observation spec: features must be a list, got {spec["features"]!r}')
    return spec


class Policy:
    """A loaded policy: ``act`` maps a batch of flat observations to actions."""

    def __init__(self, model: torch.nn.Module, metadata: dict, path: Path):
        self.model = model.eval()
        self.metadata = metadata
        self.path = path
        self.width = int(metadata['observation']['width'])

    @property
    def observation_spec(self) -> dict:
        """Return the observation layout the policy was trained on."""
        return self.metadata['observation']

    @property
    def name(self) -> str:
        """Return the policy name from its metadata."""
        return self.metadata['name']

    def logits(self, observations: np.ndarray) -> np.ndarray:
        """Return action scores ``(B, num_actions)``; the argmax is the greedy action."""
        obs = np.asarray(observations, dtype=np.float32)
        if obs.ndim == 1:
            obs = obs[None, :]
        if obs.ndim != 2 or obs.shape[1] != self.width:
            raise ValueError(f'policy {self.name!r}: observations must have shape (B, '
                             f'{self.width}), got {tuple(np.shape(observations))}')
        if not np.isfinite(obs).all():
            raise ValueError(f'policy {self.name!r}: observations contain non-finite values')
        with torch.inference_mode():
            return self.model.greedy_logits(torch.from_numpy(obs)).numpy()

    def act(self, observations: np.ndarray, greedy: bool = True,
            rng: Optional[np.random.Generator] = None) -> np.ndarray:
        """
        Actions ``(B,)`` int64: argmax by default, else sampled from softmax(logits).

        The greedy actions of a policy with ``act_rule`` 'give_way' follow `give_way.give_way`.
        """
        logits = self.logits(observations)
        if greedy and self.metadata.get('act_rule') == GIVE_WAY:
            return give_way(logits, np.asarray(observations).reshape(len(logits), -1),
                            self.observation_spec)
        if greedy:
            return logits.argmax(axis=1).astype(np.int64)
        rng = rng if rng is not None else np.random.default_rng()
        z = np.exp(logits - logits.max(axis=1, keepdims=True))
        cum = np.cumsum(z / z.sum(axis=1, keepdims=True), axis=1)
        return (cum < rng.random((len(cum), 1))).sum(axis=1).clip(0, logits.shape[1] - 1)


MAX_METADATA_BYTES = 10_000_000  # a shipped policy's JSON is a few kB


def read_metadata(stem: Path) -> dict:
    """Read and validate ``<stem>.json``."""
    json_path = stem.with_suffix('.json')
    if json_path.stat().st_size > MAX_METADATA_BYTES:
        raise ValueError(f'policy metadata {json_path}: {json_path.stat().st_size} bytes, more '
                         f'than the {MAX_METADATA_BYTES} a policy description takes')
    try:
        metadata = json.loads(json_path.read_text(encoding='utf-8'))
    except json.JSONDecodeError as err:
        raise ValueError(f'policy metadata {json_path}: not valid JSON ({err})') from err
    except RecursionError:
        raise ValueError(f'policy metadata {json_path}: nested too deeply to be a policy '
                         'description') from None
    if not isinstance(metadata, dict):
        raise ValueError(f'policy metadata {json_path}: expected an object')
    missing = [k for k in REQUIRED_KEYS if k not in metadata]
    if missing:
        raise ValueError(f'policy metadata {json_path}: missing keys {missing}')
    if metadata['format'] != POLICY_FORMAT:
        raise ValueError(f'policy metadata {json_path}: format {metadata["format"]!r}, '
                         f'expected {POLICY_FORMAT!r}')
    network = metadata['network']
    if not isinstance(network, dict) or 'kind' not in network or 'spec' not in network:
        raise ValueError(f'policy metadata {json_path}: network needs "kind" and "spec", '
                         f'got {network!r}')
    validate_observation_spec(metadata['observation'])
    rule = metadata.get('act_rule')
    if rule is not None:
        if rule != GIVE_WAY:
            raise ValueError(f'policy metadata {json_path}: act_rule {rule!r}, expected '
                             f'{GIVE_WAY!r} or none')
        neighbour_columns(metadata['observation'], 'obstacle')
        neighbour_columns(metadata['observation'], 'agents')
    return metadata


def load_policy(name_or_path: Union[str, Path], threads: Optional[int] = None) -> Policy:
    """Load a policy by name (``policies/<name>``) or path; ValueError/OSError on a bad file."""
    stem = resolve_policy(name_or_path)
    for suffix in ('.json', '.safetensors'):
        if not stem.with_suffix(suffix).exists():
            raise FileNotFoundError(f'policy file {stem.with_suffix(suffix)} does not exist')
    metadata = read_metadata(stem)
    spec = NetworkSpec.from_dict(metadata['network']['spec'])
    if spec.observation_width != metadata['observation']['width']:
        raise ValueError(f'policy metadata {stem}.json: network input width '
                         f'{spec.observation_width} != observation width '
                         f'{metadata["observation"]["width"]}')
    model = build_network(metadata['network']['kind'], spec)
    try:
        tensors = load_file(str(stem.with_suffix('.safetensors')))
    except (SafetensorError, OSError) as err:
        raise ValueError(f'policy weights {stem}.safetensors: unreadable or truncated '
                         f'({err})') from err
    expected = model.state_dict()
    if set(tensors) != set(expected):
        raise ValueError(f'policy weights {stem}.safetensors: tensors {sorted(tensors)} do not '
                         f'match the network {sorted(expected)}')
    for key, value in expected.items():
        if tuple(tensors[key].shape) != tuple(value.shape):
            raise ValueError(f'policy weights {stem}.safetensors: tensor {key} has shape '
                             f'{tuple(tensors[key].shape)}, expected {tuple(value.shape)}')
        if not torch.isfinite(tensors[key]).all():
            raise ValueError(f'policy weights {stem}.safetensors: tensor {key} is not finite')
    model.load_state_dict(tensors)
    if threads is not None:
        torch.set_num_threads(max(1, int(threads)))
    return Policy(model, metadata, stem)
