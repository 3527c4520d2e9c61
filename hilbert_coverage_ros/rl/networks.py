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
The paper's observation encoder (two conv layers + fully connected, ReLU) and its heads.

An observation is one flat float vector: ``grid_channels * grid_size**2`` egocentric grid values
(channel-major, then row, then column), followed by ``extra_features`` scalars (the normalised
Hilbert index, optionally a one-hot of the curve-guided action) concatenated after flattening.
With ``grid_channels == 0`` the encoder is a two-layer MLP over the extras (CartPole checks).
"""

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn


# Largest shapes a policy file may ask for: far above any network trained here (hidden 128),
# far below one that cannot be allocated (hidden 10**12 asks for 1.6 PB before a weight is read).
SPEC_LIMITS = {'grid_channels': 64, 'grid_size': 63, 'extra_features': 4096, 'num_actions': 64,
               'conv_channels': 1024, 'hidden': 16384}


@dataclass(frozen=True)
class NetworkSpec:
    """Shapes of a policy network; stored in the policy JSON so a loader can rebuild it."""

    grid_channels: int = 4  # egocentric channels (obstacle/outside, visited, agents, reward)
    grid_size: int = 5  # side of the egocentric window, cells
    extra_features: int = 0  # scalars appended after the flattened conv output
    num_actions: int = 5  # N, S, E, W, stay
    conv_channels: int = 16  # channels of both 3x3 conv layers
    hidden: int = 128  # width of the fully connected layer(s)

    @property
    def observation_width(self) -> int:
        """Length of one flat observation vector."""
        return self.grid_channels * self.grid_size ** 2 + self.extra_features

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> 'NetworkSpec':
        """Rebuild from :meth:`to_dict`; raise ValueError on unknown or missing keys."""
        names = set(cls.__dataclass_fields__)
        if not isinstance(data, dict) or set(data) != names:
            raise ValueError(f'network spec: expected keys {sorted(names)}, got {data!r}')
        values = {}
        for key in sorted(names):
            if (not isinstance(data[key], int) or isinstance(data[key], bool)
                    or not 0 <= data[key] <= SPEC_LIMITS[key]):
                raise ValueError(f'network spec: {key} must be an int in [0, '
                                 f'{SPEC_LIMITS[key]}], got {data[key]!r}')
            values[key] = data[key]
        if values['num_actions'] < 1 or values['hidden'] < 1:
            raise ValueError(f'network spec: num_actions and hidden must be >= 1, got {data!r}')
        return cls(**values)


class Encoder(nn.Module):
    """Conv(3x3) -> ReLU -> Conv(3x3) -> ReLU -> flatten ++ extras -> Linear -> ReLU."""

    def __init__(self, spec: NetworkSpec):
        super().__init__()
        self.spec = spec
        self.grid_width = spec.grid_channels * spec.grid_size ** 2
        if spec.grid_channels > 0:
            c = spec.conv_channels
            self.conv = nn.Sequential(
                nn.Conv2d(spec.grid_channels, c, 3, padding=1), nn.ReLU(),
                nn.Conv2d(c, c, 3, padding=1), nn.ReLU(), nn.Flatten())
            fc_in = c * spec.grid_size ** 2 + spec.extra_features
            self.fc = nn.Sequential(nn.Linear(fc_in, spec.hidden), nn.ReLU())
        else:
            self.conv = None
            self.fc = nn.Sequential(
                nn.Linear(spec.extra_features, spec.hidden), nn.ReLU(),
                nn.Linear(spec.hidden, spec.hidden), nn.ReLU())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Features ``(B, hidden)`` of flat observations ``(B, observation_width)``."""
        if self.conv is None:
            return self.fc(obs)
        s = self.spec
        grid = obs[:, :self.grid_width].reshape(-1, s.grid_channels, s.grid_size, s.grid_size)
        return self.fc(torch.cat([self.conv(grid), obs[:, self.grid_width:]], dim=1))


class ActionHead(nn.Module):
    """An encoder and a linear layer: Q values (DQN), policy logits or a value (PPO)."""

    def __init__(self, spec: NetworkSpec, outputs: int = 0):
        super().__init__()
        self.spec = spec
        self.encoder = Encoder(spec)
        self.head = nn.Linear(spec.hidden, outputs or spec.num_actions)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Return the outputs ``(B, outputs)``."""
        return self.head(self.encoder(obs))

    def greedy_logits(self, obs: torch.Tensor) -> torch.Tensor:
        """Scores whose argmax is the greedy action."""
        return self.forward(obs)


class QNetwork(ActionHead):
    """DQN: one Q value per action."""


class ActorCritic(nn.Module):
    """
    PPO: a policy network and a separate value network of the same shape.

    Separate encoders, as CleanRL does for vector observations: with a shared trunk the value
    loss (returns of tens to hundreds) swamps the policy gradient. Only ``policy`` ships.
    """

    def __init__(self, spec: NetworkSpec):
        super().__init__()
        self.spec = spec
        self.policy = ActionHead(spec)
        self.value = ActionHead(spec, outputs=1)
        # Small initial logits keep the first policy close to uniform (CleanRL's 0.01 gain).
        nn.init.orthogonal_(self.policy.head.weight, gain=0.01)
        nn.init.zeros_(self.policy.head.bias)

    def forward(self, obs: torch.Tensor) -> tuple:
        """Policy logits ``(B, num_actions)`` and values ``(B,)``."""
        return self.policy(obs), self.value(obs).squeeze(-1)

    def greedy_logits(self, obs: torch.Tensor) -> torch.Tensor:
        """Scores whose argmax is the greedy action (the policy logits)."""
        return self.policy(obs)


NETWORKS = {'q': QNetwork, 'policy': ActionHead}


def build_network(kind: str, spec: NetworkSpec) -> nn.Module:
    """Instantiate the shipped network ``kind`` ('q' or 'policy') for ``spec``."""
    if kind not in NETWORKS:
        raise ValueError(f'network kind: expected one of {sorted(NETWORKS)}, got {kind!r}')
    return NETWORKS[kind](spec)


def prepare_training(spec: NetworkSpec, observation_width: int, threads: int,
                     seed: int) -> np.random.Generator:
    """
    Check a network fits its environment, set torch's threads and seed, return the numpy RNG.

    Shared start of every algorithm: ValueError when the widths differ; `threads` <= 0 keeps
    torch's default.
    """
    if spec.observation_width != observation_width:
        raise ValueError(f'network observation width {spec.observation_width} != env '
                         f'observation width {observation_width}')
    if threads > 0:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    return np.random.default_rng(seed)
