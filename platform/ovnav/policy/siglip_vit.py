"""The SigLIP ViT-B/16 vision tower at 256 px (``vit_base_patch16_siglip_256``, WebLI), the paper's
frozen image encoder: 92.9M parameters, 768-d pooled output from the attention-pooling (MAP) head.

Architecture: 16x16 patches -> 256 tokens + learned position embeddings (no class token) -> 12
pre-norm blocks (LayerNorm eps 1e-6, 12 heads, MLP 3072, tanh-GELU) -> LayerNorm -> MAP head: one
learned latent query attends over the tokens, then ``x + MLP(LN(x))``.

Weights are never downloaded: ``load_siglip_vision(path)`` reads a local ``.safetensors`` file (or a
directory holding ``model.safetensors``) in either of two layouts, detected from the keys:

- timm (``patch_embed.proj.weight``, ``blocks.N.attn.qkv.weight``, ``attn_pool.latent`` ...), as in
  the hub repo ``timm/vit_base_patch16_siglip_256.webli``;
- Hugging Face transformers (``vision_model.embeddings.patch_embedding.weight`` ...), as in
  ``google/siglip-base-patch16-256`` (the same directory then serves the SigLIP text encoder).

Input: (B, 3, 256, 256) RGB scaled to [-1, 1]. Output: (B, 768).
"""

from dataclasses import dataclass
from pathlib import Path

import torch
from torch import nn
from torch.nn import functional as F

from ovnav.errors import UserError


HF_PATCH_KEY = "embeddings.patch_embedding.weight"


@dataclass(frozen=True)
class ViTConfig:
    image_px: int = 256
    patch_px: int = 16
    width: int = 768
    depth: int = 12
    heads: int = 12
    mlp: int = 3072
    ln_eps: float = 1e-6


class Mlp(nn.Module):
    def __init__(self, width: int, hidden: int) -> None:
        super().__init__()
        self.fc1 = nn.Linear(width, hidden)
        self.fc2 = nn.Linear(hidden, width)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc2(F.gelu(self.fc1(x), approximate="tanh"))


class Attention(nn.Module):
    def __init__(self, width: int, heads: int) -> None:
        super().__init__()
        self.heads = heads
        self.qkv = nn.Linear(width, 3 * width)
        self.proj = nn.Linear(width, width)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, n, c = x.shape
        q, k, v = self.qkv(x).view(b, n, 3, self.heads, c // self.heads).permute(2, 0, 3, 1, 4)
        y = F.scaled_dot_product_attention(q, k, v)  # (B, heads, N, head_dim)
        return self.proj(y.transpose(1, 2).reshape(b, n, c))


class Block(nn.Module):
    def __init__(self, cfg: ViTConfig) -> None:
        super().__init__()
        self.norm1 = nn.LayerNorm(cfg.width, eps=cfg.ln_eps)
        self.attn = Attention(cfg.width, cfg.heads)
        self.norm2 = nn.LayerNorm(cfg.width, eps=cfg.ln_eps)
        self.mlp = Mlp(cfg.width, cfg.mlp)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x + self.attn(self.norm1(x))
        return x + self.mlp(self.norm2(x))


class AttentionPool(nn.Module):
    """Multihead attention pooling: a learned latent query over the tokens -> one vector."""

    def __init__(self, cfg: ViTConfig) -> None:
        super().__init__()
        self.heads = cfg.heads
        self.latent = nn.Parameter(torch.zeros(1, 1, cfg.width))
        self.q = nn.Linear(cfg.width, cfg.width)
        self.kv = nn.Linear(cfg.width, 2 * cfg.width)
        self.proj = nn.Linear(cfg.width, cfg.width)
        self.norm = nn.LayerNorm(cfg.width, eps=cfg.ln_eps)
        self.mlp = Mlp(cfg.width, cfg.mlp)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, n, c = x.shape
        d = c // self.heads
        q = self.q(self.latent.expand(b, -1, -1)).view(b, 1, self.heads, d).transpose(1, 2)
        k, v = self.kv(x).view(b, n, 2, self.heads, d).permute(2, 0, 3, 1, 4)
        y = F.scaled_dot_product_attention(q, k, v).transpose(1, 2).reshape(b, 1, c)
        y = self.proj(y)
        y = y + self.mlp(self.norm(y))
        return y[:, 0]  # (B, C)


class SiglipVisionTower(nn.Module):
    """(B, 3, 256, 256) in [-1, 1] -> (B, 768) pooled embedding."""

    def __init__(self, cfg: ViTConfig = ViTConfig()) -> None:
        super().__init__()
        self.cfg = cfg
        grid = cfg.image_px // cfg.patch_px
        self.patch_embed = nn.Module()
        self.patch_embed.proj = nn.Conv2d(3, cfg.width, cfg.patch_px, stride=cfg.patch_px)
        self.pos_embed = nn.Parameter(torch.zeros(1, grid * grid, cfg.width))
        self.blocks = nn.ModuleList(Block(cfg) for _ in range(cfg.depth))
        self.norm = nn.LayerNorm(cfg.width, eps=cfg.ln_eps)
        self.attn_pool = AttentionPool(cfg)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.patch_embed.proj(x).flatten(2).transpose(1, 2) + self.pos_embed  # (B, 256, 768)
        for block in self.blocks:
            x = block(x)
        return self.attn_pool(self.norm(x))


def hf_to_timm(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """Rename a Hugging Face ``SiglipVisionModel``/``SiglipModel`` state dict to this module's names
    (keys with or without the ``vision_model.`` prefix; the text tower's keys are dropped)."""
    prefix = "vision_model." if HF_PATCH_KEY not in state else ""
    s = {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix)}
    out = {
        "patch_embed.proj.weight": s["embeddings.patch_embedding.weight"],
        "patch_embed.proj.bias": s["embeddings.patch_embedding.bias"],
        "pos_embed": s["embeddings.position_embedding.weight"][None],
        "norm.weight": s["post_layernorm.weight"],
        "norm.bias": s["post_layernorm.bias"],
        "attn_pool.latent": s["head.probe"],
        "attn_pool.proj.weight": s["head.attention.out_proj.weight"],
        "attn_pool.proj.bias": s["head.attention.out_proj.bias"],
    }
    width = out["norm.weight"].shape[0]
    in_w, in_b = s["head.attention.in_proj_weight"], s["head.attention.in_proj_bias"]
    out["attn_pool.q.weight"], out["attn_pool.q.bias"] = in_w[:width], in_b[:width]
    out["attn_pool.kv.weight"], out["attn_pool.kv.bias"] = in_w[width:], in_b[width:]
    for ours, theirs in (("norm", "layernorm"), ("mlp.fc1", "mlp.fc1"), ("mlp.fc2", "mlp.fc2")):
        for p in ("weight", "bias"):
            out[f"attn_pool.{ours}.{p}"] = s[f"head.{theirs}.{p}"]
    layer = 0
    while f"encoder.layers.{layer}.layer_norm1.weight" in s:
        src, dst = f"encoder.layers.{layer}.", f"blocks.{layer}."
        for p in ("weight", "bias"):
            out[dst + f"attn.qkv.{p}"] = torch.cat([s[src + f"self_attn.{n}_proj.{p}"] for n in "qkv"])
            out[dst + f"attn.proj.{p}"] = s[src + f"self_attn.out_proj.{p}"]
            for ours, theirs in (("norm1", "layer_norm1"), ("norm2", "layer_norm2"),
                                 ("mlp.fc1", "mlp.fc1"), ("mlp.fc2", "mlp.fc2")):
                out[dst + f"{ours}.{p}"] = s[src + f"{theirs}.{p}"]
        layer += 1
    return out


def load_siglip_vision(path: str | Path | None, cfg: ViTConfig = ViTConfig()) -> SiglipVisionTower:
    """The tower with weights from a local safetensors file or directory; a UserError says what to put where."""
    from safetensors.torch import load_file

    how = ("put the weights of timm/vit_base_patch16_siglip_256.webli (model.safetensors) or of "
           "google/siglip-base-patch16-256 (model.safetensors) in a directory and pass it with "
           "--image-weights DIR (no hub is reachable from here)")
    if path is None:
        raise UserError(f"the 'siglip-b16-256' image encoder reads local weights: {how}")
    file = Path(path)
    if file.is_dir():
        file = file / "model.safetensors"
    if not file.is_file():
        raise UserError(f"no SigLIP vision weights at {file}: {how}")
    try:
        state = load_file(str(file))
    except Exception as err:  # noqa: BLE001 - a corrupt or foreign file
        raise UserError(f"cannot read {file} as safetensors ({err}): {how}") from err
    if HF_PATCH_KEY in state or "vision_model." + HF_PATCH_KEY in state:
        state = hf_to_timm(state)
    state = {k: v for k, v in state.items() if not k.startswith("head.")}  # timm's classifier, unused
    tower = SiglipVisionTower(cfg)
    missing, unexpected = tower.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise UserError(
            f"{file} does not match SigLIP ViT-B/16-256: missing {sorted(missing)[:4]}, "
            f"unexpected {sorted(unexpected)[:4]}; {how}"
        )
    return tower.eval()
