"""Offscreen OpenGL backend selection: EGL (default) or OSMesa, before MuJoCo touches OpenGL.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported, and PyOpenGL fixes its platform
(``PYOPENGL_PLATFORM``) when ``OpenGL`` is first imported; neither can change later in the process.
An unknown value even makes ``import mujoco`` itself raise, and ``MUJOCO_GL=osmesa`` without the
OSMesa library breaks that import with an unrelated ``AttributeError``. So a command chooses the
backend first, with ``select_backend(args.gl)``, and only then imports anything that imports mujoco::

    backend = select_backend(None)      # MUJOCO_GL from the environment, else "egl"
    context = backend.context_class(640, 480)

``select_backend`` checks that the system library is installed, sets both environment variables,
imports mujoco and makes one tiny context to prove the backend works; any failure is a ``UserError``
that lists the backends and how to install them. The choice is made once per process.
``CameraRenderer`` makes its contexts from ``GLBackend.context_class`` rather than from whatever
``mujoco.GLContext`` an earlier import picked, so only PyOpenGL's platform has to agree; the
environment variables it sets are inherited by worker processes, whose ``import mujoco`` then agrees.
"""

import ctypes.util
import importlib
import os
import sys
from dataclasses import dataclass
from typing import Any

from ovnav.errors import UserError

DEFAULT_BACKEND = "egl"

_LIBRARY: dict[str, str] = {"egl": "EGL", "osmesa": "OSMesa"}
"""Backend name -> the shared library (``lib<name>.so``) it loads."""

_INSTALL: dict[str, str] = {
    "egl": "sudo apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri",
    "osmesa": "sudo apt-get install libosmesa6",
}

_MODULE: dict[str, str] = {"egl": "mujoco.egl", "osmesa": "mujoco.osmesa"}
"""Backend name -> the mujoco module that provides its ``GLContext``."""

_SERVES: dict[str, frozenset[str]] = {
    "egl": frozenset({"egl"}),
    "osmesa": frozenset({"osmesa"}),
    "linux": frozenset({"egl", "glx"}),
}
"""PyOpenGL platform module -> the backends it can drive. PyOpenGL 3 has one module per backend;
PyOpenGL 4 serves EGL and GLX from one ``linux`` platform that picks the API when a context is made."""

BACKENDS: tuple[str, ...] = tuple(_LIBRARY)


@dataclass(frozen=True)
class GLBackend:
    """The offscreen backend this process renders with."""

    name: str
    """``egl`` or ``osmesa``."""
    context_class: Any
    """MuJoCo's ``GLContext`` class of that backend: ``context_class(max_width, max_height)``."""


_selected: GLBackend | None = None


def _options() -> str:
    return "; ".join(f"{name} (install: {_INSTALL[name]})" for name in BACKENDS)


def _fail(message: str) -> UserError:
    return UserError(
        f"{message}; offscreen rendering backends: {_options()}. Choose one with --gl NAME or MUJOCO_GL=NAME"
    )


def _requested(name: str | None) -> str:
    text = name if name is not None else os.environ.get("MUJOCO_GL", "")
    chosen = text.strip().lower() or DEFAULT_BACKEND
    if chosen not in BACKENDS:
        source = "--gl" if name is not None else "MUJOCO_GL"
        raise _fail(f"unknown rendering backend {source}={text!r}")
    return chosen


def _check_process_state(chosen: str) -> None:
    """Fail when PyOpenGL is, or is told to be, set up for another platform in this process."""
    platform_env = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
    if platform_env and platform_env != chosen:
        raise _fail(
            f"PYOPENGL_PLATFORM={platform_env!r} contradicts the backend {chosen!r}; unset PYOPENGL_PLATFORM"
        )
    gl_platform = sys.modules.get("OpenGL.platform")
    if gl_platform is not None:
        active = type(gl_platform.PLATFORM).__module__.rsplit(".", 1)[-1]
        if chosen not in _SERVES.get(active, frozenset({active})):
            raise _fail(
                f"OpenGL was already initialised for {active!r} in this process, so {chosen!r} cannot start; "
                "select the backend before anything imports mujoco or OpenGL"
            )


def _probe(chosen: str) -> Any:
    """Import mujoco for ``chosen`` and make a 16 x 16 context; return its GLContext class."""
    if ctypes.util.find_library(_LIBRARY[chosen]) is None:
        raise _fail(f"the {chosen} backend needs lib{_LIBRARY[chosen]}.so, which is not installed")
    os.environ["MUJOCO_GL"] = chosen
    os.environ["PYOPENGL_PLATFORM"] = chosen
    try:
        import mujoco  # noqa: F401  (reads MUJOCO_GL now, once per process)

        context_class = importlib.import_module(_MODULE[chosen]).GLContext
        context = context_class(16, 16)
    except Exception as err:  # the GL stacks raise anything from ImportError to AttributeError
        raise _fail(f"the {chosen} backend failed to start ({type(err).__name__}: {err})") from err
    try:
        context.make_current()
    except Exception as err:
        raise _fail(f"the {chosen} backend could not make a context current ({err})") from err
    finally:
        context.free()
    return context_class


def select_backend(name: str | None = None) -> GLBackend:
    """Choose, check and activate the offscreen backend; returns it.

    ``name`` is ``egl``, ``osmesa`` or None (then ``MUJOCO_GL`` from the environment, else ``egl``).
    Call it before anything imports mujoco. A second call with the same choice returns the first
    result; a different choice in the same process is a ``UserError`` (start a new process).
    """
    global _selected
    chosen = _requested(name)
    if _selected is not None:
        if _selected.name != chosen:
            raise _fail(
                f"this process already renders with {_selected.name!r}; the backend cannot change to "
                f"{chosen!r} within one process"
            )
        return _selected
    _check_process_state(chosen)
    _selected = GLBackend(chosen, _probe(chosen))
    return _selected
