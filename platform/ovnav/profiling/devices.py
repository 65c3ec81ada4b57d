"""Jetson Orin targets: the numbers a latency projection and a fit check need.

Figures are NVIDIA's published module specifications (Jetson Orin series datasheet / product
pages); dense FP16/BF16 tensor throughput is derived from the published sparse INT8 GPU TOPS
(sparse INT8 / 4 = dense FP16). They are peaks: the roofline applies ``efficiency`` to them, so a
projection is an estimate, always marked as such in reports.
"""

from dataclasses import asdict, dataclass

from ovnav.errors import UserError


@dataclass(frozen=True)
class DeviceTarget:
    name: str
    memory_gib: float
    """Unified CPU+GPU memory of the module."""
    memory_bandwidth_gbps: float
    """Peak DRAM bandwidth in GB/s."""
    cpu_cores: int
    gpu_fp16_tflops: float
    """Dense FP16 tensor-core peak of the GPU."""
    gpu_fp32_tflops: float
    """FP32 CUDA-core peak of the GPU."""
    efficiency: float = 0.35
    """Share of peak a batch-1 inference step reaches (small kernels, launch overhead)."""
    launch_overhead_us: float = 15.0
    """Cost of one operator launch in eager PyTorch on the module's Arm cores (about 10-30 us)."""
    os_reserved_gib: float = 1.5
    """Memory taken by the OS, the ZED SDK and the camera pipeline before the policy loads."""

    def peak_tflops(self, dtype: str) -> float:
        return self.gpu_fp32_tflops if dtype == "fp32" else self.gpu_fp16_tflops

    def as_dict(self) -> dict:
        return asdict(self)


TARGETS: dict[str, DeviceTarget] = {
    "orin-nano-8gb": DeviceTarget(
        "orin-nano-8gb", memory_gib=8, memory_bandwidth_gbps=68, cpu_cores=6, gpu_fp16_tflops=10.0, gpu_fp32_tflops=1.28
    ),
    "orin-nx-16gb": DeviceTarget(
        "orin-nx-16gb", memory_gib=16, memory_bandwidth_gbps=102.4, cpu_cores=8, gpu_fp16_tflops=12.5, gpu_fp32_tflops=1.88
    ),
    "agx-orin-64gb": DeviceTarget(
        "agx-orin-64gb", memory_gib=64, memory_bandwidth_gbps=204.8, cpu_cores=12, gpu_fp16_tflops=42.5, gpu_fp32_tflops=5.32
    ),
}

PAPER_TABLE_J = {
    "source": "OVSegDT appendix Table J (H100 and an unspecified Jetson Orin)",
    "gt": {"gpu_memory_mb": 3486, "h100_ms": (13.6, 0.9), "jetson_orin_ms": (107.0, 5.0)},
    "yoloe": {"gpu_memory_mb": 4992, "h100_ms": (65.0, 14.0), "jetson_orin_ms": (132.0, 5.0)},
}


def target(name: str) -> DeviceTarget:
    if name not in TARGETS:
        raise UserError(f"unknown target {name!r}; choose one of: {', '.join(TARGETS)}")
    return TARGETS[name]
