"""CNN backbones in plain torch (torchvision and timm do not import here).

Both map images (N, 3, H, W) float in [0, 1] to a feature map (N, C, h, w); the model turns the h*w cells into
tokens for the [sp] spatial-pooling transformer.

- ``EfficientNetB0``: Tan & Le (2019), the paper's backbone: 224x224 -> 1280 x 7 x 7. Randomly initialised
  (no weight downloads at run time); ImageNet weights could be loaded into it by name if one has them.
- ``ImpalaCNN``: Espeholt et al. (2018) style stages (conv, max-pool /2, residual block), as VPT uses;
  cheap enough for a CPU: 128x128 -> 128 x 8 x 8.
"""
from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from .config import GrootConfig

# ImageNet statistics: EfficientNet expects normalised input.
_MEAN = (0.485, 0.456, 0.406)
_STD = (0.229, 0.224, 0.225)


class SqueezeExcite(nn.Module):
    def __init__(self, channels: int, squeezed: int):
        super().__init__()
        self.reduce = nn.Conv2d(channels, squeezed, 1)
        self.expand = nn.Conv2d(squeezed, channels, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (N, C, H, W)
        s = x.mean((2, 3), keepdim=True)
        return x * torch.sigmoid(self.expand(F.silu(self.reduce(s))))


class MBConv(nn.Module):
    """Inverted residual: 1x1 expand, depthwise kxk, squeeze-excite (ratio 0.25 of the input), 1x1 project."""

    def __init__(self, c_in: int, c_out: int, expand: int, kernel: int, stride: int):
        super().__init__()
        hidden = c_in * expand
        layers: list[nn.Module] = []
        if expand != 1:
            layers += [nn.Conv2d(c_in, hidden, 1, bias=False), nn.BatchNorm2d(hidden), nn.SiLU()]
        layers += [
            nn.Conv2d(hidden, hidden, kernel, stride, kernel // 2, groups=hidden, bias=False),
            nn.BatchNorm2d(hidden), nn.SiLU(),
            SqueezeExcite(hidden, max(1, c_in // 4)),
            nn.Conv2d(hidden, c_out, 1, bias=False), nn.BatchNorm2d(c_out),
        ]
        self.block = nn.Sequential(*layers)
        self.residual = stride == 1 and c_in == c_out

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.block(x)
        return x + y if self.residual else y


class EfficientNetB0(nn.Module):
    # (expand ratio, kernel, stride, out channels, repeats): the B0 stage table.
    STAGES = ((1, 3, 1, 16, 1), (6, 3, 2, 24, 2), (6, 5, 2, 40, 2), (6, 3, 2, 80, 3),
              (6, 5, 1, 112, 3), (6, 5, 2, 192, 4), (6, 3, 1, 320, 1))
    out_channels = 1280

    def __init__(self):
        super().__init__()
        layers: list[nn.Module] = [nn.Conv2d(3, 32, 3, 2, 1, bias=False), nn.BatchNorm2d(32), nn.SiLU()]
        c = 32
        for expand, kernel, stride, c_out, repeats in self.STAGES:
            for i in range(repeats):
                layers.append(MBConv(c, c_out, expand, kernel, stride if i == 0 else 1))
                c = c_out
        layers += [nn.Conv2d(c, self.out_channels, 1, bias=False), nn.BatchNorm2d(self.out_channels), nn.SiLU()]
        self.features = nn.Sequential(*layers)
        self.register_buffer("mean", torch.tensor(_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(_STD).view(1, 3, 1, 1), persistent=False)
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out")
                if m.bias is not None:
                    nn.init.zeros_(m.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (N, 3, 224, 224) in [0, 1] -> (N, 1280, 7, 7)
        return self.features((x - self.mean) / self.std)


class ResidualBlock(nn.Module):
    def __init__(self, c: int):
        super().__init__()
        self.conv0 = nn.Conv2d(c, c, 3, padding=1)
        self.conv1 = nn.Conv2d(c, c, 3, padding=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.conv1(F.relu(self.conv0(F.relu(x))))


class ImpalaCNN(nn.Module):
    """IMPALA-style residual CNN made cheap enough for a CPU: a patchify stem (conv k=s=``stem``), then per stage a
    strided 3x3 conv (/2, instead of IMPALA's full-resolution conv + max-pool, which costs 4x more) and a residual
    block. 128x128 with stem 4 and widths (16, 32, 64) -> 64 x 8 x 8, about 13 MMAC a frame (IMPALA/VPT-style
    stages at full resolution cost over ten times more). No normalisation layers: batch 1 == batch 8 exactly."""

    def __init__(self, widths: tuple[int, ...], stem: int = 4):
        super().__init__()
        self.stem = nn.Conv2d(3, widths[0], stem, stem)
        stages: list[nn.Module] = []
        c = widths[0]
        for w in widths[1:]:
            stages.append(nn.Sequential(nn.Conv2d(c, w, 3, 2, 1), ResidualBlock(w)))
            c = w
        self.stages = nn.Sequential(*stages)
        self.out_channels = c
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, nonlinearity="relu")
                m.weight.data.mul_(1.0 / math.sqrt(2.0))  # residual branches: keep activations bounded
                nn.init.zeros_(m.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (N, 3, H, W) in [0, 1] -> (N, C, H / (stem * 2^(k-1)), ...)
        return F.relu(self.stages(self.stem(x - 0.5)))


def build_backbone(config: GrootConfig) -> nn.Module:
    if config.backbone == "efficientnet_b0":
        return EfficientNetB0()
    return ImpalaCNN(config.cnn_widths, config.cnn_stem)


def feature_grid(config: GrootConfig) -> int:
    """Side of the feature map for the configured input size (7 for B0 at 224, 8 for the small preset at 128)."""
    if config.backbone == "efficientnet_b0":
        side = config.image_size
        for _ in range(5):
            side = (side + 1) // 2
        return side
    side = config.image_size // config.cnn_stem
    for _ in range(len(config.cnn_widths) - 1):
        side = (side + 1) // 2
    return side
