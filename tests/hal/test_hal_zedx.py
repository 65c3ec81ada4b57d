"""The ZED X camera against a fake ``pyzed.sl`` (the SDK's side of the API), injected via sys.modules."""

import sys

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.hal.config import ZedXConfig
from ovnav.hal.contract import StaleSensor
from ovnav.hal.zedx import ZedXCamera


def test_left_rgb_depth_and_calibration(fake_pyzed):
    camera = ZedXCamera(ZedXConfig(depth=True, resolution="SVGA", serial_number=1234))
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
