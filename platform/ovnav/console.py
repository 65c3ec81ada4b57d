"""Input and output helpers shared by every subcommand: human text or ``--json``, and JSON files read
with errors that name the file."""

import json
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
