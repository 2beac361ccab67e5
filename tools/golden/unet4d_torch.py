"""The network of docs/method.md in PyTorch, with clps' layouts and semantics (docs/kernels.md).

Shared by the golden-fixture generator (tools/golden/make_golden_fixture.py) and the PyTorch peer
benchmark (bench/peer/pytorch_peer.py), so that both run exactly the same network.

Layouts at the boundary (ours, channel-last, as stored in the fixture):
  input    [N][b][b][w][w][1]    spatial row, spatial column, map row v, map column u, channel
  normals  [N][3]
  output   [N][w][w]             the heat-map (row y = v axis, column x = u axis)
  weights  [kh][kw][Cin][Cout]   every layer (Keras' HWIO); no biases anywhere
Inside, PyTorch's NCHW is used; conversions happen at the edges.

Semantics:
  conv{k}_obs       3x3 'same' (pad 1) over (v, u), shared over the b x b positions; no ReLU
  conv{k}_spatial   3x3 'valid' over the two spatial axes, shared over the w x w cells; ReLU
  enc/bott/dec convs 3x3 'same' + ReLU; max-pool 2x2 stride 2
  dec{l}_tconv      Keras Conv2DTranspose(3, strides 2, 'same') = PyTorch ConvTranspose2d(3, stride 2,
                    padding 0) with the last row and column cropped (oy = 2 iy + ky); ReLU
  concat            the upsampled tensor's channels first, then the skip's
  final_1x1         1x1 conv f -> 1, no ReLU
  loss              mean over N*w*w of (pred - 100 M)^2, M the sigma = 2 Gaussian density at the
                    unrounded (u, v) = ((n_x + 1)(w - 1)/2, (n_y + 1)(w - 1)/2)
  optimiser         tf.keras 2.x RMSprop, momentum 0, not centred (keras optimizer_v2/rmsprop.py):
                    ms = rho ms + (1 - rho) g^2; w -= lr g / (sqrt(ms) + eps); ms starts at 0;
                    rho 0.9, eps 1e-7. (torch.optim.RMSprop has this form with other
                    defaults, alpha 0.99, eps 1e-8: written out here so the formula is explicit.)
Layer names (the lead model's and the weights file's; dec3 is the deepest decoder level):
  conv1_obs conv1_spatial conv2_obs conv2_spatial enc1_conv1 enc1_conv2 enc2_conv1 enc2_conv2
  bott_conv1 bott_conv2 dec3_tconv dec3_conv1 dec3_conv2 dec2_tconv dec2_conv1 dec2_conv2
  dec1_tconv dec1_conv1 dec1_conv2 final_1x1
"""
import math
from collections import OrderedDict

import torch
import torch.nn.functional as F


class Config:
    def __init__(self, w=48, b=5, f=16, levels=3, convs_per_level=2):
        assert b % 2 == 1 and b >= 3 and w % (1 << levels) == 0
        self.w, self.b, self.f, self.levels, self.convs_per_level = w, b, f, levels, convs_per_level

    def as_dict(self):
        return {"w": self.w, "b": self.b, "f": self.f, "levels": self.levels,
                "convs_per_level": self.convs_per_level}  # ModelConfig::toJson

    def layers(self):
        """[(name, kind, kernel, cin, cout)] in forward order (as clps::nn::ModelConfig::layers)."""
        out, f = [], self.f
        spatial, ch, k = self.b, 1, 1
        while spatial > 1:
            out.append((f"conv{k}_obs", "obs", 3, ch, f))
            out.append((f"conv{k}_spatial", "spatial", 3, f, f))
            ch, spatial, k = f, spatial - 2, k + 1
        for lvl in range(1, self.levels):
            for c in range(1, self.convs_per_level + 1):
                out.append((f"enc{lvl}_conv{c}", "conv", 3, ch if c == 1 else f << lvl, f << lvl))
            ch = f << lvl
        for c in range(1, self.convs_per_level + 1):
            out.append((f"bott_conv{c}", "conv", 3, ch if c == 1 else f << self.levels, f << self.levels))
        ch = f << self.levels
        for lvl in range(self.levels, 0, -1):
            oc = f << (lvl - 1)
            out.append((f"dec{lvl}_tconv", "tconv", 3, ch, oc))
            for c in range(1, self.convs_per_level + 1):
                out.append((f"dec{lvl}_conv{c}", "conv", 3, 2 * oc if c == 1 else oc, oc))
            ch = oc
        out.append(("final_1x1", "conv1x1", 1, ch, 1))
        return out


def glorot_uniform(cfg, generator, dtype=torch.float32):
    """Keras' GlorotUniform per layer in our [kh][kw][Cin][Cout] layout: U(-l, l),
    l = sqrt(6 / (fan_in + fan_out)), fan_in = kh kw Cin, fan_out = kh kw Cout."""
    weights = OrderedDict()
    for name, _, k, cin, cout in cfg.layers():
        limit = math.sqrt(6.0 / (k * k * cin + k * k * cout))
        u = torch.rand((k, k, cin, cout), generator=generator, dtype=torch.float64)
        weights[name] = ((u * 2 - 1) * limit).to(dtype)
    return weights


def _oihw(w):  # ours [kh][kw][Cin][Cout] -> conv2d's [Cout][Cin][kh][kw]
    return w.permute(3, 2, 0, 1)


def _iohw(w):  # ours -> conv_transpose2d's [Cin][Cout][kh][kw] (no flip)
    return w.permute(2, 3, 0, 1)


def obs_conv(x, w):
    """x [N][S1][S2][C][w][w] (NCHW per spatial position) -> same, Cout channels, 3x3 'same'."""
    n, s1, s2, c, h, wd = x.shape
    y = F.conv2d(x.reshape(n * s1 * s2, c, h, wd), _oihw(w), padding=1)
    return y.reshape(n, s1, s2, -1, h, wd)


def spatial_conv(x, w):
    """x [N][S1][S2][C][w][w] -> [N][S1-2][S2-2][Cout][w][w], 3x3 'valid' over (S1, S2)."""
    n, s1, s2, c, h, wd = x.shape
    t = x.permute(0, 4, 5, 3, 1, 2).reshape(n * h * wd, c, s1, s2)
    y = F.conv2d(t, _oihw(w))
    co = y.shape[1]
    return y.reshape(n, h, wd, co, s1 - 2, s2 - 2).permute(0, 4, 5, 3, 1, 2)


def tconv_keras_same(x, w):
    """Keras Conv2DTranspose(3, strides 2, padding 'same'): [N][C][h][w] -> [N][Cout][2h][2w]."""
    h, wd = x.shape[2], x.shape[3]
    return F.conv_transpose2d(x, _iohw(w), stride=2, padding=0)[:, :, : 2 * h, : 2 * wd]


def to_nhwc(t):  # [N][C][H][W] -> [N][H][W][C]
    return t.permute(0, 2, 3, 1)


def forward(cfg, weights, x, record=None):
    """x: ours [N][b][b][w][w][1]. Returns the heat-maps [N][w][w]. When `record` is a dict, fills
    it with every intermediate activation in OUR layouts (names in make_golden_fixture.py)."""
    def keep(name, t, layout):
        if record is not None:
            record[name] = layout(t)

    # [N][b][b][w][w][C] -> [N][b][b][C][w][w]
    h = x.permute(0, 1, 2, 5, 3, 4)
    ours4d = lambda t: t.permute(0, 1, 2, 4, 5, 3)  # back to [N][S][S][w][w][C]
    k = 1
    while h.shape[1] > 1:
        h = obs_conv(h, weights[f"conv{k}_obs"])
        keep(f"conv{k}_obs", h, ours4d)
        h = F.relu(spatial_conv(h, weights[f"conv{k}_spatial"]))
        keep(f"conv{k}_spatial", h, ours4d)
        k += 1
    h = h[:, 0, 0]  # [N][f][w][w]: skip 1
    skips = [h]
    for lvl in range(1, cfg.levels):
        h = F.max_pool2d(h, 2)
        keep(f"enc{lvl}_pool", h, to_nhwc)
        for c in range(1, cfg.convs_per_level + 1):
            h = F.relu(F.conv2d(h, _oihw(weights[f"enc{lvl}_conv{c}"]), padding=1))
            keep(f"enc{lvl}_conv{c}", h, to_nhwc)
        skips.append(h)
    h = F.max_pool2d(h, 2)
    keep("bott_pool", h, to_nhwc)
    for c in range(1, cfg.convs_per_level + 1):
        h = F.relu(F.conv2d(h, _oihw(weights[f"bott_conv{c}"]), padding=1))
        keep(f"bott_conv{c}", h, to_nhwc)
    for lvl in range(cfg.levels, 0, -1):
        h = F.relu(tconv_keras_same(h, weights[f"dec{lvl}_tconv"]))
        keep(f"dec{lvl}_tconv", h, to_nhwc)
        h = torch.cat([h, skips[lvl - 1]], dim=1)
        keep(f"dec{lvl}_concat", h, to_nhwc)
        for c in range(1, cfg.convs_per_level + 1):
            h = F.relu(F.conv2d(h, _oihw(weights[f"dec{lvl}_conv{c}"]), padding=1))
            keep(f"dec{lvl}_conv{c}", h, to_nhwc)
    out = F.conv2d(h, _oihw(weights["final_1x1"]))[:, 0]  # [N][w][w]
    keep("final_1x1", out, lambda t: t)
    return out


def heatmap_target(normals, w, sigma=2.0, scale=100.0):
    """normals [N][3] -> scale x Gaussian density [N][w][w] at the unrounded (u, v)."""
    u = (normals[:, 0] + 1) * (w - 1) / 2
    v = (normals[:, 1] + 1) * (w - 1) / 2
    grid = torch.arange(w, dtype=normals.dtype)
    dx2 = (grid[None, None, :] - u[:, None, None]) ** 2  # columns: the u axis
    dy2 = (grid[None, :, None] - v[:, None, None]) ** 2  # rows: the v axis
    return scale * torch.exp(-(dx2 + dy2) / (2 * sigma * sigma)) / (2 * math.pi * sigma * sigma)


def heatmap_loss(pred, normals, sigma=2.0, scale=100.0):
    return torch.mean((pred - heatmap_target(normals, pred.shape[-1], sigma, scale)) ** 2)


class KerasRMSprop:
    """tf.keras 2.x RMSprop (momentum 0, not centred): ms = rho ms + (1 - rho) g^2;
    w -= lr g / (sqrt(ms) + eps), ms starting at zero."""

    def __init__(self, params, rho=0.9, epsilon=1e-7):
        self.params = list(params)
        self.ms = [torch.zeros_like(p) for p in self.params]
        self.rho, self.epsilon = rho, epsilon

    @torch.no_grad()
    def step(self, lr):
        for p, ms in zip(self.params, self.ms):
            g = p.grad
            ms.mul_(self.rho).add_((1 - self.rho) * g * g)
            p.sub_(lr * g / (ms.sqrt() + self.epsilon))
