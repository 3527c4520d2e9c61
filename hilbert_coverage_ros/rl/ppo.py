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
PPO and H-PPO (paper, Algorithm 2) over a batched vector env, one policy shared by all slots.

Each iteration collects ``rollout`` steps from every slot, computes GAE advantages, then runs
``update_epochs`` epochs of clipped-surrogate + value + entropy minibatch updates.

Curve-guided exploration (``guided_eps > 0``): with probability eps a slot takes the env's
curve-guided action, and eps <- max(eps_min, kappa * eps) after every iteration. How the guided
action enters the ratio is ``guided_log_prob``:

* ``'mixture'`` (default): the stored "old" log-probability is that of the behaviour policy that
  really drew the action, mu = eps * onehot(guided) + (1 - eps) * pi_old. The ratio pi_new / mu is
  then an importance weight and the clipped surrogate is an off-policy-corrected PPO objective:
  unbiased at theta_old, and its variance is bounded because mu >= eps on every guided action.
  A guided action that pi_old finds unlikely starts with a ratio well below 1, so with a
  positive advantage it is learned at an importance-weighted rate, and with a negative
  advantage the clip stops its gradient (the policy is not pushed away from a move it never
  chose).
* ``'policy'``: store log pi_old(a) as if the policy had drawn the action (the paper's "update
  unchanged"). Ratios start at 1 for guided actions too, so they act like on-policy samples: a
  biased gradient that imitates guided actions with positive advantage more strongly, with lower
  variance.
"""

from dataclasses import asdict, dataclass
from typing import Optional

from hilbert_coverage_ros.env.config import GAMMA
from hilbert_coverage_ros.rl.checkpoint import load_optimizer_tensors, optimizer_tensors
from hilbert_coverage_ros.rl.networks import ActorCritic, NetworkSpec, prepare_training
from hilbert_coverage_ros.rl.priors import annealing_factor, behaviour_log_prob, mix_guided
from hilbert_coverage_ros.rl.vec import VecEnv
import numpy as np
import torch
from torch import nn


@dataclass
class PPOConfig:
    """Hyper-parameters (paper Sec. VI where it gives them; CleanRL's defaults elsewhere)."""

    total_steps: int = 300_000  # agent-transitions (see rl.vec.STEPS_DEFINITION)
    learning_rate: float = 3e-4
    anneal_lr: bool = False  # linear decay of the learning rate to 0 (CleanRL CartPole: True)
    rollout: int = 128  # steps per slot per iteration
    minibatch_size: int = 64
    update_epochs: int = 4
    gamma: float = GAMMA  # the project's discount (env.config.GAMMA; the paper gives none)
    gae_lambda: float = 0.95
    clip_coef: float = 0.2
    clip_vloss: bool = True
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    norm_adv: bool = True
    guided_eps: float = 0.0  # initial curve-guided probability; 0 disables (plain PPO)
    guided_eps_min: float = 0.05
    guided_kappa: float = 0.0  # 0: chosen so eps reaches eps_min at guided_fraction of training
    guided_fraction: float = 0.5
    guided_log_prob: str = 'mixture'  # 'mixture' or 'policy' (see module docstring)
    seed: int = 1
    threads: int = 0  # torch intra-op threads; 0 leaves torch's default

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return asdict(self)


class PPO:
    """Proximal Policy Optimisation with optional curve-guided rollouts."""

    def __init__(self, env: VecEnv, spec: NetworkSpec, cfg: PPOConfig,
                 device: str = 'cpu'):
        if cfg.guided_log_prob not in ('mixture', 'policy'):
            raise ValueError(f"guided_log_prob: expected 'mixture' or 'policy', "
                             f'got {cfg.guided_log_prob!r}')
        self.rng = prepare_training(spec, env.observation_width, cfg.threads, cfg.seed)
        self.env, self.spec, self.cfg, self.device = env, spec, cfg, torch.device(device)
        self.model = ActorCritic(spec).to(self.device)
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=cfg.learning_rate, eps=1e-5)
        self.batch = cfg.rollout * env.num_slots
        self.num_iterations = max(1, -(-cfg.total_steps // self.batch))
        self.kappa = cfg.guided_kappa or annealing_factor(
            cfg.guided_eps, cfg.guided_eps_min, round(cfg.guided_fraction * self.num_iterations))
        self.eps = cfg.guided_eps
        self.steps = 0
        self.iteration = 0
        self.obs = torch.as_tensor(env.reset(seed=cfg.seed), device=self.device)
        self.episode_return = np.zeros(env.num_slots)

    def policy_actions(self, obs: torch.Tensor, greedy: bool = False) -> np.ndarray:
        """Actions of the current policy (sampled, or argmax when ``greedy``)."""
        with torch.no_grad():
            logits = self.model.greedy_logits(obs)
        if greedy:
            return logits.argmax(1).cpu().numpy()
        return torch.distributions.Categorical(logits=logits).sample().cpu().numpy()

    def behaviour(self, logits: torch.Tensor, guided: Optional[np.ndarray]) -> tuple:
        """
        Draw the rollout actions: (actions, stored log-probabilities, guided mask).

        Without guided actions (or eps 0) this is plain sampling from pi. With them, each slot
        takes its guided action with probability eps; the stored log-probability is log mu(a)
        of the mixture ('mixture') or log pi_old(a) ('policy'), see the module docstring.
        """
        dist = torch.distributions.Categorical(logits=logits)
        action = dist.sample()
        if guided is None or self.eps <= 0.0:
            return action, dist.log_prob(action), np.zeros(len(action), bool)
        mixed, took = mix_guided(action.cpu().numpy(), guided, self.eps, self.rng)
        action = torch.as_tensor(mixed, device=logits.device)
        if self.cfg.guided_log_prob == 'mixture':
            guide = torch.as_tensor(guided, device=logits.device)
            return action, behaviour_log_prob(logits, action, guide, self.eps), took
        return action, dist.log_prob(action), took

    def iterate(self) -> dict:
        """Collect one rollout and update; return scalar statistics of the iteration."""
        cfg, env, dev = self.cfg, self.env, self.device
        T, M, D = cfg.rollout, env.num_slots, env.observation_width
        obs_buf = torch.zeros((T, M, D), device=dev)
        act_buf = torch.zeros((T, M), dtype=torch.long, device=dev)
        logp_buf = torch.zeros((T, M), device=dev)
        rew_buf = torch.zeros((T, M), device=dev)
        done_buf = torch.zeros((T, M), device=dev)
        val_buf = torch.zeros((T, M), device=dev)
        if cfg.anneal_lr:
            frac = 1.0 - self.iteration / self.num_iterations
            self.optimizer.param_groups[0]['lr'] = frac * cfg.learning_rate
        finished_returns, guided_taken, coverages = [], 0, []
        for t in range(T):
            with torch.no_grad():
                logits, value = self.model(self.obs)
            guided = env.guided_actions() if self.eps > 0.0 else None
            action, logp, took = self.behaviour(logits, guided)
            guided_taken += int(took.sum())
            result = env.step(action.cpu().numpy())
            obs_buf[t], act_buf[t], logp_buf[t], val_buf[t] = self.obs, action, logp, value
            rew_buf[t] = torch.as_tensor(result.reward, device=dev)
            done_buf[t] = torch.as_tensor(result.done, dtype=torch.float32, device=dev)
            self.episode_return += result.reward
            for i in np.flatnonzero(result.done):
                finished_returns.append(self.episode_return[i])
                self.episode_return[i] = 0.0
            coverages.extend(result.info.get('episodes', {}).get('coverage_ratio', []))
            self.obs = torch.as_tensor(result.obs, device=dev)
        self.steps += T * M

        # Generalised advantage estimation; dones cut the bootstrap (CleanRL's convention).
        with torch.no_grad():
            _, next_value = self.model(self.obs)
            adv = torch.zeros((T, M), device=dev)
            last = torch.zeros(M, device=dev)
            for t in reversed(range(T)):
                nonterminal = 1.0 - done_buf[t]
                nxt = next_value if t == T - 1 else val_buf[t + 1]
                delta = rew_buf[t] + cfg.gamma * nxt * nonterminal - val_buf[t]
                last = delta + cfg.gamma * cfg.gae_lambda * nonterminal * last
                adv[t] = last
            ret = adv + val_buf

        b_obs, b_act, b_logp = obs_buf.reshape(-1, D), act_buf.reshape(-1), logp_buf.reshape(-1)
        b_adv, b_ret, b_val = adv.reshape(-1), ret.reshape(-1), val_buf.reshape(-1)
        n = b_obs.shape[0]
        losses, clipfracs, approx_kls = [], [], []
        for _ in range(cfg.update_epochs):
            order = torch.randperm(n, device=dev)
            for start in range(0, n, cfg.minibatch_size):
                mb = order[start:start + cfg.minibatch_size]
                logits, value = self.model(b_obs[mb])
                dist = torch.distributions.Categorical(logits=logits)
                new_logp = dist.log_prob(b_act[mb])
                log_ratio = new_logp - b_logp[mb]
                ratio = log_ratio.exp()
                with torch.no_grad():
                    approx_kls.append(((ratio - 1) - log_ratio).mean().item())
                    clipfracs.append(((ratio - 1.0).abs() > cfg.clip_coef).float().mean().item())
                mb_adv = b_adv[mb]
                if cfg.norm_adv and mb.numel() > 1:
                    mb_adv = (mb_adv - mb_adv.mean()) / (mb_adv.std() + 1e-8)
                pg_loss = torch.max(
                    -mb_adv * ratio,
                    -mb_adv * torch.clamp(ratio, 1 - cfg.clip_coef, 1 + cfg.clip_coef)).mean()
                if cfg.clip_vloss:
                    v_clipped = b_val[mb] + torch.clamp(value - b_val[mb], -cfg.clip_coef,
                                                        cfg.clip_coef)
                    v_loss = 0.5 * torch.max((value - b_ret[mb]) ** 2,
                                             (v_clipped - b_ret[mb]) ** 2).mean()
                else:
                    v_loss = 0.5 * ((value - b_ret[mb]) ** 2).mean()
                entropy = dist.entropy().mean()
                loss = pg_loss - cfg.ent_coef * entropy + cfg.vf_coef * v_loss
                self.optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(self.model.parameters(), cfg.max_grad_norm)
                self.optimizer.step()
                losses.append((loss.item(), pg_loss.item(), v_loss.item(), entropy.item()))

        stats_eps = self.eps
        self.eps = max(cfg.guided_eps_min, self.kappa * self.eps) if self.eps > 0 else 0.0
        self.iteration += 1
        loss_arr = np.asarray(losses)
        return {
            'steps': self.steps,
            'loss': float(loss_arr[:, 0].mean()),
            'policy_loss': float(loss_arr[:, 1].mean()),
            'value_loss': float(loss_arr[:, 2].mean()),
            'entropy': float(loss_arr[:, 3].mean()),
            'approx_kl': float(np.mean(approx_kls)),
            'clipfrac': float(np.mean(clipfracs)),
            'guided_eps': stats_eps,
            'guided_rate': guided_taken / float(T * M),
            'mean_reward': float(rew_buf.mean().item()),
            'episode_return': float(np.mean(finished_returns)) if finished_returns else None,
            'episodes': len(finished_returns),
            'episode_coverage': float(np.mean(coverages)) if coverages else None,
        }

    def done(self) -> bool:
        """Tell whether the step budget is spent."""
        return self.steps >= self.cfg.total_steps

    def state(self) -> tuple:
        """(tensors, scalars) for a checkpoint: weights, optimiser moments, counters."""
        tensors = {'model.' + k: v for k, v in self.model.state_dict().items()}
        tensors.update(optimizer_tensors(self.optimizer))
        scalars = {'steps': self.steps, 'iteration': self.iteration, 'eps': self.eps,
                   'rng': self.rng.bit_generator.state,
                   'lr': self.optimizer.param_groups[0]['lr']}
        return tensors, scalars

    def load_state(self, tensors: dict, scalars: dict) -> None:
        """Restore from :meth:`state` (the env restarts; rollouts never span a checkpoint)."""
        self.model.load_state_dict({k[6:]: v for k, v in tensors.items()
                                    if k.startswith('model.')})
        load_optimizer_tensors(self.optimizer, tensors, scalars['lr'])
        self.steps, self.iteration = scalars['steps'], scalars['iteration']
        self.eps = scalars['eps']
        self.rng.bit_generator.state = scalars['rng']
