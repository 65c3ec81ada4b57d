"""ONNX export of the cached step graph (``OVSegDT.step``, window mode) and its parity check.

The exported graph is the pure step function: it takes the new observation, the step index and
the per-environment cache, and returns logits, values and the updated cache, so a runtime without
PyTorch (onnxruntime on the robot computer) carries the cache between calls exactly like
``PolicyRunner``. The number of environments N is a dynamic axis.

Inputs:  image_features (N, Di) f32 (Di: ``PolicyConfig.image_feature_dim``, with the region features), text
         (N, Dt) f32, prev_action (N,) i64 (the previous-action token of ``PolicyConfig.step_token``; the bump,
         visit and turn codes included when the policy takes them), goal_mask (N, 224, 224)
         f32, positions (N,) i64, tokens (N, W, C) f32, token_positions (N, W) i64, valid (N, W) bool,
         and for a policy with the goal-depth input goal_depth_m (N,) f32 (metres, NaN = not seen), for one with the
         free-space input free_space_m (N, 2, COLUMNS) f32 (metres, ``ovnav.policy.free_space``), for one with the
         pose input pose (N, 3) f32 ([forward_m, left_m, heading_rad] in the episode's start frame,
         ``ovnav.nav.episode_pose``).
Outputs: logits (N, A), values (N,), tokens_out, token_positions_out, valid_out (same as the caches).

Uses torch's TorchScript-based exporter (``dynamo=False``, deprecated since torch 2.9): the newer
torch.export-based exporter needs the ``onnxscript`` package, which this platform does not install.
"""

import warnings
from pathlib import Path

import numpy as np
import torch

from ovnav.errors import UserError
from ovnav.policy import free_space
from ovnav.policy.model import OVSegDT

INPUTS = ("image_features", "text", "prev_action", "goal_mask", "positions", "tokens", "token_positions", "valid")
"""The step graph's inputs; ``input_names`` adds ``goal_depth_m``, ``free_space_m`` and ``pose`` for a policy with
them."""
OUTPUTS = ("logits", "values", "tokens_out", "token_positions_out", "valid_out")
OPSET = 17


def input_names(model: OVSegDT) -> tuple[str, ...]:
    """The exported graph's input names, in ``OVSegDT.step``'s argument order."""
    return (INPUTS + (("goal_depth_m",) if model.cfg.goal_depth_input else ())
            + (("free_space_m",) if model.cfg.free_space_input else ()) + (("pose",) if model.cfg.pose_input else ()))


class _StepGraph(torch.nn.Module):
    def __init__(self, model: OVSegDT) -> None:
        super().__init__()
        self.model = model

    def forward(self, *inputs: torch.Tensor) -> tuple[torch.Tensor, ...]:
        return step_by_name(self.model, inputs)


def step_by_name(model: OVSegDT, inputs: tuple[torch.Tensor, ...] | list[torch.Tensor]) -> tuple[torch.Tensor, ...]:
    """``model.step`` on inputs in ``input_names`` order (the optional inputs passed by name)."""
    n = len(INPUTS)
    return model.step(*inputs[:n], **dict(zip(input_names(model)[n:], inputs[n:])))


def example_inputs(model: OVSegDT, n_envs: int, steps_done: int = 0, seed: int = 0) -> tuple[torch.Tensor, ...]:
    """Random step inputs for ``n_envs`` environments with empty caches at step ``steps_done`` (``input_names``;
    goal distances in [0, 5) m, the first environment's NaN; free distances in [0, 6) m; poses within 5 m of the
    start, any heading)."""
    cfg = model.cfg
    g = torch.Generator().manual_seed(seed)
    tokens, token_positions, valid = model.empty_window(n_envs)
    depth = (5.0 * torch.rand(n_envs, generator=g)).index_fill(0, torch.tensor([0]), float("nan"))
    free = 6.0 * torch.rand(n_envs, 2, free_space.COLUMNS, generator=g)
    pose = (torch.rand(n_envs, 3, generator=g) * 2 - 1) * torch.tensor([5.0, 5.0, torch.pi])
    return (
        torch.randn(n_envs, cfg.image_feature_dim, generator=g),
        torch.nn.functional.normalize(torch.randn(n_envs, cfg.text_dim, generator=g), dim=-1),
        torch.randint(0, cfg.n_actions + 1, (n_envs,), generator=g),
        (torch.rand(n_envs, cfg.mask_px, cfg.mask_px, generator=g) > 0.8).float(),
        torch.full((n_envs,), steps_done, dtype=torch.long),
        tokens, token_positions, valid,
    ) + ((depth,) if cfg.goal_depth_input else ()) + ((free,) if cfg.free_space_input else ()) + (
        (pose,) if cfg.pose_input else ())


def export_onnx(model: OVSegDT, path: str | Path, n_envs: int = 1) -> Path:
    """Write the step graph of ``model`` (eval mode) to ``path`` (written to a temp file, then renamed)."""
    path = Path(path)
    if path.suffix != ".onnx":
        raise UserError(f"ONNX output {path} must end in .onnx")
    path.parent.mkdir(parents=True, exist_ok=True)
    model = model.eval()
    names = input_names(model)
    dynamic = {name: {0: "n_envs"} for name in names + OUTPUTS}
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore", torch.jit.TracerWarning)  # shape checks traced as constants
            torch.onnx.export(_StepGraph(model), example_inputs(model, n_envs), str(tmp), input_names=list(names),
                              output_names=list(OUTPUTS), dynamic_axes=dynamic, opset_version=OPSET, dynamo=False)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def check_onnx(model: OVSegDT, path: str | Path, n_envs: int = 2, steps: int = 0, seed: int = 1) -> float:
    """Run PyTorch and onnxruntime side by side for ``steps`` (default: context + 5, across the
    window's slide) steps, feeding each its own caches; return the max |difference| of logits and values."""
    import onnxruntime as ort

    model = model.eval()
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    steps = steps or model.cfg.context + 5
    torch_cache = onnx_cache = None
    worst = 0.0
    for t in range(steps):
        inputs = list(example_inputs(model, n_envs, steps_done=t, seed=seed + t))
        if torch_cache is not None:
            inputs_torch = inputs[:5] + torch_cache + inputs[8:]
            inputs_onnx = [x.numpy() for x in inputs[:5]] + onnx_cache + [x.numpy() for x in inputs[8:]]
        else:
            inputs_torch, inputs_onnx = inputs, [x.numpy() for x in inputs]
        with torch.no_grad():
            logits, values, *torch_cache = step_by_name(model, inputs_torch)
        feeds = dict(zip(input_names(model), inputs_onnx))
        o_logits, o_values, *onnx_cache = session.run(list(OUTPUTS), feeds)
        worst = max(worst, float(np.abs(o_logits - logits.numpy()).max()), float(np.abs(o_values - values.numpy()).max()))
    return worst
