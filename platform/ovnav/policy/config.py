"""Policy network configuration: one frozen dataclass, named presets, JSON round trip.

Every size of the OVSegDT network lives here (defaults = the paper, ``../shared/design/method.md``).
Image and text feature widths are not free parameters: they follow from the chosen encoders.
"""

import dataclasses
import json
import math
from dataclasses import dataclass

from ovnav.errors import UserError
from ovnav.nav.turns import CODES as TURN_CODES
from ovnav.nav.visits import CODES as VISIT_CODES
from ovnav.policy.image_encoder import REGION_ENCODERS, REGIONS, encoder_spec

TEXT_DIMS: dict[str, int] = {"minilm": 384, "siglip": 768}
"""Output width of each text encoder of ``ovnav.policy.text_encoder``."""


@dataclass(frozen=True)
class PolicyConfig:
    """The OVSegDT network; defaults are the paper's sizes."""

    image_encoder: str = "siglip-b16-256"
    """Frozen image encoder (``ovnav.policy.image_encoder``); its features are the image input."""
    image_px: int | None = None
    """Side of the square image the frozen encoder sees; None = the encoder's own input size (224
    for EfficientNet-Lite0, 256 for SigLIP). A smaller side costs quadratically less per frame."""
    text_encoder: str = "siglip"
    """Text encoder of the goal (``ovnav.policy.text_encoder``)."""
    n_actions: int = 4
    """STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT (6 with LOOK_UP/LOOK_DOWN)."""
    prev_action_tokens: int = 7
    """Previous-action vocabulary: 0 = episode start, else action + 1 (always 7, also for 4 actions)."""
    prev_action_dim: int = 32
    bump_input: bool = False
    """The previous-action token also says whether that action was a blocked forward move (the Create 3's
    bump): with it the embedding has a second copy of the vocabulary, rows ``prev_action_tokens`` and up."""
    visit_input: bool = False
    """The previous-action token also carries the step's visit code (``ovnav.nav.visits``: back where it was,
    facing where it came from, from odometry): the embedding holds ``CODES`` copies of the rows above; not in
    the paper."""
    turn_input: bool = False
    """The previous-action token also carries the step's turn code (``ovnav.nav.turns``: how many turns since the
    robot last moved forward): the embedding holds ``CODES`` copies of the rows above; not in the paper."""
    goal_depth_input: bool = False
    """The step token also gets the goal's distance from the depth image (``ovnav.policy.goal_depth``), added
    through its own Linear (``OVSegDT.goal_depth_embedding``); not in the paper."""
    free_space_input: bool = False
    """The step token also gets how far the view is open in each of a few directions, from the depth image
    (``ovnav.policy.free_space``), added through its own Linear (``OVSegDT.free_space_embedding``); not in the
    paper."""
    pose_input: bool = False
    """The step token also gets the robot's position and heading in its episode's start frame, from odometry
    (``ovnav.nav.episode_pose``, ``ovnav.policy.pose_input``: Habitat's GPS and compass), added through its own
    Linear (``OVSegDT.pose_embedding``); not in the paper."""
    image_regions: bool = False
    """The image input also has the encoder's activations averaged over each quadrant of the frame
    (``ovnav.policy.image_encoder``, ``REGIONS`` more vectors), added through their own Linear
    (``OVSegDT.image_region_embedding``); not in the paper. EfficientNet-Lite0 only."""
    goal_heading_head: bool = False
    """A training-only head (``OVSegDT.goal_heading_head``, a Linear on the transformer's output) that predicts which
    way the goal's shortest path leaves (``ovnav.nav.goal_heading``: 12 headings and "at the goal"), for the
    auxiliary loss of ``platform train --goal-heading-loss-coef``; acting never uses it. Not in the paper."""
    stop_logit_offset: float = 0.0
    """Added to the actor's STOP logit (action 0): a STOP threshold set after training from one greedy evaluation
    (``platform eval --stop-margins``, ``platform policy stop-offset``); 0 in the paper. Training from such a
    checkpoint keeps it, and the actor's own bias then learns around it."""
    arrival_stop_m: float | None = None
    """The arrival STOP: STOP as soon as the robot is at most this many metres (horizontally) from a point where it
    has seen the goal with a depth (``ovnav.policy.goal_memory``, from the depth image and odometry), whatever the
    network chose; None (the paper) leaves STOP to the network. Set after training from one greedy evaluation
    (``platform eval --stop-margins``, ``platform stop-sweep --arrival-stops``, ``platform policy stop-offset
    --arrival-stop-m``); acting only: training, ONNX export and the profiler ignore it. Not in the paper."""
    arrival_hfov_deg: float = 42.0
    """Horizontal field of view of the frames the policy sees, which places the arrival STOP's goal pixels: the
    benchmark camera's (``ovon``; on the robot the ZED X image cut to that view, ``[zedx].crop_to = "ovon"``)."""
    explore_until_seen: bool = False
    """While the goal has not been seen (no goal-mask pixel with a depth yet, ``ovnav.policy.goal_memory``), a
    frontier explorer on the depth image and odometry drives (``ovnav.policy.depth_explorer``) instead of the
    network, which still sees every frame; the network acts from the first sighting on, or once no frontier is
    left. Acting only, like ``arrival_stop_m``. Not in the paper."""
    approach_seen_goal: bool = False
    """Once the goal has been seen, the depth explorer's map drives the robot towards the drivable cells within 0.8 m
    of where it was seen (``DepthExplorer.approach``) instead of the network, unless the network STOPs; the arrival
    STOP ends the episode. Off on a segmenter's masks, where it drives to false positives. Acting only; not in the
    paper."""
    camera_height_m: float = 1.31
    """Height above the floor of the camera whose frames the policy sees (the ``ovon`` camera's), which places the
    depth explorer's points: on the robot the ZED X mount's (``ovnav.sim.camera``)."""
    mask_px: int = 224
    """Goal masks enter at mask_px x mask_px and are average-pooled by 2 first."""
    mask_stages: tuple[int, ...] = (32, 64, 128, 256)
    """ResNet9 (one BasicBlock per stage, GroupNorm) planes; the stem has mask_stages[0] planes."""
    mask_dim: int = 128
    """Width of the 3x3 compression conv and of the pooled mask feature."""
    d_model: int = 512
    n_layers: int = 4
    n_heads: int = 8
    mlp_hidden: int = 1024
    """SwiGLU inner width."""
    rope_base: float = 10_000.0
    max_positions: int = 500
    """Position ids lie in [0, max_positions): the episode step cap."""
    context: int = 100
    """Tokens one step attends to (itself + the last context - 1 steps); also the training chunk cap."""
    norm_eps: float = 1e-6
    dropout: float = 0.0
    """Dropout probability on the frozen image features and on each transformer block's attention and MLP
    outputs, in training updates only (``nn.Module.train``; acting and evaluation run in eval mode, where it does
    nothing); 0 in the paper. ``platform train --dropout P`` sets it."""
    seg_channels: tuple[int, ...] = (512, 256, 128, 64, 32)
    """Segmentation head: ConvTranspose 1x1 -> 4x4 to seg_channels[0], then one x2 upsampling per
    further entry (4 -> 8 -> 16 -> 32 -> 64), then a 1x1 conv to one logit per pixel."""
    seg_points: int = 12_544
    """Points sampled per mask for the Dice + BCE loss (PointRend-style, 112 x 112)."""
    seg_oversample: float = 3.0
    seg_importance: float = 0.75
    """Fraction of the points taken from the most uncertain candidates (the rest uniform)."""

    @property
    def image_dim(self) -> int:
        return encoder_spec(self.image_encoder).dim

    @property
    def image_feature_dim(self) -> int:
        """Width of one frame's encoder features: ``image_dim``, times ``1 + REGIONS`` with ``image_regions``."""
        return self.image_dim * (1 + REGIONS) if self.image_regions else self.image_dim

    @property
    def text_dim(self) -> int:
        if self.text_encoder not in TEXT_DIMS:
            raise UserError(f"unknown text encoder '{self.text_encoder}'; choose one of: {', '.join(TEXT_DIMS)}")
        return TEXT_DIMS[self.text_encoder]

    @property
    def token_dim(self) -> int:
        """Width of the concatenated token [image | text | previous action | mask] before the fusion Linear."""
        return self.image_dim + self.text_dim + self.prev_action_dim + self.mask_dim

    @property
    def prev_embedding_rows(self) -> int:
        """Rows of the previous-action embedding: the vocabulary, twice with ``bump_input``, all that
        ``ovnav.nav.visits.CODES`` times with ``visit_input``, all that ``ovnav.nav.turns.CODES`` times with
        ``turn_input``."""
        return self._visit_rows * (TURN_CODES if self.turn_input else 1)

    @property
    def _bump_rows(self) -> int:
        return self.prev_action_tokens * (2 if self.bump_input else 1)

    @property
    def _visit_rows(self) -> int:
        return self._bump_rows * (VISIT_CODES if self.visit_input else 1)

    def step_token(self, prev_action, bumped, visits=0, turns=0):
        """The previous-action embedding index of a step (ints or long tensors of one shape): ``prev_action``,
        plus ``prev_action_tokens`` where ``bumped`` (0/1) with ``bump_input``, plus the bump block's rows times
        ``visits`` (a code in ``range(ovnav.nav.visits.CODES)``) with ``visit_input``, plus the visit block's rows
        times ``turns`` (a code in ``range(ovnav.nav.turns.CODES)``) with ``turn_input``."""
        token = prev_action + self.prev_action_tokens * bumped if self.bump_input else prev_action
        token = token + self._bump_rows * visits if self.visit_input else token
        return token + self._visit_rows * turns if self.turn_input else token

    @property
    def seg_px(self) -> int:
        return 4 * 2 ** (len(self.seg_channels) - 1)

    def validate(self) -> "PolicyConfig":
        """Raise a UserError naming the field when sizes are inconsistent; return self."""
        checks = [
            (self.d_model % self.n_heads == 0, "d_model must be a multiple of n_heads"),
            ((self.d_model // max(self.n_heads, 1)) % 2 == 0, "the head width d_model / n_heads must be even (RoPE)"),
            (1 <= self.context <= self.max_positions, "context must lie in [1, max_positions]"),
            (self.mask_px % 2 == 0, "mask_px must be even (average-pooled by 2)"),
            (self.image_px is None or self.image_px >= 32, "image_px must be None or at least 32"),
            (self.n_actions >= 1 and self.prev_action_tokens >= self.n_actions + 1,
             "prev_action_tokens must be at least n_actions + 1"),
            (len(self.mask_stages) >= 1 and all(c % 2 == 0 for c in self.mask_stages),
             "mask_stages must be even widths (GroupNorm uses width / 2 groups)"),
            (self.mask_dim % 2 == 0, "mask_dim must be even"),
            (len(self.seg_channels) >= 1 and all(c % 2 == 0 for c in self.seg_channels[:-1]),
             "seg_channels must be even widths"),
            (0.0 <= self.seg_importance <= 1.0 and self.seg_oversample >= 1.0,
             "seg_importance must lie in [0, 1] and seg_oversample be >= 1"),
            (math.isfinite(self.stop_logit_offset), "stop_logit_offset must be a finite number"),
            (self.arrival_stop_m is None or (math.isfinite(self.arrival_stop_m) and self.arrival_stop_m > 0),
             "arrival_stop_m must be None (off) or a distance > 0 in metres"),
            (0.0 < self.arrival_hfov_deg < 180.0, "arrival_hfov_deg must lie in (0, 180)"),
            (0.1 <= self.camera_height_m <= 2.5, "camera_height_m must lie in 0.1-2.5 m"),
            (0.0 <= self.dropout < 1.0, "dropout must lie in [0, 1)"),
        ]
        for ok, message in checks:
            if not ok:
                raise UserError(f"policy config: {message} (got {self})")
        encoder_spec(self.image_encoder)
        if self.image_regions and self.image_encoder not in REGION_ENCODERS:
            raise UserError("policy config: image_regions needs one of the image encoders "
                            f"{', '.join(REGION_ENCODERS)}, not {self.image_encoder}")
        if self.text_encoder not in TEXT_DIMS:
            raise UserError(f"unknown text encoder '{self.text_encoder}'; choose one of: {', '.join(TEXT_DIMS)}")
        return self

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)


def config_from_dict(data: dict, source: str = "config") -> PolicyConfig:
    """A validated config from a dict (e.g. a checkpoint's config.json); unknown keys are an error."""
    fields = {f.name: f for f in dataclasses.fields(PolicyConfig)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise UserError(f"{source}: unknown policy config fields {unknown}; valid fields: {sorted(fields)}")
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
    try:
        return PolicyConfig(**values).validate()
    except (TypeError, ValueError) as err:
        raise UserError(f"{source}: invalid policy config ({err})") from err


PRESETS: dict[str, PolicyConfig] = {
    "ovsegdt-siglip": PolicyConfig(),
    "ovsegdt-lite0": PolicyConfig(image_encoder="efficientnet-lite0", text_encoder="minilm"),
    "cpu-small": PolicyConfig(
        image_encoder="efficientnet-lite0",
        text_encoder="minilm",
        image_px=128,
        mask_px=96,
        mask_stages=(16, 32, 64, 128),
        mask_dim=64,
        d_model=256,
        n_layers=4,
        n_heads=4,
        mlp_hidden=512,
        seg_channels=(64, 32, 16, 8),
        seg_points=1024,
    ),
    "tiny": PolicyConfig(
        image_encoder="efficientnet-lite0",
        text_encoder="minilm",
        mask_stages=(8, 8, 16, 16),
        mask_dim=16,
        d_model=32,
        n_layers=2,
        n_heads=2,
        mlp_hidden=64,
        seg_channels=(16, 8, 8, 8, 8),
        seg_points=512,
    ),
}
"""``ovsegdt-siglip``: the paper's network. ``ovsegdt-lite0``: the paper's widths on the embedded
encoders (EfficientNet-Lite0 + MiniLM). ``cpu-small``: the shipped CPU policy, the same architecture
at half width (transformer 256 / 4 heads of 64 / MLP 512, mask ResNet9 16..128 -> 64) on inputs sized
for 2 CPU cores: the frozen encoder sees 128 px (3.6x cheaper per frame than 224), masks enter at
96 px (max-pooled, so far objects survive) and the segmentation head predicts 32x32 from 1024
points (the head's loss was 80 % of a training pass at 224 px / 64x64 / 4096 points). ``tiny``:
the same architecture at toy widths (context still 100) for fast tests of code that needs a policy."""


def preset(name: str) -> PolicyConfig:
    """The preset called ``name``; a UserError lists the valid names."""
    if name not in PRESETS:
        raise UserError(f"unknown policy preset '{name}'; choose one of: {', '.join(PRESETS)}")
    return PRESETS[name].validate()
