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
DQN and H-DQN (paper, Algorithm 1) over a batched vector env, one Q-network shared by all slots.

Every environment step adds one transition per slot to a shared replay buffer; after
``learning_starts`` samples, one minibatch TD update runs per ``train_frequency`` samples and the
target network is copied every ``target_update_interval`` samples. Exploration is eps-greedy with
eps decayed linearly; with ``guided`` the eps-branch takes the env's curve-guided action instead of
a uniformly random one (H-DQN). The TD target is unchanged.
"""

from dataclasses import asdict, dataclass

from hilbert_coverage_ros.env.config import GAMMA
from hilbert_coverage_ros.rl.checkpoint import load_optimizer_tensors, optimizer_tensors
from hilbert_coverage_ros.rl.networks import NetworkSpec, prepare_training, QNetwork
from hilbert_coverage_ros.rl.priors import linear_epsilon, mix_guided
from hilbert_coverage_ros.rl.vec import VecEnv
import numpy as np
import torch
from torch import nn


@dataclass
class DQNConfig:
    """Hyper-parameters (paper Sec. VI where it gives them; CleanRL's defaults elsewhere)."""

    total_steps: int = 300_000  # agent-transitions (see rl.vec.STEPS_DEFINITION)
    learning_rate: float = 3e-4
    buffer_size: int = 100_000
    batch_size: int = 64
    gamma: float = GAMMA  # the project's discount (env.config.GAMMA; the paper gives none)
    target_update_interval: int = 1000  # samples between target-network copies
    eps_start: float = 0.3
    eps_end: float = 0.05
    exploration_fraction: float = 0.5  # of total_steps over which eps decays linearly
    learning_starts: int = 5_000  # samples before the first update
    train_frequency: int = 8  # samples per gradient step (72 slots: 9 updates per env step)
    max_grad_norm: float = 10.0
    guided: bool = False  # eps-branch takes the curve-guided action (H-DQN)
    steps_per_iteration: int = 1_000  # samples per call of iterate() (logging granularity)
    seed: int = 1
    threads: int = 0  # torch intra-op threads; 0 leaves torch's default

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return asdict(self)


class ReplayBuffer:
    """Fixed-size ring buffer of transitions (float32 observations)."""

    def __init__(self, capacity: int, width: int):
        self.obs = np.zeros((capacity, width), np.float32)
        self.next_obs = np.zeros((capacity, width), np.float32)
        self.actions = np.zeros(capacity, np.int64)
        self.rewards = np.zeros(capacity, np.float32)
        self.terminated = np.zeros(capacity, np.float32)
        self.capacity, self.size, self.pos = capacity, 0, 0

    def add(self, obs, actions, rewards, next_obs, terminated) -> None:
        """Append a batch of transitions, overwriting the oldest."""
        idx = (self.pos + np.arange(len(actions))) % self.capacity
        self.obs[idx], self.next_obs[idx], self.actions[idx] = obs, next_obs, actions
        self.rewards[idx], self.terminated[idx] = rewards, terminated
        self.pos = int((self.pos + len(actions)) % self.capacity)
        self.size = min(self.capacity, self.size + len(actions))

    def sample(self, batch: int, rng: np.random.Generator) -> tuple:
        """Uniform minibatch as numpy arrays."""
        idx = rng.integers(0, self.size, batch)
        return (self.obs[idx], self.actions[idx], self.rewards[idx], self.next_obs[idx],
                self.terminated[idx])


class DQN:
    """Deep Q-learning with a target network and optional curve-guided exploration."""

    def __init__(self, env: VecEnv, spec: NetworkSpec, cfg: DQNConfig, device: str = 'cpu'):
        self.rng = prepare_training(spec, env.observation_width, cfg.threads, cfg.seed)
        self.env, self.spec, self.cfg, self.device = env, spec, cfg, torch.device(device)
        self.q = QNetwork(spec).to(self.device)
        self.target = QNetwork(spec).to(self.device)
        self.target.load_state_dict(self.q.state_dict())
        self.optimizer = torch.optim.Adam(self.q.parameters(), lr=cfg.learning_rate)
        self.buffer = ReplayBuffer(cfg.buffer_size, env.observation_width)
        self.steps = 0
        self.updates = 0
        self.credit = 0.0  # samples not yet paid for by gradient steps
        self.last_target_copy = 0
        self.obs = env.reset(seed=cfg.seed)
        self.episode_return = np.zeros(env.num_slots)

    def policy_actions(self, obs: torch.Tensor, greedy: bool = True) -> np.ndarray:
        """Greedy actions of the current Q-network."""
        with torch.no_grad():
            return self.q(obs).argmax(1).cpu().numpy()

    def epsilon(self) -> float:
        """Return the current exploration probability."""
        c = self.cfg
        return linear_epsilon(self.steps, c.total_steps, c.eps_start, c.eps_end,
                              c.exploration_fraction)

    def iterate(self) -> dict:
        """Run ``steps_per_iteration`` samples of acting and learning; return statistics."""
        cfg, env, dev = self.cfg, self.env, self.device
        target_steps = min(cfg.total_steps, self.steps + cfg.steps_per_iteration)
        finished, losses, q_means, rewards, explored, coverages = [], [], [], [], 0, []
        start_steps = self.steps
        while self.steps < target_steps:
            eps = self.epsilon()
            greedy = self.policy_actions(torch.as_tensor(self.obs, device=dev))
            if cfg.guided:
                alternative = env.guided_actions()
            else:
                alternative = self.rng.integers(0, env.num_actions, env.num_slots)
            actions, took = mix_guided(greedy, alternative, eps, self.rng)
            explored += int(took.sum())
            result = env.step(actions)
            self.buffer.add(self.obs, actions, result.reward, result.final_obs, result.terminated)
            self.episode_return += result.reward
            rewards.append(float(result.reward.mean()))
            for i in np.flatnonzero(result.done):
                finished.append(self.episode_return[i])
                self.episode_return[i] = 0.0
            coverages.extend(result.info.get('episodes', {}).get('coverage_ratio', []))
            self.obs = result.obs
            self.steps += env.num_slots
            if self.steps <= cfg.learning_starts:
                continue
            self.credit += env.num_slots / cfg.train_frequency
            while self.credit >= 1.0:
                self.credit -= 1.0
                loss, q_mean = self._update()
                losses.append(loss)
                q_means.append(q_mean)
            if self.steps - self.last_target_copy >= cfg.target_update_interval:
                self.target.load_state_dict(self.q.state_dict())
                self.last_target_copy = self.steps
        return {
            'steps': self.steps,
            'loss': float(np.mean(losses)) if losses else None,
            'q_mean': float(np.mean(q_means)) if q_means else None,
            'epsilon': self.epsilon(),
            'explore_rate': explored / float(max(1, self.steps - start_steps)),
            'mean_reward': float(np.mean(rewards)) if rewards else None,
            'episode_return': float(np.mean(finished)) if finished else None,
            'episodes': len(finished),
            'episode_coverage': float(np.mean(coverages)) if coverages else None,
            'updates': self.updates,
        }

    def _update(self) -> tuple:
        """One TD minibatch step; returns (loss, mean Q)."""
        cfg, dev = self.cfg, self.device
        obs, act, rew, nxt, term = (torch.as_tensor(x, device=dev)
                                    for x in self.buffer.sample(cfg.batch_size, self.rng))
        with torch.no_grad():
            target = rew + cfg.gamma * self.target(nxt).max(1).values * (1.0 - term)
        q = self.q(obs).gather(1, act[:, None]).squeeze(1)
        loss = nn.functional.mse_loss(q, target)
        self.optimizer.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(self.q.parameters(), cfg.max_grad_norm)
        self.optimizer.step()
        self.updates += 1
        return loss.item(), q.mean().item()

    def done(self) -> bool:
        """Tell whether the step budget is spent."""
        return self.steps >= self.cfg.total_steps

    def state(self) -> tuple:
        """(tensors, scalars) for a checkpoint; the replay buffer is not saved (refilled)."""
        tensors = {'model.' + k: v for k, v in self.q.state_dict().items()}
        tensors.update({'target.' + k: v for k, v in self.target.state_dict().items()})
        tensors.update(optimizer_tensors(self.optimizer))
        scalars = {'steps': self.steps, 'updates': self.updates, 'credit': self.credit,
                   'last_target_copy': self.last_target_copy,
                   'rng': self.rng.bit_generator.state}
        return tensors, scalars

    def load_state(self, tensors: dict, scalars: dict) -> None:
        """Restore from :meth:`state`; the buffer refills, learning resumes once it is ready."""
        self.q.load_state_dict({k[6:]: v for k, v in tensors.items() if k.startswith('model.')})
        self.target.load_state_dict({k[7:]: v for k, v in tensors.items()
                                     if k.startswith('target.')})
        load_optimizer_tensors(self.optimizer, tensors, None)
        self.steps, self.updates = scalars['steps'], scalars['updates']
        self.credit, self.last_target_copy = scalars['credit'], scalars['last_target_copy']
        self.rng.bit_generator.state = scalars['rng']
