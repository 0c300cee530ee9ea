"""Nav-ACT in PyTorch on the CPU, the twin of `xnav-bench bench policy`.

The same network as xnav-learn's `NavAct`: three linear encoders (laser 128, history 220,
proprioception 30 + goal 2) concatenated into a d-wide step embedding, learned positions over the
L_o = 4 memory steps, L_a = 6 learned queries, a norm-first transformer decoder (ReLU feed-forward,
as burn's) and a linear head to 14 unified actions. Measures one forward pass at batch 1 on one
thread, a batched forward pass on all threads, and one training step (masked MSE, Adam with
coupled weight decay 1e-3) at the training batch. Prints one JSON object.

    pip install torch
    python3 bench/policy_latency.py --laser-width 128 --history-width 64 --proprioception-width 64 \
        --layers 4 --heads 4 --feedforward 1024 --batch 64 --train-batch 256
"""

import argparse
import json
import os
import time

import torch
from torch import nn


class NavAct(nn.Module):
    def __init__(self, a):
        super().__init__()
        d = a.laser_width + a.history_width + a.proprioception_width
        self.laser = nn.Linear(128, a.laser_width)
        self.history = nn.Linear(220, a.history_width)
        self.proprioception = nn.Linear(32, a.proprioception_width)
        self.positions = nn.Parameter(torch.randn(a.observation_steps, d) * 0.02)
        self.queries = nn.Parameter(torch.randn(a.chunk_length, d) * 0.02)
        layer = nn.TransformerDecoderLayer(d, a.heads, a.feedforward, dropout=0.1, batch_first=True, norm_first=True)
        self.decoder = nn.TransformerDecoder(layer, a.layers)
        self.head = nn.Linear(d, 14)

    def forward(self, laser, history, prop):
        e = torch.cat([self.laser(laser), self.history(history), self.proprioception(prop)], dim=2)
        memory = e + self.positions[: e.shape[1]].unsqueeze(0)
        queries = self.queries.unsqueeze(0).expand(e.shape[0], -1, -1)
        return self.head(self.decoder(queries, memory))


def inputs(n, a):
    return (torch.randn(n, a.observation_steps, 128), torch.randn(n, a.observation_steps, 220), torch.randn(n, a.observation_steps, 32))


def timed(seconds, f):
    f()
    start, n = time.perf_counter(), 0
    while time.perf_counter() - start < seconds:
        f()
        n += 1
    return (time.perf_counter() - start) / n


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--laser-width", type=int, default=128)
    p.add_argument("--history-width", type=int, default=64)
    p.add_argument("--proprioception-width", type=int, default=64)
    p.add_argument("--layers", type=int, default=4)
    p.add_argument("--heads", type=int, default=4)
    p.add_argument("--feedforward", type=int, default=1024)
    p.add_argument("--observation-steps", type=int, default=4)
    p.add_argument("--chunk-length", type=int, default=6)
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--train-batch", type=int, default=256)
    p.add_argument("--seconds", type=float, default=2.0)
    a = p.parse_args()
    torch.manual_seed(0)
    model = NavAct(a)
    model.eval()
    with torch.no_grad():
        torch.set_num_threads(1)
        x1 = inputs(1, a)
        latency = timed(a.seconds, lambda: model(*x1))
        torch.set_num_threads(os.cpu_count())
        xb = inputs(a.batch, a)
        batched = timed(a.seconds, lambda: model(*xb))
    model.train()
    opt = torch.optim.Adam(model.parameters(), lr=1e-4, eps=1e-8, weight_decay=1e-3)
    xt = inputs(a.train_batch, a)
    target = torch.randn(a.train_batch, a.chunk_length, 14)
    mask = torch.ones_like(target)

    def step():
        opt.zero_grad()
        loss = (((model(*xt) - target) ** 2) * mask).sum() / mask.sum()
        loss.backward()
        opt.step()

    train = timed(a.seconds, step)
    print(json.dumps({
        "framework": f"torch {torch.__version__}",
        "parameters": sum(p.numel() for p in model.parameters()),
        "network_latency_ms_batch1": 1e3 * latency,
        "forward_per_s_batched": a.batch / batched,
        "batch": a.batch,
        "threads_batched": os.cpu_count(),
        "train_samples_per_s": a.train_batch / train,
    }))


if __name__ == "__main__":
    main()
