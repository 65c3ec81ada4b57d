"""ONNX export of the cached step graph matches PyTorch (<= 1e-4) across the window's slide."""

import dataclasses

import onnx
import torch

from ovnav.policy.config import preset
from ovnav.policy.export import INPUTS, OUTPUTS, check_onnx, export_onnx
from ovnav.policy.model import OVSegDT


def test_onnx_step_matches_pytorch(tmp_path):
    torch.manual_seed(0)
    model = OVSegDT(dataclasses.replace(preset("tiny"), context=8, mask_px=32)).eval()
    path = export_onnx(model, tmp_path / "step.onnx", n_envs=1)
    graph = onnx.load(str(path)).graph
    assert [i.name for i in graph.input] == list(INPUTS)
    assert [o.name for o in graph.output] == list(OUTPUTS)
    assert not list(tmp_path.glob(".*tmp"))
    assert check_onnx(model, path, n_envs=3, steps=14) <= 1e-4  # 3 envs: the batch axis is dynamic
