"""Policy checkpoints: a directory with safetensors weights, the JSON config and JSON metadata.

Layout (``FORMAT_VERSION`` 1)::

    <checkpoint>/
      model.safetensors   every parameter and buffer of OVSegDT (incl. the mask normaliser's statistics)
      config.json         PolicyConfig fields (``ovnav.policy.config``)
      metadata.json       format_version, steps, data, commit, created_utc, torch, parameters, + extra keys

Loading never unpickles: safetensors holds raw tensors and the rest is JSON. Saving writes a
temporary sibling directory and renames it into place, so a crash never leaves a half checkpoint.
"""

import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import torch

from ovnav.errors import UserError
from ovnav.paths import REPO_ROOT
from ovnav.policy.config import PolicyConfig, config_from_dict
from ovnav.policy.model import OVSegDT

FORMAT_VERSION = 1
WEIGHTS_FILE = "model.safetensors"
CONFIG_FILE = "config.json"
METADATA_FILE = "metadata.json"


@dataclass(frozen=True)
class Checkpoint:
    model: OVSegDT
    """The network in eval mode."""
    config: PolicyConfig
    metadata: dict
    path: Path


def git_commit(repo: Path = REPO_ROOT) -> str:
    """The checkout's commit (with ``-dirty`` when it has uncommitted changes), or ``unknown``."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo,
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")


GENERATED_METADATA = ("format_version", "commit", "created_utc", "torch", "parameters")
"""The metadata keys ``save_checkpoint`` writes itself (the rest come from its caller)."""


def save_checkpoint(path: str | Path, model: OVSegDT, steps: int = 0, data: str = "", **extra) -> Path:
    """Write ``model`` to the directory ``path`` (replacing an existing checkpoint atomically).

    ``steps``: environment steps trained; ``data``: what it was trained on (scenes, split, teacher);
    ``extra``: further JSON-serialisable metadata (e.g. ``algorithm="ealm"``). Returns the path.
    """
    from safetensors.torch import save_file

    from ovnav.policy.model import parameter_counts

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    metadata = {
        "format_version": FORMAT_VERSION,
        "steps": int(steps),
        "data": data,
        "commit": git_commit(),
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "torch": torch.__version__,
        "parameters": parameter_counts(model.cfg),
        **extra,
    }
    state = {k: v.detach().cpu().contiguous().clone() for k, v in model.state_dict().items()}
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.tmp-", dir=path.parent))
    tmp.chmod(0o755)  # mkdtemp makes it private; a checkpoint is meant to be shared and shipped
    try:
        save_file(state, str(tmp / WEIGHTS_FILE), metadata={"format": "ovnav-policy", "version": str(FORMAT_VERSION)})
        (tmp / WEIGHTS_FILE).chmod(0o644)
        (tmp / CONFIG_FILE).write_text(model.cfg.to_json() + "\n", encoding="utf-8")
        (tmp / METADATA_FILE).write_text(json.dumps(metadata, indent=2, sort_keys=True) + "\n", encoding="utf-8")
        old = None
        if path.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{path.name}.old-", dir=path.parent))
            os.replace(path, old / path.name)
        os.replace(tmp, path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


def _read_json(file: Path) -> dict:
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise UserError(f"cannot read {file}: {err}; the checkpoint is corrupt, save it again") from err
    if not isinstance(data, dict):
        raise UserError(f"{file} must hold a JSON object; the checkpoint is corrupt, save it again")
    return data


def _check_directory(path: Path) -> None:
    """A UserError unless ``path`` is a directory holding every checkpoint file."""
    if not path.is_dir():
        raise UserError(f"no policy checkpoint at {path}: expected a directory holding "
                        f"{WEIGHTS_FILE}, {CONFIG_FILE} and {METADATA_FILE} (see policies/README.md)")
    missing = [name for name in (WEIGHTS_FILE, CONFIG_FILE, METADATA_FILE) if not (path / name).is_file()]
    if missing:
        raise UserError(f"policy checkpoint {path} lacks {', '.join(missing)}; save it again with save_checkpoint")


def read_config(path: str | Path) -> PolicyConfig:
    """The network config of the checkpoint directory ``path`` alone (the weights are not read)."""
    path = Path(path)
    _check_directory(path)
    return config_from_dict(_read_json(path / CONFIG_FILE), source=str(path / CONFIG_FILE))


def load_checkpoint(path: str | Path, device: torch.device | str = "cpu") -> Checkpoint:
    """Read a checkpoint directory written by ``save_checkpoint``; a UserError explains what is wrong."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    path = Path(path)
    _check_directory(path)
    metadata = _read_json(path / METADATA_FILE)
    if metadata.get("format_version") != FORMAT_VERSION:
        raise UserError(f"{path / METADATA_FILE}: format_version {metadata.get('format_version')!r} is not "
                        f"{FORMAT_VERSION}; this platform reads version {FORMAT_VERSION} only")
    config = config_from_dict(_read_json(path / CONFIG_FILE), source=str(path / CONFIG_FILE))
    try:
        state = load_file(str(path / WEIGHTS_FILE), device=str(device))
    except (SafetensorError, OSError, ValueError) as err:
        raise UserError(f"cannot read {path / WEIGHTS_FILE}: {err}; the checkpoint is corrupt") from err
    model = OVSegDT(config).to(device)
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as err:
        summary = " ".join(str(err).split())[:600]
        raise UserError(f"{path / WEIGHTS_FILE} does not match {path / CONFIG_FILE}: {summary}") from err
    return Checkpoint(model.eval(), config, metadata, path)


def load_navigation_policy(path: str | Path, seed: int = 0, temperature: float = 0.0,
                           image_weights: str | Path | None = None, predicted_masks: bool = False,
                           camera=None):
    """The evaluator's hook (``ovnav.nav.evaluate.CHECKPOINT_HOOK``): a ``NavigationPolicy`` with
    ``reset(seed)`` and ``act(obs, env) -> int``; greedy at ``temperature`` 0, else sampled (seeded by ``seed``);
    ``predicted_masks``: the goal masks come from a segmenter (the arrival STOP is then off); ``camera``: the env's
    ``CameraProfile``, which places the arrival STOP's and the depth explorer's points."""
    from ovnav.policy.navigator import NavigationPolicy

    return NavigationPolicy(path, image_weights=image_weights, temperature=temperature, seed=seed,
                            predicted_masks=predicted_masks, camera=camera)
