"""The ZED X camera against a fake ``pyzed.sl`` (the SDK's side of the API), injected via sys.modules."""

import sys

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.hal.config import ZedXConfig
from ovnav.hal.contract import StaleSensor
from ovnav.hal.zedx import ZedXCamera
from ovnav.sim.camera import PROFILES, CameraProfile, crop_window_px


def test_left_rgb_depth_and_calibration(fake_pyzed):
    camera = ZedXCamera(ZedXConfig(depth=True, resolution="SVGA", serial_number=1234, crop_to="none"))
    camera.connect()
    try:
        first = camera.read(timeout_s=2.0)
        second = camera.read(timeout_s=2.0)
        latest = camera.read_latest(max_age_s=1.0)
    finally:
        camera.disconnect()
    zed = fake_pyzed.opened[0]
    assert zed.init.camera_resolution == "SVGA" and zed.init.depth_mode == "NEURAL_LIGHT"
    assert zed.init.coordinate_units == "METER" and zed.init.serial == 1234
    assert not zed.is_open
    assert first.rgb.shape == (600, 960, 3) and first.rgb.dtype == np.uint8
    assert (first.rgb[..., 2] == 255).all()  # BGRA blue -> RGB channel 2
    assert first.rgb[0, 10, 0] == 10  # BGRA red (channel 2) -> RGB channel 0
    assert second.timestamp_ns > first.timestamp_ns
    assert latest.timestamp_ns >= second.timestamp_ns
    assert first.depth_m.shape == (600, 960) and np.allclose(first.depth_m, 2.5)
    intr = camera.intrinsics
    assert (intr.width_px, intr.height_px, intr.fx_px) == (960, 600, 368.0)
    profile = intr.to_profile(mount_height_m=0.8)
    assert profile.hfov_deg == pytest.approx(intr.hfov_deg)
    assert profile.focal_px == pytest.approx(368.0)


def test_read_latest_reports_stale_frames(fake_pyzed):
    camera = ZedXCamera(ZedXConfig())
    with pytest.raises(StaleSensor):
        camera.read_latest(max_age_s=1.0)


def test_missing_sdk_gives_the_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyzed", None)
    monkeypatch.setitem(sys.modules, "pyzed.sl", None)
    with pytest.raises(UserError, match="get_python_api.py"):
        ZedXCamera(ZedXConfig()).connect()


def test_bad_resolution_is_a_user_error():
    with pytest.raises(UserError, match="SVGA"):
        ZedXCamera(ZedXConfig(resolution="VGA"))


def test_crop_to_ovon_delivers_the_ovon_field_of_view(fake_pyzed):
    camera = ZedXCamera(ZedXConfig(depth=True, crop_to="ovon"))
    camera.connect()
    try:
        frame = camera.read(timeout_s=2.0)
    finally:
        camera.disconnect()
    # fx 368 px: the 42 deg window is 2 * 368 * tan(21 deg) = 282.5 -> 283 px wide, 283 * 16 / 9 -> 503 high,
    # centred on the principal point (480, 300): x0 = 338, y0 = 48
    assert camera.crop_px == (338, 48, 283, 503)
    assert frame.rgb.shape == (503, 283, 3) and frame.depth_m.shape == (503, 283)
    assert frame.rgb[0, 0, 0] == 338 % 256 and frame.rgb[0, -1, 0] == (338 + 282) % 256  # fake red = column
    assert camera.sensor_intrinsics.width_px == 960
    intr = camera.intrinsics
    assert (intr.cx_px, intr.cy_px) == (142.0, 252.0)
    assert intr.hfov_deg == pytest.approx(42.0, abs=0.1) and intr.vfov_deg == pytest.approx(68.6, abs=0.1)
    assert intr.to_profile(0.8).hfov_deg == pytest.approx(PROFILES["zedx-crop"].hfov_deg, abs=0.1)


def test_crop_profile_is_the_ovon_view_from_the_zedx_mount():
    crop, ovon, zedx = PROFILES["zedx-crop"], PROFILES["ovon"], PROFILES["zedx"]
    assert (crop.width_px, crop.height_px) == (283, 503)
    assert crop.vfov_deg == pytest.approx(ovon.vfov_deg, abs=0.05)
    assert crop.mount_height_m == zedx.mount_height_m


def test_a_window_wider_than_the_image_is_refused():
    wide = CameraProfile("wide", 160, 90, 120.0, 1.0)
    with pytest.raises(UserError, match=r"\[zedx\].crop_to.*does not fit in its 960 x 600"):
        crop_window_px(368.0, 480.0, 300.0, 960, 600, wide, "[zedx].crop_to")
