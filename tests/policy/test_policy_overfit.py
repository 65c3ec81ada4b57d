"""The network learns to reproduce teacher actions on a fixed batch (supervised, -log pi(a_teacher))."""

import dataclasses

import torch

from ovnav.policy.config import preset
from ovnav.policy.model import OVSegDT
from ovnav.policy.seg_head import seg_loss


def test_tiny_policy_overfits_teacher_actions_and_masks():
    torch.manual_seed(0)
    model = OVSegDT(dataclasses.replace(preset("tiny"), mask_px=64))  # small masks keep the test fast
    cfg = model.cfg
    b, t = 4, 12
    g = torch.Generator().manual_seed(1)
    image = torch.randn(b, t, cfg.image_dim, generator=g)
    text = torch.nn.functional.normalize(torch.randn(b, cfg.text_dim, generator=g), dim=-1)
    masks = torch.zeros(b, t, 64, 64)
    masks[:, :, 16:48, 12:36] = (torch.rand(b, t, 1, 1, generator=g) > 0.5).float()  # some empty masks
    teacher = torch.randint(0, cfg.n_actions, (b, t), generator=g)
    prev = torch.cat([torch.zeros(b, 1, dtype=torch.long), teacher[:, :-1] + 1], dim=1)
    positions = torch.randint(0, cfg.max_positions - t + 1, (b, 1), generator=g) + torch.arange(t)
    optimiser = torch.optim.Adam(model.parameters(), lr=3e-3)
    model.train()
    for _ in range(60):
        out = model(image, text, prev, masks, positions)
        action_loss = torch.nn.functional.cross_entropy(out.logits.reshape(-1, cfg.n_actions), teacher.reshape(-1))
        mask_loss = seg_loss(out.seg_logits.flatten(0, 1), masks.flatten(0, 1), cfg.seg_points,
                             generator=torch.Generator().manual_seed(0))
        optimiser.zero_grad()
        (action_loss + mask_loss).backward()
        optimiser.step()
    model.eval()
    with torch.no_grad():
        out = model(image, text, prev, masks, positions)
    accuracy = (out.logits.argmax(-1) == teacher).float().mean().item()
    assert accuracy >= 0.95
    predicted = out.seg_logits > 0
    target = torch.nn.functional.adaptive_max_pool2d(masks.flatten(0, 1)[:, None], 64)[:, 0].bool()
    assert (predicted.flatten(0, 1) == target).float().mean() > 0.9
