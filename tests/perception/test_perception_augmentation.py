"""Lighting augmentation (appendix H.1, Table I): sampled ranges, order of operations, clipping, seeding."""

import colorsys

import numpy as np
import pytest

from ovnav.perception.augmentation import (
    LightingAugmentation, LightingConfig, LightingParams, apply_params, sample_params,
)


def test_sampled_factors_stay_in_table_i_bounds():
    rng = np.random.default_rng(3)
    draws = [sample_params(rng) for _ in range(4000)]
    brightness = np.array([d.brightness for d in draws])
    contrast = np.array([d.contrast for d in draws])
    saturation = np.array([d.saturation for d in draws])
    hue = np.array([d.hue_shift for d in draws])
    gamma = np.array([d.gamma for d in draws])
    shadows = [d for d in draws if d.shadow_box is not None]
    for values, lo, hi in ((brightness, 0.5, 1.5), (contrast, 0.5, 1.5), (saturation, 0.7, 1.3),
                           (hue, -0.1, 0.1), (gamma, 0.6, 1.4)):
        assert values.min() >= lo and values.max() <= hi
        # uniform: the sample covers the range and its mean sits in the middle
        assert values.min() < lo + 0.02 * (hi - lo) and values.max() > hi - 0.02 * (hi - lo)
        assert values.mean() == pytest.approx((lo + hi) / 2, abs=0.03 * (hi - lo))
    assert len(shadows) / len(draws) == pytest.approx(0.5, abs=0.03)
    factors = np.array([d.shadow_factor for d in shadows])
    assert factors.min() >= 0.4 and factors.max() <= 0.8
    for d in shadows:
        x1, y1, x2, y2 = d.shadow_box
        assert 0 <= x1 <= x2 <= 1 and 0 <= y1 <= y2 <= 1


def _params(**changes) -> LightingParams:
    base = dict(brightness=1.0, contrast=1.0, saturation=1.0, hue_shift=0.0, gamma=1.0, shadow_box=None,
                shadow_factor=1.0)
    base.update(changes)
    return LightingParams(**base)


def test_identity_parameters_leave_the_image_unchanged():
    image = np.random.default_rng(0).random((6, 8, 3)).astype(np.float32)
    assert np.allclose(apply_params(image, _params()), image, atol=1e-5)


def test_each_operation_matches_its_definition():
    image = np.random.default_rng(1).random((6, 8, 3)).astype(np.float32) * 0.6
    assert np.allclose(apply_params(image, _params(brightness=1.5)), image * 1.5, atol=1e-5)
    assert np.allclose(apply_params(image, _params(gamma=1.4)), image ** 1.4, atol=1e-5)
    grey = image @ np.array([0.299, 0.587, 0.114], np.float32)
    expected = np.clip((image - grey.mean()) * 0.5 + grey.mean(), 0, 1)
    assert np.allclose(apply_params(image, _params(contrast=0.5)), expected, atol=1e-5)
    hue = apply_params(image, _params(hue_shift=0.08))
    h, s, v = colorsys.rgb_to_hsv(*image[2, 3])
    assert np.allclose(hue[2, 3], colorsys.hsv_to_rgb((h + 0.08) % 1.0, s, v), atol=1e-5)
    shadowed = apply_params(image, _params(shadow_box=(0.0, 0.0, 0.5, 0.5), shadow_factor=0.4))
    assert np.allclose(shadowed[:3, :4], image[:3, :4] * 0.4, atol=1e-5)
    assert np.allclose(shadowed[3:, :], image[3:, :], atol=1e-5)


def test_brightness_then_contrast_order_and_clipping():
    image = np.full((4, 4, 3), 0.8, np.float32)
    image[0, 0] = 0.2
    out = apply_params(image, _params(brightness=1.5, contrast=1.5))
    # brightness first: 0.8 -> 1.2 clipped to 1.0, 0.2 -> 0.3; then contrast around the new mean
    mean = (15 * 1.0 + 0.3) / 16
    assert out[1, 1, 0] == pytest.approx(min(1.0, (1.0 - mean) * 1.5 + mean), abs=1e-5)
    assert (0.3 - mean) * 1.5 + mean < 0 and out[0, 0, 0] == 0.0  # clipped at 0
    assert out.min() >= 0.0 and out.max() <= 1.0


def test_uint8_transform_is_seeded_and_clipped():
    rgb = np.random.default_rng(2).integers(0, 256, (32, 24, 3), dtype=np.uint8)
    a, b, c = LightingAugmentation(seed=7), LightingAugmentation(seed=7), LightingAugmentation(seed=8)
    out_a, out_b, out_c = a(rgb), b(rgb), c(rgb)
    assert out_a.dtype == np.uint8 and out_a.shape == rgb.shape
    assert np.array_equal(out_a, out_b)
    assert not np.array_equal(out_a, out_c)
    floats = LightingAugmentation(seed=5, config=LightingConfig(p_bright=0.5)).apply_float(rgb / 255.0)
    assert floats.dtype == np.float32 and floats.min() >= 0.0 and floats.max() <= 1.0
    with pytest.raises(ValueError, match="uint8"):
        a(rgb.astype(np.float32))
