"""Backend selection: unknown or unavailable backends fail clearly, and the choice precedes mujoco's import."""

import ctypes.util
import os
import subprocess
import sys

import pytest

from ovnav.errors import UserError
from ovnav.sim.gl import BACKENDS, select_backend


def _python(code: str, **env: str) -> subprocess.CompletedProcess:
    environment = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    environment.update(env)
    return subprocess.run(
        [sys.executable, "-c", code], env=environment, capture_output=True, text=True, timeout=60
    )


def test_unknown_backend_lists_the_options():
    with pytest.raises(UserError) as err:
        select_backend("vulkan")
    message = str(err.value)
    assert "'vulkan'" in message and "--gl" in message
    for name in BACKENDS:
        assert name in message
    assert "libegl-mesa0" in message and "libosmesa6" in message


def test_default_is_egl_and_takes_effect_before_mujoco_is_imported():
    result = _python(
        "import sys; from ovnav.sim.gl import select_backend\n"
        "assert 'mujoco' not in sys.modules\n"
        "backend = select_backend(None)\n"
        "import mujoco\n"
        "print(backend.name, mujoco.GLContext.__module__)"
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["egl", "mujoco.egl"]


def test_bad_mujoco_gl_environment_is_a_user_error_not_a_crash():
    result = _python(
        "from ovnav.errors import UserError\nfrom ovnav.sim.gl import select_backend\n"
        "try:\n    select_backend(None)\nexcept UserError as err:\n    print('UserError:', err)",
        MUJOCO_GL="glx2",
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("UserError:") and "MUJOCO_GL='glx2'" in result.stdout


def test_osmesa_works_or_says_how_to_install_it():
    result = _python(
        "from ovnav.errors import UserError\nfrom ovnav.sim.gl import select_backend\n"
        "try:\n    print('selected', select_backend('osmesa').name)\n"
        "except UserError as err:\n    print('UserError:', err)"
    )
    assert result.returncode == 0, result.stderr
    if ctypes.util.find_library("OSMesa") is None:
        assert "UserError:" in result.stdout and "libosmesa6" in result.stdout
    else:
        assert result.stdout.strip() == "selected osmesa" or "libosmesa6" in result.stdout


def test_switching_backend_in_one_process_is_refused():
    assert select_backend("egl").name == "egl"
    with pytest.raises(UserError, match="egl"):
        select_backend("osmesa")


def test_mujoco_imported_first_with_the_same_backend_is_accepted():
    result = _python(
        "import mujoco\nfrom ovnav.sim.gl import select_backend\nprint(select_backend(None).name)",
        MUJOCO_GL="egl",
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split()[-1] == "egl"
