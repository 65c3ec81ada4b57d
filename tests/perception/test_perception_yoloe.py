"""The YOLOE backend against a faithful fake of ultralytics' model and result objects.

ultralytics is an optional extra that is not installed here; the fake reproduces the parts of its
API the backend uses: ``set_classes(names, get_text_pe(names))``, ``predict(bgr, imgsz, conf,
retina_masks, verbose) -> [Results]`` with ``boxes.cls`` / ``boxes.conf`` tensors and ``masks.data``
(N, H, W) at the source size (``retina_masks=True``), ``masks`` None when nothing is detected.
"""

import numpy as np
import pytest
import torch

from ovnav.errors import UserError
from ovnav.perception import yoloe_backend
from ovnav.perception.segmenter import Thresholds, build_segmenter
from ovnav.perception.yoloe_backend import YoloeSegmenter

H, W = 24, 32
NAMES = ("chair", "sofa", "plant")


class _Boxes:
    def __init__(self, cls, conf):
        self.cls = torch.tensor(cls, dtype=torch.float32)
        self.conf = torch.tensor(conf, dtype=torch.float32)

    def __len__(self):
        return len(self.cls)


class _Masks:
    def __init__(self, data):
        self.data = torch.tensor(np.array(data), dtype=torch.float32)


class _Results:
    def __init__(self, boxes, masks):
        self.boxes, self.masks = boxes, masks


class FakeYoloe:
    """Returns programmed detections ``(class name, score, (H, W) bool mask)`` above ``conf``."""

    def __init__(self, detections):
        self.detections = detections
        self.names = None
        self.calls = []

    def get_text_pe(self, names):
        return torch.randn(1, len(names), 512)

    def set_classes(self, names, text_pe):
        assert text_pe.shape[1] == len(names)
        self.names = list(names)

    def predict(self, source, imgsz=640, conf=0.25, retina_masks=False, verbose=True):
        self.calls.append({"source": source, "imgsz": imgsz, "conf": conf, "retina_masks": retina_masks})
        kept = [(self.names.index(n), s, m) for n, s, m in self.detections if s >= conf]
        if not kept:
            return [_Results(_Boxes([], []), None)]
        return [_Results(_Boxes([k[0] for k in kept], [k[1] for k in kept]), _Masks([k[2] for k in kept]))]


def _box(r0, r1, c0, c1):
    mask = np.zeros((H, W), bool)
    mask[r0:r1, c0:c1] = True
    return mask


def _segmenter(detections, thresholds=None):
    fake = FakeYoloe(detections)
    thresholds = thresholds or Thresholds(0.25, {})
    return YoloeSegmenter(NAMES, thresholds, model=fake), fake


def test_union_of_the_goal_class_above_its_threshold():
    detections = [
        ("sofa", 0.62, _box(0, 6, 0, 8)),
        ("sofa", 0.18, _box(10, 14, 10, 20)),
        ("sofa", 0.05, _box(20, 24, 0, 4)),
        ("chair", 0.9, _box(0, 24, 28, 32)),
    ]
    segmenter, fake = _segmenter(detections, Thresholds(0.25, {"sofa": 0.15}))
    rgb = np.zeros((H, W, 3), np.uint8)
    rgb[..., 0] = 200  # red in RGB
    result = segmenter.segment(rgb, "sofa")
    assert fake.names == list(NAMES)
    call = fake.calls[-1]
    assert call["imgsz"] == 224 and call["conf"] == 0.01 and call["retina_masks"]
    assert call["source"][0, 0, 2] == 200 and call["source"][0, 0, 0] == 0  # handed over as BGR
    assert result.category == "sofa" and result.threshold == 0.15
    assert np.array_equal(result.mask, _box(0, 6, 0, 8) | _box(10, 14, 10, 20))
    assert sorted(result.instance_scores) == pytest.approx([0.05, 0.18, 0.62])
    assert result.confidence[12, 12] == pytest.approx(0.18) and result.confidence[0, 30] == 0.0
    # at the default threshold only the confident instance remains
    assert np.array_equal(segmenter.mask_at(result.confidence, 0.25), _box(0, 6, 0, 8))


def test_overlapping_instances_keep_the_best_score_and_nothing_detected_is_empty():
    detections = [("plant", 0.3, _box(0, 10, 0, 10)), ("plant", 0.7, _box(5, 15, 5, 15))]
    segmenter, _ = _segmenter(detections)
    result = segmenter.segment(np.zeros((H, W, 3), np.uint8), "plant")
    assert result.confidence[7, 7] == pytest.approx(0.7) and result.confidence[2, 2] == pytest.approx(0.3)
    empty, _ = _segmenter([])
    nothing = empty.segment(np.zeros((H, W, 3), np.uint8), "chair")
    assert not nothing.mask.any() and nothing.instance_scores == ()


def test_a_goal_text_maps_to_the_nearest_vocabulary_entry():
    segmenter, _ = _segmenter([("sofa", 0.8, _box(0, 4, 0, 4))])
    result = segmenter.segment(np.zeros((H, W, 3), np.uint8), "couch")
    assert result.category == "sofa" and result.mask.sum() == 16


def test_missing_weights_and_missing_ultralytics_are_user_errors(tmp_path, monkeypatch):
    monkeypatch.delenv(yoloe_backend.WEIGHTS_ENV, raising=False)
    with pytest.raises(UserError, match="no YOLOE weights at .*yoloe-v8l-seg.pt.*--segmenter-weights"):
        build_segmenter("yoloe", weights=tmp_path / "yoloe-v8l-seg.pt")
    weights = tmp_path / "yoloe-v8l-seg.pt"
    weights.write_bytes(b"not really weights")
    monkeypatch.setenv(yoloe_backend.WEIGHTS_ENV, str(weights))
    assert yoloe_backend.weights_path(None) == weights
    monkeypatch.setitem(__import__("sys").modules, "ultralytics", None)  # import fails like when not installed
    with pytest.raises(UserError, match=r"pip install 'ovnav-platform\[yoloe\]'"):
        build_segmenter("yoloe")


def test_unknown_segmenter_name_lists_the_choices():
    with pytest.raises(UserError, match="choose one of: gt, yoloe, embedded"):
        build_segmenter("sam")


def test_calibrate_cli_reports_missing_weights_as_an_error(tmp_path, capsys):
    from ovnav.cli import main

    status = main(["calibrate", "--segmenter", "yoloe", "--segmenter-weights", str(tmp_path / "none.pt"),
                   "--scenes", "studio"])
    assert status == 2
    assert "no YOLOE weights" in capsys.readouterr().err
