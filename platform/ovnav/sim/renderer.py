"""Offscreen rendering of one MuJoCo camera: RGB, depth in metres, instance and category ids.

One ``render(data)`` draws at most two passes into a private GL context:

1. the normal pass, read back as RGB;
2. MuJoCo's segmentation pass, read back with its depth buffer. That pass draws every geom of the
   abstract scene flat in the colour ``segid + 1`` (little-endian RGB); before drawing, the renderer
   sets each geom's ``segid`` so that the colour IS its instance id, and the reserved colour
   ``UNLABELLED_NARROW`` (255) or ``UNLABELLED_WIDE`` (2**24 - 1) for unlabelled geoms. (A negative
   segid would hide the geom, and occluders must stay.) The background stays 0. While there are
   fewer than 255 instances the red byte alone holds the id, and instance and category ids come from
   256-entry table lookups (``cv2.LUT``); otherwise from a numpy gather. The depth buffer
   (reversed Z) converts to metres; background depth is the far clipping distance.

The renderer adds little to the bare GL work (one ``mjv_updateScene`` shared by the passes, buffers
read once and reused, ids decoded with byte-table lookups); ``platform bench render`` measures it
against a bare ``mujoco.Renderer`` loop. Shadows and multisampling are off unless asked for: on a
software rasteriser they cost about 17x.

    with CameraRenderer(world.model, world.camera_name, 640, 360, world.labels) as renderer:
        frame = renderer.render(world.data)
        mask = goal_mask_for_text(frame, "couch")      # (H, W) bool
"""

from dataclasses import dataclass

import cv2
import mujoco
import numpy as np

from ovnav.errors import UserError
from ovnav.scenes.labels import SceneLabels
from ovnav.scenes.vocabulary import Category, category_id, resolve
from ovnav.sim.gl import select_backend

DEFAULT_SHADOW_SIZE_PX = 4096
DEFAULT_MULTISAMPLES = 4
MAX_SCENE_GEOMS = 10000
"""Capacity of the abstract scene, as in ``mujoco.Renderer``."""
_OBJ_GEOM = int(mujoco.mjtObj.mjOBJ_GEOM)
UNLABELLED_NARROW = 255
"""Segmentation colour of unlabelled geoms while instance ids fit in the red byte (1..254)."""
UNLABELLED_WIDE = 2**24 - 1
"""Segmentation colour (white) of unlabelled geoms in scenes with 255 or more instances."""


@dataclass(frozen=True, eq=False)
class Frame:
    """One rendered camera image. Arrays are (H, W[, 3]); a pass that was switched off is None."""

    rgb: np.ndarray | None
    """(H, W, 3) uint8."""
    depth_m: np.ndarray | None
    """(H, W) float32: distance along the optical axis in metres (far plane where nothing is hit)."""
    instance_id: np.ndarray | None
    """(H, W) int32: ``SceneLabels`` instance id, 0 for unlabelled geoms and background."""
    category_id: np.ndarray | None
    """(H, W) int32: vocabulary category id, 0 for unlabelled geoms and background."""


class CameraRenderer:
    """Renders ``camera_name`` of ``model`` at ``width_px`` x ``height_px`` with its own GL context.

    ``depth`` / ``segmentation`` switch those outputs off when not needed (RGB alone is one pass).
    ``shadows`` / ``multisample`` turn on MuJoCo's shadow map and 4x MSAA (the model's own sizes when
    it sets them). The model's visual settings are changed only while the GL context is built and
    are restored before the constructor returns. Call ``close()`` or use ``with``.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera_name: str,
        width_px: int,
        height_px: int,
        labels: SceneLabels,
        shadows: bool = False,
        multisample: bool = False,
        depth: bool = True,
        segmentation: bool = True,
    ) -> None:
        self._gl_context = None
        self._mjr_context = None
        if width_px < 1 or height_px < 1:
            raise UserError(f"image size {width_px}x{height_px} px: width and height must be at least 1")
        if labels.geom_category.shape != (model.ngeom,):
            raise ValueError(
                f"labels cover {labels.geom_category.shape[0]} geoms but the model has {model.ngeom}; "
                "label the same compiled model (ovnav.scenes.labels.label_model)"
            )
        camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera_name)
        if camera_id < 0:
            names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
            raise UserError(f"no camera named {camera_name!r} in the model; cameras: {names or 'none'}")

        self._model = model
        self._width_px, self._height_px = width_px, height_px
        self._with_depth, self._with_segmentation = depth, segmentation
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = camera_id
        self._option = mujoco.MjvOption()
        self._scene = mujoco.MjvScene(model, maxgeom=MAX_SCENE_GEOMS)
        self._rect = mujoco.MjrRect(0, 0, width_px, height_px)
        self._make_contexts(shadows, multisample)

        extent = model.stat.extent
        near_m, far_m = model.vis.map.znear * extent, model.vis.map.zfar * extent
        # Reversed-Z perspective depth z in [0, 1] (1 at near, 0 at far) -> metres: d / (z + c).
        self._depth_c = np.float32(near_m / (far_m - near_m))
        self._depth_d = np.float32(far_m * near_m / (far_m - near_m))

        shape = (height_px, width_px)
        self._rgb_buffer = np.empty((*shape, 3), np.uint8)
        self._seg_buffer = np.empty((*shape, 3), np.uint8) if segmentation else None
        self._depth_buffer = np.empty(shape, np.float32) if depth else None
        self._wide_ids = len(labels.instances) >= UNLABELLED_NARROW
        self._unlabelled = UNLABELLED_WIDE if self._wide_ids else UNLABELLED_NARROW
        self._segid_unlabelled = self._unlabelled - 1
        self._segid_of_geom = [int(i) - 1 if i > 0 else self._segid_unlabelled for i in labels.geom_instance]
        # Colour (= instance id) -> category id; 0 (background) and the unlabelled colour map to 0.
        instance_category = [0] + [category_id(i.category) for i in labels.instances]
        self._instance_category = np.zeros(max(256, len(instance_category)), np.int32)
        self._instance_category[: len(instance_category)] = instance_category
        self._byte_instance = np.arange(256, dtype=np.int32)
        self._byte_instance[UNLABELLED_NARROW] = 0

    def _make_contexts(self, shadows: bool, multisample: bool) -> None:
        """Create the GL and MuJoCo render contexts with the requested quality, then restore the model."""
        quality, global_ = self._model.vis.quality, self._model.vis.global_
        saved = (quality.shadowsize, quality.offsamples, global_.offwidth, global_.offheight)
        try:
            quality.shadowsize = (saved[0] or DEFAULT_SHADOW_SIZE_PX) if shadows else 0
            quality.offsamples = (saved[1] or DEFAULT_MULTISAMPLES) if multisample else 0
            global_.offwidth = max(saved[2], self._width_px)
            global_.offheight = max(saved[3], self._height_px)
            self._gl_context = select_backend(None).context_class(self._width_px, self._height_px)
            self._gl_context.make_current()
            self._mjr_context = mujoco.MjrContext(self._model, mujoco.mjtFontScale.mjFONTSCALE_100)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._mjr_context)
            self._mjr_context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        except BaseException:
            self.close()
            raise
        finally:
            quality.shadowsize, quality.offsamples, global_.offwidth, global_.offheight = saved

    @property
    def width_px(self) -> int:
        return self._width_px

    @property
    def height_px(self) -> int:
        return self._height_px

    @property
    def focal_px(self) -> float:
        """Pinhole focal length in pixels from the camera's vertical FOV (MuJoCo ``fovy``)."""
        fovy_rad = np.radians(self._model.cam_fovy[self._camera.fixedcamid])
        return float(self._height_px / 2 / np.tan(fovy_rad / 2))

    def render(self, data: mujoco.MjData) -> Frame:
        """Render the camera at the state in ``data`` (positions must be current: after mj_step/mj_forward).

        Returns a new ``Frame``; its arrays are not reused by later renders.
        """
        if self._mjr_context is None:
            raise RuntimeError("CameraRenderer.render called after close()")
        mujoco.mjv_updateScene(
            self._model, data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        self._gl_context.make_current()
        mujoco.mjr_render(self._rect, self._scene, self._mjr_context)
        mujoco.mjr_readPixels(self._rgb_buffer, None, self._rect, self._mjr_context)
        rgb = np.empty_like(self._rgb_buffer)
        np.copyto(rgb, self._rgb_buffer[::-1])  # GL rows run bottom-up
        if not (self._with_depth or self._with_segmentation):
            return Frame(rgb, None, None, None)

        if self._with_segmentation:
            self._colour_geoms_by_instance()
        flags = self._scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
        try:
            mujoco.mjr_render(self._rect, self._scene, self._mjr_context)
        finally:
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
        mujoco.mjr_readPixels(self._seg_buffer, self._depth_buffer, self._rect, self._mjr_context)

        depth_m = None
        if self._with_depth:
            depth_m = np.empty(self._depth_buffer.shape, np.float32)
            np.add(self._depth_buffer[::-1], self._depth_c, out=depth_m)
            np.divide(self._depth_d, depth_m, out=depth_m)
        instance_id = category_id_ = None
        if self._with_segmentation:
            instance_id, category_id_ = self._decode_ids()
        return Frame(rgb, depth_m, instance_id, category_id_)

    def _colour_geoms_by_instance(self) -> None:
        """Set each scene geom's segmentation id so that its colour is its instance id (or unlabelled)."""
        segid_of_geom, unlabelled = self._segid_of_geom, self._segid_unlabelled
        for geom in self._scene.geoms[: self._scene.ngeom]:
            geom.segid = segid_of_geom[geom.objid] if geom.objtype == _OBJ_GEOM else unlabelled

    def _decode_ids(self) -> tuple[np.ndarray, np.ndarray]:
        """(instance id, category id) images, each (H, W) int32, top row first, from the segmentation colours."""
        seg = self._seg_buffer
        if not self._wide_ids:  # ids < 255 live in the red byte alone
            red = cv2.flip(cv2.extractChannel(seg, 0), 0)
            return cv2.LUT(red, self._byte_instance), cv2.LUT(red, self._instance_category[:256])
        instance_id = seg[::-1, :, 0].astype(np.int32)
        instance_id |= seg[::-1, :, 1].astype(np.int32) << 8
        instance_id |= seg[::-1, :, 2].astype(np.int32) << 16
        instance_id[instance_id == UNLABELLED_WIDE] = 0
        return instance_id, np.take(self._instance_category, instance_id)

    def close(self) -> None:
        """Free the GL resources; safe to call twice."""
        if self._mjr_context is not None:
            if self._gl_context is not None:
                self._gl_context.make_current()
            self._mjr_context.free()
            self._mjr_context = None
        if self._gl_context is not None:
            self._gl_context.free()
            self._gl_context = None

    def __enter__(self) -> "CameraRenderer":
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


def goal_mask(frame: Frame, category: Category) -> np.ndarray:
    """(H, W) bool: the pixels of ``category`` in ``frame``."""
    if frame.category_id is None:
        raise ValueError("the frame has no category ids; render with segmentation=True")
    return frame.category_id == category_id(category)


def goal_mask_for_text(frame: Frame, text: str) -> np.ndarray:
    """(H, W) bool: the pixels of the category that free-text ``text`` names (a name or synonym)."""
    category = resolve(text)
    if category is None:
        raise UserError(
            f"goal text {text!r} names no known category or synonym; "
            "list them with 'platform scenes list --categories'"
        )
    return goal_mask(frame, category)


def category_pixel_counts(frame: Frame) -> dict[int, int]:
    """Category id -> number of pixels, for every category visible in ``frame`` (background left out)."""
    if frame.category_id is None:
        raise ValueError("the frame has no category ids; render with segmentation=True")
    counts = np.bincount(frame.category_id.ravel())
    return {int(i): int(n) for i, n in enumerate(counts) if i > 0 and n > 0}
