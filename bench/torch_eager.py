#!/usr/bin/env python3
"""PyTorch eager timing of an HDC model for hdc-bench: one thread, no_grad, the same file.

Prints JSON {"network": stats, "tick": stats}: "network" times encode + E decodes of the DiT
(the part the C++ runtime replaces), "tick" the full reference streaming tick
(hdc_training.streaming.StreamingPolicy.step, which adds Python-side schedule arithmetic).
"""
import argparse
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "training"))

import torch  # noqa: E402

from hdc_training.export import load_safetensors  # noqa: E402
from hdc_training.streaming import StreamingPolicy  # noqa: E402


def stats(ms):
    ms = sorted(ms)
    q = lambda p: ms[min(len(ms) - 1, math.ceil(p * len(ms)) - 1)]  # noqa: E731
    return {"p50": q(0.5), "p99": q(0.99), "p999": q(0.999), "max": ms[-1], "mean": sum(ms) / len(ms), "n": len(ms)}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", required=True)
    ap.add_argument("--evals", type=int, default=1)
    ap.add_argument("--ticks", type=int, default=1000)
    ap.add_argument("--warmup", type=int, default=100)
    a = ap.parse_args()
    torch.set_num_threads(1)
    model, cfg = load_safetensors(a.model)
    c = model.config
    n = cfg["schedule"]["num_levels"]
    frames = [model.norm.obs_mean + model.norm.obs_std * torch.sin(0.1 * f + torch.arange(c.obs_dim).float())
              for f in range(64)]
    jump = n // (c.action_horizon * a.evals)
    with torch.no_grad():
        obs = torch.randn(1, c.obs_horizon, c.obs_dim)
        x = torch.randn(1, c.action_horizon, c.action_dim)
        levels = torch.tensor([[(i + 1) * n // c.action_horizon for i in range(c.action_horizon)]])
        net = []
        for t in range(a.warmup + a.ticks):
            t0 = time.perf_counter()
            mem = model.encode(obs)
            for e in range(a.evals):
                x = model.decode(mem, x, levels - e * jump)
            dt = (time.perf_counter() - t0) * 1e3
            if t >= a.warmup:
                net.append(dt)
        pol = StreamingPolicy.from_config(model, cfg, evals_per_tick=a.evals,
                                          generator=torch.Generator().manual_seed(0))
        pol.reset(frames[0])
        tick = []
        for t in range(a.warmup + a.ticks):
            t0 = time.perf_counter()
            pol.step(frames[t % 64])
            dt = (time.perf_counter() - t0) * 1e3
            if t >= a.warmup:
                tick.append(dt)
    print(json.dumps({"network": stats(net), "tick": stats(tick), "torch": torch.__version__,
                      "threads": torch.get_num_threads()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
