"""The Create 3 through ``rclpy`` (a ROS 2 installation): the same interface as ``Create3Link``.

For hosts that have ROS 2 (``source /opt/ros/<distro>/setup.bash``, ``irobot_create_msgs`` built);
imported only when ``[create3].transport = "rclpy"``.
"""

import threading
import time


from ovnav.errors import UserError
from ovnav.hal.config import Create3Config
from ovnav.hal.create3.dds import Create3State


class Create3Ros2Link:
    def __init__(self, config: Create3Config):
        self.config = config
        self._lock = threading.Lock()
        self._state = Create3State()
        self._twist = (0.0, 0.0)
        self.sent_count = 0

    def connect(self) -> None:
        try:
            import rclpy
            from geometry_msgs.msg import Twist
            from irobot_create_msgs.msg import DockStatus, HazardDetectionVector, IrIntensityVector
            from nav_msgs.msg import Odometry
            from rclpy.executors import SingleThreadedExecutor
            from rclpy.qos import qos_profile_sensor_data
            from sensor_msgs.msg import BatteryState
        except ImportError as err:
            raise UserError(f"[create3].transport = 'rclpy' needs a sourced ROS 2 install with irobot_create_msgs "
                            f"({err}); or use transport = 'cyclonedds'") from None
        self._Twist = Twist
        self._context = rclpy.Context()
        rclpy.init(context=self._context, domain_id=self.config.domain_id)
        self._node = rclpy.create_node("ovnav_hal", namespace="/" + self.config.namespace.strip("/"),
                                       context=self._context)
        self._pub = self._node.create_publisher(Twist, "cmd_vel", 10)
        for name, cls in (("odom", Odometry), ("hazard_detection", HazardDetectionVector),
                          ("ir_intensity", IrIntensityVector), ("battery_state", BatteryState),
                          ("dock_status", DockStatus)):
            self._node.create_subscription(cls, name, self._callback(name), qos_profile_sensor_data)
        self._node.create_timer(1.0 / self.config.cmd_rate_hz, self._republish)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._executor.spin, name="rclpy", daemon=True)
        self._thread.start()

    def _callback(self, name: str):
        def store(msg) -> None:
            with self._lock:
                self._state.update(name, msg, time.monotonic())

        return store

    def state(self) -> Create3State:
        with self._lock:
            return self._state.copy()

    def wait_for(self, topic: str, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if topic in self.state().received_s:
                return True
            time.sleep(0.01)
        return False

    def _write(self, linear_mps: float, angular_radps: float) -> None:
        msg = self._Twist()
        msg.linear.x, msg.angular.z = float(linear_mps), float(angular_radps)
        self._pub.publish(msg)
        self.sent_count += 1

    def publish_twist(self, linear_mps: float, angular_radps: float) -> None:
        with self._lock:
            self._twist = (float(linear_mps), float(angular_radps))
        self._write(*self._twist)

    def _republish(self) -> None:
        with self._lock:
            twist = self._twist
        self._write(*twist)

    def disconnect(self) -> None:
        if getattr(self, "_executor", None) is None:
            return
        with self._lock:
            self._twist = (0.0, 0.0)
        for _ in range(3):
            self._write(0.0, 0.0)
        self._executor.shutdown()
        self._node.destroy_node()
        self._context.try_shutdown()
        self._thread.join()
        self._executor = None
