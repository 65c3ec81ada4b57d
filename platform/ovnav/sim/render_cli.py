"""Render what the robot's camera sees in a scene: RGB, depth, instance and category images, and a JSON.

Writes into --out: rgb.png; depth_mm.png (16-bit, millimetres, 0 = nothing within the far plane) and
depth.png (colourised); instance_id.png and category_id.png (16-bit raw ids, 0 = unlabelled or
background) and instance.png / category.png (colourised, category colours as in the top-down map);
render.json (pose, camera, visible categories with pixel counts); with --topdown, topdown.png (the
occupancy grid at robot height inflated by the robot radius, objects and the robot).
Without --pose the robot stands on the most open navigable cell, facing the nearest object in sight.
"""

import argparse
import math
import os
from pathlib import Path

import numpy as np

from ovnav.console import emit, to_json
from ovnav.errors import UserError
from ovnav.sim.camera import PROFILES

FAR_FRACTION = 0.999
"""Depth at or beyond this fraction of the far clipping distance counts as 'nothing hit'."""
MIN_VIEW_DISTANCE_M = 1.0
"""The default pose faces the nearest object at least this far away (when there is one)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", required=True,
                        help="shipped scene name (see 'platform scenes list') or MJCF path")
    parser.add_argument("--camera", choices=sorted(PROFILES), default="ovon", help="camera profile")
    parser.add_argument("--pose", help="robot pose 'x_m,y_m,yaw_deg' in world coordinates; write --pose=-1,2,90 "
                        "when x is negative (default: the most open navigable spot, facing the nearest object "
                        "in sight)")
    parser.add_argument("--width", type=int, help="image width in pixels (default: the profile's; keeps its HFOV)")
    parser.add_argument("--height", type=int, help="image height in pixels (default: the profile's)")
    parser.add_argument("--gl", choices=("egl", "osmesa"), help="offscreen backend (default: MUJOCO_GL, else egl)")
    parser.add_argument("--shadows", action="store_true", help="render shadows (slow on a CPU)")
    parser.add_argument("--multisample", action="store_true",
                        help="4x multisample anti-aliasing (with --shadows about 17x slower on a CPU)")
    parser.add_argument("--topdown", action="store_true",
                        help="also write topdown.png, the occupancy grid with objects and robot")
    parser.add_argument("--out", required=True, type=Path, help="output directory (created if missing)")
    parser.add_argument("--json", action="store_true", help="print render.json to stdout")


def _parse_pose(text: str) -> tuple[float, float, float]:
    """'x_m,y_m,yaw_deg' -> (x_m, y_m, yaw_rad)."""
    try:
        x_m, y_m, yaw_deg = (float(part) for part in text.split(","))
    except ValueError:
        raise UserError(
            f"--pose {text!r}: give three comma-separated numbers 'x_m,y_m,yaw_deg', e.g. --pose 1.5,2,90"
        ) from None
    return x_m, y_m, math.radians(yaw_deg)


def default_pose(grid, scene_model, scene_labels, camera) -> tuple[float, float, float]:
    """The most open cell of the largest navigable region, facing the nearest object in sight.

    ``scene_model`` is the scene without the robot (``scene_labels`` its labels), ``camera`` the
    ``CameraProfile``. An object is in sight when a ray from the camera to the centre of its geoms
    first hits one of them and that centre lies within the vertical field of view. Objects nearer
    than ``MIN_VIEW_DISTANCE_M`` are passed over while farther ones are in sight; with nothing in
    sight the robot faces the nearest object, with no objects +x.
    """
    import mujoco
    from scipy import ndimage

    region = grid.largest_component()
    if not region.any():
        raise UserError(
            f"the scene has no navigable cell for a robot of radius {grid.robot_radius_m} m; "
            "run 'platform scenes check' on it, or give --pose"
        )
    clearance = ndimage.distance_transform_edt(region)
    x_m, y_m = grid.cell_to_world(*np.unravel_index(int(np.argmax(clearance)), clearance.shape))
    if not scene_labels.instances:
        return x_m, y_m, 0.0
    data = mujoco.MjData(scene_model)
    mujoco.mj_forward(scene_model, data)
    eye = np.array([x_m, y_m, camera.mount_height_m])
    half_vfov_deg = camera.vfov_deg / 2
    hit = np.zeros(1, np.int32)
    candidates = []  # (not in sight, too near, distance_m, yaw_rad): the smallest wins
    for instance in scene_labels.instances:
        offset = data.geom_xpos[list(instance.geom_ids)].mean(0) - eye
        mujoco.mj_ray(scene_model, data, eye, offset, None, 1, -1, hit)
        distance_m = float(np.hypot(offset[0], offset[1]))
        elevation_deg = math.degrees(math.atan2(offset[2], distance_m)) - camera.pitch_deg
        in_sight = int(hit[0]) in instance.geom_ids and abs(elevation_deg) < half_vfov_deg
        yaw_rad = math.atan2(offset[1], offset[0])
        candidates.append((not in_sight, distance_m < MIN_VIEW_DISTANCE_M, distance_m, yaw_rad))
    return x_m, y_m, min(candidates)[3]


def _colourise_ids(ids: np.ndarray) -> np.ndarray:
    """(H, W) int ids -> (H, W, 3) uint8 RGB, one stable colour per id, black for 0."""
    from ovnav.scenes.topdown import category_colour

    palette = np.array([(0, 0, 0)] + [category_colour(i) for i in range(1, int(ids.max(initial=0)) + 1)], np.uint8)
    return palette[ids]


def _colourise_depth(depth_m: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(H, W) metres -> (H, W, 3) uint8 RGB (turbo, near = blue, far = red), black where nothing was hit."""
    import cv2

    top_m = float(depth_m[valid].max()) if valid.any() else 1.0
    scaled = np.clip(depth_m / max(top_m, 1e-6) * 255, 0, 255).astype(np.uint8)
    rgb = cv2.applyColorMap(scaled, cv2.COLORMAP_TURBO)[..., ::-1].copy()
    rgb[~valid] = 0
    return rgb


def _encode_png(image: np.ndarray, rgb: bool) -> bytes:
    import cv2

    ok, data = cv2.imencode(".png", np.ascontiguousarray(image[..., ::-1]) if rgb else image)
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return data.tobytes()


def _write_all(out_dir: Path, files: dict[str, bytes]) -> None:
    """Write every file to a temporary name first, then rename them all, so a failure leaves no partial set."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UserError(
            f"--out {out_dir}: cannot create the directory ({err.strerror}); choose a writable path"
        ) from None
    temporary = {name: out_dir / f".{name}.{os.getpid()}.tmp" for name in files}
    try:
        for name, payload in files.items():
            temporary[name].write_bytes(payload)
        for name in files:
            os.replace(temporary[name], out_dir / name)
    finally:
        for path in temporary.values():
            path.unlink(missing_ok=True)


def _image_files(frame, far_m: float) -> dict[str, bytes]:
    """The PNG files of one frame, by name."""
    valid = frame.depth_m < FAR_FRACTION * far_m
    depth_mm = np.where(valid, np.clip(np.round(frame.depth_m * 1000), 0, 65535), 0).astype(np.uint16)
    return {
        "rgb.png": _encode_png(frame.rgb, rgb=True),
        "depth.png": _encode_png(_colourise_depth(frame.depth_m, valid), rgb=True),
        "depth_mm.png": _encode_png(depth_mm, rgb=False),
        "instance.png": _encode_png(_colourise_ids(frame.instance_id), rgb=True),
        "instance_id.png": _encode_png(frame.instance_id.astype(np.uint16), rgb=False),
        "category.png": _encode_png(_colourise_ids(frame.category_id), rgb=True),
        "category_id.png": _encode_png(frame.category_id.astype(np.uint16), rgb=False),
    }


def _visible(frame, labels) -> list[dict]:
    from ovnav.scenes.vocabulary import by_id
    from ovnav.sim.renderer import category_pixel_counts

    total_px = frame.category_id.size
    instance_px = np.bincount(frame.instance_id.ravel(), minlength=len(labels.instances) + 1)
    rows = []
    for cat_id, pixels in sorted(category_pixel_counts(frame).items(), key=lambda item: -item[1]):
        category = by_id(cat_id)
        instances = [
            {"name": i.name, "instance_id": i.instance_id, "pixels": int(instance_px[i.instance_id])}
            for i in labels.of_category(category) if instance_px[i.instance_id] > 0
        ]
        rows.append({"category": category.name, "category_id": cat_id, "pixels": pixels,
                     "fraction": round(pixels / total_px, 5), "instances": instances})
    return rows


def run(args: argparse.Namespace) -> int:
    from ovnav.sim.gl import select_backend

    backend = select_backend(args.gl)  # before anything below imports mujoco
    import mujoco

    from ovnav.scenes.labels import label_model
    from ovnav.scenes.library import resolve_scene
    from ovnav.scenes.occupancy import draw_topdown, occupancy_grid
    from ovnav.sim import robot
    from ovnav.sim.camera import profile
    from ovnav.sim.renderer import CameraRenderer
    from ovnav.sim.world import World

    for flag in ("width", "height"):
        if getattr(args, flag) is not None and getattr(args, flag) < 1:
            raise UserError(f"--{flag} {getattr(args, flag)}: give a positive number of pixels")
    camera = profile(args.camera)
    camera = camera.with_resolution(args.width or camera.width_px, args.height or camera.height_px)
    scene_path = resolve_scene(args.scene)
    world = World(scene_path, camera=camera)
    scene_model = mujoco.MjModel.from_xml_path(str(scene_path))
    scene_labels = label_model(scene_model, str(scene_path))
    grid = occupancy_grid(scene_model, robot_radius_m=robot.BODY_RADIUS_M)

    if args.pose is not None:
        x_m, y_m, yaw_rad = _parse_pose(args.pose)
        if not grid.is_navigable(x_m, y_m):
            raise UserError(
                f"--pose {args.pose}: ({x_m}, {y_m}) is not navigable for a {robot.BODY_RADIUS_M} m robot (inside or "
                "next to an obstacle, or off the floor); pick a free spot (see --topdown) or leave --pose out"
            )
    else:
        x_m, y_m, yaw_rad = default_pose(grid, scene_model, scene_labels, camera)
    world.reset(x_m, y_m, yaw_rad)

    with CameraRenderer(world.model, world.camera_name, camera.width_px, camera.height_px, world.labels,
                        shadows=args.shadows, multisample=args.multisample) as renderer:
        frame = renderer.render(world.data)
    files = _image_files(frame, world.model.vis.map.zfar * world.model.stat.extent)
    pose = world.pose()
    if args.topdown:
        topdown = draw_topdown(grid, scene_model, scene_labels, robot_xy_yaw=pose)
        files["topdown.png"] = _encode_png(topdown, rgb=True)
    summary = {
        "scene": str(scene_path),
        "camera": {"profile": camera.name, "width_px": camera.width_px, "height_px": camera.height_px,
                   "hfov_deg": camera.hfov_deg, "mount_height_m": camera.mount_height_m},
        "pose": {"x_m": pose[0], "y_m": pose[1], "yaw_deg": math.degrees(pose[2])},
        "gl_backend": backend.name,
        "shadows": bool(args.shadows),
        "multisample": bool(args.multisample),
        "visible_categories": _visible(frame, world.labels),
        "files": sorted([*files, "render.json"]),
    }
    files["render.json"] = (to_json(summary) + "\n").encode()
    _write_all(args.out, files)
    lines = [f"rendered {scene_path.name} with camera {camera.name} ({camera.width_px}x{camera.height_px} px) at "
             f"x={pose[0]:.2f} m, y={pose[1]:.2f} m, yaw={math.degrees(pose[2]):.1f} deg -> {args.out}"]
    lines += [f"  {row['category']:<20} {row['pixels']:>8} px ({100 * row['fraction']:.1f} %)"
              for row in summary["visible_categories"]] or ["  no labelled object in view"]
    lines.append("files: " + " ".join(summary["files"]))
    emit(summary, args.json, "\n".join(lines))
    return 0

