"""Run checkpoints: written atomically, read without unpickling arbitrary objects.

A checkpoint is one ``torch.save`` file holding tensors and plain containers only (numpy arrays
are stored as tensors under a tag), loaded with ``weights_only=True``. ``write_atomic`` writes a
temporary file beside the target, fsyncs it, renames it over the target and fsyncs the folder,
so a kill at any moment leaves either the previous checkpoint or the new one, never a torn file.
"""

import os
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ovnav.errors import UserError

CHECKPOINT_NAME = "checkpoint.pt"
_NDARRAY = "__ndarray__"


def to_safe(obj: Any) -> Any:
    """Recursively replace numpy arrays/scalars by tensors (tagged) and tuples by lists."""
    if isinstance(obj, np.ndarray):
        return {_NDARRAY: torch.from_numpy(np.ascontiguousarray(obj).copy()), "dtype": str(obj.dtype)}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: to_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_safe(v) for v in obj]
    return obj


def from_safe(obj: Any) -> Any:
    """Inverse of ``to_safe`` (tuples come back as lists)."""
    if isinstance(obj, dict):
        if _NDARRAY in obj:
            return obj[_NDARRAY].numpy().astype(obj["dtype"], copy=False)
        return {k: from_safe(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [from_safe(v) for v in obj]
    return obj


def write_atomic(payload: dict, path: Path) -> None:
    """``torch.save(payload)`` to ``path`` via temp file + fsync + rename (+ fsync of the folder)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            torch.save(payload, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def read_checkpoint(path: Path) -> dict:
    """Load a checkpoint written by ``write_atomic`` (tensors and plain data only)."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"{path}: no checkpoint to resume from; start without --resume")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # a foreign or damaged file: say which and how to proceed
        raise UserError(f"{path}: not a readable training checkpoint ({err}); delete it or pick another run") from err


def rng_state(generator: torch.Generator) -> dict:
    """torch (global and the trainer's generator), numpy and python RNG states as safe data."""
    name, keys, pos, has_gauss, cached = np.random.get_state()
    return {
        "torch": torch.get_rng_state(),
        "generator": generator.get_state(),
        "numpy": {"name": name, "keys": torch.from_numpy(keys.astype(np.int64)), "pos": int(pos),
                  "has_gauss": int(has_gauss), "cached": float(cached)},
        "python": to_safe(random.getstate()),
    }


def set_rng_state(state: dict, generator: torch.Generator) -> None:
    torch.set_rng_state(state["torch"])
    generator.set_state(state["generator"])
    n = state["numpy"]
    np.random.set_state((n["name"], n["keys"].numpy().astype(np.uint32), n["pos"], n["has_gauss"], n["cached"]))
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
