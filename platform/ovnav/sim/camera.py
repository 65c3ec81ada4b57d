"""Camera profiles: resolution, field of view and mount height of the robot's camera.

``ovon`` is the benchmark camera of HM3D-OVON (portrait 360 x 640, HFOV 42 deg, 1.31 m high).
``zedx`` is the real robot's Stereolabs ZED X left camera; copy its resolution and FOV from the
camera's calibration (``CameraProfile.from_calibration``) so sim and robot see alike.
"""

import math
from dataclasses import dataclass, replace

from ovnav.errors import UserError


@dataclass(frozen=True)
class CameraProfile:
    name: str
    width_px: int
    height_px: int
    hfov_deg: float
    """Horizontal field of view."""
    mount_height_m: float
    """Height of the optical centre above the floor."""
    pitch_deg: float = 0.0
    """Tilt about the camera's horizontal axis; positive looks up."""

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view of a pinhole camera with square pixels (MuJoCo's ``fovy``)."""
        half = math.radians(self.hfov_deg) / 2
        return math.degrees(2 * math.atan(math.tan(half) * self.height_px / self.width_px))

    @property
    def focal_px(self) -> float:
        """Focal length in pixels (the same horizontally and vertically)."""
        return self.width_px / 2 / math.tan(math.radians(self.hfov_deg) / 2)

    def with_resolution(self, width_px: int, height_px: int) -> "CameraProfile":
        """The same camera at another resolution, keeping the horizontal FOV."""
        return replace(self, width_px=width_px, height_px=height_px)

    @classmethod
    def from_calibration(
        cls, name: str, width_px: int, height_px: int, fx_px: float, mount_height_m: float
    ) -> "CameraProfile":
        """A profile from a real camera's intrinsics (for the ZED X: ``left_cam.fx`` at that resolution)."""
        hfov_deg = math.degrees(2 * math.atan(width_px / (2 * fx_px)))
        return cls(name, width_px, height_px, hfov_deg, mount_height_m)


PROFILES: dict[str, CameraProfile] = {
    "ovon": CameraProfile("ovon", width_px=360, height_px=640, hfov_deg=42.0, mount_height_m=1.31),
    "zedx": CameraProfile("zedx", width_px=960, height_px=600, hfov_deg=105.0, mount_height_m=0.8),
}


def profile(name: str) -> CameraProfile:
    """The named profile; the error lists the valid names."""
    if name not in PROFILES:
        raise UserError(f"unknown camera profile {name!r}; choose one of: {', '.join(PROFILES)}")
    return PROFILES[name]


def parse_image_size(text: str | None) -> tuple[int, int] | None:
    """``--image-size WxH`` -> (width, height) pixels; None stays None (the profile's own size)."""
    if text is None:
        return None
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError as err:
        raise UserError(f"--image-size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 180x320") from err
    if w < 16 or h < 16:
        raise UserError(f"--image-size {text!r}: both sides must be at least 16 pixels")
    return w, h
