"""The scenes shipped in the repository's ``scenes/`` folder, and finding a scene by name or path."""

from pathlib import Path

from ovnav.errors import UserError
from ovnav.paths import SCENES_DIR


def shipped_scenes() -> list[Path]:
    """Every shipped scene file (``scenes/*.xml``), sorted by name."""
    return sorted(SCENES_DIR.glob("*.xml"))


def shipped_names() -> list[str]:
    """Names of the shipped scenes (file names without ``.xml``), e.g. ``apartment_0``."""
    return [path.stem for path in shipped_scenes()]


def resolve_scene(name_or_path: str | Path) -> Path:
    """The scene file a user means: a shipped name (``apartment_0``, ``studio``, or a path under
    ``scenes/`` such as ``train/apartment_6`` for the training-only apartments) or a path to an MJCF.

    Raises ``UserError`` listing the shipped names when neither matches.
    """
    text = str(name_or_path)
    path = Path(text).expanduser()
    if path.is_file():
        return path.resolve()
    shipped = SCENES_DIR / (text if text.endswith(".xml") else f"{text}.xml")
    if not path.is_absolute() and ".." not in path.parts and shipped.is_file():
        return shipped
    raise UserError(
        f"scene {text!r} is neither a file nor a shipped scene; give a path to an MJCF file or one of: "
        + ", ".join(shipped_names())
    )
