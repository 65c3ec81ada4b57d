"""The pose input: the robot's position and heading in its episode's start frame (``PolicyConfig.pose_input``).

The pose is [forward_m, left_m, heading_rad] from ``ovnav.nav.episode_pose`` (Habitat's GPS and compass,
from odometry). ``pose_features`` turns it into the network's input: sin and cos of the position at each of
``WAVELENGTHS_M`` and of the heading. A bilinear form of two such vectors (what an attention score is) can
measure how far apart two steps were (cos a cos b + sin a sin b = cos(a - b)), so the transformer can tell a
place it has been from a new one.

This input is a departure from the paper's OVSegDT (RGB, mask and text only), made because the policy
searches the same rooms again when its goal is far.
"""

import torch

WAVELENGTHS_M = (1.0, 2.0, 4.0, 8.0, 16.0)
"""Periods of the position features, in metres: from a few forward steps to an apartment's size."""
FEATURES = 2 * 2 * len(WAVELENGTHS_M) + 2
"""Width of ``pose_features``: sin and cos per axis per wavelength, then cos and sin of the heading."""


def pose_features(pose: torch.Tensor) -> torch.Tensor:
    """(*L, 3) float [forward_m, left_m, heading_rad] -> (*L, FEATURES) float32: sin(2 pi p / w) for p in
    (forward, left) and w in ``WAVELENGTHS_M`` (forward's first), then the cos of the same, then cos(heading),
    sin(heading)."""
    p = pose.float()
    wavelengths = torch.tensor(WAVELENGTHS_M, device=p.device)
    phase = (2 * torch.pi * p[..., :2, None] / wavelengths).flatten(-2)  # (*L, 2 * len(WAVELENGTHS_M))
    heading = p[..., 2:3]
    return torch.cat([torch.sin(phase), torch.cos(phase), torch.cos(heading), torch.sin(heading)], dim=-1)
