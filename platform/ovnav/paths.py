"""Where the shipped data of a checkout lives (robots, scenes, policies).

The package is installed editable from a clone (``pip install -e .``), so the shipped folders sit
next to the ``platform/`` source root. ``OVNAV_HOME`` points elsewhere when needed.
"""

import os
from pathlib import Path

REPO_ROOT = Path(os.environ.get("OVNAV_HOME", Path(__file__).resolve().parents[2]))
ROBOTS_DIR = REPO_ROOT / "robots"
CREATE3_DIR = ROBOTS_DIR / "create3"
SCENES_DIR = REPO_ROOT / "scenes"
POLICIES_DIR = REPO_ROOT / "policies"
