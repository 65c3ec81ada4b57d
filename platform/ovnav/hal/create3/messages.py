"""ROS 2 message types of the Create 3, mirrored as Cyclone DDS IDL structs.

Each struct carries the exact DDS type name ROS 2 puts on the wire (``<pkg>::msg::dds_::<Name>_``)
so a robot running Cyclone DDS as its RMW matches them without a ROS installation. Field order
and types follow the ``.msg`` definitions (plain CDR, keyless).
"""

import math
from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int16, int32, sequence, uint8, uint32


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0

    @classmethod
    def from_ns(cls, t_ns: int) -> "Time":
        return cls(int(t_ns // 1_000_000_000), int(t_ns % 1_000_000_000))

    def to_ns(self) -> int:
        return int(self.sec) * 1_000_000_000 + int(self.nanosec)


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


# irobot_create_msgs/HazardDetection type constants.
HAZARD_BACKUP_LIMIT = 0
HAZARD_BUMP = 1
HAZARD_CLIFF = 2
HAZARD_STALL = 3
HAZARD_WHEEL_DROP = 4
HAZARD_OBJECT_PROXIMITY = 5
HAZARD_NAMES = {0: "backup_limit", 1: "bump", 2: "cliff", 3: "stall", 4: "wheel_drop", 5: "object_proximity"}


@dataclass
class HazardDetection(IdlStruct, typename="irobot_create_msgs::msg::dds_::HazardDetection_"):
    header: Header = field(default_factory=Header)
    """``header.frame_id`` names the sensor (``bump_front_left``, ``cliff_side_right``...)."""
    type: uint8 = 0


@dataclass
class HazardDetectionVector(IdlStruct, typename="irobot_create_msgs::msg::dds_::HazardDetectionVector_"):
    header: Header = field(default_factory=Header)
    detections: sequence[HazardDetection] = field(default_factory=list)


@dataclass
class IrIntensity(IdlStruct, typename="irobot_create_msgs::msg::dds_::IrIntensity_"):
    header: Header = field(default_factory=Header)
    value: int16 = 0


@dataclass
class IrIntensityVector(IdlStruct, typename="irobot_create_msgs::msg::dds_::IrIntensityVector_"):
    header: Header = field(default_factory=Header)
    readings: sequence[IrIntensity] = field(default_factory=list)


@dataclass
class BatteryState(IdlStruct, typename="sensor_msgs::msg::dds_::BatteryState_"):
    header: Header = field(default_factory=Header)
    voltage: float32 = 0.0
    temperature: float32 = 0.0
    current: float32 = 0.0
    charge: float32 = 0.0
    capacity: float32 = 0.0
    design_capacity: float32 = 0.0
    percentage: float32 = 0.0
    """0..1."""
    power_supply_status: uint8 = 0
    power_supply_health: uint8 = 0
    power_supply_technology: uint8 = 0
    present: bool = True
    cell_voltage: sequence[float32] = field(default_factory=list)
    cell_temperature: sequence[float32] = field(default_factory=list)
    location: str = ""
    serial_number: str = ""


@dataclass
class DockStatus(IdlStruct, typename="irobot_create_msgs::msg::dds_::DockStatus_"):
    header: Header = field(default_factory=Header)
    dock_visible: bool = False
    is_docked: bool = False


TOPIC_TYPES: dict[str, type] = {
    "cmd_vel": Twist,
    "odom": Odometry,
    "hazard_detection": HazardDetectionVector,
    "ir_intensity": IrIntensityVector,
    "battery_state": BatteryState,
    "dock_status": DockStatus,
}
"""ROS 2 topic name (without namespace) -> message type."""

SENSOR_TOPICS: tuple[str, ...] = ("odom", "hazard_detection", "ir_intensity", "battery_state", "dock_status")


def dds_topic(namespace: str, name: str) -> str:
    """The DDS topic name of ROS 2 topic ``/<namespace>/<name>``: ``rt/<namespace>/<name>``."""
    namespace = namespace.strip("/")
    return f"rt/{namespace}/{name}" if namespace else f"rt/{name}"


def yaw_to_quaternion(yaw_rad: float) -> Quaternion:
    return Quaternion(0.0, 0.0, math.sin(yaw_rad / 2), math.cos(yaw_rad / 2))


def quaternion_to_yaw(q: Quaternion) -> float:
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
