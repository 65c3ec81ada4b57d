"""The Stereolabs ZED X left camera through ``pyzed.sl`` (the ZED SDK's Python API) as a ``Camera``.

``pyzed.sl`` ships only with the ZED SDK (``python3 /usr/local/zed/get_python_api.py`` after
installing the SDK); the unrelated PyPI package called ``pyzed`` is not it. A grab thread keeps the
newest left image (BGRA converted to RGB) and, when enabled, the depth map in metres. The left
camera's calibration gives the intrinsics and FOV, from which the simulated camera can be set up
(``CameraIntrinsics.to_profile``). With ``[zedx].crop_to`` every frame (and depth map) is cut to the
centred window that sees that sim camera's field of view (``ovnav.sim.camera.crop_window_px``), and
``intrinsics`` describe the cut frames; ``sensor_intrinsics`` keep the whole image's.
"""

import importlib
import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from ovnav.errors import UserError
from ovnav.hal.config import ZedXConfig
from ovnav.hal.contract import Camera, CameraFrame, check_fresh
from ovnav.sim.camera import CameraProfile, crop_window_px, profile

INSTALL_HINT = ("the ZED X needs pyzed.sl from the ZED SDK: install the SDK from stereolabs.com, then run "
                "'python3 /usr/local/zed/get_python_api.py' (the PyPI package named 'pyzed' is unrelated)")
RESOLUTIONS_PX = {"SVGA": (960, 600), "HD1080": (1920, 1080), "HD1200": (1920, 1200)}


def import_sl():
    """``pyzed.sl``, or a ``UserError`` with the install hint."""
    try:
        return importlib.import_module("pyzed.sl")
    except ImportError:
        raise UserError(INSTALL_HINT) from None


@dataclass(frozen=True)
class CameraIntrinsics:
    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    hfov_deg: float
    vfov_deg: float

    def to_profile(self, mount_height_m: float, name: str = "zedx") -> CameraProfile:
        """The sim camera that sees like this one (same resolution and horizontal FOV)."""
        return CameraProfile.from_calibration(name, self.width_px, self.height_px, self.fx_px, mount_height_m)

    def cropped(self, x0_px: int, y0_px: int, width_px: int, height_px: int) -> "CameraIntrinsics":
        """The intrinsics of the window ``[y0:y0+height, x0:x0+width]`` of this image."""
        hfov_deg = math.degrees(2 * math.atan(width_px / (2 * self.fx_px)))
        vfov_deg = math.degrees(2 * math.atan(height_px / (2 * self.fy_px)))
        return CameraIntrinsics(width_px, height_px, self.fx_px, self.fy_px, self.cx_px - x0_px, self.cy_px - y0_px,
                                hfov_deg, vfov_deg)


class ZedXCamera(Camera):
    def __init__(self, config: ZedXConfig, open_timeout_s: float = 5.0):
        if config.resolution not in RESOLUTIONS_PX:
            raise UserError(f"[zedx].resolution {config.resolution!r}; choose one of: {', '.join(RESOLUTIONS_PX)}")
        self.config = config
        self.open_timeout_s = open_timeout_s
        self.intrinsics: CameraIntrinsics | None = None
        """Of the frames ``read`` returns (after the crop)."""
        self.sensor_intrinsics: CameraIntrinsics | None = None
        self.crop_px: tuple[int, int, int, int] | None = None
        """(x0, y0, width, height) of the window cut from every frame; None: the whole frame."""
        self.grab_errors = 0
        self._latest: CameraFrame | None = None
        self._count = 0
        self._new_frame = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def connect(self) -> None:
        sl = import_sl()
        cfg = self.config
        init = sl.InitParameters()
        init.camera_resolution = getattr(sl.RESOLUTION, cfg.resolution)
        init.camera_fps = cfg.fps
        init.coordinate_units = sl.UNIT.METER
        init.depth_mode = getattr(sl.DEPTH_MODE, cfg.depth_mode) if cfg.depth else sl.DEPTH_MODE.NONE
        if cfg.serial_number:
            init.set_from_serial_number(cfg.serial_number)
        self._sl, self._cam = sl, sl.Camera()
        status = self._cam.open(init)
        if status != sl.ERROR_CODE.SUCCESS:
            raise UserError(f"cannot open the ZED X ({status}); check the GMSL cable and that ZED_Explorer sees it")
        info = self._cam.get_camera_information().camera_configuration
        left = info.calibration_parameters.left_cam
        sensor = CameraIntrinsics(int(info.resolution.width), int(info.resolution.height), float(left.fx),
                                  float(left.fy), float(left.cx), float(left.cy), float(left.h_fov), float(left.v_fov))
        self.sensor_intrinsics, self.intrinsics, self.crop_px = sensor, sensor, None
        if cfg.crop_to != "none":
            try:
                self.crop_px = crop_window_px(sensor.fx_px, sensor.cx_px, sensor.cy_px, sensor.width_px,
                                              sensor.height_px, profile(cfg.crop_to), f"[zedx].crop_to {cfg.crop_to!r}")
            except UserError:
                self._cam.close()
                raise
            self.intrinsics = sensor.cropped(*self.crop_px)
        self._stop.clear()
        self._thread = threading.Thread(target=self._grab_loop, name="zedx-grab", daemon=True)
        self._thread.start()

    def _grab_loop(self) -> None:
        sl = self._sl
        runtime, image, depth = sl.RuntimeParameters(), sl.Mat(), sl.Mat()
        while not self._stop.is_set():
            if self._cam.grab(runtime) != sl.ERROR_CODE.SUCCESS:
                self.grab_errors += 1
                time.sleep(0.005)
                continue
            self._cam.retrieve_image(image, sl.VIEW.LEFT)
            window = self._window()
            rgb = np.ascontiguousarray(image.get_data()[window][:, :, 2::-1])
            depth_m = None
            if self.config.depth:
                self._cam.retrieve_measure(depth, sl.MEASURE.DEPTH)
                depth_m = np.array(depth.get_data()[window], np.float32)
            stamp_ns = int(self._cam.get_timestamp(sl.TIME_REFERENCE.IMAGE).get_nanoseconds())
            with self._new_frame:
                self._latest = CameraFrame(rgb, depth_m, stamp_ns, time.monotonic())
                self._count += 1
                self._new_frame.notify_all()

    def _window(self) -> tuple[slice, slice]:
        if self.crop_px is None:
            return slice(None), slice(None)
        x0, y0, width, height = self.crop_px
        return slice(y0, y0 + height), slice(x0, x0 + width)

    def read(self, timeout_s: float = 1.0) -> CameraFrame:
        with self._new_frame:
            seen = self._count
            if not self._new_frame.wait_for(lambda: self._count > seen, timeout_s):
                raise TimeoutError(f"no ZED X frame within {timeout_s} s ({self.grab_errors} grab errors)")
            return self._latest

    @property
    def last_received_s(self) -> float | None:
        latest = self._latest
        return None if latest is None else latest.received_s

    def read_latest(self, max_age_s: float) -> CameraFrame:
        with self._new_frame:
            return check_fresh(self._latest, max_age_s, "ZED X")

    def disconnect(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None
            self._cam.close()

