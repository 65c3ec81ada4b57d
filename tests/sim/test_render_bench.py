"""'platform bench render --json' runs end to end (tiny --seconds) and reports the documented fields."""

import json
import os
import subprocess
import sys


def test_bench_render_json_schema():
    result = subprocess.run(
        [sys.executable, "-m", "ovnav", "bench", "render", "--seconds", "0.05", "--processes", "2",
         "--steps-per-frame", "2", "--resolutions", "64x48", "--json"],
        env=dict(os.environ), capture_output=True, text=True, timeout=240,
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["benchmark"] == "render" and report["processes"] == 2
    assert report["targets"] == {"ratio": 0.85, "scaling": 0.9}
    assert isinstance(report["meets_targets"], bool)
    assert [(r["width_px"], r["height_px"]) for r in report["results"]] == [(64, 48)]
    for row in report["results"]:
        for key in ("ours_fps", "raw_fps", "gl_floor_fps", "processes_total_fps", "ours_cpu_ms_per_frame",
                    "raw_cpu_ms_per_frame", "gl_floor_cpu_ms_per_frame", "processes_cpu_ms_per_frame"):
            assert row[key] > 0
        assert abs(row["ratio"] - row["ours_fps"] / row["raw_fps"]) < 1e-9
        assert abs(row["scaling"] - row["processes_total_fps"] / (2 * row["ours_fps"])) < 1e-9
        assert abs(row["cpu_scaling"] - row["ours_cpu_ms_per_frame"] / row["processes_cpu_ms_per_frame"]) < 1e-9
