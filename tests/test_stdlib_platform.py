"""The ``platform/`` source root must never shadow the standard library's ``platform`` module."""

import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


def test_no_package_named_platform():
    assert not (REPO_ROOT / "platform" / "__init__.py").exists()


def test_stdlib_platform_imports_from_repo_root():
    code = "import platform, numpy; print(platform.system()); import ovnav; print(ovnav.__version__)"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO_ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.split()[0] in {"Linux", "Darwin", "Windows"}
