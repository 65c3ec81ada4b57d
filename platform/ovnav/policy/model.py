"""The OVSegDT policy network: one token per time step, a causal transformer, linear heads.

Per step t the token is the concatenation (method.md, "fusion: concatenation")

    [ image feature (Di) | text-goal embedding (Dt) | previous-action embedding (32) | goal-mask feature (128) ]
      frozen encoder,      precomputed per text,     7 entries (0 = start),          ResNet9-GN on the mask
                                                     (14 with ``bump_input``, x4 with
                                                     ``visit_input``, ``ovnav.nav.visits``,
                                                     x7 with ``turn_input``, ``ovnav.nav.turns``)
    -> Linear -> 512   (+ Linear(goal-depth features) with ``goal_depth_input``, ``ovnav.policy.goal_depth``)
                       (+ Linear(quadrant image features) with ``image_regions``, ``ovnav.policy.image_encoder``)
                       (+ Linear(free-space features) with ``free_space_input``, ``ovnav.policy.free_space``)
                       (+ Linear(pose features) with ``pose_input``, ``ovnav.policy.pose_input``)

then a 4-layer LLaMA transformer attends causally over the last ``context`` (100) steps, and on its
512-d output: actor Linear -> action logits (categorical), critic Linear -> value, and the auxiliary
segmentation head -> 64x64 logits of the step's goal mask (and, with ``goal_heading_head``, a Linear -> the goal
heading's 13 logits, ``ovnav.nav.goal_heading``, for training only). With ``cfg.dropout`` the image features
and each block's attention and MLP outputs are dropped out in training mode (not in the paper).

The image encoder is not a submodule: it is frozen, so its features are computed once per frame
(``ovnav.policy.image_encoder``) and passed in; the rollout buffer caches them.

Shapes: B batch (or environments), T steps per chunk, A actions, C = d_model.
"""

from dataclasses import dataclass, replace

import torch
from torch import nn

from ovnav.errors import UserError
from ovnav.nav.goal_heading import CODES as GOAL_HEADING_CODES
from ovnav.nav.turns import CODES as TURN_CODES
from ovnav.nav.visits import CODES as VISIT_CODES
from ovnav.policy import free_space, goal_depth, pose_input
from ovnav.policy.config import PolicyConfig, preset
from ovnav.policy.mask_encoder import GoalMaskEncoder
from ovnav.policy.seg_head import SegmentationHead
from ovnav.policy.transformer import CausalTransformer


@dataclass
class PolicyOutput:
    logits: torch.Tensor
    """(B, T, A) action logits."""
    values: torch.Tensor
    """(B, T) state values."""
    hidden: torch.Tensor
    """(B, T, C) transformer outputs (after the final RMSNorm)."""
    seg_logits: torch.Tensor | None
    """(B, T, 64, 64) goal-mask logits, or None when not requested."""


def attention_allowed(positions: torch.Tensor, context: int, valid: torch.Tensor | None = None,
                      segment_ids: torch.Tensor | None = None) -> torch.Tensor:
    """Which key each query may attend to: (B, T, T) bool [query, key].

    Causal by order in the chunk and limited to the last ``context`` steps (a query sees itself and
    the ``context - 1`` tokens before it), within the same segment (episode) when ``segment_ids``
    (B, T) is given, and never to padded keys (``valid`` (B, T) False) other than itself.
    """
    b, t = positions.shape
    i = torch.arange(t, device=positions.device)
    allowed = (i[None, :] <= i[:, None]) & (i[None, :] > i[:, None] - context)  # (T, T)
    allowed = allowed.expand(b, t, t)
    if segment_ids is not None:
        allowed = allowed & (segment_ids[:, :, None] == segment_ids[:, None, :])
    if valid is not None:
        allowed = allowed & (valid[:, None, :] | torch.eye(t, dtype=torch.bool, device=positions.device))
    return allowed


class OVSegDT(nn.Module):
    def __init__(self, cfg: PolicyConfig) -> None:
        super().__init__()
        self.cfg = cfg.validate()
        self.goal_mask_encoder = GoalMaskEncoder(cfg.mask_stages, cfg.mask_dim)
        self.prev_action_embedding = nn.Embedding(cfg.prev_embedding_rows, cfg.prev_action_dim)
        self.fusion = nn.Linear(cfg.token_dim, cfg.d_model)
        self.goal_depth_embedding = (nn.Linear(goal_depth.FEATURES, cfg.d_model, bias=False) if cfg.goal_depth_input
                                     else None)
        self.image_region_embedding = (nn.Linear(cfg.image_feature_dim - cfg.image_dim, cfg.d_model, bias=False)
                                       if cfg.image_regions else None)
        self.free_space_embedding = (nn.Linear(free_space.FEATURES, cfg.d_model, bias=False)
                                     if cfg.free_space_input else None)
        self.pose_embedding = (nn.Linear(pose_input.FEATURES, cfg.d_model, bias=False) if cfg.pose_input
                               else None)
        self.transformer = CausalTransformer(cfg.d_model, cfg.n_layers, cfg.n_heads, cfg.mlp_hidden,
                                             cfg.rope_base, cfg.norm_eps, cfg.dropout)
        self.image_dropout = nn.Dropout(cfg.dropout)
        self.actor = nn.Linear(cfg.d_model, cfg.n_actions)
        self.critic = nn.Linear(cfg.d_model, 1)
        self.seg_head = SegmentationHead(cfg.d_model, cfg.seg_channels)
        self.goal_heading_head = nn.Linear(cfg.d_model, GOAL_HEADING_CODES) if cfg.goal_heading_head else None
        offset = torch.zeros(cfg.n_actions)
        offset[0] = cfg.stop_logit_offset
        self.register_buffer("action_logit_offset", offset, persistent=False)  # (A,), not in the weight file
        nn.init.orthogonal_(self.actor.weight, gain=0.01)
        nn.init.zeros_(self.actor.bias)
        nn.init.orthogonal_(self.critic.weight, gain=1.0)
        nn.init.zeros_(self.critic.bias)

    def tokens(self, image_features: torch.Tensor, text: torch.Tensor, prev_action: torch.Tensor,
               goal_mask: torch.Tensor, goal_depth_m: torch.Tensor | None = None,
               free_space_m: torch.Tensor | None = None, pose: torch.Tensor | None = None) -> torch.Tensor:
        """Fuse one step's inputs; every argument has the same leading dims L (e.g. (B, T) or (N,)).

        image_features (*L, cfg.image_feature_dim) float (Di, or Di * (1 + REGIONS) with ``cfg.image_regions``:
        the pooled vector first); text (*L, Dt) float; prev_action (*L,) long tokens in
        [0, cfg.prev_embedding_rows) (``PolicyConfig.step_token``); goal_mask (*L, 224, 224) float or uint8;
        goal_depth_m (*L,) float metres, NaN = not seen (``goal_depth.goal_depth_m``), needed exactly when
        ``cfg.goal_depth_input``; free_space_m (*L, 2, free_space.COLUMNS) float metres
        (``free_space.free_space_m``), needed exactly when ``cfg.free_space_input``; pose (*L, 3) float
        [forward_m, left_m, heading_rad] in the episode's start frame (``ovnav.nav.episode_pose``), needed
        exactly when ``cfg.pose_input`` -> (*L, C).
        """
        if (goal_depth_m is None) == self.cfg.goal_depth_input:
            raise UserError("this policy takes the goal-depth input; pass goal_depth_m" if self.cfg.goal_depth_input
                            else "this policy has no goal-depth input; do not pass goal_depth_m")
        if (free_space_m is None) == self.cfg.free_space_input:
            raise UserError("this policy takes the free-space input; pass free_space_m" if self.cfg.free_space_input
                            else "this policy has no free-space input; do not pass free_space_m")
        if (pose is None) == self.cfg.pose_input:
            raise UserError("this policy takes the pose input; pass pose" if self.cfg.pose_input
                            else "this policy has no pose input; do not pass pose")
        if image_features.shape[-1] != self.cfg.image_feature_dim:
            raise UserError(f"image features are {image_features.shape[-1]}-d, but this policy takes "
                            f"{self.cfg.image_feature_dim}-d ({self.cfg.image_encoder}"
                            f"{' with region features' if self.cfg.image_regions else ''}); build the encoder with "
                            f"build_image_encoder(..., regions={self.cfg.image_regions})")
        lead = prev_action.shape
        image_features = self.image_dropout(image_features.float())
        mask_feature = self.goal_mask_encoder(goal_mask.reshape(-1, *goal_mask.shape[-2:]))  # (prod L, 128)
        di = self.cfg.image_dim
        token = torch.cat([
            image_features[..., :di],
            text.float(),
            self.prev_action_embedding(prev_action.long()),
            mask_feature.view(*lead, -1),
        ], dim=-1)  # (*L, Di + Dt + 32 + 128)
        fused = self.fusion(token)
        if self.goal_depth_embedding is not None:
            fused = fused + self.goal_depth_embedding(goal_depth.goal_depth_features(goal_depth_m))
        if self.image_region_embedding is not None:
            fused = fused + self.image_region_embedding(image_features[..., di:])
        if self.free_space_embedding is not None:
            fused = fused + self.free_space_embedding(free_space.free_space_features(free_space_m))
        if self.pose_embedding is not None:
            fused = fused + self.pose_embedding(pose_input.pose_features(pose))
        return fused

    def forward(self, image_features: torch.Tensor, text: torch.Tensor, prev_action: torch.Tensor,
                goal_mask: torch.Tensor, positions: torch.Tensor, valid: torch.Tensor | None = None,
                segment_ids: torch.Tensor | None = None, with_seg: bool = True,
                goal_depth_m: torch.Tensor | None = None, free_space_m: torch.Tensor | None = None,
                pose: torch.Tensor | None = None) -> PolicyOutput:
        """A chunk of steps at once (training, or the full-window reference of inference).

        image_features (B, T, cfg.image_feature_dim); text (B, T, Dt) or (B, Dt) (one goal per chunk); prev_action
        (B, T) long; goal_mask (B, T, 224, 224) float/uint8; positions (B, T) long, contiguous per
        episode (the trainer adds a random offset in [0, 500 - T]); valid (B, T) bool, False =
        padding; segment_ids (B, T) long, tokens attend only within their segment (episode);
        goal_depth_m (B, T) float, free_space_m (B, T, 2, COLUMNS) float and pose (B, T, 3) float (``tokens``).
        """
        b, t = prev_action.shape
        if text.dim() == 2:
            text = text[:, None, :].expand(b, t, -1)
        x = self.tokens(image_features, text, prev_action, goal_mask, goal_depth_m, free_space_m, pose)  # (B,T,C)
        allowed = attention_allowed(positions, self.cfg.context, valid, segment_ids)
        hidden = self.transformer(x, positions.long(), allowed)  # (B, T, C)
        seg = self.seg_logits(hidden) if with_seg else None
        return PolicyOutput(self.action_logits(hidden), self.critic(hidden)[..., 0], hidden, seg)

    def action_logits(self, hidden: torch.Tensor) -> torch.Tensor:
        """(*L, C) -> (*L, A): the actor, with ``cfg.stop_logit_offset`` added to STOP's logit."""
        return self.actor(hidden) + self.action_logit_offset

    def seg_logits(self, hidden: torch.Tensor) -> torch.Tensor:
        """(*L, C) -> (*L, 64, 64) goal-mask logits."""
        out = self.seg_head(hidden.reshape(-1, hidden.shape[-1]))
        return out.view(*hidden.shape[:-1], *out.shape[-2:])

    def empty_window(self, n_envs: int, device: torch.device | str = "cpu",
                     dtype: torch.dtype = torch.float32) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """An empty per-environment step cache: tokens (N, context, C), positions (N, context) long,
        valid (N, context) bool (all False)."""
        w, c = self.cfg.context, self.cfg.d_model
        return (torch.zeros(n_envs, w, c, device=device, dtype=dtype),
                torch.zeros(n_envs, w, dtype=torch.long, device=device),
                torch.zeros(n_envs, w, dtype=torch.bool, device=device))

    def step(self, image_features: torch.Tensor, text: torch.Tensor, prev_action: torch.Tensor,
             goal_mask: torch.Tensor, positions: torch.Tensor, tokens: torch.Tensor, token_positions: torch.Tensor,
             valid: torch.Tensor, goal_depth_m: torch.Tensor | None = None,
             free_space_m: torch.Tensor | None = None,
             pose: torch.Tensor | None = None) -> tuple[torch.Tensor, ...]:
        """One step for N environments; exactly the chunk forward over each one's last ``context`` steps.

        Only the new step is encoded (mask encoder + fusion: the expensive, per-step part); its
        token goes into ring slot ``position % context`` of the cache, and the transformer attends
        over the cached tokens with their true position ids, causally by position. A pure function
        of its inputs (exported to ONNX as is).

        image_features (N, cfg.image_feature_dim); text (N, Dt); prev_action (N,) long; goal_mask (N, 224, 224);
        positions (N,) long = each environment's step index in its episode; tokens, token_positions,
        valid as from ``empty_window`` (valid cleared where a new episode starts); goal_depth_m (N,), free_space_m
        (N, 2, COLUMNS) and pose (N, 3) (``tokens``).
        Returns logits (N, A), values (N,), tokens, token_positions, valid.
        """
        x = self.tokens(image_features, text, prev_action, goal_mask, goal_depth_m, free_space_m, pose)  # (N, C)
        return self.step_token(x, positions, tokens, token_positions, valid)

    def step_token(self, x: torch.Tensor, positions: torch.Tensor, tokens: torch.Tensor,
                   token_positions: torch.Tensor, valid: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """The transformer and heads part of ``step`` for an already fused token x (N, C)."""
        positions = positions.long()
        tokens, token_positions, valid = self._write_window(x, positions, tokens, token_positions, valid)
        h = self._window_hidden(positions, tokens, token_positions, valid)
        return self.action_logits(h), self.critic(h)[:, 0], tokens, token_positions, valid

    def _write_window(self, x: torch.Tensor, positions: torch.Tensor, tokens: torch.Tensor,
                      token_positions: torch.Tensor, valid: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Put token x (N, C) at ring slot ``position % W``; returns tokens, token_positions, valid."""
        window = tokens.shape[1]
        here = torch.nn.functional.one_hot(positions % window, window).bool()  # (N, W)
        tokens = torch.where(here[:, :, None], x[:, None, :], tokens)  # (N, W, C)
        token_positions = torch.where(here, positions[:, None], token_positions)  # (N, W)
        return tokens, token_positions, valid | here

    def _window_hidden(self, positions: torch.Tensor, tokens: torch.Tensor, token_positions: torch.Tensor,
                       valid: torch.Tensor) -> torch.Tensor:
        """The transformer over each window, causally by true position; (N, C) output of ``positions``."""
        window = tokens.shape[1]
        slot = torch.nn.functional.one_hot(positions % window, window)  # (N, W)
        query, key = token_positions[:, :, None], token_positions[:, None, :]
        allowed = valid[:, None, :] & (key <= query) & (key > query - self.cfg.context)  # (N, W, W)
        slots = torch.arange(window, device=tokens.device)
        allowed = allowed | (slots[:, None] == slots[None, :])  # a query always sees itself
        return self.transformer(tokens, token_positions, allowed, query=slot)[:, 0]

    def step_exact_fast(self, image_features: torch.Tensor, text: torch.Tensor, prev_action: torch.Tensor,
                        goal_mask: torch.Tensor, positions: torch.Tensor, tokens: torch.Tensor,
                        token_positions: torch.Tensor, valid: torch.Tensor, k_cache: torch.Tensor,
                        v_cache: torch.Tensor, kv_valid: torch.Tensor,
                        goal_depth_m: torch.Tensor | None = None, free_space_m: torch.Tensor | None = None,
                        pose: torch.Tensor | None = None) -> tuple[torch.Tensor, ...]:
        """``step``'s result (the window forward) at about ``step_kv``'s cost while episodes are young.

        Both caches are kept: the per-layer KV cache answers for environments whose step index is
        below ``context`` (there it equals the window exactly), and the window transformer runs
        only for the environments whose window has slid. Arguments as ``step`` followed by the
        ``empty_kv_cache`` triple (and ``goal_depth_m``, ``free_space_m``, ``pose`` as in ``step``); returns logits
        (N, A), values (N,), then the six cache tensors.
        """
        positions = positions.long()
        x = self.tokens(image_features, text, prev_action, goal_mask, goal_depth_m, free_space_m, pose)  # (N, C)
        hidden, k_cache, v_cache, kv_valid = self.transformer.step(x, positions, k_cache, v_cache, kv_valid)
        tokens, token_positions, valid = self._write_window(x, positions, tokens, token_positions, valid)
        slid = torch.nonzero(positions >= self.cfg.context)[:, 0]  # (S,)
        if slid.numel():
            window_hidden = self._window_hidden(positions[slid], tokens[slid], token_positions[slid], valid[slid])
            hidden = hidden.index_copy(0, slid, window_hidden)
        return (self.action_logits(hidden), self.critic(hidden)[:, 0], tokens, token_positions, valid,
                k_cache, v_cache, kv_valid)

    def empty_kv_cache(self, n_envs: int, device: torch.device | str = "cpu",
                       dtype: torch.dtype = torch.float32) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Zeroed KV cache: k, v (L, N, H, context, D) and valid (N, context) bool."""
        t = self.transformer
        shape = (len(t.layers), n_envs, t.n_heads, self.cfg.context, t.head_dim)
        return (torch.zeros(shape, device=device, dtype=dtype), torch.zeros(shape, device=device, dtype=dtype),
                torch.zeros(n_envs, self.cfg.context, dtype=torch.bool, device=device))

    def step_kv(self, image_features: torch.Tensor, text: torch.Tensor, prev_action: torch.Tensor,
                goal_mask: torch.Tensor, positions: torch.Tensor, k_cache: torch.Tensor, v_cache: torch.Tensor,
                valid: torch.Tensor, goal_depth_m: torch.Tensor | None = None,
                free_space_m: torch.Tensor | None = None,
                pose: torch.Tensor | None = None) -> tuple[torch.Tensor, ...]:
        """One step against a per-layer sliding-window KV cache (the usual LLM decoding cache).

        Cheaper than ``step`` (one query per layer), and identical to it for the first ``context``
        steps of an episode. Once the window slides it is *not* the chunk forward over the last
        ``context`` steps: layer >= 1 keys cached earlier carry history from before the window, so
        the receptive field grows to n_layers x (context - 1) steps, which training chunks never
        show. Arguments as ``step`` with k/v_cache, valid from ``empty_kv_cache``.
        """
        x = self.tokens(image_features, text, prev_action, goal_mask, goal_depth_m, free_space_m, pose)  # (N, C)
        hidden, k_cache, v_cache, valid = self.transformer.step(x, positions.long(), k_cache, v_cache, valid)
        return self.action_logits(hidden), self.critic(hidden)[:, 0], k_cache, v_cache, valid


def with_bump_input(model: OVSegDT) -> OVSegDT:
    """A copy of ``model`` that also takes the bump (``PolicyConfig.bump_input``) and computes the same function:
    the bumped rows of the previous-action embedding start as copies of the plain ones, so fine-tuning starts
    from the trained policy and learns what a bump changes."""
    return _with_copied_prev_action_rows(model, "bump_input", "the bump input", "--bump-input")


def with_visit_input(model: OVSegDT) -> OVSegDT:
    """A copy of ``model`` that also takes the visit code (``PolicyConfig.visit_input``) and computes the same
    function: each code's block of previous-action rows starts as a copy of the present rows, so fine-tuning starts
    from the trained policy and learns what a return changes."""
    return _with_copied_prev_action_rows(model, "visit_input", "the visit input", "--visit-input")


def with_turn_input(model: OVSegDT) -> OVSegDT:
    """A copy of ``model`` that also takes the turn code (``PolicyConfig.turn_input``) and computes the same
    function: each code's block of previous-action rows starts as a copy of the present rows, so fine-tuning starts
    from the trained policy and learns what a long spin on the spot changes."""
    return _with_copied_prev_action_rows(model, "turn_input", "the turn input", "--turn-input")


def _with_copied_prev_action_rows(model: OVSegDT, flag: str, what: str, option: str) -> OVSegDT:
    """A copy of ``model`` with the config's ``flag`` set, whose larger previous-action embedding gives every token
    of ``PolicyConfig.step_token`` the row the present network uses for it (which ignores the new input); a
    UserError when the policy already takes ``what``."""
    if getattr(model.cfg, flag):
        raise UserError(f"this policy already takes {what}; fine-tune it without {option}")
    out = OVSegDT(replace(model.cfg, **{flag: True}))
    codes = [g.flatten() for g in torch.meshgrid(torch.arange(model.cfg.prev_action_tokens), torch.arange(2),
                                                 torch.arange(VISIT_CODES), torch.arange(TURN_CODES), indexing="ij")]
    state = dict(model.state_dict())
    rows = state["prev_action_embedding.weight"]
    grown = torch.empty(out.cfg.prev_embedding_rows, rows.shape[1], dtype=rows.dtype, device=rows.device)
    grown[out.cfg.step_token(*codes).to(rows.device)] = rows[model.cfg.step_token(*codes)]
    state["prev_action_embedding.weight"] = grown
    out.load_state_dict(state)
    return out.to(rows.device)


def _with_zero_initialised_input(model: OVSegDT, flag: str, module: str, what: str, option: str) -> OVSegDT:
    """A copy of ``model`` with the config's ``flag`` set, whose new bias-free Linear ``module`` starts at zero, so
    it computes the same function; a UserError when the policy already takes ``what``."""
    if getattr(model.cfg, flag):
        raise UserError(f"this policy already takes {what}; fine-tune it without {option}")
    out = OVSegDT(replace(model.cfg, **{flag: True}))
    state = dict(model.state_dict())
    state[f"{module}.weight"] = torch.zeros_like(getattr(out, module).weight)
    out.load_state_dict(state)
    return out.to(model.fusion.weight.device)


def with_goal_depth_input(model: OVSegDT) -> OVSegDT:
    """A copy of ``model`` that also takes the goal depth (``PolicyConfig.goal_depth_input``) and computes the same
    function: its ``goal_depth_embedding`` starts at zero, so fine-tuning starts from the trained policy."""
    return _with_zero_initialised_input(model, "goal_depth_input", "goal_depth_embedding", "the goal-depth input",
                                        "--goal-depth-input")


def with_image_regions(model: OVSegDT) -> OVSegDT:
    """A copy of ``model`` that also takes the quadrant image features (``PolicyConfig.image_regions``) and computes
    the same function: its ``image_region_embedding`` starts at zero, so fine-tuning starts from the trained policy."""
    return _with_zero_initialised_input(model, "image_regions", "image_region_embedding", "the region features",
                                        "--image-regions")


def with_free_space_input(model: OVSegDT) -> OVSegDT:
    """A copy of ``model`` that also takes the free space (``PolicyConfig.free_space_input``) and computes the same
    function: its ``free_space_embedding`` starts at zero, so fine-tuning starts from the trained policy."""
    return _with_zero_initialised_input(model, "free_space_input", "free_space_embedding", "the free-space input",
                                        "--free-space-input")


def with_pose_input(model: OVSegDT) -> OVSegDT:
    """A copy of ``model`` that also takes the pose in the episode's start frame (``PolicyConfig.pose_input``) and
    computes the same function: its ``pose_embedding`` starts at zero, so fine-tuning starts from the trained
    policy."""
    return _with_zero_initialised_input(model, "pose_input", "pose_embedding", "the pose input", "--pose-input")


def with_goal_heading_head(model: OVSegDT) -> OVSegDT:
    """A copy of ``model`` with a ``goal_heading_head`` (``PolicyConfig.goal_heading_head``) at zero (every code
    equally likely until training moves it); it acts exactly as ``model`` (acting never uses the head). A UserError
    when the model already has one."""
    if model.cfg.goal_heading_head:
        raise UserError("this policy already has the goal-heading head")
    out = OVSegDT(replace(model.cfg, goal_heading_head=True))
    head = {f"goal_heading_head.{name}": torch.zeros_like(p) for name, p in out.goal_heading_head.named_parameters()}
    out.load_state_dict({**model.state_dict(), **head})
    return out.to(model.fusion.weight.device)


def build_policy(cfg: PolicyConfig | str) -> OVSegDT:
    """A randomly initialised network from a config or a preset name (``ovsegdt-siglip``, ``cpu-small`` ...)."""
    return OVSegDT(preset(cfg) if isinstance(cfg, str) else cfg)


COMPONENTS = ("goal_mask_encoder", "prev_action_embedding", "fusion", "goal_depth_embedding", "image_region_embedding",
              "free_space_embedding", "pose_embedding", "transformer", "actor", "critic", "seg_head",
              "goal_heading_head")


def parameter_counts(cfg: PolicyConfig | str) -> dict:
    """Parameters per component, counted on the meta device (nothing allocated).

    The frozen image encoder is counted from its spec; the text encoder is not part of the policy
    (its embeddings are precomputed per vocabulary word).
    """
    cfg = preset(cfg) if isinstance(cfg, str) else cfg.validate()
    from ovnav.policy.image_encoder import encoder_spec

    with torch.device("meta"):
        net = OVSegDT(cfg)
    components = {name: sum(p.numel() for p in getattr(net, name).parameters())
                  for name in COMPONENTS if getattr(net, name) is not None}
    image = encoder_spec(cfg.image_encoder).params
    trainable = sum(components.values())
    return {
        "components": {f"image_encoder ({cfg.image_encoder}, frozen)": image, **components},
        "trainable": trainable,
        "frozen": image,
        "total": trainable + image,
    }


def with_stop_logit_offset(model: OVSegDT, offset: float, arrival_stop_m: float | None = None,
                           explore_until_seen: bool | None = None, approach_seen_goal: bool | None = None) -> OVSegDT:
    """A copy of ``model`` with the same weights whose STOP logit is ``offset`` above the actor's
    (``PolicyConfig.stop_logit_offset`` set to ``offset``, replacing the model's own), whose arrival STOP is
    ``arrival_stop_m`` (``PolicyConfig.arrival_stop_m``; None: off) and whose depth explorer and approach are on or
    off (``PolicyConfig.explore_until_seen``, ``approach_seen_goal``; None: the model's own)."""
    explore = model.cfg.explore_until_seen if explore_until_seen is None else bool(explore_until_seen)
    approach = model.cfg.approach_seen_goal if approach_seen_goal is None else bool(approach_seen_goal)
    out = OVSegDT(replace(model.cfg, stop_logit_offset=float(offset), arrival_stop_m=arrival_stop_m,
                          explore_until_seen=explore, approach_seen_goal=approach))
    out.load_state_dict(model.state_dict())
    return out.to(model.fusion.weight.device).train(model.training)
