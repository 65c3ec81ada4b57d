"""Run the navigation loop on a robot: sim, the real Create 3, or a replayed recording.

    platform run --backend sim --scene studio --policy expert --goal "bed" --goal "tv" --record run.mcap
    platform run --backend real --robot-config robots/create3/robot.toml --goal "white box" --max-speed 0.2
    platform run --backend replay --log run.mcap --policy policies/ovsegdt

Goals are pursued one after another from where the robot stands; each ends at STOP or after
--max-steps. A status line shows progress; at the end a summary and a top-down picture (the scene
map in sim, an occupancy grid from the lidar otherwise). Ctrl-C or SIGTERM stop the robot (a zero
twist is always the last command).
"""

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ovnav.console import emit
from ovnav.errors import UserError
from ovnav.hal.contract import BACKENDS, Robot, backend_class
from ovnav.hal.loop import RunResult, run_navigation
from ovnav.hal.safety import Terminated, stop_on_signals
from ovnav.policy.temperature import add_temperature_arguments, temperature_from_args
from ovnav.recording import topics as T
from ovnav.sim.camera import PROFILES, parse_image_size, profile
from ovnav.sim.odometry import parse_noise

DEFAULT_SCENE = "studio"
DEFAULT_SEGMENTER = {"sim": "gt", "real": "embedded", "replay": "recorded"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--backend", choices=sorted(BACKENDS), default="sim")
    parser.add_argument("--scene", default=DEFAULT_SCENE, help="sim: a shipped scene name or an MJCF path")
    parser.add_argument("--policy", default=None,
                        help="a policy directory or shipped policy name (default: the shipped one); "
                             "'expert' (sim only) runs the privileged teacher, 'random' a seeded baseline")
    add_temperature_arguments(parser, seeded_by="--seed")
    parser.add_argument("--goal", action="append", default=[], help="a goal in words; repeat for a sequence")
    parser.add_argument("--max-steps", type=int, default=500, help="steps per goal")
    parser.add_argument("--record", type=Path, default=None, help="write an MCAP recording here")
    parser.add_argument("--max-speed", type=float, default=None, help="lower the linear speed limit (m/s)")
    parser.add_argument("--robot-config", type=Path, default=None, help="real: the robot config file")
    parser.add_argument("--log", type=Path, default=None, help="replay: the MCAP recording to feed back")
    parser.add_argument("--segmenter", default=None,
                        help="goal masks: gt (sim), embedded, yoloe, or none (empty masks, for policies that "
                             "ignore them); default gt in sim, embedded on the robot, the recorded masks in replay")
    parser.add_argument("--segmenter-weights", type=Path, default=None, help="the segmenter's weights file or folder")
    parser.add_argument("--camera", default="ovon",
                        help=f"sim camera profile (ovnav.sim.camera: {', '.join(PROFILES)})")
    parser.add_argument("--image-size", default=None, metavar="WxH",
                        help="frames resized to W x H pixels before the segmenter and the policy (sim renders at "
                             "that size): the frame size the policy was trained and evaluated at, 90x160 for the "
                             "shipped one (default: as the camera delivers them)")
    parser.add_argument("--odometry-noise", default="none", metavar="SLIP,NOISE",
                        help="sim: drifting wheel odometry, per-wheel scale error std and per-increment noise std, "
                             "e.g. 0.02,0.05 (seeded by --seed; default none)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--topdown", type=Path, default=Path("run_topdown.png"), help="trajectory picture (PNG)")
    parser.add_argument("--quiet", action="store_true", help="no live status line")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")


DEPTH_ADVICE = {"real": "set depth = true under [zedx] in the --robot-config file",
                "replay": "record with a policy or robot config that retrieves depth"}


def make_robot(args: argparse.Namespace, depth: bool = False) -> Robot:
    """The --backend robot; with ``depth`` (a policy that reads the depth image) one that gives ``depth_m``,
    else a UserError that says how to get it."""
    cls = backend_class(args.backend)
    odometry_noise = parse_noise(args.odometry_noise)
    if odometry_noise is not None and args.backend != "sim":
        raise UserError(f"--odometry-noise {args.odometry_noise}: only the sim backend simulates odometry; "
                        f"the {args.backend} robot's is what it is")
    if args.backend == "sim":
        camera = profile(args.camera)
        frame_px = parse_image_size(args.image_size)
        if frame_px is not None:
            camera = camera.with_resolution(*frame_px)
        return cls(args.scene, camera=camera, seed=args.seed, max_speed_mps=args.max_speed, depth=depth,
                   odometry_noise=odometry_noise)
    if args.backend == "real":
        from ovnav.hal.config import load_config

        robot = cls(load_config(args.robot_config), max_speed_mps=args.max_speed)
    elif args.log is None:
        raise UserError("--backend replay needs --log RECORDING.mcap")
    else:
        robot = cls(args.log, max_speed_mps=args.max_speed)
    if depth and "depth_m" not in robot.observation_features:
        raise UserError(f"the policy takes the goal depth, but the {args.backend} robot gives no depth image; "
                        f"{DEPTH_ADVICE[args.backend]}")
    return robot


def mask_source(args: argparse.Namespace) -> str:
    """The goal masks' source: ``--segmenter`` or the backend's default (``DEFAULT_SEGMENTER``)."""
    return args.segmenter or DEFAULT_SEGMENTER[args.backend]


def masks_are_predicted(source: str, robot: Robot) -> bool:
    """Whether the masks of ``source`` (a ``mask_source``) come from a perception model (``segmenter_predicts``; for
    ``recorded``, whatever the recording ran, a model when it does not say)."""
    from ovnav.perception.predicted_masks import segmenter_predicts

    if source == "recorded":
        source = getattr(robot, "recorded_segmenter", None) or "unknown"
    return segmenter_predicts(source)


def make_masker(name: str, weights: Path | None = None):
    """(obs, goal) -> (H, W) uint8 mask from a perception segmenter, the recorded mask, or none (empty)."""
    if name == "none":
        return lambda obs, goal: np.zeros(obs["rgb"].shape[:2] if "rgb" in obs else (1, 1), np.uint8)
    if name == "recorded":
        def recorded(obs: dict, goal: str) -> np.ndarray:
            if "goal_mask" not in obs:
                raise UserError("the recording has no goal masks; pass --segmenter embedded")
            return obs["goal_mask"]

        return recorded
    from ovnav.perception.segmenter import build_segmenter

    segmenter = build_segmenter(name, weights=weights)

    def predicted(obs: dict, goal: str) -> np.ndarray:
        return segmenter.segment(obs["rgb"], goal, obs.get("category_id")).mask.astype(np.uint8)

    return predicted


def make_embedder(encoder_name: str | None):
    if encoder_name is None:
        return lambda goal: np.zeros(1, np.float32)
    from ovnav.policy.text_encoder import build_text_encoder

    encoder = build_text_encoder(encoder_name)
    return lambda goal: np.asarray(encoder.encode([goal])[0], np.float32)


def write_picture(path: Path, rgb: np.ndarray) -> Path:
    import cv2

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.png")
    if not cv2.imwrite(str(tmp), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)):
        raise UserError(f"cannot write {path}")
    tmp.replace(path)
    return path


def topdown_picture(args: argparse.Namespace, robot: Robot, result: RunResult, lidar_map) -> np.ndarray:
    """The scene map with the true path in sim; the lidar occupancy grid with the odometry path otherwise."""
    if args.backend == "sim":
        from ovnav.nav.generate import compile_scene, scene_grid
        from ovnav.scenes.labels import label_model
        from ovnav.scenes.topdown import draw_topdown

        grid, _ = scene_grid(args.scene)
        model, data = compile_scene(args.scene)
        path = np.array([p[:2] for p in result.trajectory_true]).reshape(-1, 2)
        last = result.trajectory_true[-1] if result.trajectory_true else None
        return draw_topdown(grid, model, label_model(model, args.scene), robot_xy_yaw=last, path_xy=path, data=data)
    return lidar_map.picture(result.trajectory_odom)


def camera_description(robot: Robot) -> dict[str, Any] | None:
    """The real camera's calibration (of the frames the policy gets, after ``[zedx].crop_to``), the window
    cut from the sensor's image, and the sim profile that matches it; the sim profile in sim."""
    from dataclasses import asdict

    camera = getattr(robot, "camera", None)
    intrinsics = getattr(camera, "intrinsics", None)
    if intrinsics is not None:
        mount_m = robot.config.zedx.mount_height_m
        return {"calibration": asdict(intrinsics), "crop_px": camera.crop_px,
                "sim_profile": asdict(intrinsics.to_profile(mount_m))}
    profile = getattr(robot, "camera_profile", None)
    return None if profile is None else {"sim_profile": asdict(profile)}


def navigate(args: argparse.Namespace, robot: Robot, policy, goals: list[str], on_step=None) -> RunResult:
    """Connect, run the loop with recording, always end with a zero twist; returns the result."""
    from ovnav.hal.lidar_map import LidarMap
    from ovnav.hal.motion import execute_action

    segmenter = mask_source(args)
    masker = make_masker(segmenter, args.segmenter_weights)
    embed = make_embedder(policy.text_encoder)
    recorder = None
    if args.record is not None:
        from ovnav.recording.writer import Recorder

        recorder = Recorder(args.record)
    lidar_map = LidarMap()
    result = RunResult()
    try:
        with stop_on_signals(), robot:
            judge = None
            if args.backend == "sim":
                from ovnav.hal.sim_robot import sim_judge

                judge = sim_judge(robot)
            executor = robot.execute_recorded if args.backend == "replay" else (lambda a: execute_action(robot, a))
            if recorder is not None:
                recorder.write(T.RUN, {"backend": args.backend, "scene": args.scene, "policy": policy.name,
                                        "goals": goals, "segmenter": segmenter, "camera": camera_description(robot)},
                               int(robot.now_s() * 1e9))
            result = run_navigation(robot, policy, goals, masker, executor, embed, args.max_steps, recorder, judge,
                                    live=not args.quiet, lidar_map=lidar_map, on_step=on_step,
                                    frame_px=parse_image_size(args.image_size))
            if recorder is not None:
                recorder.write(T.RUN, {"summary": result.summary()}, int(robot.now_s() * 1e9))
            if args.topdown is not None:
                result.picture = topdown_picture(args, robot, result, lidar_map)
    except (KeyboardInterrupt, Terminated) as stop:
        result.interrupted = f"stopped by {type(stop).__name__}"
        raise
    finally:
        if recorder is not None:
            recorder.close()
    return result


def summary_text(summary: dict[str, Any]) -> str:
    lines = []
    for g in summary["goals"]:
        outcome = ""
        if "success" in g:
            outcome = f" success={g['success']} distance={g['distance_m']} m"
        lines.append(f"goal {g['goal']!r}: {g['steps']} steps, {'STOP' if g['stopped'] else 'no STOP'}, "
                     f"{g['collisions']} collisions, {g['path_m']} m{outcome}")
    lines.append(f"actions: {summary['action_counts']}; median policy time {summary['median_inference_ms']} ms")
    if summary["safety_events"]:
        lines.append(f"safety: {', '.join(summary['safety_events'])}")
    for key in ("arrival_stop", "explorer", "agreement", "interrupted", "recording", "topdown"):
        if key in summary:
            lines.append(f"{key}: {summary[key]}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from ovnav.hal.policies import build_policy, takes_depth

    temperature = temperature_from_args(args)
    robot = make_robot(args, depth=takes_depth(args.policy))
    predicted = masks_are_predicted(mask_source(args), robot)
    goals = list(args.goal)
    agreement = None
    if args.backend == "replay":
        from ovnav.hal.replay_cli import AgreementPolicy

        goals = goals or robot.goals()
        policy = agreement = AgreementPolicy(build_policy(args.policy, robot, args.seed, temperature, predicted))
    else:
        if not goals:
            raise UserError("give at least one --goal, e.g. --goal \"white box\"")
        policy = build_policy(args.policy, robot, args.seed, temperature, predicted)
    try:
        result = navigate(args, robot, policy, goals)
    except Terminated:
        sys.stderr.write("terminated: the robot was sent a zero twist\n")
        return 143
    summary = {"policy": policy.name, **result.summary()}
    checkpoint = getattr(policy, "inner", policy)
    if getattr(getattr(checkpoint, "config", None), "arrival_stop_m", None) is not None:
        in_force = checkpoint.policy.arrival_stop_m
        summary["arrival_stop"] = (f"{in_force:g} m" if in_force is not None
                                   else f"off on the {mask_source(args)} segmenter's masks")
    navigator = getattr(checkpoint, "policy", None)
    height_m = getattr(navigator, "explorer_camera_height_m", None)
    if height_m is not None:
        drives = [what for what, on in (("until the goal is seen", navigator.config.explore_until_seen),
                                        ("to where it was seen", navigator.approach_seen_goal)) if on]
        summary["explorer"] = (f"drives {' and '.join(drives) or 'never (off on these masks)'} (depth from a camera "
                               f"{height_m:g} m above the floor)")
    if agreement is not None:
        summary["agreement"] = agreement.report()
    if args.record is not None:
        summary["recording"] = str(args.record)
    summary["topdown"] = str(write_picture(args.topdown, result.picture))
    emit(summary, args.json, summary_text(summary))
    return 0
