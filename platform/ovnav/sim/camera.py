"""Camera profiles: resolution, field of view and mount height of the robot's camera.

``ovon`` is the benchmark camera of HM3D-OVON (portrait 360 x 640, HFOV 42 deg, 1.31 m high).
``zedx`` is the real robot's Stereolabs ZED X left camera; copy its resolution and FOV from the
camera's calibration (``CameraProfile.from_calibration``) so sim and robot see alike.
``zedx-crop`` is the centre of the ZED X image cut to the ``ovon`` field of view and aspect ratio,
from the ZED X's mount: what a policy trained on ``ovon`` sees on the robot with ``[zedx].crop_to =
"ovon"`` (``ovnav.hal.zedx``). Only the mount height (0.8 m against 1.31 m) still differs.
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

    def cropped_to(self, target: "CameraProfile", name: str) -> "CameraProfile":
        """The centred window of this camera that sees ``target``'s horizontal FOV and aspect ratio,
        from this camera's mount (``crop_window_px`` gives its size)."""
        _, _, width, height = crop_window_px(self.focal_px, self.width_px / 2, self.height_px / 2, self.width_px,
                                             self.height_px, target, self.name)
        return replace(self, name=name, width_px=width, height_px=height, hfov_deg=target.hfov_deg)


def crop_window_px(focal_px: float, cx_px: float, cy_px: float, width_px: int, height_px: int,
                   target: CameraProfile, source: str) -> tuple[int, int, int, int]:
    """(x0, y0, width, height) pixels of the window, centred on the principal point ``(cx_px, cy_px)``, of a
    ``width_px`` x ``height_px`` image with focal length ``focal_px`` that has ``target``'s horizontal FOV and
    aspect ratio. A ``UserError`` naming ``source`` when the window does not fit in the image."""
    crop_w = round(2 * focal_px * math.tan(math.radians(target.hfov_deg) / 2))
    crop_h = round(crop_w * target.height_px / target.width_px)
    x0, y0 = round(cx_px - crop_w / 2), round(cy_px - crop_h / 2)
    if x0 < 0 or y0 < 0 or x0 + crop_w > width_px or y0 + crop_h > height_px:
        raise UserError(f"{source}: a {crop_w} x {crop_h} px window for the {target.name!r} field of view "
                        f"(HFOV {target.hfov_deg:g} deg) does not fit in its {width_px} x {height_px} px image "
                        f"around ({cx_px:.0f}, {cy_px:.0f}); crop to a narrower camera or not at all")
    return x0, y0, crop_w, crop_h


OVON = CameraProfile("ovon", width_px=360, height_px=640, hfov_deg=42.0, mount_height_m=1.31)
ZEDX = CameraProfile("zedx", width_px=960, height_px=600, hfov_deg=105.0, mount_height_m=0.8)
PROFILES: dict[str, CameraProfile] = {
    "ovon": OVON,
    "zedx": ZEDX,
    "zedx-crop": ZEDX.cropped_to(OVON, "zedx-crop"),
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
