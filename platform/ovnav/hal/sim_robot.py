"""The simulated robot behind the HAL contract: ``ovnav.sim.world.World`` + ``CameraRenderer``.

Twists go through the same ``SafetyGuard`` as on hardware (on sim time) and then to
``World.set_twist``, which applies the Create 3's limits and its 0.5 s command timeout; robot time
passes only in ``advance``. Observations carry, besides the real robot's keys, the ground truth a
simulator has: ``category_id`` (per-pixel ids for the ``gt`` segmenter) and ``gt.pose``. The odometry is the
world's wheel odometry (``ovnav.sim.odometry``), drifting as on the robot with ``odometry_noise``.
"""

import math
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ovnav.hal.config import SafetyConfig
from ovnav.hal.contract import LIDAR_FEATURES, ODOMETRY_FEATURES, Feature, Robot, camera_features
from ovnav.hal.safety import SafetyGuard
from ovnav.sim import robot as create3
from ovnav.sim.camera import CameraProfile, profile
from ovnav.sim.odometry import OdometryNoise

HAZARD_BUMP, HAZARD_CLIFF = 1, 2


def ir_intensity(range_m: np.ndarray) -> np.ndarray:
    """(7,) ranges -> Create-3-like intensities (0 beyond range, up to ~3500 at contact)."""
    r = np.asarray(range_m, np.float64)
    out = np.where(np.isfinite(r), 3500.0 * np.exp(-np.nan_to_num(r, posinf=1.0) / 0.05), 0.0)
    return out.astype(np.int16)


class SimRobot(Robot):
    name = "create3-sim"
    control_period_s = create3.CONTROL_PERIOD_S
    """Closed-loop motion runs at the simulated controller's rate (50 Hz)."""

    def __init__(self, scene: str | Path, camera: CameraProfile | str = "ovon", seed: int = 0,
                 start_xy_yaw: tuple[float, float, float] | None = None, max_speed_mps: float | None = None,
                 safety: SafetyConfig = SafetyConfig(), depth: bool = False, lidar: bool = True,
                 odometry_noise: OdometryNoise | None = None):
        self.scene = str(scene)
        self.odometry_noise = odometry_noise
        self.camera_profile = profile(camera) if isinstance(camera, str) else camera
        self.seed = seed
        self.start_xy_yaw = start_xy_yaw
        self.guard = SafetyGuard(safety, max_speed_mps)
        self.depth = depth
        self.lidar = lidar
        self.world = None
        self.renderer = None

    @property
    def observation_features(self) -> dict[str, Feature]:
        out = dict(ODOMETRY_FEATURES)
        out.update(camera_features(self.camera_profile.height_px, self.camera_profile.width_px, self.depth))
        out["category_id"] = Feature("int32", (self.camera_profile.height_px, self.camera_profile.width_px),
                                     "ground-truth vocabulary category per pixel (sim only)")
        out["gt.pose"] = Feature("float64", (3,), "true x_m, y_m, yaw_rad (sim only)")
        if self.lidar:
            out.update(LIDAR_FEATURES)
        return out

    @property
    def is_connected(self) -> bool:
        return self.world is not None

    def connect(self) -> None:
        from ovnav.scenes.library import resolve_scene
        from ovnav.sim.renderer import CameraRenderer
        from ovnav.sim.world import World

        self.world = World(resolve_scene(self.scene), camera=self.camera_profile, seed=self.seed,
                           odometry_noise=self.odometry_noise)
        self.renderer = CameraRenderer(self.world.model, self.world.camera_name, self.camera_profile.width_px,
                                       self.camera_profile.height_px, self.world.labels, depth=self.depth,
                                       segmentation=True)
        start = self.start_xy_yaw if self.start_xy_yaw is not None else self.default_start()
        self.world.reset(*start)

    def default_start(self) -> tuple[float, float, float]:
        """A navigable cell of the scene's largest free component, drawn with ``seed``."""
        from ovnav.nav.generate import scene_grid

        grid, _ = scene_grid(self.scene)
        rows, cols = np.nonzero(grid.largest_component())
        rng = np.random.default_rng(self.seed)
        i = int(rng.integers(len(rows)))
        x, y = grid.cell_to_world(int(rows[i]), int(cols[i]))
        return float(x), float(y), float(rng.uniform(-math.pi, math.pi))

    def now_s(self) -> float:
        return self.world.time_s

    def advance(self, duration_s: float) -> None:
        if duration_s > 0:
            self.world.step(max(duration_s, create3.CONTROL_PERIOD_S))

    def _hazards(self):
        """(hazards as (type, sensor name) like the Create 3's hazard_detection, the raw sensor readings)."""
        readings = self.world.sensors()
        out = [(HAZARD_BUMP, zone) for zone in readings.bumped_zones]
        out += [(HAZARD_CLIFF, site.split("/")[-1]) for site, seen in zip(create3.CLIFF_SITES, readings.cliff) if seen]
        return tuple(out), readings

    def get_odometry(self) -> dict[str, Any]:
        x, y, yaw = self.world.odometry()
        v, w = self.world.odometry_twist()
        hazards, readings = self._hazards()
        kinds = {kind for kind, _ in hazards}
        return {"odom.x_m": x, "odom.y_m": y, "odom.yaw_rad": yaw, "odom.linear_mps": v, "odom.angular_radps": w,
                "hazard.bump": HAZARD_BUMP in kinds, "hazard.cliff": HAZARD_CLIFF in kinds, "hazards": hazards,
                "ir_intensity": ir_intensity(readings.ir_range_m), "timestamp_s": self.world.time_s,
                "gt.pose": np.array(self.world.pose())}

    def get_observation(self) -> dict[str, Any]:
        obs = self.get_odometry()
        frame = self.renderer.render(self.world.data)
        obs["rgb"] = frame.rgb
        obs["category_id"] = frame.category_id
        if self.depth:
            obs["depth_m"] = frame.depth_m
        if self.lidar:
            obs["lidar_points"] = self._lidar_in_base(self.world.lidar_points())
        return obs

    def _lidar_in_base(self, points: np.ndarray) -> np.ndarray:
        data = self.world.data
        site = data.site(self.world.lidar_site)
        base = data.body(create3.BASE_BODY)
        base_rot = base.xmat.reshape(3, 3)
        rot = base_rot.T @ site.xmat.reshape(3, 3)
        offset = base_rot.T @ (site.xpos - base.xpos)
        out = points.copy()
        out[:, :3] = points[:, :3] @ rot.T.astype(np.float32) + offset.astype(np.float32)
        return out

    def send_action(self, action: dict[str, float]) -> dict[str, float]:
        now = self.world.time_s
        self.guard.observe(now, self._hazards()[0])
        cmd = self.guard.request(action["linear_mps"], action["angular_radps"], now)
        v, w = self.world.set_twist(cmd.linear_mps, cmd.angular_radps)
        return {"linear_mps": float(v), "angular_radps": float(w)}

    def disconnect(self) -> None:
        if self.world is None:
            return
        self.world.set_twist(0.0, 0.0)
        self.renderer.close()
        self.world = None
        self.renderer = None


@lru_cache(maxsize=4)
def scene_goals(scene: str, camera: str):
    """The scene's grid, graph and goal sets by category (``ovnav.nav.generate.SceneTask``), once per process."""
    from ovnav.nav.generate import scene_task

    return scene_task(scene, camera=camera)


def sim_judge(robot: SimRobot):
    """A ``loop.Judge``: success = STOP within 0.25 m of a goal viewpoint (the benchmark's rule), true pose."""
    from ovnav.nav import metrics
    from ovnav.scenes.vocabulary import resolve

    def judge(goal_text: str, stopped: bool) -> dict[str, Any]:
        task = scene_goals(robot.scene, robot.camera_profile.name)
        category = resolve(goal_text)
        if category is None or category.name not in task.goal_sets:
            return {"success": False, "distance_m": None, "category": None}
        viewpoints = task.goal_sets[category.name].all_viewpoints_xy_m()
        x, y, _ = robot.world.pose()
        return {"success": metrics.is_success(stopped, (x, y), viewpoints), "category": category.name,
                "distance_m": round(float(metrics.nearest_viewpoint_m((x, y), viewpoints)), 3)}

    return judge
