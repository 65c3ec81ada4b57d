"""Latency measurement that is correct for the device: warm-up, many repeats, order statistics.

On CUDA every repeat is bracketed by CUDA events and the device is synchronised before reading
them, so asynchronous kernel launches are not mistaken for finished work. On the CPU
``time.perf_counter_ns`` is used.
"""

import time
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class LatencyStats:
    """Latency of one repeated measurement, in milliseconds."""

    mean_ms: float
    std_ms: float
    p50_ms: float
    p95_ms: float
    p99_ms: float
    min_ms: float
    max_ms: float
    repeats: int

    @classmethod
    def from_samples(cls, samples_ms: np.ndarray) -> "LatencyStats":
        """Statistics of (R,) latency samples in ms."""
        s = np.asarray(samples_ms, np.float64)
        if s.size == 0:
            raise ValueError("no latency samples")
        p50, p95, p99 = np.percentile(s, [50, 95, 99])
        return cls(
            mean_ms=float(s.mean()),
            std_ms=float(s.std(ddof=1)) if s.size > 1 else 0.0,
            p50_ms=float(p50),
            p95_ms=float(p95),
            p99_ms=float(p99),
            min_ms=float(s.min()),
            max_ms=float(s.max()),
            repeats=int(s.size),
        )

    def as_dict(self) -> dict:
        return asdict(self)


def measure(fn: Callable[[], object], repeats: int = 100, warmup: int = 10, device: str = "cpu") -> tuple[LatencyStats, np.ndarray]:
    """Call ``fn`` ``warmup`` times, then time ``repeats`` calls one by one.

    Returns the statistics and the (repeats,) samples in ms. ``device`` is ``cpu`` or ``cuda[:N]``.
    """
    if repeats < 1:
        raise ValueError("repeats must be >= 1")
    for _ in range(warmup):
        fn()
    samples = np.empty(repeats, np.float64)
    if device.startswith("cuda"):
        import torch

        torch.cuda.synchronize(device)
        starts = [torch.cuda.Event(enable_timing=True) for _ in range(repeats)]
        ends = [torch.cuda.Event(enable_timing=True) for _ in range(repeats)]
        for i in range(repeats):
            starts[i].record()
            fn()
            ends[i].record()
        torch.cuda.synchronize(device)
        for i in range(repeats):
            samples[i] = starts[i].elapsed_time(ends[i])
    else:
        for i in range(repeats):
            t0 = time.perf_counter_ns()
            fn()
            samples[i] = (time.perf_counter_ns() - t0) / 1e6
    return LatencyStats.from_samples(samples), samples
