#!/usr/bin/env python3
"""A CleanRL-style single-file TD3 (Fujimoto et al. 2018) on a dgn_rs task: a client that uses
the package the way gymnasium code uses any env. The only env-specific line is `make_env`'s
`dgn_rs.make(env_id, flat=True)` where such scripts call `gym.make(env_id)`; everything else
is the usual gymnasium 1.x vector API (SyncVectorEnv with next-step autoreset,
RecordEpisodeStatistics, action/observation spaces).

Not run in CI (it needs torch, a large download): run it by hand, e.g.

    pip install ./python torch
    python tools/td3_dgn_rs.py --env-id Lift --total-timesteps 2000 --learning-starts 500

It prints the steps per second, each finished episode's return and success, and the losses.
"""

import argparse
import random
import time

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

import dgn_rs


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env-id", default="Lift")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--total-timesteps", type=int, default=2000)
    p.add_argument("--learning-rate", type=float, default=3e-4)
    p.add_argument("--buffer-size", type=int, default=100_000)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--tau", type=float, default=0.005)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--policy-noise", type=float, default=0.2)
    p.add_argument("--exploration-noise", type=float, default=0.1)
    p.add_argument("--learning-starts", type=int, default=500)
    p.add_argument("--policy-frequency", type=int, default=2)
    p.add_argument("--noise-clip", type=float, default=0.5)
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    return p.parse_args()


def make_env(env_id, seed):
    def thunk():
        env = dgn_rs.make(env_id, flat=True)  # gym.make(env_id) in CleanRL's scripts
        env = gym.wrappers.RecordEpisodeStatistics(env)
        env.action_space.seed(seed)
        return env

    return thunk


class QNetwork(nn.Module):
    def __init__(self, env):
        super().__init__()
        obs = np.prod(env.single_observation_space.shape)
        act = np.prod(env.single_action_space.shape)
        self.fc1 = nn.Linear(obs + act, 256)
        self.fc2 = nn.Linear(256, 256)
        self.fc3 = nn.Linear(256, 1)

    def forward(self, x, a):
        x = torch.cat([x, a], 1)
        return self.fc3(F.relu(self.fc2(F.relu(self.fc1(x)))))


class Actor(nn.Module):
    def __init__(self, env):
        super().__init__()
        self.fc1 = nn.Linear(np.prod(env.single_observation_space.shape), 256)
        self.fc2 = nn.Linear(256, 256)
        self.fc_mu = nn.Linear(256, np.prod(env.single_action_space.shape))
        high, low = env.single_action_space.high, env.single_action_space.low
        self.register_buffer("action_scale", torch.tensor((high - low) / 2.0, dtype=torch.float32))
        self.register_buffer("action_bias", torch.tensor((high + low) / 2.0, dtype=torch.float32))

    def forward(self, x):
        x = torch.tanh(self.fc_mu(F.relu(self.fc2(F.relu(self.fc1(x))))))
        return x * self.action_scale + self.action_bias


class ReplayBuffer:
    def __init__(self, size, obs_dim, act_dim):
        self.obs = np.zeros((size, obs_dim), np.float32)
        self.next_obs = np.zeros((size, obs_dim), np.float32)
        self.actions = np.zeros((size, act_dim), np.float32)
        self.rewards = np.zeros(size, np.float32)
        self.dones = np.zeros(size, np.float32)
        self.size, self.n, self.i = size, 0, 0

    def add(self, o, o2, a, r, d):
        self.obs[self.i], self.next_obs[self.i], self.actions[self.i] = o, o2, a
        self.rewards[self.i], self.dones[self.i] = r, d
        self.i = (self.i + 1) % self.size
        self.n = min(self.n + 1, self.size)

    def sample(self, batch, rng):
        j = rng.integers(0, self.n, batch)
        t = lambda x: torch.as_tensor(x[j])  # noqa: E731
        return t(self.obs), t(self.actions), t(self.next_obs), t(self.rewards), t(self.dones)


def main():
    args = parse_args()
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)

    envs = gym.vector.SyncVectorEnv([make_env(args.env_id, args.seed)])
    assert isinstance(envs.single_action_space, gym.spaces.Box), "only continuous actions"
    actor, qf1, qf2 = Actor(envs), QNetwork(envs), QNetwork(envs)
    target_actor, qf1_target, qf2_target = Actor(envs), QNetwork(envs), QNetwork(envs)
    target_actor.load_state_dict(actor.state_dict())
    qf1_target.load_state_dict(qf1.state_dict())
    qf2_target.load_state_dict(qf2.state_dict())
    q_optimizer = torch.optim.Adam(list(qf1.parameters()) + list(qf2.parameters()), lr=args.learning_rate)
    actor_optimizer = torch.optim.Adam(actor.parameters(), lr=args.learning_rate)
    obs_dim = int(np.prod(envs.single_observation_space.shape))
    act_dim = int(np.prod(envs.single_action_space.shape))
    rb = ReplayBuffer(args.buffer_size, obs_dim, act_dim)

    start = time.time()
    obs, _ = envs.reset(seed=args.seed)
    autoreset = np.zeros(envs.num_envs, bool)
    episodes, successes = 0, 0
    for global_step in range(args.total_timesteps):
        if global_step < args.learning_starts:
            actions = np.array([envs.single_action_space.sample() for _ in range(envs.num_envs)])
        else:
            with torch.no_grad():
                actions = actor(torch.as_tensor(obs, dtype=torch.float32))
                actions += torch.normal(0, actor.action_scale * args.exploration_noise)
                actions = actions.numpy().clip(envs.single_action_space.low, envs.single_action_space.high)
        next_obs, rewards, terminations, truncations, infos = envs.step(actions)
        if "episode" in infos:
            for i in np.flatnonzero(infos["_episode"]):
                episodes += 1
                successes += int(terminations[i])
                print(f"global_step={global_step}, episodic_return={infos['episode']['r'][i]:.1f}, "
                      f"length={infos['episode']['l'][i]}, success={bool(terminations[i])}")
        # Next-step autoreset: a step right after an episode's end only resets; store no transition.
        for i in range(envs.num_envs):
            if not autoreset[i]:
                rb.add(obs[i], next_obs[i], actions[i], rewards[i], terminations[i])
        autoreset = np.logical_or(terminations, truncations)
        obs = next_obs

        if global_step > args.learning_starts:
            o, a, o2, r, d = rb.sample(args.batch_size, rng)
            with torch.no_grad():
                clipped_noise = (torch.randn_like(a) * args.policy_noise).clamp(-args.noise_clip, args.noise_clip)
                clipped_noise *= target_actor.action_scale
                next_a = (target_actor(o2) + clipped_noise).clamp(
                    torch.as_tensor(envs.single_action_space.low), torch.as_tensor(envs.single_action_space.high))
                min_q = torch.min(qf1_target(o2, next_a), qf2_target(o2, next_a)).view(-1)
                target = r + (1 - d) * args.gamma * min_q
            qf1_loss = F.mse_loss(qf1(o, a).view(-1), target)
            qf2_loss = F.mse_loss(qf2(o, a).view(-1), target)
            q_optimizer.zero_grad()
            (qf1_loss + qf2_loss).backward()
            q_optimizer.step()
            if global_step % args.policy_frequency == 0:
                actor_loss = -qf1(o, actor(o)).mean()
                actor_optimizer.zero_grad()
                actor_loss.backward()
                actor_optimizer.step()
                for net, tgt in ((actor, target_actor), (qf1, qf1_target), (qf2, qf2_target)):
                    for p, tp in zip(net.parameters(), tgt.parameters()):
                        tp.data.copy_(args.tau * p.data + (1 - args.tau) * tp.data)
            if global_step % 500 == 0:
                print(f"global_step={global_step}, qf1_loss={qf1_loss.item():.4f}, "
                      f"actor_loss={actor_loss.item():.4f}, SPS={int(global_step / (time.time() - start))}")
    envs.close()
    print(f"done: {args.total_timesteps} steps in {time.time() - start:.1f} s, "
          f"{episodes} episodes, {successes} successes, replay {rb.n} transitions")


if __name__ == "__main__":
    main()
