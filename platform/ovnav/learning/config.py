"""Training configuration: one frozen dataclass holding every default of the paper's tables A and B.

The attribute docstrings below become ``platform train --help``; the resolved config is written
to ``RUN_DIR/config.json`` so that every run says where each number came from.
"""

import argparse
import ast
import dataclasses
import inspect
import json
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from ovnav.errors import UserError

CONFIG_JSON = "config.json"
"""The resolved config of a run, in its run directory."""
ALGOS = ("ealm", "ppo", "dagger", "dagger-ppo", "early-switch", "dagrl")


@dataclass(frozen=True)
class TrainConfig:
    algo: str = "ealm"
    """training algorithm: ealm, ppo, dagger, dagger-ppo (fixed sum), early-switch, dagrl"""
    total_steps: int = 200_000_000
    """environment steps to train for, summed over all envs and ranks (paper: 200M)"""
    num_envs: int = 40
    """parallel environments per rank (paper: 40)"""
    rollout_steps: int = 100
    """steps per env per update (Table B: 100)"""
    seed: int = 0
    """seed of torch, numpy, python and the environments (rank r adds r)"""

    clip_param: float = 0.2
    """PPO ratio clip epsilon (Table B)"""
    linear_clip_decay: bool = False
    """decay the clip epsilon linearly with the learning rate (Table B: False)"""
    ppo_epochs: int = 1
    """passes over each rollout (Table B: 1)"""
    num_minibatches: int = 2
    """minibatches per epoch, made of whole episode chunks (Table B: 2)"""
    value_loss_coef: float = 0.5
    """weight of the value loss in the total loss (Table B: 0.5)"""
    value_clip: float = 0.2
    """clip of the value change from the rollout's value (PPO value clipping); 0 disables it"""
    entropy_coef: float = 0.01
    """weight of the entropy bonus (Table B: 0.01)"""
    seg_loss_coef: float = 1.0
    """weight of the auxiliary segmentation loss L_seg (method: 1.0)"""
    goal_heading_loss_coef: float = 0.0
    """weight of the auxiliary goal-heading loss: cross-entropy of a head on the transformer's output against which
    way the goal's shortest path leaves (ovnav.nav.goal_heading, computed beside the teacher's labels); above 0 a
    new run gives its network that head (PolicyConfig.goal_heading_head); 0 = off, the paper"""
    lr: float = 2.5e-4
    """Adam learning rate (tables A, B)"""
    prev_action_lr_scale: float = 1.0
    """learning-rate multiplier of the previous-action embedding (e.g. 30 when --bump-input adds rows to a
    trained network: Adam moves a weight about lr per step, and the new rows start as copies that must
    travel as far apart as the trained rows are)"""
    goal_depth_lr_scale: float = 1.0
    """learning-rate multiplier of the goal-depth Linear (``--goal-depth-input``), which starts at zero on a
    trained network"""
    free_space_lr_scale: float = 1.0
    """learning-rate multiplier of the free-space Linear (``--free-space-input``), which starts at zero on a
    trained network"""
    pose_lr_scale: float = 1.0
    """learning-rate multiplier of the pose Linear (``--pose-input``), which starts at zero on a trained network"""
    image_regions_lr_scale: float = 1.0
    """learning-rate multiplier of the quadrant image features' Linear (``--image-regions``), which starts at zero
    on a trained network"""
    adam_eps: float = 1e-5
    """Adam epsilon (Table B)"""
    max_grad_norm: float = 0.2
    """gradient-norm clip (Table B)"""
    gamma: float = 0.99
    """discount factor (Table B)"""
    gae_lambda: float = 0.95
    """GAE lambda (Table B)"""
    use_gae: bool = True
    """generalised advantage estimation; off = discounted returns minus value (Table B: True)"""
    normalize_advantage: bool = False
    """normalise advantages per minibatch (Table B: False)"""
    lr_schedule: str = "linear"
    """linear (paper: decay to 0 over training) or constant (the authors' code)"""
    critic_warmup_updates: int = 0
    """first updates that train only the critic (action loss off); the authors' code uses 1"""
    reward_window: int = 50
    """episodes in the sliding window of train SR, SPL and collisions (Table B: 50)"""

    ealm_h_low: float = 0.35
    """EALM: entropy (nats) at and below which lambda = 1 (pure PPO)"""
    ealm_h_high: float = 0.75
    """EALM: entropy (nats) at and above which lambda = 0 (pure DAgger)"""
    ealm_lambda_mode: str = "ema"
    """EALM lambda: ema (one per minibatch from an EMA of the mean entropy, authors' code) or per-sample (paper)"""
    ealm_ema_decay: float = 0.95
    """EALM: decay of the entropy EMA (authors' code: 0.95)"""
    fixed_sum_ppo_weight: float = 1.0
    """dagger-ppo: weight of the PPO action loss in the fixed sum"""
    fixed_sum_dagger_weight: float = 1.0
    """dagger-ppo: weight of the DAgger loss in the fixed sum"""
    switch_start_steps: int = 40_000_000
    """early-switch: env steps where the linear hand-over from DAgger to PPO starts (paper: 40M)"""
    switch_end_steps: int = 60_000_000
    """early-switch: env steps where the hand-over ends (paper: 60M)"""
    dagrl_switch_steps: int = 40_000_000
    """dagrl: env steps of pure DAgger before PPO fine-tuning"""
    dagrl_critic_warmup_updates: int = 10
    """dagrl: updates after the switch that train only the critic"""

    teacher_drive_prob: float = 0.0
    """DAgger's beta mixture (Ross et al. 2011): probability that an env executes the teacher's label
    instead of the student's sampled action, decaying linearly to 0 over teacher_drive_steps; 0 = the
    paper (the student always drives). Early on it shows the student whole successful episodes."""
    teacher_drive_steps: int = 0
    """env steps over which teacher_drive_prob decays linearly to 0 (0 = constant)"""

    dagger_replay_steps: int = 0
    """DAgger's aggregated dataset: keep the latest N teacher-labelled steps (cached frame inputs, about
    16 KB a step for cpu-small) and add imitation minibatches drawn from them to every update; 0 = off
    (the paper: each rollout is imitated once). Per rank; saved beside each checkpoint for --resume."""
    dagger_replay_minibatches: int = 0
    """imitation minibatches from the replay per update, each the size of an on-policy minibatch"""
    dagger_stop_weight: float = 1.0
    """weight of the imitation loss at steps the teacher labels STOP (on-policy and replay); 1 = the
    paper. STOP is the rarest label (3 in 1000 of the sighted explorer's), so an unweighted student
    near the goal may never rank it first. With 5 (and the expert-view-stop teacher) the shipped
    policy's stage 9 STOPped short of the radius more often and lost half its val_unseen SR."""

    context_length: int = 100
    """longest training chunk in steps (Table A: context 100)"""
    max_positions: int = 500
    """position ids available to the transformer (episode cap 500)"""
    shuffle_position_ids: bool = True
    """each chunk starts at a random position id in [0, max_positions - L] (Table A: True)"""

    checkpoint_every: int = 10
    """updates between checkpoints (a kill loses at most this many)"""
    weight_ema: float = 0.0
    """decay per update of an exponential moving average of the network's weights, written as
    policy_ema/ beside policy/ (ovnav.learning.weight_ema; e.g. 0.9: about the last 10 updates); 0 = off"""

    @property
    def steps_per_update(self) -> int:
        """Env steps one rank collects per update."""
        return self.num_envs * self.rollout_steps

    def validate(self) -> "TrainConfig":
        """Raise ``UserError`` naming the bad field; return ``self`` when every value is usable."""
        checks = [
            (self.algo in ALGOS, "algo", f"choose one of {', '.join(ALGOS)}"),
            (self.lr_schedule in ("linear", "constant"), "lr_schedule", "choose linear or constant"),
            (self.prev_action_lr_scale > 0.0, "prev_action_lr_scale", "must be > 0"),
            (self.goal_depth_lr_scale > 0.0, "goal_depth_lr_scale", "must be > 0"),
            (self.image_regions_lr_scale > 0.0, "image_regions_lr_scale", "must be > 0"),
            (self.free_space_lr_scale > 0.0, "free_space_lr_scale", "must be > 0"),
            (self.pose_lr_scale > 0.0, "pose_lr_scale", "must be > 0"),
            (self.goal_heading_loss_coef >= 0.0, "goal_heading_loss_coef", "must be >= 0 (0: off)"),
            (self.ealm_lambda_mode in ("ema", "per-sample"), "ealm_lambda_mode", "choose ema or per-sample"),
            (self.ealm_h_high > self.ealm_h_low, "ealm_h_high", "must exceed ealm_h_low"),
            (0.0 <= self.ealm_ema_decay < 1.0, "ealm_ema_decay", "must be in [0, 1)"),
            (self.switch_end_steps > self.switch_start_steps, "switch_end_steps", "must exceed switch_start_steps"),
            (self.num_envs >= 1, "num_envs", "must be >= 1"),
            (0.0 <= self.teacher_drive_prob <= 1.0, "teacher_drive_prob", "must be in [0, 1]"),
            (self.teacher_drive_steps >= 0, "teacher_drive_steps", "must be >= 0"),
            (self.dagger_stop_weight > 0.0, "dagger_stop_weight", "must be > 0"),
            (self.rollout_steps >= 1, "rollout_steps", "must be >= 1"),
            (self.dagger_replay_steps >= 0, "dagger_replay_steps", "must be >= 0"),
            (self.dagger_replay_minibatches >= 0, "dagger_replay_minibatches", "must be >= 0"),
            (self.dagger_replay_minibatches == 0 or self.dagger_replay_steps > 0, "dagger_replay_minibatches",
             "needs --dagger-replay-steps > 0 (the replay's capacity)"),
            (self.num_minibatches >= 1, "num_minibatches", "must be >= 1"),
            (self.ppo_epochs >= 1, "ppo_epochs", "must be >= 1"),
            (1 <= self.context_length <= self.max_positions, "context_length", "must be in [1, max_positions]"),
            (self.checkpoint_every >= 1, "checkpoint_every", "must be >= 1"),
            (0.0 <= self.weight_ema < 1.0, "weight_ema", "must be in [0, 1) (0: off)"),
            (self.total_steps >= 1, "total_steps", "must be >= 1"),
        ]
        for ok, name, how in checks:
            if not ok:
                raise UserError(f"training config field '{name}' = {getattr(self, name)!r}: {how}")
        return self

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any], source: str = "config") -> "TrainConfig":
        """Build from a dict (e.g. a saved ``config.json``); unknown keys are an error naming ``source``."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise UserError(f"{source}: unknown training config field(s) {unknown}; known: {sorted(known)}")
        return cls(**values).validate()


def field_docs(cls: type) -> dict[str, str]:
    """The attribute docstrings of a dataclass (the string literal right after each field)."""
    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body
    docs = {}
    for node, nxt in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            if isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str):
                docs[node.target.id] = nxt.value.value
    return docs


def add_config_arguments(parser: argparse.ArgumentParser, skip: tuple[str, ...] = ()) -> None:
    """Add ``--field-name`` options for every ``TrainConfig`` field (help from its docstring).

    Absent options are left out of the namespace (``SUPPRESS``), so only options the user gave
    override a resumed run's config.
    """
    docs = field_docs(TrainConfig)
    group = parser.add_argument_group("training hyperparameters (defaults: paper tables A and B)")
    for f in fields(TrainConfig):
        if f.name in skip:
            continue
        flag = "--" + f.name.replace("_", "-")
        help_text = f"{docs.get(f.name, '')} (default: {f.default})"
        if f.type in (bool, "bool"):
            group.add_argument(flag, dest=f.name, default=argparse.SUPPRESS, type=_parse_bool, metavar="true|false",
                               help=help_text)
        else:
            kind = {"int": int, "float": float, "str": str}.get(f.type if isinstance(f.type, str) else f.type.__name__)
            group.add_argument(flag, dest=f.name, default=argparse.SUPPRESS, type=kind, help=help_text)


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Keeps the module docstring's layout and shows defaults."""


def _parse_bool(text: str) -> bool:
    lowered = text.strip().lower()
    if lowered in ("1", "true", "yes", "on"):
        return True
    if lowered in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def config_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The ``TrainConfig`` fields the user set on the command line."""
    return {f.name: getattr(args, f.name) for f in fields(TrainConfig) if getattr(args, f.name, None) is not None}


def save_config(config: TrainConfig, path: Path, extra: dict[str, Any] | None = None) -> None:
    """Write ``{"train": config, **extra}`` as JSON atomically."""
    payload = {"train": config.to_dict(), **(extra or {})}
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(payload, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    tmp.replace(path)


def load_config(path: Path) -> tuple[TrainConfig, dict[str, Any]]:
    """Read a run's ``config.json``: the training config and the rest (policy preset, env settings)."""
    try:
        payload = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as err:
        raise UserError(f"{path}: cannot read the run config ({err}); is this a run directory?") from err
    train = payload.pop("train", None)
    if not isinstance(train, dict):
        raise UserError(f"{path}: no 'train' section; the file was not written by 'platform train'")
    return TrainConfig.from_dict(train, source=str(path)), payload
