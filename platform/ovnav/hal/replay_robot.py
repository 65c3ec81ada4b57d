"""The replay backend: a run recording (MCAP) fed back through the navigation loop.

Every recorded ``/step`` becomes one observation with what was recorded at that instant: the RGB
(jpeg decoded), the goal mask, depth, lidar points, odometry (``/tf``) and hazards, plus
``recorded.action`` and ``recorded.goal``. ``execute_recorded`` is the loop's executor: it moves to
the next recorded step (the motion the robot really made) and raises ``EndOfRun`` at the end.
Twists still pass the ``SafetyGuard`` on log time, so its decisions can be checked offline.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ovnav.errors import UserError
from ovnav.hal.config import SafetyConfig
from ovnav.hal.contract import LIDAR_FEATURES, ODOMETRY_FEATURES, Feature, Robot, camera_features
from ovnav.hal.loop import EndOfRun
from ovnav.hal.safety import SafetyGuard
from ovnav.recording import topics as T
from ovnav.recording.reader import read_recording
from ovnav.sim.actions import Action
from ovnav.sim.motion import ActionResult


@dataclass(frozen=True)
class RecordedStep:
    t_ns: int
    goal: str
    action: Action
    messages: dict[str, Any]
    """Topic -> decoded message at this step's time."""


def _quat_yaw(q) -> float:
    return float(np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z)))


def load_steps(path: str | Path) -> tuple[list[RecordedStep], Any]:
    """The recorded steps in time order and the ``Recording`` (for its truncation report)."""
    rec = read_recording(path)
    steps: list[RecordedStep] = []
    pending: dict[str, Any] = {}
    for m in rec.messages:  # file order: a step's sensors, /policy, /step, then its /cmd_vel
        if m.topic == T.STEP:
            pending[T.STEP] = m.message
            steps.append(RecordedStep(m.log_time_ns, m.message["goal"], Action(m.message["action"]), pending))
            pending = {}
        elif m.topic == T.CMD_VEL and steps and T.CMD_VEL not in steps[-1].messages:
            steps[-1].messages[T.CMD_VEL] = m.message
        else:
            pending[m.topic] = m.message
    if not steps:
        raise UserError(f"{path}: no /step messages (record one with 'platform run --record FILE.mcap')")
    return steps, rec


class ReplayRobot(Robot):
    name = "replay"

    def __init__(self, path: str | Path, max_speed_mps: float | None = None, safety: SafetyConfig = SafetyConfig()):
        self.path = Path(path)
        self.steps, self.recording = load_steps(self.path)
        self.guard = SafetyGuard(safety, max_speed_mps)
        self.index = 0
        self._returned: int | None = None
        """The step ``get_observation`` last returned."""
        self._connected = False

    @property
    def observation_features(self) -> dict[str, Feature]:
        first = self.steps[0].messages
        out = dict(ODOMETRY_FEATURES)
        if T.RGB in first:
            h, w = self._rgb(first[T.RGB]).shape[:2]
            out.update(camera_features(h, w, T.DEPTH in first))
        if T.LIDAR in first:
            out.update(LIDAR_FEATURES)
        return out

    @property
    def is_connected(self) -> bool:
        return self._connected

    def connect(self) -> None:
        self.index = 0
        self._returned = None
        self._connected = True

    def disconnect(self) -> None:
        self._connected = False

    @property
    def recorded_segmenter(self) -> str | None:
        """The segmenter the recorded run took its goal masks from (its ``/run`` message; None when it has none)."""
        return self.steps[0].messages.get(T.RUN, {}).get("segmenter")

    @property
    def recorded_camera(self) -> dict | None:
        """The sim profile (``CameraProfile`` fields) matching the recorded run's camera, from its ``/run`` message;
        None when it has none."""
        camera = self.steps[0].messages.get(T.RUN, {}).get("camera") or {}
        return camera.get("sim_profile")

    def goals(self) -> list[str]:
        """The recorded goals in order."""
        return [s.goal for i, s in enumerate(self.steps) if i == 0 or s.messages[T.STEP]["step"] == 0]

    def now_s(self) -> float:
        return self.steps[min(self.index, len(self.steps) - 1)].t_ns / 1e9

    def advance(self, duration_s: float) -> None:
        """Time is the recording's: nothing to wait for."""

    @staticmethod
    def _rgb(msg) -> np.ndarray:
        return cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)[..., ::-1].copy()

    def get_odometry(self) -> dict[str, Any]:
        msgs = self.steps[min(self.index, len(self.steps) - 1)].messages
        tf = msgs.get(T.TF)
        hazards = msgs.get(T.HAZARDS, {"hazards": [], "bump": False, "cliff": False})
        return {"odom.x_m": tf.translation.x if tf else 0.0, "odom.y_m": tf.translation.y if tf else 0.0,
                "odom.yaw_rad": _quat_yaw(tf.rotation) if tf else 0.0, "odom.linear_mps": 0.0,
                "odom.angular_radps": 0.0, "hazard.bump": bool(hazards["bump"]), "hazard.cliff": bool(hazards["cliff"]),
                "hazards": tuple(tuple(h) for h in hazards["hazards"]), "ir_intensity": np.zeros(7, np.int16),
                "timestamp_s": self.now_s()}

    def get_observation(self) -> dict[str, Any]:
        if self._returned == self.index:  # nothing was executed since (a STOP): the log moves on
            if self.index + 1 >= len(self.steps):
                raise EndOfRun(f"end of {self.path.name} after {len(self.steps)} steps")
            self.index += 1
        self._returned = self.index
        step = self.steps[self.index]
        msgs = step.messages
        obs = self.get_odometry()
        obs["recorded.action"] = step.action
        obs["recorded.goal"] = step.goal
        if T.RGB in msgs:
            obs["rgb"] = self._rgb(msgs[T.RGB])
        if T.GOAL_MASK in msgs:
            m = msgs[T.GOAL_MASK]
            obs["goal_mask"] = (np.frombuffer(m.data, np.uint8).reshape(m.height, m.width) > 0).astype(np.uint8)
        if T.DEPTH in msgs:
            d = msgs[T.DEPTH]
            obs["depth_m"] = np.frombuffer(d.data, np.float32).reshape(d.height, d.width)
        if T.LIDAR in msgs:
            obs["lidar_points"] = np.frombuffer(msgs[T.LIDAR].data, np.float32).reshape(-1, 4)
        return obs

    def send_action(self, action: dict[str, float]) -> dict[str, float]:
        now = self.now_s()
        self.guard.observe(now, self.get_odometry()["hazards"])
        return self.guard.request(action["linear_mps"], action["angular_radps"], now).as_action()

    def execute_recorded(self, action: Action) -> tuple[ActionResult, list[dict[str, float]]]:
        """The loop's executor: what the robot did after this step is the next recorded step."""
        before = self.get_odometry()
        if self.index + 1 >= len(self.steps):
            raise EndOfRun(f"end of {self.path.name} after {len(self.steps)} steps")
        cmd = self.steps[self.index].messages.get(T.CMD_VEL, {})
        self.index += 1
        after = self.get_odometry()
        dx, dy = after["odom.x_m"] - before["odom.x_m"], after["odom.y_m"] - before["odom.y_m"]
        moved = dx * np.cos(before["odom.yaw_rad"]) + dy * np.sin(before["odom.yaw_rad"])
        turned = np.degrees(np.angle(np.exp(1j * (after["odom.yaw_rad"] - before["odom.yaw_rad"]))))
        sent = [cmd["last"]] if "last" in cmd else []
        collided = bool(cmd.get("collided", False))
        return ActionResult(collided, float(moved), float(turned), self.now_s() - before["timestamp_s"],
                            bumped=collided and cmd.get("action") == Action.MOVE_FORWARD.name), sent
