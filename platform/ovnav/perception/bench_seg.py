"""Segmenter latency on the CPU and its share of a navigation step, measured in one run.

    platform bench seg [--segmenter embedded] [--input-px 224] [--scene apartment_4] [--json]

``segment_ms``: one ``segment(rgb, goal)`` call on a camera frame of the profile's full resolution
(resize to the segmenter's input, network, resize back, threshold), the segmenter's network run at
``--input-px`` square (embedded; YOLOE always runs at 224). ``network_ms``: the forward pass alone.
``sim_step_ms``: the raw simulator step (``World.execute`` of a random move and one RGB +
segmentation render at the profile's resolution, as the env does) on the same machine in the same run. ``seg_share`` =
segment / (sim step + segment): the fraction of a predicted-mask navigation step (policy excluded)
spent segmenting. Medians of ``--repeats`` calls after ``--warmup``; absolute numbers depend on the
machine and its load, the share much less.
"""

import argparse
import dataclasses
import time

import numpy as np

from ovnav.console import emit


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--segmenter", default="embedded", help="embedded, yoloe or gt")
    parser.add_argument("--segmenter-weights", default=None)
    parser.add_argument("--input-px", type=int, default=224, help="embedded network input side")
    parser.add_argument("--scene", default="apartment_4")
    parser.add_argument("--camera", default="ovon")
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1,
                        help="torch CPU threads (1 gives stable numbers on a shared machine; 0: torch's default)")
    parser.add_argument("--json", action="store_true")


def _median_ms(call, repeats: int, warmup: int) -> float:
    for _ in range(warmup):
        call()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return float(np.median(times) * 1000)


def run(args: argparse.Namespace) -> int:
    import torch

    from ovnav.perception.dataset import SceneViewRenderer
    from ovnav.perception.segmenter import build_segmenter
    from ovnav.scenes.library import resolve_scene
    from ovnav.sim.camera import profile

    if args.threads:
        torch.set_num_threads(args.threads)
    camera = profile(args.camera)
    with SceneViewRenderer(resolve_scene(args.scene), profiles=(camera,), long_side_px=None) as views:
        x, y = views.random_position(np.random.default_rng(0))
        rgb, ids = views.render_pose(x, y, 0.3, camera)  # the profile's full resolution, like the env
    segmenter = build_segmenter(args.segmenter, weights=args.segmenter_weights)
    network_ms = None
    model = getattr(segmenter, "model", None)
    if args.segmenter == "embedded":
        model.config = dataclasses.replace(model.config, input_px=args.input_px)
        image = torch.rand(1, 3, args.input_px, args.input_px)
        text = torch.from_numpy(segmenter.encoder.encode(["sofa"]))
        with torch.no_grad():
            network_ms = _median_ms(lambda: model(image, text), args.repeats, args.warmup)
    segmenter.segment(rgb, "sofa", ids)
    segment_ms = _median_ms(lambda: segmenter.segment(rgb, "sofa", ids), args.repeats, args.warmup)
    sim_step_ms = _sim_step_ms(resolve_scene(args.scene), camera, (x, y), max(10, args.repeats))
    result = {
        "segmenter": args.segmenter, "input_px": args.input_px if args.segmenter == "embedded" else 224,
        "frame": f"{rgb.shape[1]}x{rgb.shape[0]}", "threads": torch.get_num_threads(),
        "segment_ms": segment_ms, "network_ms": network_ms, "sim_step_ms": sim_step_ms,
        "seg_share": segment_ms / (segment_ms + sim_step_ms),
    }
    text = (f"{args.segmenter} at {result['input_px']} px on a {result['frame']} frame "
            f"({result['threads']} threads): segment {segment_ms:.1f} ms"
            + (f" (network {network_ms:.1f} ms)" if network_ms is not None else "")
            + f"; sim step {sim_step_ms:.1f} ms; segmenter share of the step {result['seg_share']:.0%}")
    emit(result, args.json, text)
    return 0


def _sim_step_ms(scene_path, camera, start_xy_m: tuple[float, float], steps: int) -> float:
    """Mean ms of ``World.execute`` (random forward / turn) + one RGB and segmentation render."""
    from ovnav.sim.actions import Action
    from ovnav.sim.renderer import CameraRenderer
    from ovnav.sim.world import World

    world = World(scene_path, camera=camera)
    world.reset(start_xy_m[0], start_xy_m[1], 0.0)
    moves = np.random.default_rng(0).integers(1, 4, size=steps)
    with CameraRenderer(world.model, world.camera_name, camera.width_px, camera.height_px, world.labels,
                        depth=False) as renderer:
        renderer.render(world.data)
        start = time.perf_counter()
        for move in moves:
            world.execute(Action(int(move)))
            renderer.render(world.data)
        return (time.perf_counter() - start) / steps * 1000
