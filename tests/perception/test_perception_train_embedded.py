"""Training the embedded segmenter's heads: the whole-map loss, a short real run, and the saved weights."""

import json

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from safetensors import safe_open

from ovnav.errors import UserError
from ovnav.paths import SCENES_DIR
from ovnav.perception import dataset, train_embedded
from ovnav.perception.embedded_backend import EmbeddedSegmenter, load_model, save_weights
from ovnav.perception.embedded_model import ContextHead, EmbeddedConfig, EmbeddedSegNet
from ovnav.perception.segmenter import build_segmenter, segmenter_dir
from ovnav.scenes import vocabulary

SMALL = EmbeddedConfig(head="context", hidden_channels=16)


@pytest.fixture(scope="module")
def studio_frames() -> dataset.Frames:
    return dataset.render_scenes([SCENES_DIR / "studio.xml"], 12, 160, seed=3, long_sides_px=(160,))


def test_the_map_loss_weights_object_pixels_and_averages_over_goals():
    torch.manual_seed(0)
    model = EmbeddedSegNet(SMALL)
    columns = torch.randn(1, 1, 2, 176)
    target = torch.tensor([[[[1.0, 0.0], [0.0, 0.0]]]])  # pixel 0 is on goal 0's object, pixel 1 is background
    text = F.normalize(torch.randn(2, 384), dim=-1)
    logits = model.head.logits(model.head.pixel_embeddings(columns), model.head.text_embeddings(text))[0, 0]
    p = torch.sigmoid(logits)  # (2 pixels, 2 goals)
    bce = -(3.0 * target[0, 0] * torch.log(p) + (1 - target[0, 0]) * torch.log(1 - p))
    expected = (5.0 * bce[0].mean() + 1.0 * bce[1].mean()) / 6.0
    loss = train_embedded.map_loss(model, columns, target, text, positive_weight=3.0)
    assert loss.item() == pytest.approx(expected.item(), rel=1e-6)


def test_the_context_head_sees_its_neighbours_and_the_pixel_head_does_not():
    torch.manual_seed(0)
    columns = torch.randn(1, 20, 20, 176)
    changed = columns.clone()
    changed[0, 10, 14] += 5.0  # four cells right of (10, 10)
    for head, moves in (("context", True), ("pixel", False)):
        model = EmbeddedSegNet(EmbeddedConfig(head=head, hidden_channels=16)).eval()
        with torch.no_grad():
            before = model.head.pixel_embeddings(columns)[0, 10, 10]
            after = model.head.pixel_embeddings(changed)[0, 10, 10]
        assert (not torch.allclose(before, after)) == moves, head


def test_a_short_run_on_whole_maps_lowers_the_loss(studio_frames):
    torch.manual_seed(0)
    model = EmbeddedSegNet(SMALL)
    model.trunk.load_imagenet()
    model.train()
    trained = torch.tensor([vocabulary.category_id(c) for c in vocabulary.VOCABULARY])
    columns, targets = train_embedded.view_maps(model, studio_frames, trained)
    assert columns.shape == (12, 40, 40, 176) and targets.shape == (12, 40, 40, len(trained))
    assert targets.float().sum(-1).max() <= 1.0 + 1e-3  # shares of one cell
    text = torch.from_numpy(np.random.default_rng(0).standard_normal((len(trained), 384)).astype(np.float32))
    text = F.normalize(text, dim=-1)
    optimiser = torch.optim.AdamW(model.head.parameters(), lr=3e-3)
    losses = []
    for _ in range(60):
        loss = train_embedded.map_loss(model, columns.float(), targets.float(), text)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        losses.append(loss.item())
    assert losses[-1] < 0.5 * losses[0], (losses[0], losses[-1])


def test_the_cli_ships_a_context_head_that_loads_and_segments(tmp_path):
    out = tmp_path / "seg"
    assert train_embedded.main([
        "--scenes", "studio", "--val-scenes", "studio", "--frames-per-scene", "8", "--val-frames-per-scene", "4",
        "--render-long-side", "160", "--head", "context", "--hidden-channels", "16", "--minutes", "0.02",
        "--threads", "1", "--baseline", str(segmenter_dir("embedded")), "--out", str(out)]) == 0
    model = load_model(out)
    assert isinstance(model.head, ContextHead) and model.config == EmbeddedConfig(head="context", hidden_channels=16)
    card = (out / "card.md").read_text()
    assert "dilated convolutions" in card and f"the baseline {segmenter_dir('embedded')}, on the same views" in card
    segmenter = build_segmenter("embedded", weights=out)
    chosen = json.loads(safe_open(str(out / "model.safetensors"), framework="pt").metadata()["info"])["validation"]
    assert segmenter.thresholds.default == chosen["threshold"]  # uncalibrated: the held-out choice
    save_weights(tmp_path / "bare" / "model.safetensors", EmbeddedSegNet(SMALL), info={})  # records no choice
    assert EmbeddedSegmenter.default_threshold(tmp_path / "bare") == EmbeddedSegmenter.DEFAULT_THRESHOLD
    rgb = np.zeros((90, 160, 3), np.uint8)
    result = segmenter.segment(rgb, "sofa")
    assert result.mask.shape == (90, 160) and 0.0 <= result.confidence.min() <= result.confidence.max() <= 1.0

    with pytest.raises(UserError, match="--head pixel does not match"):
        train_embedded.main(["--scenes", "studio", "--val-scenes", "studio", "--init", str(out), "--head", "pixel",
                             "--out", str(tmp_path / "other")])
    assert not (tmp_path / "other").exists()


def test_an_unknown_head_is_refused():
    with pytest.raises(UserError, match="unknown embedded segmenter head 'unet'"):
        EmbeddedSegNet(EmbeddedConfig(head="unet"))
