"""FLOP counts: measured with torch's dispatcher-level counter, and analytic for the transformer.

Convention: one multiply-add is 2 FLOPs, and only matrix products and convolutions are counted
(what ``torch.utils.flop_counter.FlopCounterMode`` counts); norms and activations are memory-bound
and enter the roofline through their bytes instead. Attention is counted as the dense products the
kernels execute (a causal mask does not halve them).
"""

from dataclasses import dataclass
from typing import Callable

import torch
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils.flop_counter import FlopCounterMode


def count_flops(fn: Callable[[], object]) -> int:
    """Matmul and convolution FLOPs executed by one call of ``fn``."""
    counter = FlopCounterMode(display=False)
    with counter, torch.no_grad():
        fn()
    return int(counter.get_total_flops())


class _OpCounter(TorchDispatchMode):
    def __init__(self) -> None:
        super().__init__()
        self.kernels = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        if not func.is_view:
            self.kernels += 1
        return func(*args, **(kwargs or {}))


def count_kernels(fn: Callable[[], object]) -> int:
    """Operators that launch work (views excluded) in one call of ``fn``: each costs a kernel
    launch on a GPU, which dominates batch-1 latency of small layers."""
    counter = _OpCounter()
    with counter, torch.no_grad():
        fn()
    return counter.kernels


@dataclass(frozen=True)
class TransformerShape:
    """The sizes that determine a LLaMA-style decoder's cost."""

    n_layers: int
    d_model: int
    n_heads: int
    d_mlp: int
    """Hidden width of the SwiGLU MLP (gate and up projections each map d_model -> d_mlp)."""

    @property
    def head_dim(self) -> int:
        return self.d_model // self.n_heads


def decoder_flops(shape: TransformerShape, n_new: int, n_keys: int) -> int:
    """FLOPs of ``n_new`` query tokens attending to ``n_keys`` keys through every layer.

    Per layer and new token: Q, K, V, O projections ``4 * 2 d^2``; scores and weighted values
    ``2 * 2 n_keys d``; SwiGLU ``3 * 2 d f``. A KV-cached step is ``n_new = 1`` with
    ``n_keys = window``; recomputing the window is ``n_new = n_keys = window``.
    """
    d, f = shape.d_model, shape.d_mlp
    per_token = 8 * d * d + 4 * n_keys * d + 6 * d * f
    return shape.n_layers * n_new * per_token


def linear_flops(in_features: int, out_features: int, n_tokens: int = 1) -> int:
    """FLOPs of a dense layer applied to ``n_tokens`` inputs."""
    return 2 * in_features * out_features * n_tokens
