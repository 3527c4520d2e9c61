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

"""Tests for curve-guided exploration, behaviour probabilities and the eps schedules."""

from hilbert_coverage_ros.rl.networks import NetworkSpec
from hilbert_coverage_ros.rl.ppo import PPO, PPOConfig
from hilbert_coverage_ros.rl.priors import (annealing_factor, behaviour_log_prob, linear_epsilon,
                                            mix_guided)
from hilbert_coverage_ros.rl.vec import StepResult
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
import torch


class ConstantGuideEnv:
    """Slots see random vectors; the curve-guided action is always ``guide``."""

    def __init__(self, num_slots: int = 64, width: int = 3, guide: int = 4):
        self.num_slots, self.observation_width, self.num_actions = num_slots, width, 5
        self.guide = guide
        self.rng = np.random.default_rng(0)
        self.actions = []

    def reset(self, seed: int) -> np.ndarray:
        return self.rng.random((self.num_slots, self.observation_width), dtype=np.float32)

    def step(self, actions: np.ndarray) -> StepResult:
        self.actions.append(np.array(actions))
        obs = self.reset(0)
        zeros = np.zeros(self.num_slots, bool)
        return StepResult(obs, np.zeros(self.num_slots, np.float32), zeros, zeros, obs, {})

    def guided_actions(self) -> np.ndarray:
        return np.full(self.num_slots, self.guide)


def test_mix_guided_takes_guided_action_at_rate():
    rng = np.random.default_rng(3)
    own = np.zeros(20000, np.int64)
    guided = np.full(20000, 3)
    actions, took = mix_guided(own, guided, 0.3, rng)
    assert abs(took.mean() - 0.3) < 0.015
    assert (actions[took] == 3).all() and (actions[~took] == 0).all()
    with pytest.raises(ValueError, match='eps'):
        mix_guided(own, guided, 1.5, rng)


def test_ppo_rollout_follows_guide_at_configured_rate():
    env = ConstantGuideEnv(num_slots=32)
    cfg = PPOConfig(total_steps=32 * 16, rollout=16, minibatch_size=256, update_epochs=1,
                    guided_eps=0.3, guided_kappa=1.0, guided_eps_min=0.3)
    agent = PPO(env, NetworkSpec(grid_channels=0, extra_features=3, hidden=8), cfg)
    stats = agent.iterate()
    assert abs(stats['guided_rate'] - 0.3) < 0.05
    taken = np.concatenate(env.actions)
    # guided share + the near-uniform initial policy picking the guide by itself (0.7 * 1/5)
    assert abs((taken == 4).mean() - (0.3 + 0.7 / 5)) < 0.05


def test_ppo_guided_eps_anneals_geometrically():
    env = ConstantGuideEnv(num_slots=4)
    cfg = PPOConfig(total_steps=4 * 8 * 3, rollout=8, minibatch_size=32, update_epochs=1,
                    guided_eps=0.3, guided_kappa=0.5, guided_eps_min=0.1)
    agent = PPO(env, NetworkSpec(grid_channels=0, extra_features=3, hidden=8), cfg)
    seen = [agent.iterate()['guided_eps'] for _ in range(3)]
    assert seen == pytest.approx([0.3, 0.15, 0.1])


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 1.0), st.integers(0, 4), st.integers(0, 2 ** 16))
def test_behaviour_probabilities_form_the_mixture(eps, guide, seed):
    torch.manual_seed(seed)
    logits = torch.randn(1, 5)
    pi = torch.softmax(logits, 1)[0]
    mu = torch.stack([behaviour_log_prob(logits, torch.tensor([a]), torch.tensor([guide]), eps)
                      for a in range(5)]).exp().squeeze(1)
    expected = (1 - eps) * pi + eps * torch.nn.functional.one_hot(torch.tensor(guide), 5)
    assert torch.allclose(mu, expected, atol=1e-6)
    assert mu.sum().item() == pytest.approx(1.0, abs=1e-5)


def test_schedules():
    kappa = annealing_factor(0.3, 0.05, 10)
    assert 0.3 * kappa ** 10 == pytest.approx(0.05)
    assert annealing_factor(0.0, 0.05, 10) == 1.0
    assert linear_epsilon(0, 100, 0.3, 0.05, 0.5) == pytest.approx(0.3)
    assert linear_epsilon(25, 100, 0.3, 0.05, 0.5) == pytest.approx(0.175)
    assert linear_epsilon(90, 100, 0.3, 0.05, 0.5) == pytest.approx(0.05)
