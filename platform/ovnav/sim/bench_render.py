"""Rendering speed: physics + RGB + segmentation frames/s, ours against a bare mujoco.Renderer in one run.

Each frame steps the physics (--steps-per-frame steps of the robot in the scene) and renders the
robot camera's RGB and segmentation. Three loops run interleaved in short blocks, so that load from
other processes hits them alike:

- ``ours``: ``CameraRenderer.render`` (RGB + instance and category ids; depth off);
- ``raw``: the bare ``mujoco.Renderer`` loop doing the same passes (``update_scene``, ``render``,
  segmentation ``render``); ``ratio`` = ours / raw (target >= 0.85);
- ``gl_floor``: the scene update, the two GL passes and their read-backs alone (no id decoding,
  no image flip): the GL work every renderer pays; ``ratio_to_gl_floor`` = ours / gl_floor.

Then --processes workers (spawned, each with its own GL context) run ``ours`` at once:
``scaling`` = their total frames/s / (N x the one-process frames/s) (target >= 0.9 on N free cores).

Other processes on the machine lower every frames/s figure; the CPU milliseconds per frame (of the
measuring process, all its threads) do not. ``cpu_ratio`` = raw / ours CPU per frame and
``cpu_scaling`` = one-process / N-process CPU per frame (1.0: N processes cost no more per frame,
so they scale with free cores) are the figures to read on a shared machine.

Mesa's llvmpipe rasterises with a pool of threads, one per core, unless ``LP_NUM_THREADS`` says
otherwise; N such processes on N cores then fight over the cores. --raster-threads 0 (the default
here) rasterises in each process's own thread, the configuration for one renderer per core.
"""

import argparse
import multiprocessing
import os
import time
from dataclasses import dataclass

import numpy as np

from ovnav.console import emit

DEFAULT_RESOLUTIONS = "640x360,224x224"
TARGET_RATIO = 0.85
TARGET_SCALING = 0.9
BLOCK_S = 0.25
"""Length of one interleaved measurement block."""
WARMUP_FRAMES = 5


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", default="studio", help="shipped scene name or MJCF path")
    parser.add_argument("--resolutions", default=DEFAULT_RESOLUTIONS,
                        help="image sizes WIDTHxHEIGHT, comma-separated")
    parser.add_argument("--processes", type=int, default=os.cpu_count() or 1,
                        help="worker processes for the scaling run")
    parser.add_argument("--seconds", type=float, default=3.0, help="measuring time per loop and resolution, seconds")
    parser.add_argument("--steps-per-frame", type=int, default=4,
                        help="physics steps per frame (4 = one 20 ms control period)")
    parser.add_argument("--raster-threads", default="0",
                        help="LP_NUM_THREADS for Mesa llvmpipe in every process ('0' = in the rendering thread, "
                        "'auto' = as the environment has it; Mesa's default is one per core)")
    parser.add_argument("--gl", choices=("egl", "osmesa"), help="offscreen backend (default: MUJOCO_GL, else egl)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


class _Setup:
    """A World with the robot on an open navigable cell and the three loops over its camera."""

    def __init__(self, scene_path: str, width_px: int, height_px: int, steps_per_frame: int) -> None:
        import mujoco

        from ovnav.scenes.labels import label_model
        from ovnav.scenes.occupancy import occupancy_grid
        from ovnav.sim.camera import PROFILES
        from ovnav.sim.render_cli import default_pose
        from ovnav.sim.renderer import CameraRenderer
        from ovnav.sim.world import World

        camera = PROFILES["ovon"].with_resolution(width_px, height_px)
        self.world = World(scene_path, camera=camera)
        scene_model = mujoco.MjModel.from_xml_path(scene_path)
        grid = occupancy_grid(scene_model)
        self.world.reset(*default_pose(grid, scene_model, label_model(scene_model, scene_path), camera))
        model = self.world.model
        self.steps_per_frame = steps_per_frame
        self.ours = CameraRenderer(model, self.world.camera_name, width_px, height_px, self.world.labels, depth=False)
        # The bare renderer gets the settings ours uses: shadows and MSAA off, a framebuffer that fits.
        quality, global_ = model.vis.quality, model.vis.global_
        saved = (quality.shadowsize, quality.offsamples, global_.offwidth, global_.offheight)
        quality.shadowsize = quality.offsamples = 0
        global_.offwidth, global_.offheight = max(saved[2], width_px), max(saved[3], height_px)
        try:
            self.raw = mujoco.Renderer(model, height_px, width_px)
        except BaseException:
            self.ours.close()
            raise
        finally:
            quality.shadowsize, quality.offsamples, global_.offwidth, global_.offheight = saved
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = model.camera(self.world.camera_name).id
        self._rect = mujoco.MjrRect(0, 0, width_px, height_px)
        self._buffers = (np.empty((height_px, width_px, 3), np.uint8), np.empty((height_px, width_px, 3), np.uint8))
        self.loops = {"ours": self._ours_frame, "raw": self._raw_frame, "gl_floor": self._floor_frame}

    def _physics(self) -> None:
        import mujoco

        mujoco.mj_step(self.world.model, self.world.data, self.steps_per_frame)

    def _ours_frame(self) -> None:
        self._physics()
        self.ours.render(self.world.data)

    def _raw_frame(self) -> None:
        self._physics()
        self.raw.update_scene(self.world.data, self._camera)
        self.raw.render()
        self.raw.enable_segmentation_rendering()
        self.raw.render()
        self.raw.disable_segmentation_rendering()

    def _floor_frame(self) -> None:
        import mujoco

        self._physics()
        scene, context = self.raw.scene, self.raw._mjr_context  # the bare renderer's own GL objects
        self.raw.update_scene(self.world.data, self._camera)
        self.raw._gl_context.make_current()
        mujoco.mjr_render(self._rect, scene, context)
        mujoco.mjr_readPixels(self._buffers[0], None, self._rect, context)
        scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
        mujoco.mjr_render(self._rect, scene, context)
        scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
        mujoco.mjr_readPixels(self._buffers[1], None, self._rect, context)

    def warm_up(self, names=None) -> None:
        for name in names or self.loops:
            for _ in range(WARMUP_FRAMES):
                self.loops[name]()

    def close(self) -> None:
        self.ours.close()
        self.raw.close()


def _parse_resolutions(text: str) -> list[tuple[int, int]]:
    """'640x360,224x224' -> [(640, 360), (224, 224)]."""
    try:
        sizes = [tuple(int(v) for v in part.lower().split("x")) for part in text.split(",")]
    except ValueError:
        sizes = []
    if not sizes or any(len(size) != 2 or min(size) < 1 for size in sizes):
        from ovnav.errors import UserError

        raise UserError(f"--resolutions {text!r}: give WIDTHxHEIGHT pairs separated by commas, e.g. 640x360,224x224")
    return sizes


@dataclass(frozen=True)
class _Rate:
    """Frames per wall-clock second, and CPU milliseconds (this process, all its threads) per frame."""

    fps: float
    cpu_ms_per_frame: float


def _run_for(loop, seconds: float) -> tuple[int, float, float]:
    """Call ``loop`` until ``seconds`` have passed; (frames, elapsed wall seconds, CPU seconds)."""
    frames, start, start_cpu = 0, time.perf_counter(), time.process_time()
    while True:
        loop()
        frames += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return frames, elapsed, time.process_time() - start_cpu


def _interleaved_rates(setup: _Setup, seconds: float) -> dict[str, _Rate]:
    """Every loop's rate, measured in alternating blocks of ``BLOCK_S`` until each had ``seconds``."""
    totals = {name: np.zeros(3) for name in setup.loops}
    blocks = max(1, round(seconds / BLOCK_S))
    for _ in range(blocks):
        for name, loop in setup.loops.items():
            totals[name] += _run_for(loop, seconds / blocks)
    return {name: _Rate(frames / wall_s, 1000 * cpu_s / frames) for name, (frames, wall_s, cpu_s) in totals.items()}


def _worker(scene_path: str, width_px: int, height_px: int, steps: int, seconds: float, barrier, results) -> None:
    """One scaling-run process: set up, wait for all, run ``ours`` for ``seconds``, report frames/s."""
    from ovnav.sim.gl import select_backend

    select_backend(None)  # MUJOCO_GL was set by the parent's select_backend and is inherited
    setup = _Setup(scene_path, width_px, height_px, steps)
    try:
        setup.warm_up(["ours"])
        barrier.wait()
        frames, wall_s, cpu_s = _run_for(setup.loops["ours"], seconds)
        results.put((frames / wall_s, 1000 * cpu_s / frames))
    finally:
        setup.close()


def _multi_process_rate(processes: int, scene_path: str, width_px: int, height_px: int, steps: int,
                       seconds: float) -> _Rate:
    """Total frames/s of ``processes`` spawned workers rendering at once, and their mean CPU ms per frame."""
    context = multiprocessing.get_context("spawn")
    barrier, results = context.Barrier(processes), context.Queue()
    workers = [
        context.Process(target=_worker, args=(scene_path, width_px, height_px, steps, seconds, barrier, results))
        for _ in range(processes)
    ]
    for worker in workers:
        worker.start()
    try:
        rates = [results.get(timeout=120 + 4 * seconds) for _ in workers]
    finally:
        for worker in workers:
            worker.join(timeout=30)
            if worker.is_alive():
                worker.terminate()
    return _Rate(sum(fps for fps, _ in rates), sum(cpu_ms for _, cpu_ms in rates) / len(rates))


def _gl_renderer_name() -> str:
    from OpenGL import GL

    name = GL.glGetString(GL.GL_RENDERER)
    return name.decode() if name else "unknown"


def run(args: argparse.Namespace) -> int:
    from ovnav.errors import UserError
    from ovnav.sim.gl import select_backend

    if args.raster_threads != "auto":
        if not args.raster_threads.isdigit():
            raise UserError(f"--raster-threads {args.raster_threads!r}: give a whole number or 'auto'")
        os.environ["LP_NUM_THREADS"] = args.raster_threads  # read when the first GL context starts
    backend = select_backend(args.gl)
    from ovnav.scenes.library import resolve_scene

    if args.processes < 1 or args.seconds <= 0 or args.steps_per_frame < 0:
        raise UserError("--processes must be >= 1, --seconds > 0 and --steps-per-frame >= 0")
    resolutions = _parse_resolutions(args.resolutions)
    scene_path = str(resolve_scene(args.scene))
    load_1min = os.getloadavg()[0]
    rows, gl_renderer = [], "unknown"
    for width_px, height_px in resolutions:
        setup = _Setup(scene_path, width_px, height_px, args.steps_per_frame)
        try:
            setup.warm_up()
            gl_renderer = _gl_renderer_name()
            rate = _interleaved_rates(setup, args.seconds)
        finally:
            setup.close()
        if args.processes > 1:
            many = _multi_process_rate(args.processes, scene_path, width_px, height_px,
                                       args.steps_per_frame, args.seconds)
        else:
            many = rate["ours"]
        ours, raw, floor = rate["ours"], rate["raw"], rate["gl_floor"]
        rows.append({
            "width_px": width_px, "height_px": height_px,
            "ours_fps": ours.fps, "raw_fps": raw.fps, "gl_floor_fps": floor.fps,
            "ratio": ours.fps / raw.fps, "ratio_to_gl_floor": ours.fps / floor.fps,
            "processes_total_fps": many.fps, "scaling": many.fps / (args.processes * ours.fps),
            "ours_cpu_ms_per_frame": ours.cpu_ms_per_frame, "raw_cpu_ms_per_frame": raw.cpu_ms_per_frame,
            "gl_floor_cpu_ms_per_frame": floor.cpu_ms_per_frame,
            "processes_cpu_ms_per_frame": many.cpu_ms_per_frame,
            "cpu_ratio": raw.cpu_ms_per_frame / ours.cpu_ms_per_frame,
            "cpu_scaling": ours.cpu_ms_per_frame / many.cpu_ms_per_frame,
        })
    result = {
        "benchmark": "render",
        "scene": scene_path,
        "gl_backend": backend.name,
        "gl_renderer": gl_renderer,
        "cpu_count": os.cpu_count(),
        "load_average_1min_before": load_1min,
        "processes": args.processes,
        "seconds": args.seconds,
        "steps_per_frame": args.steps_per_frame,
        "raster_threads": os.environ.get("LP_NUM_THREADS", "auto"),
        "passes": ["physics", "rgb", "segmentation"],
        "results": rows,
        "targets": {"ratio": TARGET_RATIO, "scaling": TARGET_SCALING},
        "meets_targets": all(r["ratio"] >= TARGET_RATIO and r["scaling"] >= TARGET_SCALING for r in rows),
    }
    emit(result, args.json, _table(result))
    return 0


def _table(result: dict) -> str:
    """The human-readable report."""
    n = result["processes"]
    scene = os.path.basename(result["scene"])
    lines = [f"render benchmark: {scene}, {result['gl_backend']} ({result['gl_renderer']}), "
             f"{result['steps_per_frame']} physics steps + RGB + segmentation per frame, "
             f"LP_NUM_THREADS={result['raster_threads']}, load {result['load_average_1min_before']:.2f} before",
             f"{'size':>9} {'ours':>7} {'raw':>7} {'floor':>7} {'ratio':>6} {f'{n} procs':>8} {'scaling':>8}"
             f" | cpu ms/frame: {'ours':>6} {'raw':>6} {f'{n} procs':>8}"]
    for r in result["results"]:
        lines.append(f"{r['width_px']:>4}x{r['height_px']:<4} {r['ours_fps']:>7.1f} {r['raw_fps']:>7.1f} "
                     f"{r['gl_floor_fps']:>7.1f} {r['ratio']:>6.2f} {r['processes_total_fps']:>8.1f} "
                     f"{r['scaling']:>8.2f} |               {r['ours_cpu_ms_per_frame']:>6.2f} "
                     f"{r['raw_cpu_ms_per_frame']:>6.2f} {r['processes_cpu_ms_per_frame']:>8.2f}")
    lines.append(f"frames/s; ratio = ours/raw (target >= {TARGET_RATIO}); scaling = {n} procs / ({n} x 1 proc) "
                 f"(target >= {TARGET_SCALING}, needs {n} free cores)")
    return "\n".join(lines)
