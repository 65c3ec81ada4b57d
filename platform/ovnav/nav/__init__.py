"""The open-vocabulary ObjectNav task: episodes, geodesic distance, reward, metrics, teachers, envs.

Read in this order: ``episodes`` (the versioned file format), ``geodesic`` (distance fields on the
occupancy grid), ``viewpoints`` and ``generate`` (making solvable episodes per split), ``reward`` and
``metrics`` (exactly method.md), ``env`` (the Gymnasium env), ``teachers`` and ``frontier`` (privileged
experts), ``vector_env`` (worker processes), ``evaluate`` / ``eval_cli`` / ``episodes_cli`` /
``bench_env`` (the commands).
"""
