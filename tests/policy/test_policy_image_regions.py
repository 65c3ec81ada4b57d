"""The quadrant image features (``PolicyConfig.image_regions``): the encoder's pooled vector followed by one per
quadrant, a trained network given them without changing what it computes, configs and encoders that refuse
them, a short fine-tuning run that adds them, the navigator and the ONNX step graph of such a policy."""

import dataclasses

import numpy as np
import pytest
import torch

from policy_chunks import random_chunk
from tiny_finetune import finetune
from ovnav.errors import UserError
from ovnav.learning.train_cli import init_network, policy_config_of
from ovnav.policy.checkpoint import load_checkpoint, read_config, save_checkpoint
from ovnav.policy.config import PolicyConfig, preset
from ovnav.policy.export import check_onnx, export_onnx
from ovnav.policy.image_encoder import REGIONS, build_image_encoder
from ovnav.policy.model import OVSegDT, build_policy, with_image_regions
from ovnav.policy.navigator import NavigationPolicy


def _frames() -> np.ndarray:
    """(5, 160, 90, 3): a grey portrait frame, then the same with a white patch in its top left, top right,
    bottom left and bottom right corner."""
    frames = np.full((5, 160, 90, 3), 128, np.uint8)
    frames[1, :60, :35] = frames[2, :60, 55:] = frames[3, 100:, :35] = frames[4, 100:, 55:] = 255
    return frames


def test_region_features_are_the_pooled_vector_then_one_per_quadrant():
    plain = build_image_encoder("efficientnet-lite0", input_px=128)
    regions = build_image_encoder("efficientnet-lite0", input_px=128, regions=True)
    frames = _frames()
    pooled, out = plain.features(frames), regions.features(frames)
    assert regions.dim == out.shape[1] == 1280 * (1 + REGIONS) and plain.dim == 1280
    torch.testing.assert_close(out[:, :1280], pooled)
    quadrants = out[:, 1280:].view(len(frames), REGIONS, 1280)
    # 128 px -> a 4 x 4 head map; its 2 x 2 quadrants average back to the pooled vector
    torch.testing.assert_close(quadrants.mean(dim=1), pooled, rtol=1e-5, atol=1e-6)
    # a patch changes most the features of its own quadrant (0 top left, 1 top right, 2 bottom left, 3 bottom right)
    change = (quadrants[1:] - quadrants[0]).abs().mean(dim=2)  # (patch, quadrant)
    assert change.argmax(dim=1).tolist() == [0, 1, 2, 3]


def test_region_features_are_refused_where_they_do_not_exist():
    with pytest.raises(UserError, match="image_regions needs one of the image encoders efficientnet-lite0"):
        PolicyConfig(image_regions=True).validate()
    with pytest.raises(UserError, match="not siglip-b16-256"):
        build_image_encoder("siglip-b16-256", regions=True)


def test_with_image_regions_starts_as_the_same_function():
    torch.manual_seed(0)
    model = build_policy("tiny").eval()
    wide = with_image_regions(model).eval()
    assert wide.cfg == dataclasses.replace(model.cfg, image_regions=True)
    assert wide.cfg.image_feature_dim == 1280 * (1 + REGIONS)
    x = random_chunk(model.cfg)
    quadrant_features = torch.randn(*x["image_features"].shape[:2], 1280 * REGIONS)
    x_wide = {**x, "image_features": torch.cat([x["image_features"], quadrant_features], dim=-1)}
    with torch.no_grad():
        reference = model(**x, with_seg=False).logits
        torch.testing.assert_close(wide(**x_wide, with_seg=False).logits, reference, rtol=0, atol=0)
        wide.image_region_embedding.weight[:, 0] += 1.0  # training can now read the first quadrant
        assert not torch.equal(wide(**x_wide, with_seg=False).logits, reference)
    with pytest.raises(UserError, match=r"1280-d, but this policy takes 6400-d .*regions=True"):
        wide(**x)
    with pytest.raises(UserError, match="already takes the region features"):
        with_image_regions(wide)


def test_train_init_with_image_regions(tmp_path):
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "ckpt", build_policy("tiny"), steps=0)
    settings = {"policy": None, "init": str(path), "image_regions": True}
    config = policy_config_of(settings)
    assert config.image_regions
    network = init_network(settings)
    assert network.cfg == config and not network.image_region_embedding.weight.any()

    assert finetune(tmp_path, path, "--image-regions", "--image-regions-lr-scale", "30") == 0
    assert read_config(tmp_path / "run" / "policy") == config
    trained = load_checkpoint(tmp_path / "run" / "policy").model
    assert trained.image_region_embedding.weight.any()  # the DAgger updates reached the new Linear


def test_navigator_and_onnx_graph_of_a_region_policy(tmp_path):
    torch.manual_seed(0)
    model = with_image_regions(OVSegDT(dataclasses.replace(preset("tiny"), context=8, mask_px=32)))
    with torch.no_grad():
        model.image_region_embedding.weight.normal_()
    policy = NavigationPolicy(save_checkpoint(tmp_path / "wide", model, steps=0, data="random init"))
    assert policy.encoder.dim == model.cfg.image_feature_dim
    obs = {"goal_mask": np.zeros((160, 90), np.uint8), "prev_action": 0,
           "goal_embedding": np.zeros(policy.config.text_dim, np.float32)}
    probs = []
    for frame in _frames()[:2]:
        policy.reset()
        probs.append(policy.decide({**obs, "rgb": frame})[1])
    assert not np.allclose(probs[0], probs[1])
    path = export_onnx(model.eval(), tmp_path / "step.onnx", n_envs=1)
    assert check_onnx(model, path, n_envs=2, steps=10) <= 1e-4
