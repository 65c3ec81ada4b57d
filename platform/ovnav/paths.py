"""Where the shipped data of a checkout lives (robots, scenes, policies).

The package is installed editable from a clone (``pip install -e .``), so the shipped folders sit
next to the ``platform/`` source root. ``OVNAV_HOME`` points elsewhere when needed.
"""

import os
from pathlib import Path

from ovnav.errors import UserError

REPO_ROOT = Path(os.environ.get("OVNAV_HOME", Path(__file__).resolve().parents[2]))
ROBOTS_DIR = REPO_ROOT / "robots"
CREATE3_DIR = ROBOTS_DIR / "create3"
SCENES_DIR = REPO_ROOT / "scenes"
POLICIES_DIR = REPO_ROOT / "policies"

DEFAULT_POLICY = "ovsegdt"
"""The shipped policy under ``policies/``: the default of ``platform run`` and ``platform eval``."""


def resolve_policy_path(name: str) -> Path:
    """A policy directory from a path or the name of a shipped policy under ``policies/``."""
    path = Path(name)
    if path.is_dir():
        return path
    shipped = POLICIES_DIR / name
    if shipped.is_dir():
        return shipped
    available = sorted(p.parent.name for p in POLICIES_DIR.glob("*/model.safetensors")) if POLICIES_DIR.is_dir() else []
    raise UserError(f"--policy {name!r}: no such directory and no shipped policy of that name "
                    f"(shipped: {', '.join(available) or 'none yet'}); pass a 'platform train' run's policy/ "
                    "directory, or --policy expert in sim")
