"""The timing harness, the roofline and the report schema."""

import time

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.profiling import devices, report, roofline
from ovnav.profiling.timing import LatencyStats, measure


def test_stats_of_known_samples():
    stats = LatencyStats.from_samples(np.arange(1, 101, dtype=float))
    assert stats.mean_ms == 50.5
    assert stats.p50_ms == 50.5
    assert stats.p99_ms == pytest.approx(99.01)
    assert stats.min_ms == 1 and stats.max_ms == 100 and stats.repeats == 100


def test_measure_times_a_function_of_known_cost():
    calls = []

    def sleep_5ms():
        calls.append(1)
        time.sleep(0.005)

    stats, samples = measure(sleep_5ms, repeats=20, warmup=3)
    assert len(calls) == 23 and samples.shape == (20,)
    assert 5.0 <= stats.p50_ms < 25.0
    assert stats.min_ms >= 5.0


def test_roofline_compute_and_memory_bound():
    t = devices.target("agx-orin-64gb")
    heavy = roofline.ComponentCost("vit", flops=int(100e9), bytes_moved=int(190e6))
    light = roofline.ComponentCost("heads", flops=int(4e3), bytes_moved=int(8e6))
    assert roofline.bound(heavy, t, "fp16") == "compute"
    assert roofline.bound(light, t, "fp16") == "memory"
    expected_ms = 1e3 * 100e9 / (t.gpu_fp16_tflops * 1e12 * t.efficiency)
    assert roofline.projected_ms(heavy, t, "fp16") == pytest.approx(expected_ms)
    assert roofline.fits(4 * 2**30, devices.target("orin-nano-8gb"))
    assert not roofline.fits(7 * 2**30, devices.target("orin-nano-8gb"))


def test_unknown_target_names_the_choices():
    with pytest.raises(UserError, match="orin-nano-8gb"):
        devices.target("xavier")


def _minimal_report() -> dict:
    stats = LatencyStats.from_samples(np.array([1.0, 2.0, 3.0])).as_dict()
    return {
        "schema_version": report.SCHEMA_VERSION,
        "machine": {"cpu": "x", "cpu_count": 2, "torch": "t", "torch_threads": 2},
        "config": {"policy": "p", "seg": "gt", "device": "cpu", "dtype": "fp32"},
        "latency_ms": {"step": stats, "components": {"transformer": stats}},
        "memory": {"parameters_bytes": 2**20},
        "flops": {"transformer": 10, "step": 10},
        "projection": {"orin-nano-8gb": {"fits": True, "total_ms": 1.0, "components": {"transformer": {"ms": 1.0, "bound": "memory"}}}},
        "paper_table_j": devices.PAPER_TABLE_J,
    }


def test_report_round_trip_and_compare(tmp_path):
    r = _minimal_report()
    paths = report.write(r, tmp_path, step_samples_ms=np.array([1.0, 2.0, 3.0]))
    assert {p.name for p in paths} == {"report.json", "report.md", "latency_breakdown.png", "latency_distribution.png"}
    loaded = report.load(tmp_path / "report.json")
    assert loaded["latency_ms"]["step"]["mean_ms"] == 2.0
    table = report.compare(loaded, loaded)
    assert "whole step (ms)" in table and "1.00" in table


def test_report_schema_errors_name_the_field(tmp_path):
    r = _minimal_report()
    del r["latency_ms"]["components"]["transformer"]["p95_ms"]
    with pytest.raises(UserError, match="p95_ms"):
        report.validate(r)
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(UserError, match="not valid JSON"):
        report.load(tmp_path / "bad.json")
