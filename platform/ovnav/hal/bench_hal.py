"""Sensor-to-command latency of the real-backend loop against the fake robot on loopback.

A fake Create 3 (Cyclone DDS) and a fake MID-360 (SDK2 UDP, real time, 200 k points/s) run in this
process; ``RealRobot`` talks to them exactly as to the hardware. Each iteration waits for a lidar
frame to complete, builds the observation, runs the policy and sends a twist; the latency ends when
the fake robot's DDS reader receives that twist. Shares: decoding (the frame's packets, measured in
the receiver), observation assembly, inference, publishing (send_action -> DDS -> robot). The ZED X
is absent (it needs its SDK): the policy sees a synthetic 960 x 600 image. ``--policy tiny`` (the
default) is a randomly initialised ``tiny`` OVSegDT with the EfficientNet-Lite0 encoder, loaded
through the checkpoint path; ``random`` measures the loop alone. The fake robot's DDS reader
thread shares this process's GIL, so ``publish`` includes a thread hand-off the real robot (its own
computer) does not pay.
"""

import argparse
import os
import socket
import tempfile
import time
from pathlib import Path

import numpy as np

from ovnav.console import emit
from ovnav.hal.config import RobotConfig
from ovnav.sim.actions import prev_action_token


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--iterations", type=int, default=30)
    parser.add_argument("--policy", default="tiny", help="tiny (random-init OVSegDT), random, or a policy directory")
    parser.add_argument("--domain-id", type=int, default=None, help="DDS domain (default: one from the pid)")
    parser.add_argument("--json", action="store_true")


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def _tiny_policy_dir(out: Path) -> Path:
    from ovnav.policy.checkpoint import save_checkpoint
    from ovnav.policy.model import build_policy

    return save_checkpoint(out / "tiny", build_policy("tiny"), data="random init (bench)")


def _build_policy(name: str, workdir: Path):
    from ovnav.hal.policies import CheckpointPolicy, build_policy

    if name == "tiny":
        return CheckpointPolicy(_tiny_policy_dir(workdir))
    return build_policy(name, robot=None)


def run(args: argparse.Namespace) -> int:
    from ovnav.hal.fakes.create3_dds import FakeCreate3
    from ovnav.hal.fakes.mid360_sender import Mid360Sender
    from ovnav.hal.real_robot import RealRobot

    domain = args.domain_id if args.domain_id is not None else 150 + os.getpid() % 80
    disc, cmd, host_cmd, push, points, imu = _free_ports(6)
    config = RobotConfig().with_overrides(
        create3={"domain_id": domain, "network_interface": "lo"}, zedx={"enabled": False},
        mid360={"lidar_ip": "127.0.0.1", "host_ip": "127.0.0.1", "broadcast_ip": "127.0.0.1", "discovery_port": disc,
                "lidar_command_port": cmd, "host_command_port": host_cmd, "host_push_port": push,
                "host_point_port": points, "host_imu_port": imu},
        safety={"watchdog_s": 5.0})
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        policy = _build_policy(args.policy, Path(tmp))
        embed_dim = getattr(getattr(policy, "config", None), "text_dim", 1)
        rgb = np.random.default_rng(0).integers(0, 255, (600, 960, 3), np.uint8)
        with FakeCreate3(domain) as fake, Mid360Sender("127.0.0.1", disc, cmd) as lidar_fake:
            lidar_fake.start_streaming()
            with RealRobot(config) as robot:
                robot.base.wait_for("odom", 5.0)
                policy.reset("white box")
                for i in range(args.iterations + 2):
                    decode_before = robot.lidar.stats.decode_s
                    frames_before = robot.lidar.stats.frames
                    frame = robot.lidar.read(timeout_s=2.0, newest=True)
                    t0 = frame.received_s
                    obs = robot.get_observation()
                    obs.update(rgb=rgb, goal_mask=np.zeros(rgb.shape[:2], np.uint8),
                               goal_embedding=np.zeros(embed_dim, np.float32), prev_action=prev_action_token(None),
                               bumped=0, goal_text="white box")
                    t1 = time.monotonic()
                    policy.act(obs)
                    t2 = time.monotonic()
                    marker = 0.001 * (1 + i % 500)
                    robot.send_action({"linear_mps": 0.0, "angular_radps": marker})
                    t3 = _wait_received(fake, marker, t2)
                    frames = max(1, robot.lidar.stats.frames - frames_before)
                    decode_s = (robot.lidar.stats.decode_s - decode_before) / frames
                    if i >= 2 and t3 is not None:  # skip warm-up
                        rows.append((decode_s, t1 - t0, t2 - t1, t3 - t2))
            stats = robot.lidar.stats
    if not rows:
        emit({"error": "no command reached the fake robot"}, args.json)
        return 1
    a = np.array(rows) * 1e3
    total = a.sum(axis=1)
    names = ("decode", "observation", "inference", "publish")
    report = {
        "iterations": len(rows), "policy": args.policy,
        "latency_ms": {"median": round(float(np.median(total)), 2), "p90": round(float(np.percentile(total, 90)), 2)},
        "stage_median_ms": {n: round(float(np.median(a[:, k])), 3) for k, n in enumerate(names)},
        "share_of_latency": {n: round(float(a[:, k].sum() / total.sum()), 3) for k, n in enumerate(names)},
        "latency_over_lidar_period": round(float(np.median(total)) / 100.0, 3),
        "lidar": {"packets": stats.packets, "frames": stats.frames, "bad_packets": stats.bad_packets,
                  "lost_packets": stats.lost_packets},
    }
    latency = report["latency_ms"]
    lines = [f"sensor-to-command latency: median {latency['median']} ms, p90 {latency['p90']} ms "
             f"({report['latency_over_lidar_period']} of the 100 ms lidar period) over {len(rows)} iterations"]
    lines += [f"  {n:<12} {report['stage_median_ms'][n]:8.3f} ms median, {100 * report['share_of_latency'][n]:5.1f} %"
              for n in names]
    text = "\n".join(lines)
    emit(report, args.json, text)
    return 0


def _wait_received(fake, marker: float, after_s: float, timeout_s: float = 1.0) -> float | None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for t, _, w in reversed(list(fake.received)):
            if t < after_s:
                break
            if abs(w - marker) < 1e-9:
                return t
        time.sleep(0.0002)
    return None
