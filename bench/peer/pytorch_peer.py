#!/usr/bin/env python3
"""PyTorch peer benchmark: the default network of docs/method.md (w = 48, b = 5, f = 16, B = 3)
in PyTorch on the CPU, the same layouts and semantics as clps (the network is
tools/golden/unet4d_torch.py, shared with the golden fixture), printing JSON:

  train_samples_per_s      forward, heat-map loss, backward, tf.keras RMSprop step, at --batch (128)
  forward_samples_per_s    forward only (no autograd), at --batch
  per_patch_samples_per_s  inference one sample at a time, as the authors' code evaluates patches

Run through bench/peer/run_peer.sh (installs PyTorch). Timings: one warm-up, then repetitions
until --seconds have passed (at least --min-reps); the median is reported with min and max.
"""
import argparse
import json
import os
import platform
import statistics
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "golden"))
import unet4d_torch as net  # noqa: E402


def timed(fn, seconds, min_reps):
    fn()  # warm-up
    samples, start = [], time.perf_counter()
    while len(samples) < min_reps or time.perf_counter() - start < seconds:
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return {"median_s": statistics.median(samples), "min_s": min(samples), "max_s": max(samples), "reps": len(samples)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--w", type=int, default=48)
    ap.add_argument("--b", type=int, default=5)
    ap.add_argument("--f", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=20.0, help="minimum time per measurement")
    ap.add_argument("--min-reps", type=int, default=3)
    ap.add_argument("--skip-train", action="store_true")
    args = ap.parse_args()

    torch.set_num_threads(args.threads)
    cfg = net.Config(w=args.w, b=args.b, f=args.f)
    gen = torch.Generator().manual_seed(1)
    weights = {k: v.requires_grad_(True) for k, v in net.glorot_uniform(cfg, gen).items()}
    opt = net.KerasRMSprop(weights.values())

    def batch_of(n):
        shape = (n, cfg.b, cfg.b, cfg.w, cfg.w, 1)
        x = torch.rand(shape, generator=gen) * (torch.rand(shape, generator=gen) > 0.4)
        xy = torch.rand((n, 2), generator=gen) * 1.2 - 0.6
        normals = torch.cat([xy, torch.sqrt(1 - (xy ** 2).sum(1, keepdim=True))], 1)
        return x.contiguous(), normals

    x, normals = batch_of(args.batch)
    result = {"benchmark": "pytorch_peer", "torch": torch.__version__, "threads": torch.get_num_threads(),
              "machine": platform.processor() or platform.machine(), "config": cfg.as_dict(), "batch": args.batch,
              "parameters": sum(v.numel() for v in weights.values())}

    if not args.skip_train:
        last_loss = []

        def train_step():
            for p in weights.values():
                p.grad = None
            loss = net.heatmap_loss(net.forward(cfg, weights, x), normals)
            loss.backward()
            opt.step(1e-3)
            last_loss.append(loss.item())

        t = timed(train_step, args.seconds, args.min_reps)
        result["train"] = t
        result["train_samples_per_s"] = args.batch / t["median_s"]
        result["train_loss_first_last"] = [last_loss[0], last_loss[-1]]
        print(f"train: {result['train_samples_per_s']:.2f} samples/s", file=sys.stderr)

    with torch.no_grad():
        t = timed(lambda: net.forward(cfg, weights, x), args.seconds, args.min_reps)
        result["forward"] = t
        result["forward_samples_per_s"] = args.batch / t["median_s"]
        print(f"forward: {result['forward_samples_per_s']:.2f} samples/s", file=sys.stderr)

        one = [x[i:i + 1].clone() for i in range(min(args.batch, 64))]
        count = [0]

        def per_patch():  # 16 patches, one forward each
            for k in range(16):
                net.forward(cfg, weights, one[(count[0] + k) % len(one)])
            count[0] += 16

        t = timed(per_patch, args.seconds, args.min_reps)
        result["per_patch"] = t
        result["per_patch_samples_per_s"] = 16 / t["median_s"]
        print(f"per patch: {result['per_patch_samples_per_s']:.2f} samples/s", file=sys.stderr)

    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
