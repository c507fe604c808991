#!/usr/bin/env python3
"""Reference PPO update in PyTorch, written from rsl_rl's `PPO.update` (v5) with FALCON's optimiser set-up.

Reads the case written by `cargo run --release -p hafo-ppo --example rsl_rl_case` (initial weights, a rollout
batch, the mini-batch order, the settings) and writes what rsl_rl's update computes on it:

* per mini-batch, in order: the KL between the rollout policy and the current one (rsl_rl's formula, checked
  before the step), the learning rate after the adaptive rule, the clipped surrogate loss, the clipped value loss,
  the mean entropy, the clip fraction, and both gradient norms before clipping;
* after the last step: the actor means and critic values on the whole batch, and sigma.

The update follows rsl_rl: a Gaussian policy with a learned sigma (`std` parameter), ratio = exp(logp - logp_old),
surrogate = max(-A r, -A clip(r, 1 - eps, 1 + eps)), value loss = max((V - R)^2, (V_old + clip(V - V_old) - R)^2),
loss = surrogate + c_v value - c_e entropy, and the KL rule (lr / 1.5 above 2 KL*, x 1.5 below KL*/2, within
[min_lr, max_lr]) applied on every mini-batch before the step. As in FALCON (and HAFO's Table C.3), each network
has its own AdamW (weight decay 0.01) and its own gradient-norm clip; sigma belongs to the actor.

Usage: python rsl_rl_reference.py CASE.json EXPECTED.json   (needs torch and numpy)
"""
import json
import math
import sys

import torch


def mlp(layers):
    mods = []
    for i, layer in enumerate(layers):
        lin = torch.nn.Linear(layer["in"], layer["out"])
        with torch.no_grad():
            lin.weight.copy_(torch.tensor(layer["weight"], dtype=torch.float32).view(layer["out"], layer["in"]))
            lin.bias.copy_(torch.tensor(layer["bias"], dtype=torch.float32))
        mods.append(lin)
        if i + 1 < len(layers):
            mods.append(torch.nn.ELU())
    return torch.nn.Sequential(*mods)


def main(case_path, out_path):
    torch.set_num_threads(1)
    case = json.load(open(case_path))
    sz, cfg, b = case["sizes"], case["ppo"], case["batch"]
    n, da, dc, na = sz["samples"], sz["actor_obs"], sz["critic_obs"], sz["actions"]
    t = lambda key, *shape: torch.tensor(b[key], dtype=torch.float32).view(*shape)
    actor_obs, critic_obs = t("actor_obs", n, da), t("critic_obs", n, dc)
    actions, old_logp, old_mu = t("actions", n, na), t("log_probs", n), t("means", n, na)
    old_values, advantages, returns = t("values", n), t("advantages", n), t("returns", n)
    old_sigma = torch.tensor(case["std"], dtype=torch.float32)

    actor, critic = mlp(case["actor"]), mlp(case["critic"])
    std = torch.nn.Parameter(old_sigma.clone())
    a = cfg["adamw"]
    opt_kw = dict(lr=cfg["learning_rate"], betas=(a["beta1"], a["beta2"]), eps=a["eps"], weight_decay=a["weight_decay"])
    actor_params = list(actor.parameters()) + [std]
    actor_opt = torch.optim.AdamW(actor_params, **opt_kw)
    critic_opt = torch.optim.AdamW(critic.parameters(), **opt_kw)
    lr = cfg["learning_rate"]
    clip = cfg["clip_param"]
    steps = []
    for idx in case["minibatches"]:
        idx = torch.tensor(idx, dtype=torch.long)
        mu = actor(actor_obs[idx])
        sigma = std.expand_as(mu)
        dist = torch.distributions.Normal(mu, sigma)
        logp = dist.log_prob(actions[idx]).sum(-1)
        entropy = dist.entropy().sum(-1)
        value = critic(critic_obs[idx]).squeeze(-1)
        # Adaptive learning rate (rsl_rl: before the step, on this mini-batch).
        with torch.no_grad():
            s, so, mo = sigma, old_sigma.expand_as(mu), old_mu[idx]
            kl = torch.sum(torch.log(s / so + 1.0e-5) + (so.square() + (mo - mu).square()) / (2.0 * s.square()) - 0.5, -1)
            kl_mean = kl.mean().item()
            if kl_mean > cfg["desired_kl"] * 2.0:
                lr = max(cfg["min_lr"], lr / cfg["lr_factor"])
            elif 0.0 < kl_mean < cfg["desired_kl"] / 2.0:
                lr = min(cfg["max_lr"], lr * cfg["lr_factor"])
            for opt in (actor_opt, critic_opt):
                for g in opt.param_groups:
                    g["lr"] = lr
        ratio = torch.exp(logp - old_logp[idx])
        adv = advantages[idx]
        surrogate = torch.max(-adv * ratio, -adv * torch.clamp(ratio, 1.0 - clip, 1.0 + clip)).mean()
        ov, ret = old_values[idx], returns[idx]
        if cfg["use_clipped_value_loss"]:
            v_clipped = ov + (value - ov).clamp(-clip, clip)
            value_loss = torch.max((value - ret).square(), (v_clipped - ret).square()).mean()
        else:
            value_loss = (value - ret).square().mean()
        loss = surrogate + cfg["value_loss_coef"] * value_loss - cfg["entropy_coef"] * entropy.mean()
        actor_opt.zero_grad()
        critic_opt.zero_grad()
        loss.backward()
        actor_norm = torch.nn.utils.clip_grad_norm_(actor_params, cfg["max_grad_norm"]).item()
        critic_norm = torch.nn.utils.clip_grad_norm_(critic.parameters(), cfg["max_grad_norm"]).item()
        actor_opt.step()
        critic_opt.step()
        steps.append({
            "kl": kl_mean,
            "learning_rate": lr,
            "surrogate_loss": surrogate.item(),
            "value_loss": value_loss.item(),
            "entropy": entropy.mean().item(),
            "clip_fraction": ((ratio - 1.0).abs() > clip).float().mean().item(),
            "actor_grad_norm": actor_norm,
            "critic_grad_norm": critic_norm,
        })
    with torch.no_grad():
        means = actor(actor_obs).reshape(-1).tolist()
        values = critic(critic_obs).reshape(-1).tolist()
    out = {
        "about": "written by rsl_rl_reference.py with torch " + torch.__version__,
        "steps": steps,
        "means": means,
        "values": values,
        "std": std.detach().tolist(),
    }
    json.dump(out, open(out_path, "w"))
    print(f"{len(steps)} steps; final lr {lr:.3e}; first KL {steps[0]['kl']:.5f}; wrote {out_path}")


if __name__ == "__main__":
    if len(sys.argv) != 3 or not math.isfinite(1.0):
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
