"""Random lighting augmentation of the paper's appendix H.1 (Table I) as an observation transform.

Per image, with independently sampled factors, in this order:

1. colour jitter: brightness x alpha_b, contrast (blend with the mean grey level) alpha_c,
   saturation (blend with the per-pixel grey level) alpha_s, each ~ U(1 - p, 1 + p) with
   p = 0.5, 0.5, 0.3; then a hue shift delta_h ~ U(-0.1, 0.1) (fraction of the colour circle);
2. gamma correction: I <- I ** gamma, gamma ~ U(0.6, 1.4);
3. random shadow: with probability 0.5 a random axis-aligned rectangle is multiplied by s ~ U(0.4, 0.8);
4. clip to [0, 1].

Each jitter step clips to [0, 1] like torchvision's colour jitter. ``LightingAugmentation`` works on
float images in [0, 1] and on uint8 RGB (the env's observation) and is seeded.
"""

from dataclasses import dataclass

import numpy as np

_GREY_WEIGHTS = np.array([0.299, 0.587, 0.114], np.float32)


@dataclass(frozen=True)
class LightingConfig:
    """Table I of the paper."""

    p_bright: float = 0.5
    p_contrast: float = 0.5
    p_saturation: float = 0.3
    p_hue: float = 0.1
    gamma_min: float = 0.6
    gamma_max: float = 1.4
    p_shadow: float = 0.5
    shadow_min: float = 0.4
    shadow_max: float = 0.8


@dataclass(frozen=True)
class LightingParams:
    """The factors sampled for one image (kept so tests and logs can check them)."""

    brightness: float
    contrast: float
    saturation: float
    hue_shift: float
    gamma: float
    shadow_box: tuple[float, float, float, float] | None
    """``(x1, y1, x2, y2)`` as fractions of width and height, or None for no shadow."""
    shadow_factor: float


def sample_params(rng: np.random.Generator, config: LightingConfig = LightingConfig()) -> LightingParams:
    """Draw one image's factors from the Table I distributions."""
    brightness = rng.uniform(1 - config.p_bright, 1 + config.p_bright)
    contrast = rng.uniform(1 - config.p_contrast, 1 + config.p_contrast)
    saturation = rng.uniform(1 - config.p_saturation, 1 + config.p_saturation)
    hue_shift = rng.uniform(-config.p_hue, config.p_hue)
    gamma = rng.uniform(config.gamma_min, config.gamma_max)
    box = None
    factor = 1.0
    if rng.random() < config.p_shadow:
        xs = np.sort(rng.uniform(0.0, 1.0, 2))
        ys = np.sort(rng.uniform(0.0, 1.0, 2))
        box = (float(xs[0]), float(ys[0]), float(xs[1]), float(ys[1]))
        factor = rng.uniform(config.shadow_min, config.shadow_max)
    return LightingParams(
        float(brightness), float(contrast), float(saturation), float(hue_shift), float(gamma), box, float(factor)
    )


def _grey(image: np.ndarray) -> np.ndarray:
    return image @ _GREY_WEIGHTS  # (H, W)


def _shift_hue(image: np.ndarray, shift: float) -> np.ndarray:
    """Rotate the hue of an (H, W, 3) float image in [0, 1] by ``shift`` turns (HSV round trip)."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    maxc = image.max(axis=-1)
    minc = image.min(axis=-1)
    chroma = maxc - minc
    safe = np.where(chroma > 0, chroma, 1.0)
    hue = np.where(
        maxc == r, ((g - b) / safe) % 6.0, np.where(maxc == g, (b - r) / safe + 2.0, (r - g) / safe + 4.0)
    )
    hue = np.where(chroma > 0, hue / 6.0, 0.0)
    hue = (hue + shift) % 1.0
    # back to RGB from (hue, chroma, value)
    h6 = hue * 6.0
    x = chroma * (1.0 - np.abs(h6 % 2.0 - 1.0))
    sector = np.floor(h6).astype(np.int32) % 6
    zeros = np.zeros_like(chroma)
    table_r = np.stack([chroma, x, zeros, zeros, x, chroma])
    table_g = np.stack([x, chroma, chroma, x, zeros, zeros])
    table_b = np.stack([zeros, zeros, x, chroma, chroma, x])
    index = sector[None]
    m = (maxc - chroma)[..., None]
    rgb = np.stack(
        [np.take_along_axis(t, index, 0)[0] for t in (table_r, table_g, table_b)], axis=-1
    )
    return (rgb + m).astype(np.float32)


def apply_params(image: np.ndarray, params: LightingParams) -> np.ndarray:
    """Apply sampled factors to an (H, W, 3) float image in [0, 1]; returns a new float32 image."""
    out = np.clip(np.asarray(image, np.float32) * params.brightness, 0.0, 1.0)
    mean_grey = float(_grey(out).mean())
    out = np.clip((out - mean_grey) * params.contrast + mean_grey, 0.0, 1.0)
    grey = _grey(out)[..., None]
    out = np.clip((out - grey) * params.saturation + grey, 0.0, 1.0)
    out = np.clip(_shift_hue(out, params.hue_shift), 0.0, 1.0)
    out = out ** params.gamma
    if params.shadow_box is not None:
        height, width = out.shape[:2]
        x1, y1, x2, y2 = params.shadow_box
        c1, c2 = int(round(x1 * width)), int(round(x2 * width))
        r1, r2 = int(round(y1 * height)), int(round(y2 * height))
        out[r1:r2, c1:c2] *= params.shadow_factor
    return np.clip(out, 0.0, 1.0)


class LightingAugmentation:
    """Seeded random lighting transform: ``aug(rgb_uint8) -> rgb_uint8``, ``aug.apply_float(img) -> img``."""

    def __init__(self, seed: int | None = 0, config: LightingConfig = LightingConfig()):
        self.config = config
        self.rng = np.random.default_rng(seed)
        self.last_params: LightingParams | None = None

    def apply_float(self, image: np.ndarray) -> np.ndarray:
        """(H, W, 3) float in [0, 1] -> (H, W, 3) float32 in [0, 1], with fresh random factors."""
        self.last_params = sample_params(self.rng, self.config)
        return apply_params(image, self.last_params)

    def __call__(self, rgb: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 RGB -> (H, W, 3) uint8 RGB, with fresh random factors."""
        out = self.apply_float(_unit_float(rgb))
        return np.round(out * 255.0).astype(np.uint8)

    def again(self, rgb: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 RGB with the factors of the last call (the same view at another size)."""
        if self.last_params is None:
            raise ValueError("again() needs an earlier call that drew the factors")
        return np.round(apply_params(_unit_float(rgb), self.last_params) * 255.0).astype(np.uint8)


def _unit_float(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {rgb.dtype} {rgb.shape}")
    return rgb.astype(np.float32) / 255.0
