"""PPO's update step in PyTorch on the CPU, the twin of `xnav-bench bench learn`'s update timing.

Same work per minibatch as xnav-learn's `Learner::update`: Gaussian actor and critic MLPs with
ELU, the clipped surrogate, the clipped value loss, the entropy bonus, a global-norm gradient
clip (torch.nn.utils.clip_grad_norm_) and Adam (eps 1e-8). Prints one JSON object.

    pip install torch
    python3 bench/ppo_update.py --observations 498 --actions 12 --hidden 1024 512 256 \
        --batch 24576 --minibatches 4 --epochs 1 --threads 2
"""

import argparse
import json
import time

import torch
from torch import nn


def mlp(inputs, hidden, outputs):
    layers, size = [], inputs
    for h in hidden:
        layers += [nn.Linear(size, h), nn.ELU()]
        size = h
    layers.append(nn.Linear(size, outputs))
    return nn.Sequential(*layers)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--observations", type=int, default=498)
    p.add_argument("--actions", type=int, default=12)
    p.add_argument("--hidden", type=int, nargs="+", default=[1024, 512, 256])
    p.add_argument("--batch", type=int, default=24576)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--epochs", type=int, default=1)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    actor, critic = mlp(a.observations, a.hidden, a.actions), mlp(a.observations, a.hidden, 1)
    log_std = nn.Parameter(torch.zeros(a.actions))
    params = list(actor.parameters()) + list(critic.parameters()) + [log_std]
    optim = torch.optim.Adam(params, lr=1e-3, eps=1e-8)
    n = a.batch
    obs, act = torch.randn(n, a.observations), torch.randn(n, a.actions)
    old_logp, adv = -1.4 * a.actions + 0.1 * torch.randn(n), torch.randn(n)
    ret, old_v = torch.randn(n), torch.randn(n)
    m = n // a.minibatches

    def one_update():
        for _ in range(a.epochs):
            order = torch.randperm(n)
            for k in range(a.minibatches):
                i = order[k * m:(k + 1) * m]
                mean, v = actor(obs[i]), critic(obs[i]).squeeze(-1)
                dist = torch.distributions.Normal(mean, log_std.exp())
                logp = dist.log_prob(act[i]).sum(-1)
                ratio = torch.exp(logp - old_logp[i])
                surrogate = torch.max(-adv[i] * ratio, -adv[i] * ratio.clamp(0.8, 1.2)).mean()
                v_clip = old_v[i] + (v - old_v[i]).clamp(-0.2, 0.2)
                value = torch.max((v - ret[i]) ** 2, (v_clip - ret[i]) ** 2).mean()
                loss = surrogate + value - 0.01 * dist.entropy().sum(-1).mean()
                optim.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(params, 1.0)
                optim.step()

    one_update()  # warm-up
    times = []
    for _ in range(a.repeats):
        t = time.perf_counter()
        one_update()
        times.append(time.perf_counter() - t)
    best = min(times)
    print(json.dumps({
        "framework": "pytorch", "version": torch.__version__, "threads": a.threads,
        "observations": a.observations, "hidden": a.hidden, "batch": n, "minibatches": a.minibatches,
        "epochs": a.epochs, "update_s": best, "update_samples_per_s": n / best,
    }))


if __name__ == "__main__":
    main()
