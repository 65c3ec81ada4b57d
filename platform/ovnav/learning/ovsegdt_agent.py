"""OVSegDT as a ``TrainablePolicy``: the frozen image encoder, the network and its step cache.

Per frame (``frame_inputs``, once, stored in the rollout): the frozen encoder's features (N, Di),
the goal mask squashed to ``mask_px`` x ``mask_px`` uint8 by the deployed policy's
``squash_mask`` (max pooling: small far objects survive), the goal embedding (N, Dt) and the previous-action
token (``PolicyConfig.step_token``: with the bump, the visit and the turn codes when the network takes them), and for a
network with the
goal-depth input the goal's distance (``ovnav.policy.goal_depth``) from the frame's depth under its mask, and for
one with the free-space input the open distance per direction (``ovnav.policy.free_space``) from its depth, and for
one with the pose input the observation's ``episode_pose`` (``ovnav.nav.episode_pose``).
With predicted masks as input (``seg_target`` in the observation) the segmentation target is the
GT mask, else it is the input mask (method.md, "Segmentation head"). A network with the goal-heading head also
stores the observation's ``goal_heading`` code (``ovnav.nav.goal_heading``) as the target of its loss
(``goal_heading_loss``: cross-entropy over the steps that have one).

Acting uses ``OVSegDT.step_exact_fast`` (the window cache, answered by the KV cache while an
episode is younger than the window), which equals the chunk forward over the last ``context``
steps with true position ids: the same computation training chunks see.
"""

from pathlib import Path

import numpy as np
import torch

from ovnav.policy.config import PolicyConfig, preset
from ovnav.policy.free_space import free_space_m
from ovnav.policy.goal_depth import goal_depth_m
from ovnav.policy.image_encoder import FrozenImageEncoder, build_image_encoder
from ovnav.policy.model import OVSegDT
from ovnav.policy.navigator import squash_mask
from ovnav.policy.seg_head import seg_loss


def goal_heading_loss(logits: torch.Tensor, codes: torch.Tensor) -> torch.Tensor:
    """Mean cross-entropy of goal-heading logits (B, CODES) against codes (B,) long over the steps whose code is
    not -1 (no teacher); a zero that still depends on ``logits`` when none has one."""
    known = codes >= 0
    if not bool(known.any()):
        return 0.0 * logits.sum()
    return torch.nn.functional.cross_entropy(logits[known.to(logits.device)], codes[known].to(logits.device))


def resize_mask(mask: np.ndarray | torch.Tensor, size_px: int) -> torch.Tensor:
    """(N, H, W) 0/1 masks -> (N, size, size) uint8, exactly as the deployed policy squashes them."""
    return squash_mask(mask, size_px)


class OVSegDTAgent:
    """Wraps an ``OVSegDT`` network and its frozen image encoder for the trainer."""

    def __init__(self, config: PolicyConfig | str, encoder: FrozenImageEncoder | None = None,
                 encoder_weights: str | None = None, device: torch.device | str = "cpu"):
        self.policy_config = preset(config) if isinstance(config, str) else config.validate()
        self.preset_name = config if isinstance(config, str) else None
        self.device = torch.device(device)
        self.network = OVSegDT(self.policy_config).to(self.device).eval()
        self.encoder = encoder or build_image_encoder(
            self.policy_config.image_encoder, encoder_weights, self.policy_config.image_px,
            self.policy_config.image_regions)
        self.encoder.network.to(self.device)
        self.num_actions = self.policy_config.n_actions
        self.mask_encoder_frozen = False

    def freeze_mask_encoder(self) -> None:
        """Fine-tuning on predicted masks (method.md): the goal-mask encoder keeps its weights and its
        running normalisation statistics; call before the trainer collects the trainable parameters."""
        self.network.goal_mask_encoder.requires_grad_(False)
        self.mask_encoder_frozen = True

    def frame_inputs(self, obs: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
        cfg = self.policy_config
        inputs = {
            "image": self.encoder.features(torch.as_tensor(np.asarray(obs["rgb"])).to(self.device)).cpu(),
            "mask": resize_mask(obs["goal_mask"], cfg.mask_px),
            "text": torch.as_tensor(np.asarray(obs["goal_embedding"]), dtype=torch.float32),
            "prev_action": cfg.step_token(torch.as_tensor(np.asarray(obs["prev_action"]), dtype=torch.long),
                                          torch.as_tensor(np.asarray(obs["bumped"]), dtype=torch.long),
                                          torch.as_tensor(np.asarray(obs["visits"]), dtype=torch.long),
                                          torch.as_tensor(np.asarray(obs["turns"]), dtype=torch.long)),
        }
        if cfg.goal_depth_input:
            inputs["goal_depth_m"] = torch.from_numpy(goal_depth_m(obs["depth_m"], obs["goal_mask"]))
        if cfg.free_space_input:
            inputs["free_space_m"] = torch.from_numpy(free_space_m(obs["depth_m"]))
        if cfg.pose_input:
            inputs["pose"] = torch.as_tensor(np.asarray(obs["episode_pose"]), dtype=torch.float32)
        if "seg_target" in obs:
            inputs["seg_target"] = resize_mask(obs["seg_target"], cfg.mask_px)
        if cfg.goal_heading_head and "goal_heading" in obs:
            inputs["goal_heading"] = torch.as_tensor(np.asarray(obs["goal_heading"]), dtype=torch.long)
        return inputs

    STATE_KEYS = ("tokens", "positions", "valid", "k", "v", "kv_valid")

    def initial_state(self, num_envs: int) -> dict[str, torch.Tensor]:
        cache = (*self.network.empty_window(num_envs, self.device), *self.network.empty_kv_cache(num_envs, self.device))
        return dict(zip(self.STATE_KEYS, cache))

    @torch.no_grad()
    def act(self, inputs, episode_step, state):
        d = self.device
        fresh = (episode_step == 0).to(d)[:, None]
        cache = {**state, "valid": state["valid"] & ~fresh, "kv_valid": state["kv_valid"] & ~fresh}
        logits, values, *cache = self.network.step_exact_fast(
            inputs["image"].to(d), inputs["text"].to(d), inputs["prev_action"].to(d), inputs["mask"].to(d),
            episode_step.to(d), *(cache[k] for k in self.STATE_KEYS), **self._optional_inputs(inputs))
        return logits.cpu(), values.cpu(), dict(zip(self.STATE_KEYS, cache))

    def forward_chunks(self, inputs, position_ids, valid):
        d = self.device
        if self.mask_encoder_frozen:
            self.network.goal_mask_encoder.eval()  # no running-statistics updates during the update pass
        out = self.network(inputs["image"].to(d), inputs["text"].to(d), inputs["prev_action"].to(d),
                           inputs["mask"].to(d), position_ids.to(d), valid.to(d), with_seg=True,
                           **self._optional_inputs(inputs))
        v = valid.to(d)
        target = inputs.get("seg_target", inputs["mask"]).to(d)
        cfg = self.policy_config
        aux = {"seg": seg_loss(out.seg_logits[v], target[v], cfg.seg_points, cfg.seg_oversample, cfg.seg_importance)}
        if self.network.goal_heading_head is not None:
            aux["goal_heading"] = goal_heading_loss(self.network.goal_heading_head(out.hidden[v]),
                                                    inputs.get("goal_heading", torch.full(valid.shape, -1))[v.cpu()])
        return out.logits.cpu(), out.values.cpu(), {name: loss.cpu() for name, loss in aux.items()}

    def _optional_inputs(self, inputs: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """The network's optional keyword inputs (``goal_depth_m``, ``free_space_m``, ``pose``) that it takes, on
        its device."""
        cfg = self.policy_config
        takes = {"goal_depth_m": cfg.goal_depth_input, "free_space_m": cfg.free_space_input, "pose": cfg.pose_input}
        return {name: inputs[name].to(self.device) for name, used in takes.items() if used}

    def save_policy(self, out_dir: Path, metadata: dict, network: OVSegDT | None = None) -> Path:
        """The network (or ``network``, e.g. its weight average) as a policy checkpoint
        (``ovnav.policy.checkpoint``: safetensors + JSON).

        ``metadata`` needs ``env_steps``; ``data`` (what it was trained on) and the rest are stored as given.
        """
        from ovnav.policy.checkpoint import save_checkpoint

        extra = dict(metadata)
        steps, data = int(extra.pop("env_steps")), str(extra.pop("data", ""))
        return save_checkpoint(out_dir, network or self.network, steps=steps, data=data, **extra)
