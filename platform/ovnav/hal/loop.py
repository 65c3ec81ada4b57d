"""The navigation loop shared by every backend: sequential language goals, policy, motion, recording.

Per step: observation (its frames resized to the policy's frame size when one is given) -> goal mask
(a segmenter, or the recorded mask in replay), the previous action and whether it was a blocked
forward move (``bumped``) -> policy ->
the discrete action executed closed loop on odometry (``ovnav.hal.motion``) -> the next step. A goal
ends when the policy says STOP or after ``max_steps``; then the next goal starts from where the robot
stands (the paper's real-robot demo). Everything the policy saw and did can go to an MCAP
``Recorder``.
"""

import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import cv2
import numpy as np

from ovnav.hal.contract import Robot
from ovnav.recording import topics as T
from ovnav.sim.actions import Action, prev_action_token
from ovnav.sim.motion import ActionResult

Masker = Callable[[dict[str, Any], str], np.ndarray]
"""(observation, goal text) -> (H, W) uint8 0/1 goal mask."""
Executor = Callable[[Action], tuple[ActionResult, list[dict[str, float]]]]
"""Runs one discrete action; returns its result and the twists actually sent."""
Judge = Callable[[str, bool], dict[str, Any]]
"""(goal text, stopped) -> ground-truth outcome (sim only): success, distance_m."""


class EndOfRun(Exception):
    """The backend has nothing more to give (a replayed recording ended)."""


@dataclass
class GoalResult:
    goal: str
    steps: int = 0
    stopped: bool = False
    collisions: int = 0
    path_m: float = 0.0
    duration_s: float = 0.0
    """Robot time."""
    outcome: dict[str, Any] = field(default_factory=dict)
    """Ground truth where the backend knows it (sim): ``success``, ``distance_m``."""


@dataclass
class RunResult:
    goals: list[GoalResult] = field(default_factory=list)
    trajectory_odom: list[tuple[float, float, float]] = field(default_factory=list)
    """Odometry pose after every step."""
    trajectory_true: list[tuple[float, float, float]] = field(default_factory=list)
    """True pose after every step (sim only)."""
    actions: list[int] = field(default_factory=list)
    inference_s: list[float] = field(default_factory=list)
    safety_events: list[tuple[float, str]] = field(default_factory=list)
    interrupted: str = ""
    picture: np.ndarray | None = None
    """(H, W, 3) uint8 top-down trajectory picture, filled by the caller."""

    def summary(self) -> dict[str, Any]:
        goals = [{"goal": g.goal, "steps": g.steps, "stopped": g.stopped, "collisions": g.collisions,
                  "path_m": round(g.path_m, 3), "duration_s": round(g.duration_s, 2), **g.outcome} for g in self.goals]
        out = {"goals": goals, "steps": len(self.actions),
               "action_counts": {a.name: self.actions.count(int(a)) for a in Action if int(a) in self.actions},
               "median_inference_ms": round(1e3 * float(np.median(self.inference_s)), 1) if self.inference_s else None,
               "safety_events": [what for _, what in self.safety_events]}
        if self.interrupted:
            out["interrupted"] = self.interrupted
        return out


def status_line(goal_index: int, n_goals: int, goal: str, step: int, action: Action, odom: dict,
                inference_s: float) -> str:
    return (f"\r[goal {goal_index + 1}/{n_goals} {goal!r}] step {step:3d} {action.name:<12} "
            f"odom ({odom['odom.x_m']:+.2f}, {odom['odom.y_m']:+.2f}, {np.degrees(odom['odom.yaw_rad']):+4.0f} deg) "
            f"policy {1e3 * inference_s:5.1f} ms   ")


FRAME_KEYS = {"rgb": cv2.INTER_AREA, "depth_m": cv2.INTER_NEAREST, "goal_mask": cv2.INTER_NEAREST,
              "category_id": cv2.INTER_NEAREST}
"""The per-pixel observation keys and how each is resized: colour is averaged, depth, masks and ids
are never mixed across pixels."""


def resize_frames(obs: dict[str, Any], frame_px: tuple[int, int] | None) -> dict[str, Any]:
    """``obs`` with every per-pixel key (``FRAME_KEYS``) at ``frame_px`` = (width, height), e.g. a 503 x 283
    ZED X window brought to the 90 x 160 frames the policy was trained on; None or the same size: unchanged."""
    if frame_px is None:
        return obs
    for key, interpolation in FRAME_KEYS.items():
        image = obs.get(key)
        if image is not None and (image.shape[1], image.shape[0]) != tuple(frame_px):
            obs[key] = cv2.resize(image, tuple(frame_px), interpolation=interpolation)
    return obs


def run_navigation(robot: Robot, policy, goals: list[str], masker: Masker, executor: Executor,
                   embed: Callable[[str], np.ndarray], max_steps: int = 500, recorder=None, judge: Judge | None = None,
                   live: bool = True, lidar_map=None,
                   on_step: Callable[[int, dict, Any], None] | None = None,
                   frame_px: tuple[int, int] | None = None) -> RunResult:
    """Drive ``robot`` to each goal in turn; returns what happened.

    ``lidar_map`` (a ``LidarMap``) integrates every lidar frame; ``on_step(step, obs, decision)`` sees each
    decision; ``frame_px`` (width, height) resizes every frame before the segmenter, the policy and the recording.
    """
    result = RunResult()
    step_total = 0
    try:
        for gi, goal in enumerate(goals):
            policy.reset(goal)
            embedding = embed(goal)
            record = GoalResult(goal)
            result.goals.append(record)
            start_s = robot.now_s()
            prev: Action | None = None
            bumped = False
            for step in range(max_steps):
                obs = resize_frames(robot.get_observation(), frame_px)
                if lidar_map is not None and obs.get("lidar_points") is not None:
                    lidar_map.add(obs["lidar_points"], (obs["odom.x_m"], obs["odom.y_m"], obs["odom.yaw_rad"]))
                obs["goal_mask"] = masker(obs, goal)
                obs.update(goal_embedding=embedding, prev_action=prev_action_token(prev), bumped=int(bumped),
                           goal_text=goal)
                t0 = time.perf_counter()
                decision = policy.act(obs)
                inference_s = time.perf_counter() - t0
                result.inference_s.append(inference_s)
                result.actions.append(int(decision.action))
                if on_step is not None:
                    on_step(step_total, obs, decision)
                t_ns = int(robot.now_s() * 1e9)
                if recorder is not None:
                    _record_step(recorder, t_ns, obs, decision, goal, gi, step)
                if live:
                    sys.stderr.write(status_line(gi, len(goals), goal, step, decision.action, obs, inference_s))
                step_total += 1
                record.steps = step + 1
                if decision.action == Action.STOP:
                    robot.send_action({"linear_mps": 0.0, "angular_radps": 0.0})
                    record.stopped = True
                    break
                action_result, sent = executor(decision.action)
                bumped = action_result.bumped  # in replay: the recorded move's, whatever this policy chose
                record.collisions += int(bumped)
                record.path_m += abs(action_result.moved_m)
                odom = robot.get_odometry()
                result.trajectory_odom.append((odom["odom.x_m"], odom["odom.y_m"], odom["odom.yaw_rad"]))
                if "gt.pose" in odom:
                    result.trajectory_true.append(tuple(float(v) for v in odom["gt.pose"]))
                if recorder is not None and sent:  # stamped with its step, so a replay finds it there
                    recorder.write(T.CMD_VEL, {"action": decision.action.name, "twists": len(sent),
                                               "last": sent[-1], "collided": action_result.collided,
                                               "max_linear_mps": max(abs(t["linear_mps"]) for t in sent),
                                               "max_angular_radps": max(abs(t["angular_radps"]) for t in sent)},
                                   t_ns)
                prev = decision.action
            record.duration_s = robot.now_s() - start_s
            if judge is not None:
                record.outcome = judge(goal, record.stopped)
    except EndOfRun as end:
        result.interrupted = str(end)
    finally:
        if live:
            sys.stderr.write("\n")
        result.safety_events = list(robot.guard.events)
    return result


def _record_step(recorder, t_ns: int, obs: dict, decision, goal: str, goal_index: int, step: int) -> None:
    recorder.write_observation(obs, t_ns)
    recorder.write(T.POLICY, {"goal": goal, "action": int(decision.action),
                              "probs": None if decision.probs is None else [float(p) for p in decision.probs],
                              "value": decision.value}, t_ns)
    recorder.write(T.STEP, {"goal": goal, "goal_index": goal_index, "step": step, "action": int(decision.action),
                            "action_name": decision.action.name, "prev_action": int(obs["prev_action"]),
                            "bumped": int(obs["bumped"])}, t_ns)
