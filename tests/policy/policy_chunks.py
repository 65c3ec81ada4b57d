"""A random chunk of step inputs for the policy tests (two episodes of six steps)."""

import torch


def random_chunk(cfg, seed: int = 0) -> dict[str, torch.Tensor]:
    """``OVSegDT.forward`` keyword arguments for config ``cfg``: B = 2 chunks of T = 6 steps, seeded."""
    g = torch.Generator().manual_seed(seed)
    b, t = 2, 6
    return dict(image_features=torch.randn(b, t, cfg.image_feature_dim, generator=g),
                text=torch.randn(b, cfg.text_dim, generator=g),
                prev_action=torch.randint(0, 5, (b, t), generator=g),
                goal_mask=(torch.rand(b, t, cfg.mask_px, cfg.mask_px, generator=g) > 0.8).float(),
                positions=torch.arange(t).expand(b, -1))
