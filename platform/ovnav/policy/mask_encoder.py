"""Goal-mask encoder: a binary mask of the goal category's pixels -> one feature vector.

224x224 mask -> average pool 2 (112x112, soft coverage) -> running mean/var normalisation ->
ResNet9 with GroupNorm (stem 7x7/2 + max pool, one BasicBlock per stage, planes 32/64/128/256,
strides 1/2/2/2) -> 3x3 conv to 128 + GroupNorm + ReLU -> global average pool -> (B, 128).
About 1.5M parameters at the paper's widths.
"""

import torch
from torch import nn
from torch.nn import functional as F


class RunningMeanAndVar(nn.Module):
    """Per-channel input normalisation whose statistics track every training batch seen.

    In training mode each call first folds the batch's mean/variance into the running ones
    (parallel-variance update, exact over all samples so far), then normalises with them; in eval
    mode the statistics are fixed. They are buffers, so checkpoints carry them.
    """

    def __init__(self, channels: int, min_var: float = 1e-2) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(1, channels, 1, 1))
        self.register_buffer("var", torch.ones(1, channels, 1, 1))
        self.register_buffer("count", torch.zeros(()))
        self.min_var = min_var

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.training and x.shape[0] > 0:
            with torch.no_grad():
                n = torch.tensor(float(x.shape[0] * x.shape[2] * x.shape[3]), device=x.device)
                batch_mean = x.mean(dim=(0, 2, 3), keepdim=True)
                batch_var = x.var(dim=(0, 2, 3), keepdim=True, unbiased=False)
                total = self.count + n
                delta = batch_mean - self.mean
                m2 = self.var * self.count + batch_var * n + delta.square() * self.count * n / total
                self.mean.add_(delta * n / total)
                self.var.copy_(m2 / total)
                self.count.copy_(total)
        return (x - self.mean) / self.var.clamp_min(self.min_var).sqrt()


def group_norm(channels: int) -> nn.GroupNorm:
    """GroupNorm with channels / 2 groups (two channels per group), as in the DD-PPO ResNets."""
    return nn.GroupNorm(channels // 2, channels)


class BasicBlock(nn.Module):
    def __init__(self, in_ch: int, out_ch: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(in_ch, out_ch, 3, stride=stride, padding=1, bias=False)
        self.gn1 = group_norm(out_ch)
        self.conv2 = nn.Conv2d(out_ch, out_ch, 3, padding=1, bias=False)
        self.gn2 = group_norm(out_ch)
        self.downsample = None
        if stride != 1 or in_ch != out_ch:
            self.downsample = nn.Sequential(nn.Conv2d(in_ch, out_ch, 1, stride=stride, bias=False), group_norm(out_ch))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        skip = x if self.downsample is None else self.downsample(x)
        y = F.relu(self.gn1(self.conv1(x)))
        return F.relu(self.gn2(self.conv2(y)) + skip)


class GoalMaskEncoder(nn.Module):
    """(N, mask_px, mask_px) binary masks (float or uint8) -> (N, out_dim) float32."""

    def __init__(self, stages: tuple[int, ...] = (32, 64, 128, 256), out_dim: int = 128) -> None:
        super().__init__()
        self.normalise = RunningMeanAndVar(1)
        base = stages[0]
        self.stem = nn.Sequential(nn.Conv2d(1, base, 7, stride=2, padding=3, bias=False), group_norm(base), nn.ReLU())
        blocks, in_ch = [], base
        for i, planes in enumerate(stages):
            blocks.append(BasicBlock(in_ch, planes, stride=1 if i == 0 else 2))
            in_ch = planes
        self.blocks = nn.Sequential(*blocks)
        self.compress = nn.Sequential(nn.Conv2d(in_ch, out_dim, 3, padding=1, bias=False), group_norm(out_dim), nn.ReLU())
        self.out_dim = out_dim

    def forward(self, masks: torch.Tensor) -> torch.Tensor:
        x = masks.float().unsqueeze(1)  # (N, 1, 224, 224)
        x = F.avg_pool2d(x, 2)  # (N, 1, 112, 112)
        x = self.normalise(x)
        x = F.max_pool2d(self.stem(x), 3, stride=2, padding=1)  # (N, 32, 28, 28)
        x = self.blocks(x)  # (N, 256, 4, 4)
        x = self.compress(x)  # (N, 128, 4, 4)
        return x.mean(dim=(2, 3))  # (N, 128)
