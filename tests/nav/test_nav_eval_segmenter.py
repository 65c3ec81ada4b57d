"""``platform eval --segmenter``: predicted masks reach the policy and the report carries FPR/FNR/mIoU."""

import json
import subprocess
import sys
from pathlib import Path

EPISODES = Path(__file__).resolve().parents[2] / "scenes" / "episodes" / "val_unseen.json.gz"


def test_eval_with_the_embedded_segmenter_reports_segmentation_metrics(tmp_path):
    """Two episodes in two worker processes: every frame of both is counted once."""
    out = tmp_path / "eval.json"
    cmd = [sys.executable, "-m", "ovnav", "eval", "--policy", "shortest-path", "--episodes", str(EPISODES),
           "--n", "2", "--workers", "2", "--segmenter", "embedded", "--pictures", "0", "--quiet", "--json", str(out)]
    printed = subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=300).stdout
    doc = json.loads(out.read_text())
    seg = doc["summary"]["segmentation"]
    frames = seg["tp"] + seg["tn"] + seg["fp"] + seg["fn"]
    assert frames == sum(e["steps"] + 1 for e in doc["episodes"])  # the reset observation and one per step
    assert 0.0 <= seg["fpr"] <= 1.0 and 0.0 <= seg["fnr"] <= 1.0
    assert doc["segmenter"] == "embedded" and doc["segmenter_weights"] is None and doc["segmenter_thresholds"] is None
    assert "segmenter embedded: FPR" in printed
