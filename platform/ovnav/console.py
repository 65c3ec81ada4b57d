"""Input and output helpers shared by every subcommand: human text or ``--json``, and JSON files read
with errors that name the file."""

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ovnav.errors import UserError


def _default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if hasattr(obj, "__fspath__"):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def read_json_file(path: str | Path, missing: str) -> Any:
    """The parsed JSON of ``path``; a ``UserError`` naming it when it is absent (``missing`` says how
    to make it) or not valid JSON."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(f"{path}: {missing}") from None
    except json.JSONDecodeError as err:
        raise UserError(f"{path}: not valid JSON ({err})") from None


def _finite(obj: Any) -> Any:
    """``obj`` with every infinite or NaN float (numpy's too) replaced by None, in dicts, lists and arrays."""
    if isinstance(obj, dict):
        return {key: _finite(value) for key, value in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(value) for value in obj]
    if isinstance(obj, np.ndarray):
        return _finite(obj.tolist())
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def to_json(obj: Any) -> str:
    """Serialise ``obj`` (dicts, lists, numpy scalars and arrays, paths) as indented, strict JSON: an
    infinite or NaN float (an unreachable distance, the mean of no values) is written as null."""
    return json.dumps(_finite(obj), indent=2, default=_default, allow_nan=False)


def emit(obj: Any, as_json: bool, text: str | None = None) -> None:
    """Print ``obj`` as JSON when ``as_json`` is set, else ``text`` (or a key: value listing)."""
    if as_json:
        sys.stdout.write(to_json(obj) + "\n")
    elif text is not None:
        sys.stdout.write(text.rstrip("\n") + "\n")
    elif isinstance(obj, dict):
        for key, value in obj.items():
            sys.stdout.write(f"{key}: {value}\n")
    else:
        sys.stdout.write(f"{obj}\n")
