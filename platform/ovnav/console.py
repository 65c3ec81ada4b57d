"""Output helpers shared by every subcommand: human text or ``--json``."""

import json
import sys
from typing import Any

import numpy as np


def _default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if hasattr(obj, "__fspath__"):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def to_json(obj: Any) -> str:
    """Serialise ``obj`` (dicts, lists, numpy scalars and arrays, paths) as indented JSON."""
    return json.dumps(obj, indent=2, default=_default)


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
