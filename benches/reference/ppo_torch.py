#!/usr/bin/env python3
"""PyTorch reference for hafo-ppo's update benchmark (not part of the Rust build).

Times one full rsl_rl/FALCON-style dual-agent PPO update on the CPU with the same shapes as
`cargo run --release -p hafo-ppo --example bench_update`: 2 agents, each with an actor
[111 -> 512 -> 256 -> 128 -> 15 or 14] and a critic [120 -> 512 -> 256 -> 128 -> 1], ELU,
a learned std parameter, one AdamW per network (lr 1e-3, weight decay 0.01), 4096 envs x 24
steps, 5 epochs x 4 mini-batches, clipped surrogate and value losses, entropy 0.01, gradient
norm clip 1.0 per network, KL-adaptive learning rate checked on every mini-batch.

Usage: python ppo_torch.py [--threads 1,2] [--repeats 1] [--epochs 5]

Prints the wall time of each update and the process CPU time (all threads), which is the steadier
figure to compare with the Rust side's `cpu` when the machine is shared.
"""
import argparse
import time

import torch
import torch.nn as nn

ENVS, STEPS, EPOCHS, MINI_BATCHES = 4096, 24, 5, 4
ACTOR_OBS, CRITIC_OBS, ACTIONS = 111, 120, (15, 14)
HIDDEN = (512, 256, 128)


def mlp(inp, out):
    layers, last = [], inp
    for h in HIDDEN:
        layers += [nn.Linear(last, h), nn.ELU()]
        last = h
    layers.append(nn.Linear(last, out))
    return nn.Sequential(*layers)


class Agent:
    def __init__(self, actions, init_std):
        self.actor = mlp(ACTOR_OBS, actions)
        self.critic = mlp(CRITIC_OBS, 1)
        self.std = nn.Parameter(init_std * torch.ones(actions))
        self.lr = 1e-3
        self.actor_opt = torch.optim.AdamW(list(self.actor.parameters()) + [self.std], lr=self.lr, weight_decay=0.01)
        self.critic_opt = torch.optim.AdamW(self.critic.parameters(), lr=self.lr, weight_decay=0.01)
        n = ENVS * STEPS
        # Synthetic rollout (the update's cost does not depend on the values).
        self.actions = torch.randn(n, actions)
        self.old_mu = torch.randn(n, actions) * 0.1
        self.old_sigma = torch.full((n, actions), init_std)
        self.old_logp = torch.randn(n)
        self.advantages = torch.randn(n)
        self.returns = torch.randn(n)
        self.values = torch.randn(n)


def update_agent(agent, obs, cobs, idx, desired_kl=0.01, clip=0.2):
    mu = agent.actor(obs)
    dist = torch.distributions.Normal(mu, mu * 0.0 + agent.std)
    logp = dist.log_prob(agent.actions[idx]).sum(dim=-1)
    entropy = dist.entropy().sum(dim=-1)
    value = agent.critic(cobs).squeeze(-1)
    # KL-adaptive learning rate (FALCON's formula), before the step.
    with torch.inference_mode():
        sigma = agent.std.detach().expand_as(mu)
        old_mu, old_sigma = agent.old_mu[idx], agent.old_sigma[idx]
        kl = torch.sum(torch.log(sigma / old_sigma + 1e-5)
                       + (old_sigma.square() + (old_mu - mu.detach()).square()) / (2.0 * sigma.square() + 1e-5) - 0.5, dim=-1).mean()
        if kl > 2 * desired_kl:
            agent.lr = max(1e-5, agent.lr / 1.5)
        elif 0.0 < kl < desired_kl / 2:
            agent.lr = min(1e-2, agent.lr * 1.5)
        for opt in (agent.actor_opt, agent.critic_opt):
            for g in opt.param_groups:
                g["lr"] = agent.lr
    adv, ret, old_v = agent.advantages[idx], agent.returns[idx], agent.values[idx]
    ratio = torch.exp(logp - agent.old_logp[idx])
    surrogate = torch.max(-adv * ratio, -adv * torch.clamp(ratio, 1 - clip, 1 + clip)).mean()
    v_clipped = old_v + (value - old_v).clamp(-clip, clip)
    value_loss = torch.max((value - ret).pow(2), (v_clipped - ret).pow(2)).mean()
    actor_loss = surrogate - 0.01 * entropy.mean()
    agent.actor_opt.zero_grad()
    actor_loss.backward()
    nn.utils.clip_grad_norm_(list(agent.actor.parameters()) + [agent.std], 1.0)
    agent.actor_opt.step()
    agent.critic_opt.zero_grad()
    value_loss.backward()
    nn.utils.clip_grad_norm_(agent.critic.parameters(), 1.0)
    agent.critic_opt.step()


def update(agents, obs, cobs, epochs=EPOCHS):
    n = ENVS * STEPS
    mb = n // MINI_BATCHES
    perm = torch.randperm(n)
    for _ in range(epochs):
        for b in range(MINI_BATCHES):
            idx = perm[b * mb:(b + 1) * mb]
            o, c = obs[idx], cobs[idx]
            for agent in agents:
                update_agent(agent, o, c, idx)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--epochs", type=int, default=EPOCHS, help="shorter updates for profiling")
    args = ap.parse_args()
    torch.manual_seed(0)
    print(f"torch {torch.__version__}")
    for t in [int(x) for x in args.threads.split(",")]:
        torch.set_num_threads(t)
        agents = [Agent(ACTIONS[0], 0.8), Agent(ACTIONS[1], 0.6)]
        obs = torch.randn(ENVS * STEPS, ACTOR_OBS)
        cobs = torch.randn(ENVS * STEPS, CRITIC_OBS)
        # Warm-up: one mini-batch step per agent (first-call allocations).
        idx = torch.arange(1024)
        for agent in agents:
            update_agent(agent, obs[idx], cobs[idx], idx)
        for _ in range(args.repeats):
            start, cpu0 = time.perf_counter(), time.process_time()
            update(agents, obs, cobs, args.epochs)
            secs, cpu = time.perf_counter() - start, time.process_time() - cpu0
            samples = ENVS * STEPS
            print(f"threads {t}: update {secs:.2f} s (cpu {cpu:.2f} s), {samples / secs:.0f} rollout samples/s "
                  f"({samples * args.epochs / secs:.0f} sample-gradients/s)")


if __name__ == "__main__":
    main()
