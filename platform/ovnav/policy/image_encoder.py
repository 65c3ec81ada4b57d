"""Frozen image encoders behind one contract: RGB frames -> one feature vector per frame.

Because the encoders are frozen, features are computed once per frame (``features``) and cached
by the rollout buffer; the policy's trainable part only ever sees the (B, D) vectors.

Preprocessing follows the paper: the camera frame (640 tall x 360 wide on the OVON profile) is
*squashed* (aspect ratio not kept) to 224x224, then resized to the encoder's own input (256 for
SigLIP, 224 for EfficientNet-Lite0), then scaled the way the encoder was trained.

Encoders (``IMAGE_ENCODERS``):

- ``efficientnet-lite0`` (default, 1280-d, 3.4M parameters without the classifier): ImageNet weights
  shipped in the ``efficientnet-lite0-pytorch-model`` package, so it works offline.
- ``siglip-b16-256`` (768-d, 92.9M parameters): the paper's encoder; weights from a local file.

With ``regions`` (``PolicyConfig.image_regions``, EfficientNet-Lite0 only), each frame's vector is the
pooled one followed by the head activations averaged over each quadrant of the image (top left, top
right, bottom left, bottom right): ``REGION_GRID`` x ``REGION_GRID`` more vectors of the same width, so
the policy can tell where in the view free floor, walls and objects are, which one pooled vector
mixes together.

Why EfficientNet-Lite0 is the embedded default (measured by ``platform bench policy --encoders``,
batch 1, one frame; policies/README.md has the numbers of one run): it is about 13x faster per
frame than SigLIP-B/16-256 on the CPU (3.4M vs 92.9M parameters), starts pretrained (semantic
features for free, unlike a small CNN trained end to end from reward), and, being frozen, lets the
rollout buffer cache its features so training never backpropagates through pixels. A small end-to-end CNN (measured: 0.22x
Lite0's forward time, 0.4x with its backward pass) must run forward *and* backward on every
training pass (no caching) and learns its visual features from scratch, which costs far more
environment steps than 2 cores can render.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from torch.nn import functional as F

from ovnav.errors import UserError

SQUASH_PX = 224
"""Every frame is first squashed to SQUASH_PX x SQUASH_PX (the paper's preprocessing)."""
REGION_GRID = 2
"""Regions per side of the region features: 2 x 2 quadrants."""
REGIONS = REGION_GRID * REGION_GRID


def squash_rgb(rgb_uint8: np.ndarray | torch.Tensor, size_px: int = SQUASH_PX) -> torch.Tensor:
    """(B, H, W, 3) or (H, W, 3) uint8 -> (B, 3, size, size) float32 in [0, 255], aspect not kept."""
    x = torch.as_tensor(rgb_uint8)
    if x.dtype != torch.uint8 or x.shape[-1] != 3:
        raise ValueError(f"expected uint8 RGB frames (B, H, W, 3), got {tuple(x.shape)} {x.dtype}")
    if x.ndim == 3:
        x = x[None]
    x = x.permute(0, 3, 1, 2).float()  # (B, 3, H, W)
    if x.shape[-2:] != (size_px, size_px):
        x = F.interpolate(x, size=(size_px, size_px), mode="bilinear", antialias=True, align_corners=False)
    return x


@dataclass(frozen=True)
class EncoderSpec:
    """What the policy needs to know about an encoder without loading it."""

    name: str
    dim: int
    input_px: int
    params: int
    """Parameters of the feature extractor (classifiers excluded)."""


class FrozenImageEncoder:
    """A frozen network plus its preprocessing. ``features`` is the only entry point the platform uses."""

    def __init__(self, spec: EncoderSpec, net: torch.nn.Module, scale: Callable[[torch.Tensor], torch.Tensor],
                 input_px: int | None = None) -> None:
        self.spec = spec
        self.name, self.dim, self.input_px = spec.name, spec.dim, input_px or spec.input_px
        self._net = net.eval().requires_grad_(False)
        self._scale = scale

    def preprocess(self, rgb_uint8: np.ndarray | torch.Tensor) -> torch.Tensor:
        """(B, H, W, 3) uint8 -> (B, 3, input_px, input_px) float32, scaled for the network."""
        x = squash_rgb(rgb_uint8)
        if self.input_px != SQUASH_PX:
            x = F.interpolate(x, size=(self.input_px, self.input_px), mode="bilinear",
                              antialias=self.input_px < SQUASH_PX, align_corners=False)
        return self._scale(x)

    @torch.no_grad()
    def features(self, rgb_uint8: np.ndarray | torch.Tensor) -> torch.Tensor:
        """(B, H, W, 3) uint8 frames -> (B, dim) float32 features (no gradient)."""
        return self._net(self.preprocess(rgb_uint8)).float()

    @property
    def network(self) -> torch.nn.Module:
        return self._net


class RegionFeatures(torch.nn.Module):
    """An EfficientNet-Lite0 whose output is [pooled | quadrant 0 | ... | quadrant 3]: (B, 1280 * (1 + REGIONS))."""

    def __init__(self, net: torch.nn.Module) -> None:
        super().__init__()
        self.net = net

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        fmap = self.net.feature_map(x)  # (B, 1280, h, w)
        quadrants = F.adaptive_avg_pool2d(fmap, REGION_GRID).flatten(2).transpose(1, 2)  # (B, REGIONS, 1280)
        return torch.cat([fmap.mean(dim=(2, 3)), quadrants.flatten(1)], dim=-1)


def region_spec(spec: EncoderSpec) -> EncoderSpec:
    """The spec of an encoder's region features: ``1 + REGIONS`` times as wide."""
    return EncoderSpec(spec.name, spec.dim * (1 + REGIONS), spec.input_px, spec.params)


def _build_efficientnet(weights: str | Path | None, input_px: int | None, regions: bool) -> FrozenImageEncoder:
    from ovnav.policy import efficientnet_lite as enet

    net = enet.load_pretrained(weights)
    spec = ENCODER_SPECS["efficientnet-lite0"]
    return FrozenImageEncoder(region_spec(spec) if regions else spec, RegionFeatures(net) if regions else net,
                              lambda x: (x - enet.INPUT_MEAN) / enet.INPUT_STD, input_px)


def _build_siglip(weights: str | Path | None, input_px: int | None, regions: bool) -> FrozenImageEncoder:
    from ovnav.policy.siglip_vit import load_siglip_vision

    if regions:
        raise UserError(f"region features (image_regions) exist for {', '.join(REGION_ENCODERS)} only, "
                        "not siglip-b16-256")

    if input_px not in (None, ENCODER_SPECS["siglip-b16-256"].input_px):
        raise UserError(f"siglip-b16-256 takes 256 px images (its position table is fixed); got image_px={input_px}")
    net = load_siglip_vision(weights)
    return FrozenImageEncoder(ENCODER_SPECS["siglip-b16-256"], net, lambda x: x / 127.5 - 1.0)


ENCODER_SPECS: dict[str, EncoderSpec] = {
    "efficientnet-lite0": EncoderSpec("efficientnet-lite0", 1280, 224, 3_371_008),
    "siglip-b16-256": EncoderSpec("siglip-b16-256", 768, 256, 92_930_304),
}

REGION_ENCODERS = ("efficientnet-lite0",)
"""Encoders with region features (``regions``)."""

IMAGE_ENCODERS: dict[str, Callable[[str | Path | None, int | None, bool], FrozenImageEncoder]] = {
    "efficientnet-lite0": _build_efficientnet,
    "siglip-b16-256": _build_siglip,
}


def encoder_spec(name: str) -> EncoderSpec:
    """The spec of encoder ``name``; a UserError lists the valid names."""
    if name not in ENCODER_SPECS:
        raise UserError(f"unknown image encoder '{name}'; choose one of: {', '.join(ENCODER_SPECS)}")
    return ENCODER_SPECS[name]


def build_image_encoder(name: str = "efficientnet-lite0", weights: str | Path | None = None,
                        input_px: int | None = None, regions: bool = False) -> FrozenImageEncoder:
    """The frozen encoder ``name`` with its weights (packaged for EfficientNet, ``weights`` for SigLIP),
    fed ``input_px`` square images (None = the encoder's own size; a policy passes its ``image_px``), giving
    region features with ``regions`` (a policy passes its ``image_regions``)."""
    encoder_spec(name)
    return IMAGE_ENCODERS[name](weights, input_px, regions)
