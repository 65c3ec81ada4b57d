"""Auxiliary segmentation head and its point-sampled Dice + BCE loss.

The head decodes the transformer's 512-d output of a step back into the goal mask of that step:
512x1x1 -> ConvTranspose 4x4 -> 4x4 -> (ConvTranspose 4/2 + GroupNorm + ReLU) x4 -> 64x64 -> 1x1
conv -> (N, 64, 64) logits. About 7M parameters at the paper's widths.

The loss follows PointRend / Mask2Former: instead of every pixel, ``n_points`` points per mask are
scored, most of them where the prediction is least certain (|logit| smallest among
``oversample * n_points`` random candidates), the rest uniformly at random. Dice uses +1 smoothing, so
an empty target with an empty prediction costs nothing and the loss applies to empty masks too.
"""

import torch
from torch import nn
from torch.nn import functional as F

from ovnav.policy.mask_encoder import group_norm


class SegmentationHead(nn.Module):
    """(N, dim) hidden states -> (N, 4 * 2**(len(channels)-1), same) mask logits."""

    def __init__(self, dim: int, channels: tuple[int, ...]) -> None:
        super().__init__()
        layers: list[nn.Module] = [nn.ConvTranspose2d(dim, channels[0], 4), group_norm(channels[0]), nn.ReLU()]
        for c_in, c_out in zip(channels[:-1], channels[1:]):
            layers += [nn.ConvTranspose2d(c_in, c_out, 4, stride=2, padding=1), group_norm(c_out), nn.ReLU()]
        layers.append(nn.Conv2d(channels[-1], 1, 1))
        self.net = nn.Sequential(*layers)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return self.net(h[:, :, None, None])[:, 0]  # (N, 64, 64)


def point_sample(maps: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
    """Bilinear values of maps (N, H, W) at points (N, P, 2) given as (x, y) in [0, 1] -> (N, P)."""
    grid = (2.0 * points - 1.0).unsqueeze(1)  # (N, 1, P, 2) in [-1, 1]
    return F.grid_sample(maps.unsqueeze(1), grid, mode="bilinear", align_corners=False)[:, 0, 0]


def uncertain_points(logits: torch.Tensor, n_points: int, oversample: float, importance: float,
                     generator: torch.Generator | None = None) -> torch.Tensor:
    """(N, H, W) logits -> (N, n_points, 2) sample points, ``importance`` of them where |logit| is smallest."""
    n = logits.shape[0]
    n_candidates = int(n_points * oversample)
    n_uncertain = int(n_points * importance)
    candidates = torch.rand(n, n_candidates, 2, device=logits.device, generator=generator)
    with torch.no_grad():
        uncertainty = -point_sample(logits.detach(), candidates).abs()  # (N, n_candidates)
    index = uncertainty.topk(n_uncertain, dim=1).indices  # (N, n_uncertain)
    chosen = torch.gather(candidates, 1, index.unsqueeze(-1).expand(-1, -1, 2))
    uniform = torch.rand(n, n_points - n_uncertain, 2, device=logits.device, generator=generator)
    return torch.cat([chosen, uniform], dim=1)


def seg_loss(logits: torch.Tensor, target: torch.Tensor, n_points: int = 12_544, oversample: float = 3.0,
             importance: float = 0.75, weights: torch.Tensor | None = None,
             generator: torch.Generator | None = None) -> torch.Tensor:
    """Dice + BCE over sampled points, averaged over masks.

    logits (N, h, w) from the head; target (N, H, W) binary (any resolution, e.g. the 224x224 input
    mask or the GT mask), float or uint8; weights (N,) optional per-mask weights (e.g. 0 for padding).
    """
    if logits.shape[0] == 0:
        return logits.sum() * 0.0
    points = uncertain_points(logits, n_points, oversample, importance, generator)
    pred = point_sample(logits, points)  # (N, P)
    truth = point_sample(target.to(logits.dtype), points)  # (N, P) in [0, 1]
    bce = F.binary_cross_entropy_with_logits(pred, truth, reduction="none").mean(dim=1)  # (N,)
    prob = pred.sigmoid()
    dice = 1.0 - (2.0 * (prob * truth).sum(1) + 1.0) / (prob.sum(1) + truth.sum(1) + 1.0)  # (N,)
    per_mask = bce + dice
    if weights is None:
        return per_mask.mean()
    weights = weights.to(per_mask.dtype)
    return (per_mask * weights).sum() / weights.sum().clamp_min(1.0)
