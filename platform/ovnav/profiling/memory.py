"""Memory accounting: parameters, KV cache, process peak RSS and CUDA allocator peaks (bytes)."""

import resource
import sys

import torch


def tensor_bytes(module: torch.nn.Module) -> int:
    """Bytes of a module's parameters and buffers."""
    params = sum(p.numel() * p.element_size() for p in module.parameters())
    buffers = sum(b.numel() * b.element_size() for b in module.buffers())
    return params + buffers


def kv_cache_bytes(n_layers: int, n_heads: int, head_dim: int, window: int, n_envs: int, dtype: torch.dtype) -> int:
    """Bytes of a KV cache: keys and values of ``window`` steps for each layer and environment."""
    element = torch.empty((), dtype=dtype).element_size()
    return 2 * n_layers * n_envs * window * n_heads * head_dim * element


def peak_rss_bytes() -> int:
    """Peak resident set size of this process since it started."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)


def cuda_peaks(device: str) -> dict:
    """CUDA caching-allocator peaks on ``device`` since the last reset, in bytes."""
    return {
        "max_allocated_bytes": int(torch.cuda.max_memory_allocated(device)),
        "max_reserved_bytes": int(torch.cuda.max_memory_reserved(device)),
    }
