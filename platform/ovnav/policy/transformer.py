"""A LLaMA-style causal transformer over one token per time step, with a sliding-window KV cache.

Pre-norm blocks: x + Attn(RMSNorm(x)), then x + SwiGLU(RMSNorm(x)); rotary position embeddings
(RoPE) on queries and keys; no biases; a final RMSNorm; with ``dropout`` > 0 each block's attention and
MLP outputs are dropped out in ``forward`` in training mode (``step`` is inference and has none).
Positions are given per token, so a chunk may start at any offset ("shuffle position ids") and a cached
step uses the true step index.

Two entry points share every weight and every formula:

- ``forward(x (B, T, C), positions (B, T), allowed (B, T, T) bool)``: a whole chunk at once
  (optionally only one token's output, which the window cache of ``OVSegDT.step`` uses).
- ``step(x (N, C), positions (N,), cache)``: one new token per environment against a ring buffer of
  the last ``window`` keys/values. Keys are cached *after* RoPE, so they stay valid as the window
  slides; the ring-buffer slot is ``position % window`` and is written by a one-hot blend, which
  keeps the step a pure function of its inputs (exportable to ONNX).
"""

import torch
from torch import nn
from torch.nn import functional as F


class RMSNorm(nn.Module):
    def __init__(self, dim: int, eps: float) -> None:
        super().__init__()
        self.weight = nn.Parameter(torch.ones(dim))
        self.eps = eps

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.weight * (x * torch.rsqrt(x.pow(2).mean(-1, keepdim=True) + self.eps))


def rope_angles(positions: torch.Tensor, head_dim: int, base: float) -> tuple[torch.Tensor, torch.Tensor]:
    """positions (...,) long -> cos, sin (..., head_dim) for ``rotate_half``-style RoPE."""
    inv_freq = base ** (-torch.arange(0, head_dim, 2, dtype=torch.float32, device=positions.device) / head_dim)
    angles = positions.to(torch.float32).unsqueeze(-1) * inv_freq  # (..., head_dim / 2)
    angles = torch.cat([angles, angles], dim=-1)  # (..., head_dim)
    return angles.cos(), angles.sin()


def apply_rope(x: torch.Tensor, cos: torch.Tensor, sin: torch.Tensor) -> torch.Tensor:
    """x (B, H, T, D); cos/sin (B, 1, T, D)."""
    half = x.shape[-1] // 2
    rotated = torch.cat([-x[..., half:], x[..., :half]], dim=-1)
    return x * cos + rotated * sin


def attend(q: torch.Tensor, k: torch.Tensor, v: torch.Tensor, allowed: torch.Tensor) -> torch.Tensor:
    """q (B, H, T, D), k/v (B, H, S, D), allowed (B, 1, T, S) bool -> (B, H, T, D). Every row must allow
    at least one key (a token always sees itself)."""
    scores = (q @ k.transpose(-1, -2)) * (q.shape[-1] ** -0.5)  # (B, H, T, S)
    scores = scores.masked_fill(~allowed, torch.finfo(scores.dtype).min)
    return F.softmax(scores, dim=-1) @ v


class Attention(nn.Module):
    def __init__(self, dim: int, n_heads: int) -> None:
        super().__init__()
        self.n_heads, self.head_dim = n_heads, dim // n_heads
        self.q_proj = nn.Linear(dim, dim, bias=False)
        self.k_proj = nn.Linear(dim, dim, bias=False)
        self.v_proj = nn.Linear(dim, dim, bias=False)
        self.o_proj = nn.Linear(dim, dim, bias=False)

    def _heads(self, x: torch.Tensor) -> torch.Tensor:
        b, t, _ = x.shape
        return x.view(b, t, self.n_heads, self.head_dim).transpose(1, 2)  # (B, H, T, D)

    def _merge(self, y: torch.Tensor) -> torch.Tensor:
        b, _, t, _ = y.shape
        return self.o_proj(y.transpose(1, 2).reshape(b, t, self.n_heads * self.head_dim))

    def forward(self, x, cos, sin, allowed, query=None):
        """x (B, T, C), cos/sin (B, 1, T, D), allowed (B, 1, T, T) -> (B, T, C); with ``query`` (B, T)
        one-hot, only that token's output is computed -> (B, 1, C)."""
        k = apply_rope(self._heads(self.k_proj(x)), cos, sin)
        v = self._heads(self.v_proj(x))
        if query is not None:
            pick = query.to(x.dtype)
            x = (x * pick[:, :, None]).sum(1, keepdim=True)  # (B, 1, C)
            cos = (cos * pick[:, None, :, None]).sum(2, keepdim=True)  # (B, 1, 1, D)
            sin = (sin * pick[:, None, :, None]).sum(2, keepdim=True)
            allowed = (allowed & query.bool()[:, None, :, None]).any(2, keepdim=True)  # (B, 1, 1, T)
        q = apply_rope(self._heads(self.q_proj(x)), cos, sin)
        return self._merge(attend(q, k, v, allowed))

    def step(self, x, cos, sin, k_cache, v_cache, slot, allowed):
        """x (N, 1, C); k/v_cache (N, H, W, D); slot (N, 1, W, 1) one-hot of the ring slot to write;
        allowed (N, 1, 1, W). Returns y (N, 1, C) and the updated caches."""
        q = apply_rope(self._heads(self.q_proj(x)), cos, sin)  # (N, H, 1, D)
        k = apply_rope(self._heads(self.k_proj(x)), cos, sin)
        v = self._heads(self.v_proj(x))
        k_cache = k_cache * (1.0 - slot) + k * slot  # (N, H, W, D)
        v_cache = v_cache * (1.0 - slot) + v * slot
        return self._merge(attend(q, k_cache, v_cache, allowed)), k_cache, v_cache


class SwiGLU(nn.Module):
    def __init__(self, dim: int, hidden: int) -> None:
        super().__init__()
        self.gate_proj = nn.Linear(dim, hidden, bias=False)
        self.up_proj = nn.Linear(dim, hidden, bias=False)
        self.down_proj = nn.Linear(hidden, dim, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.down_proj(F.silu(self.gate_proj(x)) * self.up_proj(x))


class Block(nn.Module):
    def __init__(self, dim: int, n_heads: int, mlp_hidden: int, eps: float, dropout: float = 0.0) -> None:
        super().__init__()
        self.attn_norm = RMSNorm(dim, eps)
        self.attn = Attention(dim, n_heads)
        self.mlp_norm = RMSNorm(dim, eps)
        self.mlp = SwiGLU(dim, mlp_hidden)
        self.dropout = nn.Dropout(dropout)

    def forward(self, x, cos, sin, allowed, query=None):
        y = self.dropout(self.attn(self.attn_norm(x), cos, sin, allowed, query))
        if query is not None:
            x = (x * query.to(x.dtype)[:, :, None]).sum(1, keepdim=True)  # (B, 1, C)
        x = x + y
        return x + self.dropout(self.mlp(self.mlp_norm(x)))

    def step(self, x, cos, sin, k_cache, v_cache, slot, allowed):
        y, k_cache, v_cache = self.attn.step(self.attn_norm(x), cos, sin, k_cache, v_cache, slot, allowed)
        x = x + y
        return x + self.mlp(self.mlp_norm(x)), k_cache, v_cache


class CausalTransformer(nn.Module):
    """Token sequence (B, T, C) -> hidden states (B, T, C)."""

    def __init__(self, dim: int, n_layers: int, n_heads: int, mlp_hidden: int, rope_base: float, eps: float,
                 dropout: float = 0.0) -> None:
        super().__init__()
        self.layers = nn.ModuleList(Block(dim, n_heads, mlp_hidden, eps, dropout) for _ in range(n_layers))
        self.norm = RMSNorm(dim, eps)
        self.n_heads, self.head_dim, self.rope_base = n_heads, dim // n_heads, rope_base

    def forward(self, x: torch.Tensor, positions: torch.Tensor, allowed: torch.Tensor,
                query: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, T, C), positions (B, T) long, allowed (B, T, T) bool (query, key) -> (B, T, C).

        ``query`` (B, T) one-hot: only that token's output is wanted -> (B, 1, C); the last layer
        then computes one query instead of T (the others still need every token's keys).
        """
        cos, sin = rope_angles(positions, self.head_dim, self.rope_base)
        cos, sin, allowed = cos.unsqueeze(1), sin.unsqueeze(1), allowed.unsqueeze(1)
        for i, layer in enumerate(self.layers):
            x = layer(x, cos, sin, allowed, query if i == len(self.layers) - 1 else None)
        return self.norm(x)

    def step(self, x, positions, k_cache, v_cache, valid):
        """One token per environment.

        x (N, C); positions (N,) long (the true step index); k_cache/v_cache (L, N, H, W, D) holding
        earlier steps' post-RoPE keys/values at slot ``position % W``; valid (N, W) bool marks filled
        slots *before* this step. Returns hidden (N, C), the new caches, and the new valid mask
        (this step's slot set)."""
        window = k_cache.shape[3]
        slot = F.one_hot(positions % window, window).to(x.dtype)  # (N, W)
        valid = valid | slot.bool()
        allowed = valid[:, None, None, :]  # (N, 1, 1, W)
        slot = slot[:, None, :, None]  # (N, 1, W, 1)
        cos, sin = rope_angles(positions[:, None], self.head_dim, self.rope_base)  # (N, 1, D)
        cos, sin = cos.unsqueeze(1), sin.unsqueeze(1)  # (N, 1, 1, D)
        h = x.unsqueeze(1)  # (N, 1, C)
        new_k, new_v = [], []
        for i, layer in enumerate(self.layers):
            h, k, v = layer.step(h, cos, sin, k_cache[i], v_cache[i], slot, allowed)
            new_k.append(k)
            new_v.append(v)
        return self.norm(h[:, 0]), torch.stack(new_k), torch.stack(new_v), valid
