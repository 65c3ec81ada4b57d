"""The goal-depth input: how far ahead the nearest visible part of the goal is (``PolicyConfig.goal_depth_input``).

Per frame, ``goal_depth_m`` takes the depth image (metres along the optical axis: the simulator's
depth pass, or the ZED X depth map on the robot) under the goal mask and returns its
``NEAR_PERCENTILE`` percentile, a distance that a few stray mask or depth pixels cannot pull in;
NaN when the mask shows nothing with a valid depth. ``goal_depth_features`` turns it into the
network's input: a "seen with a depth" flag and one step per threshold of ``THRESHOLDS_M``
(1 when the goal is nearer than it), so a linear layer can place a decision at any of those
distances. A success needs the robot within 0.25 m of a viewpoint, and viewpoints lie up to 1 m
from the object, so the thresholds are dense around 1 m.

This input is a departure from the paper's OVSegDT (RGB, mask and text only), made because the
policy's failures at the goal are STOPs 0.3-3 m short of the success region.
"""

import numpy as np
import torch

from ovnav.errors import UserError

THRESHOLDS_M = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 4.0)
"""Distances at which the goal-depth features step from 0 to 1 (goal nearer than the threshold)."""
FEATURES = 1 + len(THRESHOLDS_M)
"""Width of ``goal_depth_features``: the flag, then one step per threshold."""
NEAR_PERCENTILE = 10.0
"""Percentile of the depths under the mask taken as the goal's distance."""


def goal_depth_m(depth_m: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(N, H, W) or (H, W) depth in metres (NaN, inf or <= 0 = no depth) and 0/1 goal masks of the same
    shape -> (N,) float32 distance to the goal's near side in metres, NaN where the mask shows no valid depth."""
    depth, goal = np.asarray(depth_m, np.float32), np.asarray(mask)
    if depth.shape != goal.shape:
        raise UserError(f"the depth image has shape {depth.shape} but the goal mask {goal.shape}; the goal-depth "
                        "input needs depth registered to the camera image (same size), e.g. the ZED X depth "
                        "map at the image resolution")
    if depth.ndim == 2:
        depth, goal = depth[None], goal[None]
    out = np.full(len(depth), np.nan, np.float32)
    for i, (d, m) in enumerate(zip(depth, goal)):
        values = d[m > 0]
        values = values[np.isfinite(values) & (values > 0)]
        if values.size:
            out[i] = np.percentile(values, NEAR_PERCENTILE)
    return out


def goal_depth_features(distance_m: torch.Tensor) -> torch.Tensor:
    """(*L,) float goal distances in metres (NaN = not seen) -> (*L, FEATURES) float32:
    [finite, d < 0.5, d < 0.75, ..., d < 4.0] as 0/1."""
    d = distance_m.float()[..., None]
    thresholds = torch.tensor(THRESHOLDS_M, dtype=torch.float32, device=d.device)
    return torch.cat([torch.isfinite(d), d < thresholds], dim=-1).float()
