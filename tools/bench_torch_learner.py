#!/usr/bin/env python3
"""PyTorch twin of `dgn bench learner`: the same networks and updates on the CPU.

Builds the official DGN/RLPD state networks (rl/actor.py FcActor, rl/critic.py MultiFcQ with its
scalar-per-member biases and member-shared LayerNorm, learned_cov.py's 2x128 covariance MLP) at
the `paper` (1024) or `cpu` (256) width, and times, at batch 256 on Lift's dimensions (57, 7):

* a critic update: target smoothing + min over a random 2 of 5 target critics, the summed
  ensemble MSE, Adam, Polyak (tau 0.01);
* an actor update: -min_5 Q(s, clamp_ST(mu(s) + clipped noise)) through the critic with its
  parameters frozen (only d/da is needed, as in dgn-rs), Adam, Polyak;
* a DGN refit: deltas over 2850 demo pairs, then 2 AdamW epochs of batch 128 on the Gaussian NLL.

Usage (same thread count as the Rust run, never at the same time as it):
    python tools/bench_torch_learner.py --preset cpu --threads 2 [--adam default|foreach|fused] [--target all|subset] [--json]
"""
import argparse
import json
import math
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class MultiLinear(nn.Module):
    def __init__(self, m, i, o):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(m, i, o).uniform_(-1 / math.sqrt(i), 1 / math.sqrt(i)))
        self.bias = nn.Parameter(torch.zeros(m, 1, 1))

    def forward(self, x, k=None):  # [m, b, i]; k: evaluate only members k
        if k is None:
            return torch.baddbmm(self.bias, x, self.weight)
        return torch.baddbmm(self.bias[k], x, self.weight[k])


class Critic(nn.Module):
    def __init__(self, i, h, m=5, layers=3):
        super().__init__()
        dims = [i] + [h] * layers
        self.hidden = nn.ModuleList(MultiLinear(m, a, b) for a, b in zip(dims[:-1], dims[1:]))
        self.norms = nn.ModuleList(nn.LayerNorm(h) for _ in range(layers))
        self.head = MultiLinear(m, h, 1)
        self.m = m

    def forward(self, s, a, k=None):
        m = self.m if k is None else len(k)
        x = torch.cat([s, a], 1).unsqueeze(0).expand(m, -1, -1)
        for lin, ln in zip(self.hidden, self.norms):
            x = F.relu(ln(lin(x, k)))
        return self.head(x, k).squeeze(-1)  # [m, b]


def actor_net(i, h, o, layers=3):
    mods, d = [], i
    for _ in range(layers):
        mods += [nn.Linear(d, h), nn.Dropout(0.0), nn.ReLU()]
        d = h
    return nn.Sequential(*mods, nn.Linear(h, o), nn.Tanh())


def cov_net(i, d, h=128):
    return nn.Sequential(nn.Linear(i, h), nn.ReLU(), nn.Dropout(0.5), nn.Linear(h, h), nn.ReLU(),
                         nn.Dropout(0.5), nn.Linear(h, d * (d + 1) // 2))


def scale_tril(raw, d):
    idx = torch.tril_indices(d, d)
    L = raw.new_zeros(raw.shape[0], d, d)
    L[:, idx[0], idx[1]] = raw
    diag = torch.diagonal(L, dim1=1, dim2=2)
    return L - torch.diag_embed(diag) + torch.diag_embed(F.softplus(diag) + 1e-5)


def polyak(target, online, tau=0.01):
    with torch.no_grad():
        for t, o in zip(target.parameters(), online.parameters()):
            t.lerp_(o, tau)


def adam(params, kind, lr, **kw):
    opts = {"default": {}, "foreach": {"foreach": True}, "fused": {"fused": True}}[kind]
    return torch.optim.Adam(params, lr=lr, eps=1e-8, **opts, **kw)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--preset", choices=["paper", "cpu"], default="cpu")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--iters", type=int, default=40)
    p.add_argument("--adam", choices=["default", "foreach", "fused"], default="foreach")
    p.add_argument("--target", choices=["all", "subset"], default="all",
                   help="TD target: evaluate all 5 target critics and index the drawn 2 (the "
                        "official code), or evaluate only the drawn 2 (what dgn-core does)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    h = 1024 if a.preset == "paper" else 256
    od, ad, b = 57, 7, 256
    actor, critic = actor_net(od, h, ad), Critic(od + ad, h)
    actor_t, critic_t = actor_net(od, h, ad), Critic(od + ad, h)
    actor_t.load_state_dict(actor.state_dict())
    critic_t.load_state_dict(critic.state_dict())
    for p_ in list(actor_t.parameters()) + list(critic_t.parameters()):
        p_.requires_grad_(False)
    if a.adam == "fused":
        try:
            adam([torch.zeros(1, requires_grad=True)], "fused", 1e-4)
        except (RuntimeError, TypeError) as e:
            raise SystemExit(f"fused Adam unavailable on this torch/CPU: {e}")
    opt_a, opt_c = adam(actor.parameters(), a.adam, 1e-4), adam(critic.parameters(), a.adam, 1e-4)
    batches = [tuple(torch.rand(b, n) * 2 - 1 for n in (od, ad, 1, od)) for _ in range(4)]
    lim = 1 - 1e-6

    def critic_step(s, act, r, s2):
        with torch.no_grad():
            a2 = (actor_t(s2) + (torch.randn(b, ad) * 0.1).clamp(-0.3, 0.3)).clamp(-lim, lim)
            k = torch.randperm(5)[:2]
            if a.target == "all":
                q2 = critic_t(s2, a2)[k]
            else:
                q2 = critic_t(s2, a2, k)
            y = r.squeeze(1) + 0.97 * q2.min(0).values
        q = critic(s, act)
        loss = ((q - y) ** 2).sum(0).mean()
        opt_c.zero_grad(set_to_none=True)
        loss.backward()
        opt_c.step()
        polyak(critic_t, critic)

    def actor_step(s):
        for p_ in critic.parameters():
            p_.requires_grad_(False)
        x = actor(s) + (torch.randn(b, ad) * 0.1).clamp(-0.3, 0.3)
        x = x + (x.clamp(-lim, lim) - x).detach()
        loss = -critic(s, x).min(0).values.mean()
        opt_a.zero_grad(set_to_none=True)
        loss.backward()
        opt_a.step()
        for p_ in critic.parameters():
            p_.requires_grad_(True)
        polyak(actor_t, actor)

    warm = max(3, a.iters // 4)
    for i in range(warm):
        critic_step(*batches[i % 4])
        actor_step(batches[i % 4][0])
    t0 = time.perf_counter()
    for i in range(a.iters):
        critic_step(*batches[i % 4])
    critic_s = (time.perf_counter() - t0) / a.iters
    t0 = time.perf_counter()
    for i in range(a.iters):
        actor_step(batches[i % 4][0])
    actor_s = (time.perf_counter() - t0) / a.iters
    s1 = batches[0][0][:1]
    actor.eval()
    with torch.no_grad():
        t0 = time.perf_counter()
        for _ in range(200):
            actor(s1).numpy()
        act_us = 1e6 * (time.perf_counter() - t0) / 200
    actor.train()

    # DGN refit: 50 demos x 57 steps.
    n = 50 * 57
    ds, da = torch.rand(n, od) * 2 - 1, torch.rand(n, ad) * 2 - 1
    cov = cov_net(od, ad)
    opt_cov = torch.optim.AdamW(cov.parameters(), lr=3e-4, weight_decay=3e-2, eps=1e-8,
                                **({"foreach": True} if a.adam != "default" else {}))

    def refit():
        actor.eval()
        with torch.no_grad():
            delta = da - torch.cat([actor(ds[i:i + 1024]) for i in range(0, n, 1024)])
        actor.train()
        cov.train()
        for _ in range(2):
            perm = torch.randperm(n)
            for i in range(0, n, 128):
                j = perm[i:i + 128]
                L = scale_tril(cov(ds[j]), ad)
                dist = torch.distributions.MultivariateNormal(torch.zeros(ad), scale_tril=L)
                loss = -dist.log_prob(delta[j]).mean()
                opt_cov.zero_grad(set_to_none=True)
                loss.backward()
                opt_cov.step()
        cov.eval()

    refit()
    t0 = time.perf_counter()
    for _ in range(3):
        refit()
    refit_ms = 1e3 * (time.perf_counter() - t0) / 3
    # GEMM FLOPs of one critic update, counted as dgn-rs's `critic_update_flop` does.
    i, layers, members, k = od + ad, 3, 5, 2
    per = i * h + (layers - 1) * h * h + h
    gflop = 2e-9 * b * (members * per + members * (2 * per - i * h) + k * per)
    out = {
        "critic_update_gflop": gflop, "critic_gflop_per_s": gflop / critic_s,
        "framework": f"torch {torch.__version__}", "adam": a.adam, "target": a.target, "preset": a.preset,
        "threads": a.threads, "batch": b,
        "critic_updates_per_s": 1 / critic_s, "actor_updates_per_s": 1 / actor_s,
        "rl_train_ms": 1e3 * (5 * critic_s + actor_s), "refit_ms": refit_ms, "refit_pairs": n,
        "act_us": act_us,
    }
    if a.json:
        print(json.dumps(out))
    else:
        print(f"torch {a.preset} ({a.threads} threads, Adam {a.adam}, target {a.target}): critic {out['critic_updates_per_s']:.1f} "
              f"updates/s, actor {out['actor_updates_per_s']:.1f} updates/s, rl_train {out['rl_train_ms']:.1f} ms, "
              f"DGN refit {refit_ms:.0f} ms over {n} pairs, batch-1 act {act_us:.0f} us")


if __name__ == "__main__":
    main()
