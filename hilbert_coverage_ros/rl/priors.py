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
Hilbert priors for training: curve-guided exploration, its behaviour probabilities, eps schedules.

Curve-guided exploration (paper, Algorithms 1 and 2): with probability eps a slot's action is the
environment's curve-guided action (the move towards the next cell along the Hilbert curve) instead
of the learner's own choice. For PPO the rollout is then drawn from the mixture
``mu = eps * onehot(guided) + (1 - eps) * pi_old``; :func:`behaviour_log_prob` gives log mu(a).
The third prior, potential-based Hilbert shaping, is part of the environment's reward
(``env.core.hilbert_shaping``).
"""

import math

import numpy as np
import torch


def mix_guided(own_actions: np.ndarray, guided_actions: np.ndarray, eps: float,
               rng: np.random.Generator) -> tuple:
    """Replace each action by the guided one with probability ``eps``; return (actions, mask)."""
    own_actions = np.asarray(own_actions)
    if not 0.0 <= eps <= 1.0:
        raise ValueError(f'guided exploration eps must lie in [0, 1], got {eps!r}')
    take_guided = rng.random(own_actions.shape[0]) < eps
    actions = np.where(take_guided, np.asarray(guided_actions), own_actions)
    return actions.astype(np.int64), take_guided


def behaviour_log_prob(logits: torch.Tensor, actions: torch.Tensor, guided: torch.Tensor,
                       eps: float) -> torch.Tensor:
    """Log-probability mu(a) of the mixture eps * onehot(guided) + (1 - eps) * softmax(logits)."""
    probs = torch.softmax(logits, dim=-1).gather(1, actions[:, None]).squeeze(1)
    mixture = (1.0 - eps) * probs + eps * (actions == guided).to(probs.dtype)
    return torch.log(mixture.clamp_min(1e-12))


def annealing_factor(eps_start: float, eps_min: float, iterations: int) -> float:
    """Return kappa so that eps <- max(eps_min, kappa * eps) hits eps_min after ``iterations``."""
    if eps_start <= 0.0 or eps_min <= 0.0 or eps_min >= eps_start:
        return 1.0
    return math.exp(math.log(eps_min / eps_start) / max(1, iterations))


def linear_epsilon(step: int, total_steps: int, eps_start: float, eps_end: float,
                   fraction: float) -> float:
    """Linear decay from ``eps_start`` to ``eps_end`` over ``fraction * total_steps`` steps."""
    duration = max(1.0, fraction * total_steps)
    return eps_end + (eps_start - eps_end) * max(0.0, 1.0 - step / duration)
