"""Fixtures for the HAL tests: unique DDS domains on loopback, free UDP ports, a fake ``pyzed.sl``."""

import itertools
import os
import socket
import sys
import types

import numpy as np
import pytest

from ovnav.hal.config import Mid360Config

_domains = itertools.count()


@pytest.fixture
def domain_id() -> int:
    """A DDS domain id no other test of this run uses (tests never share DDS traffic)."""
    return 20 + (os.getpid() * 7 + next(_domains)) % 200


def free_udp_ports(n: int) -> list[int]:
    socks = []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


@pytest.fixture
def lidar_config() -> Mid360Config:
    """A MID-360 config on loopback with free ports (the fake lidar listens on the first two)."""
    disc, cmd, host_cmd, push, points, imu = free_udp_ports(6)
    return Mid360Config(lidar_ip="127.0.0.1", host_ip="127.0.0.1", broadcast_ip="127.0.0.1",
                        discovery_port=disc, lidar_command_port=cmd, host_command_port=host_cmd,
                        host_push_port=push, host_point_port=points, host_imu_port=imu)


def make_fake_sl(width_px: int = 960, height_px: int = 600, fx_px: float = 368.0) -> types.ModuleType:
    """A stand-in for the ZED SDK's ``pyzed.sl`` with the calls the HAL makes (the other side of the API).

    Frames are a moving BGRA gradient whose blue channel is 255 (so BGRA->RGB order is checkable),
    depth is 2.5 m everywhere, calibration is a pinhole with ``fx_px``.
    """
    sl = types.ModuleType("pyzed.sl")

    class Enum:
        def __init__(self, *names):
            for i, name in enumerate(names):
                setattr(self, name, name)

    sl.RESOLUTION = Enum("SVGA", "HD1080", "HD1200")
    sl.DEPTH_MODE = Enum("NONE", "NEURAL_LIGHT", "NEURAL", "NEURAL_PLUS")
    sl.UNIT = Enum("METER")
    sl.VIEW = Enum("LEFT", "RIGHT")
    sl.MEASURE = Enum("DEPTH")
    sl.TIME_REFERENCE = Enum("IMAGE", "CURRENT")
    sl.ERROR_CODE = Enum("SUCCESS", "CAMERA_NOT_DETECTED")
    sl.opened = []

    class InitParameters:
        def __init__(self):
            self.camera_resolution, self.camera_fps = "HD1200", 30
            self.depth_mode, self.coordinate_units, self.serial = "NEURAL", "MILLIMETER", 0

        def set_from_serial_number(self, serial):
            self.serial = serial

    class RuntimeParameters:
        pass

    class Mat:
        def __init__(self):
            self.data = None

        def get_data(self):
            return self.data

    class Timestamp:
        def __init__(self, ns):
            self.ns = ns

        def get_nanoseconds(self):
            return self.ns

    class Camera:
        def __init__(self):
            self.frame = 0
            self.is_open = False

        def open(self, init):
            self.init = init
            self.is_open = True
            sl.opened.append(self)
            return sl.ERROR_CODE.SUCCESS

        def grab(self, runtime):
            import time

            time.sleep(1 / 60)
            self.frame += 1
            return sl.ERROR_CODE.SUCCESS

        def retrieve_image(self, mat, view):
            bgra = np.zeros((height_px, width_px, 4), np.uint8)
            bgra[..., 0] = 255
            bgra[..., 1] = self.frame % 256
            bgra[..., 2] = np.arange(width_px, dtype=np.uint8)[None, :]
            bgra[..., 3] = 255
            mat.data = bgra

        def retrieve_measure(self, mat, measure):
            mat.data = np.full((height_px, width_px), 2.5, np.float32)

        def get_timestamp(self, ref):
            return Timestamp(1_000_000 * self.frame)

        def get_camera_information(self):
            left = types.SimpleNamespace(fx=fx_px, fy=fx_px, cx=width_px / 2, cy=height_px / 2,
                                         h_fov=float(np.degrees(2 * np.arctan(width_px / 2 / fx_px))),
                                         v_fov=float(np.degrees(2 * np.arctan(height_px / 2 / fx_px))))
            config = types.SimpleNamespace(calibration_parameters=types.SimpleNamespace(left_cam=left),
                                           resolution=types.SimpleNamespace(width=width_px, height=height_px))
            return types.SimpleNamespace(camera_configuration=config)

        def close(self):
            self.is_open = False

    for cls in (InitParameters, RuntimeParameters, Mat, Camera):
        setattr(sl, cls.__name__, cls)
    return sl


@pytest.fixture
def fake_pyzed(monkeypatch):
    sl = make_fake_sl()
    package = types.ModuleType("pyzed")
    package.sl = sl
    monkeypatch.setitem(sys.modules, "pyzed", package)
    monkeypatch.setitem(sys.modules, "pyzed.sl", sl)
    return sl
