"""xnav's exported policies in PyTorch (and onnxruntime), from `xnav-bench export`.

    python3 python/xnav_policy.py --check DIR            # PyTorch against DIR/sample.json
    python3 python/xnav_policy.py --check DIR --onnx     # onnxruntime against it

Each prints one JSON object with `max_abs_diff` and exits non-zero above its tolerance
(1e-5 for PyTorch, 1e-4 for onnxruntime).

In code:

    policy = load("exported/xnav")            # a torch.nn.Module; config in policy.config
    runner = Runner(policy, kind="wheeled")    # the observation window and the chunk strategy
    action = runner.act(observation)           # one raw unified observation -> 14-d action

The formats: `model.safetensors` holds PyTorch-named float32 tensors (a Linear weight is
[out, in]); `config.json` says what the inputs hold, how actions become commands, the
normaliser, the window, the chunk strategy and the control period (docs/deployment.md).
"""

import argparse
import json
import math
import struct
import sys
from collections import deque
from pathlib import Path

try:
    import torch
    from torch import nn
    from torch.nn import functional as F

    _Module = nn.Module
except ImportError:  # `--check --onnx` needs only numpy and onnxruntime
    torch = nn = F = None
    _Module = object


def load_safetensors(path):
    """The tensors of a safetensors file, by name (float32 only, as xnav writes them)."""
    data = Path(path).read_bytes()
    (length,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + length])
    base = 8 + length
    tensors = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        if info["dtype"] != "F32":
            raise ValueError(f"{path}: {name} is {info['dtype']}, not F32")
        start, end = info["data_offsets"]
        values = torch.frombuffer(bytearray(data[base + start : base + end]), dtype=torch.float32)
        tensors[name] = values.reshape(info["shape"]).clone()
    return tensors


class ExpertMlp(_Module):
    """A Stage-1 expert: the normaliser, then rsl_rl's actor (Linear, ELU, ..., Linear)."""

    def __init__(self, config):
        super().__init__()
        self.config = config
        net = config["network"]
        sizes = [net["observation_size"], *net["hidden"], net["action_size"]]
        layers = []
        for i, (a, b) in enumerate(zip(sizes, sizes[1:])):
            layers.append(nn.Linear(a, b))
            if i + 2 < len(sizes):
                layers.append(nn.ELU())
        self.actor = nn.Sequential(*layers)
        norm = config["normalizer"]
        self.normalize = norm is not None
        if self.normalize:
            # xnav normalises in float64 and then narrows; so does this module.
            self.register_buffer("obs_mean", torch.tensor(norm["mean"], dtype=torch.float64), persistent=False)
            self.register_buffer("obs_scale", torch.tensor(norm["scale"], dtype=torch.float64), persistent=False)
            self.clip = float(norm["clip"])

    def load_state(self, tensors):
        own = {k: v for k, v in tensors.items() if k.startswith("actor.")}
        self.load_state_dict(own, strict=True)

    def forward(self, obs):
        x = obs
        if self.normalize:
            x = ((x.double() - self.obs_mean) * self.obs_scale).clamp(-self.clip, self.clip).float()
        return self.actor(x)


class Attention(_Module):
    """burn's multi-head attention: heads of d_k, scores / sqrt(d_k), softmax over the keys."""

    def __init__(self, d, heads):
        super().__init__()
        self.query, self.key, self.value, self.output = (nn.Linear(d, d) for _ in range(4))
        self.heads, self.d_k = heads, d // heads

    def forward(self, q, k, v):
        b, lq, d = q.shape
        split = lambda x, layer: layer(x).reshape(b, x.shape[1], self.heads, self.d_k).transpose(1, 2)
        scores = split(q, self.query) @ split(k, self.key).transpose(-1, -2)
        weights = torch.softmax(scores / math.sqrt(self.d_k), dim=-1)
        context = (weights @ split(v, self.value)).transpose(1, 2).reshape(b, lq, d)
        return self.output(context)


class FeedForward(_Module):
    def __init__(self, d, hidden):
        super().__init__()
        self.linear_inner, self.linear_outer = nn.Linear(d, hidden), nn.Linear(hidden, d)

    def forward(self, x):
        return self.linear_outer(F.gelu(self.linear_inner(x)))


class DecoderLayer(_Module):
    def __init__(self, d, heads, hidden):
        super().__init__()
        self.self_attn, self.cross_attn = Attention(d, heads), Attention(d, heads)
        self.pwff = FeedForward(d, hidden)
        self.norm_1, self.norm_2, self.norm_3 = (nn.LayerNorm(d, eps=1e-5) for _ in range(3))


def prenorm_decoder(layers, y, memory):
    """burn's pre-norm transformer decoder without masks: self-attention on norm 3,
    cross-attention on norm 1, the feed-forward block on norm 2, each added to its input."""
    for layer in layers:
        r = layer.norm_3(y)
        y = y + layer.self_attn(r, r, r)
        r = layer.norm_1(y)
        y = y + layer.cross_attn(r, memory, memory)
        y = y + layer.pwff(layer.norm_2(y))
    return y


class NavAct(_Module):
    """Nav-ACT (X-Nav, its variants, BCT): `obs` [B, L_o, W] raw unified observations, oldest
    first -> the de-standardised chunk [B, L_a, 14]."""

    def __init__(self, config):
        super().__init__()
        self.config = config
        s = config["network"]["shape"]
        d = s["laser_width"] + s["history_width"] + s["proprioception_width"]
        self.style = s.get("style", "PreNorm")
        self.laser = nn.Linear(s["laser"], s["laser_width"])
        self.history = nn.Linear(s["history"], s["history_width"])
        self.proprioception = nn.Linear(s["proprioception"] + s["goal"], s["proprioception_width"])
        self.memory_positions = nn.Parameter(torch.zeros(s["observation_steps"], d))
        self.queries = nn.Parameter(torch.zeros(s["chunk_length"], d))
        self.decoder = nn.Module()
        self.decoder.layers = nn.ModuleList(DecoderLayer(d, s["heads"], s["feedforward"]) for _ in range(s["layers"]))
        self.head = nn.Linear(d, s["actions"])
        self._buffers_and_slices(config)

    def _buffers_and_slices(self, config):
        norm = config["normalizer"]
        for name, values in [
            ("observation_mean", norm["observation"]["mean"]),
            ("observation_std", norm["observation"]["std"]),
            ("action_mean", norm["action"]["mean"]),
            ("action_std", norm["action"]["std"]),
        ]:
            self.register_buffer(name, torch.tensor(values, dtype=torch.float32))
        slices = {x["name"]: (x["start"], x["start"] + x["len"]) for x in config["observation"]["slices"]}
        inputs = config["observation"]["encoder_inputs"]
        self.laser_slice, self.history_slice = slices[inputs["laser"]], slices[inputs["history"]]
        self.proprioception_slices = [slices[name] for name in inputs["proprioception"]]

    def load_state(self, tensors):
        self.load_state_dict(tensors, strict=True)

    def forward(self, obs):
        x = (obs - self.observation_mean) / self.observation_std
        part = lambda s: x[..., s[0] : s[1]]
        embedding = torch.cat(
            [
                self.laser(part(self.laser_slice)),
                self.history(part(self.history_slice)),
                self.proprioception(torch.cat([part(s) for s in self.proprioception_slices], dim=-1)),
            ],
            dim=-1,
        )
        positions = self.memory_positions[: obs.shape[1]].unsqueeze(0)
        queries = self.queries.unsqueeze(0).expand(obs.shape[0], -1, -1)
        if self.style == "PreNorm":
            y = prenorm_decoder(self.decoder.layers, queries, embedding + positions)
        else:
            # ACT's post-norm decoder: queries in every layer, positions on the keys.
            keys, y = embedding + positions, torch.zeros_like(queries)
            for layer in self.decoder.layers:
                q = y + queries
                y = layer.norm_1(y + layer.self_attn(q, q, y))
                y = layer.norm_2(y + layer.cross_attn(y + queries, keys, embedding))
                y = layer.norm_3(y + layer.pwff(y))
        return self.head(y) * self.action_std + self.action_mean


class Bc(NavAct):
    """BC: the three encoders on the newest observation of the window, ReLU layers, one action
    [B, 1, 14]. Its slices, normaliser and encoders are Nav-ACT's; it has no decoder."""

    def __init__(self, config):
        _Module.__init__(self)
        self.config = config
        s = config["network"]["shape"]
        self.laser = nn.Linear(s["laser"], s["laser_width"])
        self.history = nn.Linear(s["history"], s["history_width"])
        self.proprioception = nn.Linear(s["proprioception"] + s["goal"], s["proprioception_width"])
        widths = [s["laser_width"] + s["history_width"] + s["proprioception_width"], *config["network"]["hidden"]]
        self.hidden = nn.ModuleList(nn.Linear(a, b) for a, b in zip(widths, widths[1:]))
        self.head = nn.Linear(widths[-1], s["actions"])
        NavAct._buffers_and_slices(self, config)

    def forward(self, obs):
        x = ((obs - self.observation_mean) / self.observation_std)[:, -1:, :]
        part = lambda s: x[..., s[0] : s[1]]
        y = torch.cat(
            [
                self.laser(part(self.laser_slice)),
                self.history(part(self.history_slice)),
                self.proprioception(torch.cat([part(s) for s in self.proprioception_slices], dim=-1)),
            ],
            dim=-1,
        )
        for layer in self.hidden:
            y = torch.relu(layer(y))
        return self.head(y) * self.action_std + self.action_mean


class Denoiser(_Module):
    """Diffusion Policy's denoiser D(x; sigma) (EDM preconditioning): noisy-chunk tokens with the
    noise level cross-attend to the encoders' memory through a pre-norm decoder."""

    def __init__(self, shape, edm):
        super().__init__()
        s = shape
        d = s["laser_width"] + s["history_width"] + s["proprioception_width"]
        self.sigma_data = edm["sigma_data"]
        self.laser = nn.Linear(s["laser"], s["laser_width"])
        self.history = nn.Linear(s["history"], s["history_width"])
        self.proprioception = nn.Linear(s["proprioception"] + s["goal"], s["proprioception_width"])
        self.memory_positions = nn.Parameter(torch.zeros(s["observation_steps"], d))
        self.action_in = nn.Linear(s["actions"], d)
        self.action_positions = nn.Parameter(torch.zeros(s["chunk_length"], d))
        self.noise_in = nn.Linear(1, d)
        self.decoder = nn.Module()
        self.decoder.layers = nn.ModuleList(DecoderLayer(d, s["heads"], s["feedforward"]) for _ in range(s["layers"]))
        self.head = nn.Linear(d, s["actions"])

    def memory(self, laser, history, proprioception_goal):
        embedding = torch.cat(
            [self.laser(laser), self.history(history), self.proprioception(proprioception_goal)], dim=-1
        )
        return embedding + self.memory_positions[: laser.shape[1]].unsqueeze(0)

    def forward(self, memory, x, sigma, extra=None):
        """D(x; sigma) for float32 x [B, L_a, 14]; the coefficients in float64, then narrowed."""
        total = sigma * sigma + self.sigma_data * self.sigma_data
        c = lambda v: torch.tensor(v, dtype=torch.float32)
        c_skip, c_out = c(self.sigma_data**2 / total), c(sigma * self.sigma_data / math.sqrt(total))
        c_in, c_noise = c(1.0 / math.sqrt(total)), c([[[0.25 * math.log(sigma)]]])
        tokens = self.action_in(x * c_in) + self.action_positions[: x.shape[1]].unsqueeze(0) + self.noise_in(c_noise)
        if extra is not None:
            tokens = tokens + extra
        f = self.head(prenorm_decoder(self.decoder.layers, tokens, memory))
        return x * c_skip + f * c_out


class DiffusionPolicy(_Module):
    """Diffusion Policy: `obs` [B, L_o, W] and standard-normal `noise` [B, L_a, 14] -> the
    de-standardised chunk, by the sampler of `config["sampling"]` (the state in float64)."""

    def __init__(self, config):
        super().__init__()
        self.config = config
        sampling = config["sampling"]
        self.sigmas, self.solver = sampling["sigmas"], sampling.get("solver")
        self.sigma_max = sampling["edm"]["sigma_max"]
        self.denoiser = Denoiser(config["network"]["shape"], sampling["edm"])
        NavAct._buffers_and_slices(self, config)

    def load_state(self, tensors):
        # The file names the denoiser's parameters as DpNet does, without this module's prefix.
        named = {k if k in NORMALISER else f"denoiser.{k}": v for k, v in tensors.items()}
        self.load_state_dict(named, strict=True)

    def memory(self, obs):
        x = (obs - self.observation_mean) / self.observation_std
        part = lambda s: x[..., s[0] : s[1]]
        prop = torch.cat([part(s) for s in self.proprioception_slices], dim=-1)
        return self.denoiser.memory(part(self.laser_slice), part(self.history_slice), prop)

    def forward(self, obs, noise):
        memory = self.memory(obs)
        denoise = lambda x, sigma: self.denoiser(memory, x.float(), sigma).double()
        x = noise.double() * self.sigma_max
        for s, nxt in zip(self.sigmas, self.sigmas[1:]):
            k = (x - denoise(x, s)) / s
            e = x + (nxt - s) * k
            if self.solver == "Heun" and nxt > 0:
                x = x + (nxt - s) * 0.5 * (k + (e - denoise(e, nxt)) / nxt)
            else:
                x = e
        return x.float() * self.action_std + self.action_mean


class ConsistencyPolicy(DiffusionPolicy):
    """Consistency Policy: jumps G(x, t, s) = (s/t) x + (1 - s/t) g(x, t, s) from
    x = sigma_max * noise, g the denoiser told the level s/t it jumps to (float32 throughout)."""

    def __init__(self, config):
        super().__init__(config)
        d = self.denoiser.noise_in.out_features
        self.level_hidden, self.target_level = nn.Linear(1, d), nn.Linear(d, d)

    def load_state(self, tensors):
        self.load_state_dict(tensors, strict=True)

    def forward(self, obs, noise):
        memory = self.memory(obs)
        x = (noise.double() * self.sigma_max).float()
        for t, s in zip(self.sigmas, self.sigmas[1:]):
            ratio = s / t
            keep = torch.tensor(ratio, dtype=torch.float32)
            extra = self.target_level(F.silu(self.level_hidden(torch.tensor([[[ratio]]], dtype=torch.float32))))
            x = x * keep + self.denoiser(memory, x, t, extra) * (1 - keep)
        return x * self.action_std + self.action_mean


NORMALISER = {"observation_mean", "observation_std", "action_mean", "action_std"}


def load(directory):
    """The exported policy in `directory` as a torch module in eval mode."""
    directory = Path(directory)
    config = json.loads((directory / "config.json").read_text())
    kinds = {
        "mlp": ExpertMlp,
        "navact": NavAct,
        "bc": Bc,
        "diffusion": DiffusionPolicy,
        "consistency": ConsistencyPolicy,
    }
    module = kinds[config["network"]["type"]](config)
    module.load_state(load_safetensors(directory / "model.safetensors"))
    return module.eval()


class Runner:
    """One robot's episode with a chunking student: keeps the observation window and applies the
    config's chunk strategy (eq. 12's temporal ensemble for wheeled robots by default)."""

    def __init__(self, policy, kind):
        self.policy, self.kind = policy, kind
        self.config = policy.config
        self.mask = torch.tensor(self.config["action"]["mask"][kind], dtype=torch.bool)
        self.reset()

    def reset(self):
        self.window, self.chunks, self.pending, self.step = deque(), [], deque(), 0

    def act(self, observation):
        with torch.no_grad():
            return self._act(observation)

    def _act(self, observation):
        lo, la = self.config["window"], self.config["chunk_length"]
        obs = torch.as_tensor(observation, dtype=torch.float32)
        while len(self.window) < lo:
            self.window.append(obs)
        self.window.append(obs)
        self.window.popleft()
        inference = self.config["inference"]
        strategy = inference[self.kind]
        if strategy != "ExecuteChunk" or not self.pending:
            window = torch.stack(list(self.window)).unsqueeze(0)
            if "noise" in self.config["inputs"]:
                chunk = self.policy(window, torch.randn(1, la, self.mask.shape[0]))[0]
            else:
                chunk = self.policy(window)[0]
            if strategy == "ExecuteChunk":
                self.pending.extend(chunk[: max(1, min(inference["executed_steps"], la))])
            elif strategy == "FirstAction":
                self.chunks = [(self.step, chunk)]
            else:
                self.chunks.append((self.step, chunk))
                self.chunks = [(t, c) for t, c in self.chunks if t + la > self.step]
        if strategy == "ExecuteChunk":
            action = self.pending.popleft()
        elif strategy == "FirstAction":
            action = self.chunks[-1][1][0]
        else:
            live = [(t, c) for t, c in self.chunks if self.step < t + la]
            weights = torch.tensor([math.exp(-inference["temporal_ensemble_k"] * i) for i in range(len(live))])
            weights = (weights / weights.sum()).double()
            action = sum(w * c[self.step - t].double() for w, (t, c) in zip(weights, live)).float()
        self.step += 1
        return torch.where(self.mask, action, torch.zeros_like(action))


def check(directory, runtime):
    directory = Path(directory)
    sample = json.loads((directory / "sample.json").read_text())
    config = json.loads((directory / "config.json").read_text())
    if runtime == "onnx":
        import numpy as np
        import onnxruntime

        expected = np.asarray(sample["actions"], dtype=np.float32)
        session = onnxruntime.InferenceSession(str(directory / "model.onnx"), providers=["CPUExecutionProvider"])
        feed = {name: np.asarray(values, dtype=np.float32) for name, values in sample["inputs"].items()}
        diff = float(np.abs(session.run(["actions"], feed)[0] - expected).max())
        tolerance = 1e-4
    else:
        expected = torch.tensor(sample["actions"], dtype=torch.float32)
        inputs = {name: torch.tensor(values, dtype=torch.float32) for name, values in sample["inputs"].items()}
        with torch.no_grad():
            got = load(directory)(**inputs)
        diff = float((got - expected).abs().max())
        tolerance = 1e-5
    report = {
        "method": config["method"],
        "runtime": runtime,
        "samples": len(sample["actions"]),
        "max_abs_diff": diff,
        "tolerance": tolerance,
        "ok": diff <= tolerance,
    }
    print(json.dumps(report))
    return 0 if diff <= tolerance else 1


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", metavar="DIR", required=True, help="an `xnav-bench export` folder")
    parser.add_argument("--onnx", action="store_true", help="check model.onnx with onnxruntime instead of PyTorch")
    args = parser.parse_args()
    sys.exit(check(args.check, "onnx" if args.onnx else "torch"))
