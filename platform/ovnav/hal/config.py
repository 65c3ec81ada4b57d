"""The robot config file: every network address, port, DDS domain id and limit of the real robot.

One TOML (or JSON) file, e.g. ``robots/create3/robot.toml``, with the sections ``[create3]``,
``[zedx]``, ``[mid360]`` and ``[safety]``; every field is documented in
``robots/create3/ROBOT_CONFIG.md``. Missing fields take the defaults below, unknown fields are an
error that names the file and the field.
"""

import dataclasses
import json
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from ovnav.errors import UserError
from ovnav.paths import CREATE3_DIR
from ovnav.sim.camera import PROFILES

DEFAULT_CONFIG_PATH = CREATE3_DIR / "robot.toml"


@dataclass(frozen=True)
class Create3Config:
    transport: str = "cyclonedds"
    """``cyclonedds`` (no ROS install needed) or ``rclpy`` (a ROS 2 install)."""
    domain_id: int = 0
    """ROS_DOMAIN_ID of the robot."""
    namespace: str = ""
    """Robot namespace without slashes (``""`` -> topics ``rt/cmd_vel``; ``"c3"`` -> ``rt/c3/cmd_vel``)."""
    network_interface: str = "auto"
    """Network interface Cyclone DDS binds (``usb0``, ``lo``, or ``auto``)."""
    peers: tuple[str, ...] = ()
    """Unicast discovery peers (e.g. the robot's 192.168.186.2); empty = multicast discovery."""
    cmd_rate_hz: float = 15.0
    """Rate at which the latest Twist is re-published (the robot stops without fresh commands)."""


@dataclass(frozen=True)
class ZedXConfig:
    enabled: bool = True
    resolution: str = "SVGA"
    """``SVGA`` (960x600), ``HD1080`` or ``HD1200``."""
    fps: int = 30
    depth: bool = False
    """Also retrieve the depth map (``NEURAL_LIGHT``)."""
    depth_mode: str = "NEURAL_LIGHT"
    mount_height_m: float = 0.8
    serial_number: int = 0
    """0 = the first camera found."""
    crop_to: str = "ovon"
    """A sim camera profile: cut the centre of every frame to its field of view and aspect ratio, so
    the policy sees what it was trained on (the shipped policy: ``ovon``); ``none`` keeps the whole
    frame (for a policy trained with ``--camera zedx``)."""


@dataclass(frozen=True)
class Mid360Config:
    enabled: bool = True
    lidar_ip: str = "192.168.1.112"
    """192.168.1.1XX with XX the last two digits of the serial number."""
    host_ip: str = "192.168.1.50"
    """The computer's address on the lidar's network (where the lidar sends data)."""
    broadcast_ip: str = "255.255.255.255"
    """Where discovery requests go."""
    discovery_port: int = 56000
    lidar_command_port: int = 56100
    host_command_port: int = 56101
    host_push_port: int = 56201
    host_point_port: int = 56301
    host_imu_port: int = 56401
    point_data_type: int = 1
    """1 Cartesian 32-bit (mm), 2 Cartesian 16-bit (10 mm), 3 spherical."""
    imu_enabled: bool = True
    frame_period_s: float = 0.1
    mount_xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.35)
    """Lidar origin in base_link."""
    configure: bool = True
    """Send the host address / data type / work mode commands on connect."""


@dataclass(frozen=True)
class SafetyConfig:
    max_linear_mps: float = 0.306
    max_angular_radps: float = 1.9
    watchdog_s: float = 0.5
    """Zero velocity when the policy or a sensor is silent for longer than this."""
    backoff_mps: float = -0.14
    backoff_s: float = 0.5


@dataclass(frozen=True)
class RobotConfig:
    create3: Create3Config = field(default_factory=Create3Config)
    zedx: ZedXConfig = field(default_factory=ZedXConfig)
    mid360: Mid360Config = field(default_factory=Mid360Config)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    source: str = "<defaults>"
    """The file this config came from."""

    def with_overrides(self, **sections: dict[str, Any]) -> "RobotConfig":
        """A copy with some fields of some sections replaced, e.g. ``mid360={"lidar_ip": "127.0.0.1"}``."""
        replaced = {name: dataclasses.replace(getattr(self, name), **values) for name, values in sections.items()}
        return dataclasses.replace(self, **replaced)


_SECTIONS = {"create3": Create3Config, "zedx": ZedXConfig, "mid360": Mid360Config, "safety": SafetyConfig}


def _build_section(cls: type, values: dict[str, Any], where: str) -> Any:
    known = {f.name: f for f in fields(cls)}
    kwargs = {}
    for key, value in values.items():
        if key not in known:
            raise UserError(f"{where}: unknown field {key!r}; valid fields: {', '.join(known)}")
        default = getattr(cls(), key)
        if isinstance(default, tuple):
            value = tuple(value)
        elif isinstance(default, bool) and not isinstance(value, bool):
            raise UserError(f"{where}.{key}: expected true/false, got {value!r}")
        elif isinstance(default, (int, float)) and not isinstance(default, bool):
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise UserError(f"{where}.{key}: expected a number, got {value!r}")
            value = type(default)(value)
        elif isinstance(default, str) and not isinstance(value, str):
            raise UserError(f"{where}.{key}: expected a string, got {value!r}")
        kwargs[key] = value
    return cls(**kwargs)


def parse_config(data: dict[str, Any], source: str = "<dict>") -> RobotConfig:
    """A ``RobotConfig`` from the parsed file contents; errors name ``source`` and the field."""
    sections = {}
    for name, values in data.items():
        if name not in _SECTIONS:
            raise UserError(f"{source}: unknown section [{name}]; valid sections: {', '.join(_SECTIONS)}")
        if not isinstance(values, dict):
            raise UserError(f"{source}: [{name}] must be a table of fields")
        sections[name] = _build_section(_SECTIONS[name], values, f"{source} [{name}]")
    config = RobotConfig(**sections, source=source)
    if config.create3.transport not in ("cyclonedds", "rclpy"):
        raise UserError(f"{source} [create3].transport: {config.create3.transport!r}; use cyclonedds or rclpy")
    if config.zedx.crop_to != "none" and config.zedx.crop_to not in PROFILES:
        raise UserError(f"{source} [zedx].crop_to: {config.zedx.crop_to!r}; use none or a camera profile: "
                        f"{', '.join(PROFILES)}")
    if config.mid360.point_data_type not in (1, 2, 3):
        raise UserError(f"{source} [mid360].point_data_type: {config.mid360.point_data_type}; use 1, 2 or 3")
    return config


def load_config(path: str | Path | None = None) -> RobotConfig:
    """Read a robot config file (``.toml`` or ``.json``); ``None`` reads ``robots/create3/robot.toml``."""
    path = Path(path) if path is not None else DEFAULT_CONFIG_PATH
    if not path.is_file():
        raise UserError(f"robot config {path} not found; pass --robot-config PATH (see robots/create3/ROBOT_CONFIG.md)")
    text = path.read_text(encoding="utf-8")
    try:
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (ValueError, tomllib.TOMLDecodeError) as err:
        raise UserError(f"robot config {path}: cannot parse: {err}") from None
    return parse_config(data, str(path))
