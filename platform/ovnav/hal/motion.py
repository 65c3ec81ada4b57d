"""Discrete policy actions as twist commands, closed loop on odometry, for any ``Robot``.

``RobotMotionBase`` adapts the HAL contract to the simulator's ``ovnav.sim.motion.MotionBase``, so
``execute_action`` runs exactly the sim's action profile (``ovnav.sim.motion.execute``: speed ramps,
heading hold, bump and stall detection) on the simulated and on the real robot; every twist goes
through the robot's safety layer. ``LOOK_UP``/``LOOK_DOWN`` have no motion on a fixed camera mount.
"""

from dataclasses import replace

from ovnav.hal.contract import Robot
from ovnav.sim.actions import Action
from ovnav.sim.motion import ActionResult, MotionConfig, execute

class RobotMotionBase:
    """``MotionBase`` over a ``Robot``: ``drive`` sends a twist and lets one control period pass."""

    def __init__(self, robot: Robot, control_period_s: float):
        self.robot = robot
        self.control_period_s = control_period_s
        self._odom = robot.get_odometry()
        self.sent: list[dict[str, float]] = []

    def _refresh(self) -> dict:
        self._odom = self.robot.get_odometry()
        return self._odom

    def odometry_pose(self) -> tuple[float, float, float]:
        o = self._odom
        return o["odom.x_m"], o["odom.y_m"], o["odom.yaw_rad"]

    def odometry_speed(self) -> tuple[float, float]:
        return self._odom["odom.linear_mps"], self._odom["odom.angular_radps"]

    def drive(self, v_mps: float, omega_radps: float) -> bool:
        start_s = self.robot.now_s()
        self.sent.append(self.robot.send_action({"linear_mps": v_mps, "angular_radps": omega_radps}))
        self.robot.advance(self.control_period_s - (self.robot.now_s() - start_s))
        return bool(self._refresh()["hazard.bump"])

    def halt(self) -> None:
        self.sent.append(self.robot.send_action({"linear_mps": 0.0, "angular_radps": 0.0}))

    def bumper_pressed(self) -> bool:
        return bool(self._refresh()["hazard.bump"])

    def now_s(self) -> float:
        return self.robot.now_s()


def execute_action(robot: Robot, action: Action, control_period_s: float | None = None,
                   config: MotionConfig = MotionConfig()) -> tuple[ActionResult, list[dict[str, float]]]:
    """Run one discrete action on ``robot`` (at its ``control_period_s`` unless given); returns the
    result and the twists actually sent."""
    base = RobotMotionBase(robot, control_period_s or robot.control_period_s)
    if action in (Action.LOOK_UP, Action.LOOK_DOWN):
        return ActionResult(False, 0.0, 0.0, 0.0), []
    # plan within what the safety layer lets through (``--max-speed``), so the profile stays closed loop
    limited = replace(config, max_speed_mps=min(config.max_speed_mps, robot.guard.limits.max_linear_mps))
    return execute(base, action, limited), base.sent
