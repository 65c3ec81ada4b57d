"""Test-wide settings: headless EGL rendering, one torch/OpenMP thread.

The tests' networks are small: with 2 threads on a 2-core machine, thread hand-offs cost more than
they gain (the policy cache test took 5x longer), and subprocess tests would oversubscribe the cores.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
