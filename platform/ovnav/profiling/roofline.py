"""Roofline projection of per-step latency onto a target device, from counted FLOPs and bytes.

For each component ``t = max(flops / (peak * efficiency), bytes / (bandwidth * efficiency))
+ kernels * launch_overhead``; the step is the sum of its components (batch-1 inference runs them one after another). The result is
a projection for planning, not a measurement, and reports say so.
"""

from dataclasses import dataclass

from ovnav.profiling.devices import DeviceTarget


@dataclass(frozen=True)
class ComponentCost:
    name: str
    flops: int
    bytes_moved: int
    """Weights read plus activations read and written once per step."""
    kernels: int = 0
    """Operators launched (each pays the target's launch overhead)."""


def projected_ms(cost: ComponentCost, target: DeviceTarget, dtype: str) -> float:
    """Projected latency of one component on ``target`` in milliseconds."""
    compute_s = cost.flops / (target.peak_tflops(dtype) * 1e12 * target.efficiency)
    memory_s = cost.bytes_moved / (target.memory_bandwidth_gbps * 1e9 * target.efficiency)
    return 1e3 * max(compute_s, memory_s) + cost.kernels * target.launch_overhead_us / 1e3


def bound(cost: ComponentCost, target: DeviceTarget, dtype: str) -> str:
    """``compute``, ``memory`` or ``launch``: which term limits the component on ``target``."""
    compute_s = cost.flops / (target.peak_tflops(dtype) * 1e12 * target.efficiency)
    memory_s = cost.bytes_moved / (target.memory_bandwidth_gbps * 1e9 * target.efficiency)
    launch_s = cost.kernels * target.launch_overhead_us / 1e6
    return max((compute_s, "compute"), (memory_s, "memory"), (launch_s, "launch"))[1]


def fits(total_bytes: int, target: DeviceTarget) -> bool:
    """Whether ``total_bytes`` of policy memory fit next to the OS share of the target's memory."""
    return total_bytes <= (target.memory_gib - target.os_reserved_gib) * 2**30
