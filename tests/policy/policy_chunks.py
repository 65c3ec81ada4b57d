"""Random inputs for the policy tests: a chunk of step inputs (two episodes of six steps), one navigator
observation, and a navigator whose grown previous-action rows differ from the first block."""

import numpy as np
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


def navigator_observation(prev_action: int = 2, seed: int = 0) -> dict:
    """One ``NavigationPolicy.decide`` observation: a seeded random 640 x 360 frame, an empty goal mask, a unit
    384-d (MiniLM-sized) goal embedding and ``prev_action``."""
    rng = np.random.default_rng(seed)
    return {"rgb": rng.integers(0, 256, (640, 360, 3), dtype=np.uint8), "goal_mask": np.zeros((640, 360), np.uint8),
            "goal_embedding": np.full(384, 384 ** -0.5, dtype=np.float32), "prev_action": prev_action,
            "goal_text": "sofa"}


def navigator_with_grown_rows(tmp_path, grow):
    """A ``NavigationPolicy`` of the tiny network given an input by ``grow`` (``with_bump_input``,
    ``with_visit_input``), its previous-action rows past the first 7 shifted by 3 so the new input matters."""
    from ovnav.policy.checkpoint import load_navigation_policy, save_checkpoint
    from ovnav.policy.model import build_policy

    torch.manual_seed(0)
    model = grow(build_policy("tiny"))
    with torch.no_grad():
        model.prev_action_embedding.weight[7:] += 3.0
    return load_navigation_policy(save_checkpoint(tmp_path / "ckpt", model, steps=0), seed=0)
