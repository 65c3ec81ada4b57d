"""Frozen image encoders: packaged EfficientNet-Lite0 weights, SigLIP layout conversion and errors."""

from pathlib import Path

import cv2
import matplotlib
import numpy as np
import pytest
import torch

from ovnav.errors import UserError
from ovnav.policy.efficientnet_lite import INPUT_MEAN, INPUT_STD, load_pretrained
from ovnav.policy.image_encoder import ENCODER_SPECS, build_image_encoder, squash_rgb
from ovnav.policy.siglip_vit import SiglipVisionTower, ViTConfig, hf_to_timm, load_siglip_vision

MILITARY_UNIFORM = 652  # ImageNet class of matplotlib's Grace Hopper portrait


def test_efficientnet_lite0_weights_classify_a_known_photo():
    photo = Path(matplotlib.get_data_path()) / "sample_data" / "grace_hopper.jpg"
    rgb = cv2.cvtColor(cv2.imread(str(photo)), cv2.COLOR_BGR2RGB)
    x = (squash_rgb(rgb) - INPUT_MEAN) / INPUT_STD
    with torch.no_grad():
        logits = load_pretrained().classify(x)
    assert int(logits.argmax()) == MILITARY_UNIFORM


def test_features_from_camera_frames():
    encoder = build_image_encoder("efficientnet-lite0")
    frames = np.random.default_rng(0).integers(0, 256, (2, 640, 360, 3), dtype=np.uint8)
    features = encoder.features(frames)
    assert features.shape == (2, 1280) == (2, encoder.dim) and features.dtype == torch.float32
    assert not features.requires_grad
    assert sum(p.numel() for n, p in encoder.network.named_parameters() if not n.startswith("_fc")) \
        == ENCODER_SPECS["efficientnet-lite0"].params
    torch.testing.assert_close(encoder.features(frames[:1]), features[:1], atol=1e-4, rtol=1e-4)
    with pytest.raises(ValueError, match="uint8"):
        encoder.features(frames.astype(np.float32))


def test_siglip_needs_local_weights(tmp_path):
    with pytest.raises(UserError, match="model.safetensors"):
        build_image_encoder("siglip-b16-256")
    with pytest.raises(UserError, match="no SigLIP vision weights"):
        build_image_encoder("siglip-b16-256", tmp_path)
    (tmp_path / "model.safetensors").write_bytes(b"nonsense")
    with pytest.raises(UserError, match="cannot read"):
        build_image_encoder("siglip-b16-256", tmp_path)
    with pytest.raises(UserError, match="efficientnet-lite0, siglip-b16-256"):
        build_image_encoder("resnet50")


def test_siglip_tower_matches_transformers_on_a_small_config(tmp_path):
    """Our ViT + MAP head, loaded from a Hugging Face SigLIP state dict, reproduces its pooled output."""
    from safetensors.torch import save_file
    from transformers import SiglipVisionConfig, SiglipVisionModel

    torch.manual_seed(0)
    hf_cfg = SiglipVisionConfig(hidden_size=64, intermediate_size=128, num_hidden_layers=2, num_attention_heads=4,
                                image_size=32, patch_size=16, layer_norm_eps=1e-6)
    reference = SiglipVisionModel(hf_cfg).eval()
    for p in reference.parameters():
        p.data.normal_(0, 0.05)
    state = {k: v.contiguous() for k, v in reference.state_dict().items()}
    save_file(state, str(tmp_path / "model.safetensors"))
    cfg = ViTConfig(image_px=32, patch_px=16, width=64, depth=2, heads=4, mlp=128)
    ours = load_siglip_vision(tmp_path, cfg)
    x = torch.rand(2, 3, 32, 32) * 2 - 1
    with torch.no_grad():
        expected = reference(pixel_values=x).pooler_output
        torch.testing.assert_close(ours(x), expected, atol=1e-5, rtol=1e-4)
    assert set(hf_to_timm(state)) == set(SiglipVisionTower(cfg).state_dict())
    full_model_layout = {f"vision_model.{k}": v for k, v in state.items()}  # as in a SiglipModel checkpoint
    full_model_layout["text_model.embeddings.token_embedding.weight"] = torch.zeros(3, 4)
    save_file(full_model_layout, str(tmp_path / "full.safetensors"))
    with torch.no_grad():
        torch.testing.assert_close(load_siglip_vision(tmp_path / "full.safetensors", cfg)(x), expected,
                                   atol=1e-5, rtol=1e-4)
