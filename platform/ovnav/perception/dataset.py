"""Rendered segmentation data: random navigable camera views of scenes with per-pixel category ids.

A free-flying camera (a mocap body added to the scene with MjSpec, no robot) is put at random
navigable cells of the scene's occupancy grid with a random heading and the mount height and tilt
of one of the camera profiles (the benchmark's ``ovon`` or the robot's ``zedx``), jittered. Before
each view the scene's lights and materials are randomised (light intensities, tints of every
material and geom colour, now and then a fully random colour for walls and floor); optionally the
appendix H.1 lighting augmentation is applied to the RGB afterwards. Each view is rendered with its
longer side at one of the renderer's render sizes (224 px by default; 160 px is the policy's 90 x 160
navigation frame, upsampled like the segmenter upsamples it at run time), then resized to a square
``size_px`` (RGB with area averaging, category ids with nearest neighbour), the segmenter's input.

``sample_goals`` picks evaluation goals per frame: a visible category or an absent one.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import mujoco
import numpy as np

from ovnav.perception.augmentation import LightingAugmentation
from ovnav.scenes import vocabulary
from ovnav.scenes.labels import label_model
from ovnav.scenes.occupancy import occupancy_grid
from ovnav.sim.camera import PROFILES, CameraProfile

RIG_BODY = "perception_camera_rig"
RIG_CAMERA = "perception_camera"
RENDER_LONG_SIDE_PX = 224
MIN_VISIBLE_PX = 20
"""A category counts as visible in a frame from this many pixels (at ``size_px``)."""


@dataclass(frozen=True)
class Frames:
    """A batch of rendered views."""

    rgb: np.ndarray
    """(N, S, S, 3) uint8."""
    category_id: np.ndarray
    """(N, S, S) uint8: vocabulary category ids (0 background)."""
    scene: tuple[str, ...]
    """(N,) scene name of each frame."""

    def __len__(self) -> int:
        return len(self.rgb)


def concat(parts: list[Frames]) -> Frames:
    return Frames(
        np.concatenate([p.rgb for p in parts]), np.concatenate([p.category_id for p in parts]),
        tuple(s for p in parts for s in p.scene),
    )


def _with_camera_rig(scene_path: Path) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(scene_path))
    rig = spec.worldbody.add_body(name=RIG_BODY, mocap=True)
    rig.add_camera(name=RIG_CAMERA, fovy=60.0)
    return spec.compile()


def camera_quat(yaw_rad: float, pitch_rad: float) -> np.ndarray:
    """(4,) MuJoCo quaternion of a camera looking along heading ``yaw_rad``, tilted up by ``pitch_rad``.

    MuJoCo cameras look along their -z axis with +y up.
    """
    forward = np.array([math.cos(yaw_rad) * math.cos(pitch_rad), math.sin(yaw_rad) * math.cos(pitch_rad),
                        math.sin(pitch_rad)])
    up = np.array([-math.cos(yaw_rad) * math.sin(pitch_rad), -math.sin(yaw_rad) * math.sin(pitch_rad),
                   math.cos(pitch_rad)])
    right = np.cross(forward, up)
    rotation = np.stack([right, up, -forward], axis=1)  # columns: camera x, y, z in world
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation.reshape(-1))
    return quat


class SceneViewRenderer:
    """Random views of one scene; ``render(rng, count, size_px)`` -> ``Frames``."""

    def __init__(self, scene_path: str | Path, profiles: tuple[CameraProfile, ...] = (PROFILES["ovon"],
                                                                                     PROFILES["zedx"]),
                 long_side_px: int | None = RENDER_LONG_SIDE_PX,
                 view_long_sides_px: tuple[int, ...] | None = None) -> None:
        """``long_side_px``: render size of the longer image side in ``render_pose`` (None: the profiles'
        own resolution); ``view_long_sides_px``: the sizes random views (``render``) draw from, one per
        view (default: ``long_side_px`` alone)."""
        from ovnav.sim.renderer import CameraRenderer

        self.scene_path = Path(scene_path)
        self.name = self.scene_path.stem
        self.model = _with_camera_rig(self.scene_path)
        self.data = mujoco.MjData(self.model)
        self.labels = label_model(self.model, str(self.scene_path))
        grid = occupancy_grid(self.model)
        self.grid = grid
        self.cells = np.argwhere(grid.largest_component())  # (M, 2) row, col
        if len(self.cells) == 0:
            raise ValueError(f"{self.scene_path}: no navigable cell to put a camera on")
        self.profiles = profiles
        self.long_side_px = long_side_px
        self.view_long_sides_px = tuple(view_long_sides_px or (long_side_px,))
        if any(side is not None and side < 16 for side in self.view_long_sides_px):
            raise ValueError(f"view render sizes {self.view_long_sides_px}: each long side must be >= 16 px")
        self._camera_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, RIG_CAMERA)
        self._mocap = int(self.model.body_mocapid[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, RIG_BODY)])
        self._renderer_class = CameraRenderer
        self._renderers: dict[tuple[str, int | None], CameraRenderer] = {}
        self._base = (self.model.mat_rgba.copy(), self.model.geom_rgba.copy(), self.model.light_diffuse.copy(),
                      self.model.light_ambient.copy(), self.model.vis.headlight.diffuse.copy(),
                      self.model.vis.headlight.ambient.copy(), self.model.geom_matid.copy())
        self._labelled_geom = self.labels.geom_category > 0

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()

    def __enter__(self) -> "SceneViewRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def randomise_appearance(self, rng: np.random.Generator) -> None:
        """Jitter light intensities and material / geom colours around the scene's own values."""
        mat_rgba, geom_rgba, light_diffuse, light_ambient, head_diffuse, head_ambient, geom_matid = self._base
        m = self.model
        m.geom_matid[:] = geom_matid
        m.mat_rgba[:, :3] = np.clip(mat_rgba[:, :3] * rng.uniform(0.7, 1.3, (len(mat_rgba), 3)), 0, 1)
        m.geom_rgba[:, :3] = np.clip(geom_rgba[:, :3] * rng.uniform(0.7, 1.3, (len(geom_rgba), 3)), 0, 1)
        scenery = np.flatnonzero(~self._labelled_geom & (rng.random(m.ngeom) < 0.2))
        m.geom_rgba[scenery, :3] = rng.uniform(0.1, 0.95, (len(scenery), 3))
        if rng.random() < 0.5:
            m.geom_matid[scenery] = -1  # a plain colour instead of the textured material
        m.light_diffuse[:] = np.clip(light_diffuse * rng.uniform(0.4, 1.5), 0, 1)
        m.light_ambient[:] = np.clip(light_ambient * rng.uniform(0.5, 1.5), 0, 1)
        m.vis.headlight.diffuse[:] = np.clip(head_diffuse * rng.uniform(0.4, 1.5), 0, 1)
        m.vis.headlight.ambient[:] = np.clip(head_ambient * rng.uniform(0.5, 1.5), 0, 1)

    def random_position(self, rng: np.random.Generator) -> tuple[float, float]:
        """World (x, y) of a random cell of the largest navigable component."""
        row, col = self.cells[rng.integers(len(self.cells))]
        return self.grid.cell_to_world(int(row), int(col))

    def place_camera(self, rng: np.random.Generator, profile: CameraProfile) -> None:
        """A random navigable position and heading, the profile's height and tilt jittered."""
        x_m, y_m = self.random_position(rng)
        height_m = profile.mount_height_m + rng.uniform(-0.15, 0.15)
        pitch_rad = math.radians(profile.pitch_deg + rng.uniform(-25.0, 10.0))
        self.data.mocap_pos[self._mocap] = (x_m, y_m, height_m)
        self.data.mocap_quat[self._mocap] = camera_quat(rng.uniform(-math.pi, math.pi), pitch_rad)
        self.model.cam_fovy[self._camera_id] = profile.vfov_deg
        mujoco.mj_forward(self.model, self.data)

    def render_pose(self, x_m: float, y_m: float, yaw_rad: float, profile: CameraProfile, pitch_deg: float = 0.0
                    ) -> tuple[np.ndarray, np.ndarray]:
        """One view from a given pose with the scene's own appearance: ((h, w, 3) uint8 RGB, (h, w) int32 ids).

        The camera sits at the profile's mount height; the image has the profile's aspect with the
        longer side ``long_side_px`` (or the profile's resolution).
        """
        renderer = self._renderer(profile, self.long_side_px)
        self.data.mocap_pos[self._mocap] = (x_m, y_m, profile.mount_height_m)
        self.data.mocap_quat[self._mocap] = camera_quat(yaw_rad, math.radians(profile.pitch_deg + pitch_deg))
        self.model.cam_fovy[self._camera_id] = profile.vfov_deg
        mujoco.mj_forward(self.model, self.data)
        frame = renderer.render(self.data)
        return frame.rgb, frame.category_id

    def _renderer(self, profile: CameraProfile, long_side_px: int | None):
        """The (cached) offscreen renderer of ``profile`` with its longer side at ``long_side_px``."""
        key = (profile.name, long_side_px)
        if key not in self._renderers:
            width, height = _render_size(profile, long_side_px)
            self._renderers[key] = self._renderer_class(self.model, RIG_CAMERA, width, height, self.labels,
                                                        depth=False)
        return self._renderers[key]

    def render(self, rng: np.random.Generator, count: int, size_px: int, randomise: bool = True,
               lighting: LightingAugmentation | None = None) -> Frames:
        """``count`` random views at ``size_px`` square, each rendered at a size drawn from
        ``view_long_sides_px``; ``lighting`` (if given) augments about half of them."""
        rgb = np.empty((count, size_px, size_px, 3), np.uint8)
        ids = np.empty((count, size_px, size_px), np.uint8)
        for i in range(count):
            profile = self.profiles[rng.integers(len(self.profiles))]
            if randomise:
                self.randomise_appearance(rng)
            sides = self.view_long_sides_px
            long_side_px = sides[rng.integers(len(sides))] if len(sides) > 1 else sides[0]
            self.place_camera(rng, profile)
            frame = self._renderer(profile, long_side_px).render(self.data)
            image = cv2.resize(frame.rgb, (size_px, size_px), interpolation=cv2.INTER_AREA)
            if lighting is not None and rng.random() < 0.5:
                image = lighting(image)
            rgb[i] = image
            ids[i] = cv2.resize(frame.category_id.astype(np.uint8), (size_px, size_px),
                                interpolation=cv2.INTER_NEAREST)
        self._restore()
        return Frames(rgb, ids, (self.name,) * count)

    def _restore(self) -> None:
        mat_rgba, geom_rgba, light_diffuse, light_ambient, head_diffuse, head_ambient, geom_matid = self._base
        self.model.geom_matid[:] = geom_matid
        self.model.mat_rgba[:] = mat_rgba
        self.model.geom_rgba[:] = geom_rgba
        self.model.light_diffuse[:] = light_diffuse
        self.model.light_ambient[:] = light_ambient
        self.model.vis.headlight.diffuse[:] = head_diffuse
        self.model.vis.headlight.ambient[:] = head_ambient


def _render_size(profile: CameraProfile, long_side_px: int | None) -> tuple[int, int]:
    """(width, height) with the profile's aspect and the longer side ``long_side_px`` (None: as is)."""
    if long_side_px is None:
        return profile.width_px, profile.height_px
    scale = long_side_px / max(profile.width_px, profile.height_px)
    return max(1, round(profile.width_px * scale)), max(1, round(profile.height_px * scale))


def render_scenes(scene_paths: list[Path], frames_per_scene: int, size_px: int, seed: int,
                  randomise: bool = True, lighting_seed: int | None = None,
                  long_sides_px: tuple[int, ...] = (RENDER_LONG_SIDE_PX,)) -> Frames:
    """Render ``frames_per_scene`` views of every scene (seeded), each at a render size drawn from
    ``long_sides_px`` (longer side); lighting augmentation if ``lighting_seed``."""
    rng = np.random.default_rng(seed)
    lighting = None if lighting_seed is None else LightingAugmentation(lighting_seed)
    parts = []
    for path in scene_paths:
        with SceneViewRenderer(path, view_long_sides_px=long_sides_px) as views:
            parts.append(views.render(rng, frames_per_scene, size_px, randomise, lighting))
    return concat(parts)


def visible_categories(category_id: np.ndarray, min_px: int = MIN_VISIBLE_PX) -> np.ndarray:
    """Category ids with at least ``min_px`` pixels in an (H, W) id map."""
    counts = np.bincount(category_id.reshape(-1), minlength=len(vocabulary.VOCABULARY) + 1)
    counts[0] = 0
    return np.flatnonzero(counts >= min_px)


def sample_goals(frames: Frames, rng: np.random.Generator, p_visible: float = 0.5,
                 category_ids: tuple[int, ...] | None = None) -> list[int]:
    """One goal category id per frame: visible with probability ``p_visible`` (when any), else absent.

    ``category_ids`` restricts the goals (default: the whole vocabulary). An absent goal has no pixel
    in the frame.
    """
    allowed = np.array(category_ids if category_ids else range(1, len(vocabulary.VOCABULARY) + 1))
    goals = []
    for ids in frames.category_id:
        visible = np.intersect1d(visible_categories(ids), allowed)
        present = np.unique(ids)
        absent = np.setdiff1d(allowed, present)
        if len(visible) and (rng.random() < p_visible or not len(absent)):
            goals.append(int(rng.choice(visible)))
        else:
            goals.append(int(rng.choice(absent)))
    return goals


def save(path: str | Path, frames: Frames) -> Path:
    """Write frames to a compressed .npz (temp file then rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, rgb=frames.rgb, category_id=frames.category_id, scene=np.array(frames.scene))
    tmp.replace(path)
    return path


def load(path: str | Path) -> Frames:
    with np.load(path) as f:
        return Frames(f["rgb"], f["category_id"], tuple(str(s) for s in f["scene"]))
