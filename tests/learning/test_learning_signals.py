"""A training process stopped by SIGTERM saves and exits cleanly (and resumes exactly); one killed
by SIGKILL leaves its last periodic checkpoint intact."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import torch

from learning_signal_run import CONFIG, make_trainer
from ovnav.learning import checkpoint as ckpt

HERE = Path(__file__).parent


def _start(run_dir: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])}
    return subprocess.Popen([sys.executable, str(HERE / "learning_signal_run.py"), str(run_dir)], env=env)


def _wait_for_checkpoint(run_dir: Path, proc: subprocess.Popen, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not (run_dir / ckpt.CHECKPOINT_NAME).exists():
        assert proc.poll() is None, "the training process ended before its first checkpoint"
        assert time.monotonic() < deadline, "no checkpoint within the time limit"
        time.sleep(0.1)
    time.sleep(0.3)  # land inside a later rollout


def _params(trainer) -> torch.Tensor:
    return torch.cat([p.detach().flatten() for p in trainer.agent.network.parameters()])


def test_sigterm_saves_exits_cleanly_and_resumes_exactly(tmp_path):
    proc = _start(tmp_path / "run")
    _wait_for_checkpoint(tmp_path / "run", proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 0
    stopped_at = ckpt.read_checkpoint(tmp_path / "run" / ckpt.CHECKPOINT_NAME)["counters"]["update"]
    assert 2 <= stopped_at < CONFIG.total_steps // (CONFIG.num_envs * CONFIG.rollout_steps)
    resumed = make_trainer(tmp_path / "run", resume=True)
    resumed.train()
    straight = make_trainer(tmp_path / "straight")
    straight.train()
    torch.testing.assert_close(_params(resumed), _params(straight), rtol=0, atol=0)


def test_sigkill_leaves_a_readable_periodic_checkpoint(tmp_path):
    proc = _start(tmp_path / "run")
    _wait_for_checkpoint(tmp_path / "run", proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    payload = ckpt.read_checkpoint(tmp_path / "run" / ckpt.CHECKPOINT_NAME)
    assert payload["counters"]["update"] % CONFIG.checkpoint_every == 0
    assert not [p for p in (tmp_path / "run").iterdir() if p.name.endswith(".tmp")]
    resumed = make_trainer(tmp_path / "run", resume=True)
    assert resumed.update == payload["counters"]["update"]
