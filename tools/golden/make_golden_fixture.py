#!/usr/bin/env python3
"""Golden end-to-end fixture: the WHOLE network of docs/method.md in PyTorch, small configuration
(w = 8, b = 5, f = 4, B = 3 levels, two convolutions per level, batch 3), forward, heat-map loss,
backward and 3 tf.keras-RMSprop steps (lr 1e-3), written as one safetensors file in clps' layouts.
The network itself (layouts, semantics, layer names) is tools/golden/unet4d_torch.py.

Run through tools/golden/regenerate.sh (installs PyTorch, writes tests/fixtures/...).
Usage: make_golden_fixture.py OUT.safetensors

Precision: inputs and weights are drawn as float32 values; everything is then computed in
float64 (the most accurate reference for a float32 implementation) and stored as float32. After
each update the weights are rounded to float32, so every stored state is exactly the state the
next step starts from. The RMSprop state (ms) stays float64 and is not stored.

Tensors (all F32, our layouts: docs/kernels.md):
  weights/<layer>              initial weights [kh][kw][Cin][Cout] (Glorot uniform, seeded)
  input                        observation-map patches [N][b][b][w][w][1] (>= 0, some cells 0)
  normals                      ground-truth unit normals [N][3] (n_z > 0)
  target                       100 x the Gaussian target [N][w][w]
  step{s}/loss                 [] the loss at step s = 0, 1, 2 (before that step's update)
  step{s}/output               the heat-maps [N][w][w]
  step{s}/grad_output          d loss / d output [N][w][w]
  step{s}/grad/<layer>         d loss / d weights
  step{s}/weights_after/<layer> the weights after step s's update
  step0/act/<name>             step 0's intermediate activations (forward values):
      conv{k}_obs      [N][s][s][w][w][f] (no ReLU)     conv{k}_spatial [N][s-2][s-2][w][w][f] (ReLU)
      enc{l}_pool      max-pool output                  enc{l}_conv{c}, bott_conv{c} (ReLU)
      bott_pool        max-pool output before the bottleneck
      dec{l}_tconv     (ReLU)  dec{l}_concat  [upsampled, skip]  dec{l}_conv{c} (ReLU)
      final_1x1        = step0/output
    skip 1 is conv{last}_spatial squeezed to [N][w][w][f]; skip l+1 is enc{l}_conv{last}.
Layer names: conv1_obs, conv1_spatial, conv2_obs, conv2_spatial, enc1_conv1, enc1_conv2,
enc2_conv1, enc2_conv2, bott_conv1, bott_conv2, dec3_tconv, dec3_conv1, dec3_conv2, dec2_tconv,
dec2_conv1, dec2_conv2, dec1_tconv, dec1_conv1, dec1_conv2, final_1x1 (dec3 = the deepest
decoder level, at w/4; dec1 at full resolution).
"""
import json
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import unet4d_torch as net  # noqa: E402
from make_numpy_sample import write_safetensors  # noqa: E402

SEED = 20211203
BATCH = 3
STEPS = 3
LR = 1e-3


def main():
    out_path = sys.argv[1]
    cfg = net.Config(w=8, b=5, f=4, levels=3, convs_per_level=2)
    gen = torch.Generator().manual_seed(SEED)

    weights32 = net.glorot_uniform(cfg, gen, torch.float32)
    # Observation maps: nonnegative, about 40% of the cells empty (as real maps are sparse).
    values = torch.rand((BATCH, cfg.b, cfg.b, cfg.w, cfg.w, 1), generator=gen, dtype=torch.float64)
    keep = torch.rand(values.shape, generator=gen, dtype=torch.float64) > 0.4
    input32 = (values * keep * 2.0).to(torch.float32)
    # Unit normals with n_z >= 0.3.
    normals = []
    while len(normals) < BATCH:
        x, y = (torch.rand(2, generator=gen, dtype=torch.float64) * 2 - 1).tolist()
        if x * x + y * y <= 1 - 0.09:
            normals.append([x, y, (1 - x * x - y * y) ** 0.5])
    normals32 = torch.tensor(normals, dtype=torch.float64).to(torch.float32)

    tensors = {}
    f32 = lambda t: t.detach().to(torch.float32).contiguous().numpy()
    for name, w in weights32.items():
        tensors[f"weights/{name}"] = f32(w)
    tensors["input"] = f32(input32)
    tensors["normals"] = f32(normals32)

    x = input32.double()
    normals64 = normals32.double()
    tensors["target"] = f32(net.heatmap_target(normals64, cfg.w))
    params = {k: v.double().clone().requires_grad_(True) for k, v in weights32.items()}
    opt = net.KerasRMSprop(params.values())
    losses = []
    for step in range(STEPS):
        record = {} if step == 0 else None
        out = net.forward(cfg, params, x, record)
        out.retain_grad()
        loss = net.heatmap_loss(out, normals64)
        for p in params.values():
            p.grad = None
        loss.backward()
        losses.append(loss.item())
        tensors[f"step{step}/loss"] = np.array(loss.item(), dtype=np.float32)
        tensors[f"step{step}/output"] = f32(out)
        tensors[f"step{step}/grad_output"] = f32(out.grad)
        for name, p in params.items():
            tensors[f"step{step}/grad/{name}"] = f32(p.grad)
        if record is not None:
            for name, t in record.items():
                tensors[f"step0/act/{name}"] = f32(t)
        opt.step(LR)
        with torch.no_grad():
            for name, p in params.items():
                p.copy_(p.to(torch.float32).double())  # the stored float32 state is the next step's
                tensors[f"step{step}/weights_after/{name}"] = f32(p)

    layers = [{"name": n, "kind": k, "kernel": ks, "cin": ci, "cout": co} for n, k, ks, ci, co in cfg.layers()]
    metadata = {
        "format": "clps golden fixture v1",
        "generator": "tools/golden/make_golden_fixture.py (network: tools/golden/unet4d_torch.py)",
        "config": json.dumps(cfg.as_dict()),
        "batch": str(BATCH),
        "steps": str(STEPS),
        "learning_rate": repr(LR),
        "optimizer": "tf.keras 2.x RMSprop: ms = rho*ms + (1-rho)*g^2; w -= lr*g/(sqrt(ms)+eps); ms0 = 0",
        "rho": "0.9",
        "epsilon": "1e-07",
        "heatmap": json.dumps({"sigma": 2.0, "scale": 100.0}),
        "layers": json.dumps(layers),
        "naming": "weights/<layer>, input, normals, target, step{s}/{loss,output,grad_output}, "
                  "step{s}/grad/<layer>, step{s}/weights_after/<layer>, step0/act/<activation>",
        "precision": "computed in float64 from float32 inputs and weights, stored float32",
        "seed": str(SEED),
        "torch": torch.__version__,
    }
    tmp = out_path + ".tmp"
    write_safetensors(tmp, tensors, metadata)
    os.replace(tmp, out_path)
    print(f"{out_path}: {len(tensors)} tensors, {os.path.getsize(out_path)} bytes; losses {losses}")


if __name__ == "__main__":
    main()
