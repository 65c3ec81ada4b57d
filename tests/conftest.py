"""Test-wide settings: headless EGL rendering and few torch threads on the 2-core CI machine."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "2")
