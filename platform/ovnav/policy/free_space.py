"""The free-space input: how far the view is open in each direction (``PolicyConfig.free_space_input``).

Per frame, ``free_space_m`` cuts the depth image (metres along the optical axis: the simulator's depth
pass, or the ZED X depth map on the robot) into ``COLUMNS`` vertical strips, left to right, and
returns two distances per strip:

- near: the least depth anywhere in the strip. With a level camera the floor enters the frame only
  some way ahead (1.9 m for the 1.31 m high ``ovon`` camera, 1.2 m for the ZED X at 0.8 m on the
  robot), so this is the nearest obstacle in that direction, capped by where the floor comes into view;
- horizon: the median depth of the rows at the frame's vertical centre (``HORIZON_BAND_FRACTION`` of
  its height), what lies ahead at camera height: a wall a metre away, or a door open onto a corridor.

Pixels without a depth (NaN, inf or <= 0: the ZED X reports none beyond its range) count as far.
``free_space_features`` turns the distances into the network's input, one 0/1 step per threshold
(1 when the distance is below it), so a linear layer can place a decision at any of them.

This input is a departure from the paper's OVSegDT (RGB, mask and text only), made because the
policy explores less well than its teachers, which plan on the free space they see.
"""

import numpy as np
import torch

from ovnav.errors import UserError

COLUMNS = 9
"""Vertical strips of the frame, left to right."""
HORIZON_BAND_FRACTION = 0.125
"""Height of the band of centre rows whose median depth is the strip's horizon distance, as a fraction of the frame."""
NEAR_THRESHOLDS_M = (0.5, 0.75, 1.0, 1.5)
"""Distances at which a strip's near features step from 0 to 1 (an obstacle nearer than the threshold)."""
HORIZON_THRESHOLDS_M = (1.0, 2.0, 3.0, 5.0)
"""Distances at which a strip's horizon features step from 0 to 1 (the view ends nearer than the threshold)."""
FEATURES = COLUMNS * (len(NEAR_THRESHOLDS_M) + len(HORIZON_THRESHOLDS_M))
"""Width of ``free_space_features``."""


def free_space_m(depth_m: np.ndarray) -> np.ndarray:
    """(N, H, W) or (H, W) depth in metres (NaN, inf or <= 0 = no depth) -> (N, 2, COLUMNS) float32:
    [near, horizon] distance of each strip, left to right (inf where the strip has no depth at all)."""
    depth = np.asarray(depth_m, np.float32)
    if depth.ndim == 2:
        depth = depth[None]
    if depth.ndim != 3 or depth.shape[2] < COLUMNS:
        raise UserError(f"the free-space input needs (H, W) depth images at least {COLUMNS} pixels wide, "
                        f"got shape {depth_m.shape}")
    far = np.where(np.isfinite(depth) & (depth > 0), depth, np.inf)
    height = far.shape[1]
    band = max(1, round(height * HORIZON_BAND_FRACTION))
    top = (height - band) // 2
    out = np.empty((len(far), 2, COLUMNS), np.float32)
    for i, cols in enumerate(np.array_split(np.arange(far.shape[2]), COLUMNS)):
        strip = far[:, :, cols[0]:cols[-1] + 1]
        out[:, 0, i] = strip.min(axis=(1, 2))
        out[:, 1, i] = np.median(strip[:, top:top + band].reshape(len(far), -1), axis=1)
    return out


def free_space_features(distance_m: torch.Tensor) -> torch.Tensor:
    """(*L, 2, COLUMNS) float distances in metres (``free_space_m``) -> (*L, FEATURES) float32:
    per strip, [near < 0.5, near < 0.75, near < 1.0, near < 1.5], then per strip the horizon steps, as 0/1."""
    d = distance_m.float()
    near = d[..., 0, :, None] < torch.tensor(NEAR_THRESHOLDS_M, device=d.device)  # (*L, COLUMNS, 4)
    horizon = d[..., 1, :, None] < torch.tensor(HORIZON_THRESHOLDS_M, device=d.device)
    return torch.cat([near.flatten(-2), horizon.flatten(-2)], dim=-1).float()
