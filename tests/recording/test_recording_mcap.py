"""MCAP record -> read round trip with Foxglove schemas, and truncated files read up to the last chunk."""

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.recording import topics as T
from ovnav.recording.reader import read_recording
from ovnav.recording.writer import Recorder


def observation(i: int) -> dict:
    rng = np.random.default_rng(i)
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[:, : 8 + i] = (200, 30, 30)
    return {"rgb": rgb, "goal_mask": (rng.random((48, 64)) > 0.8).astype(np.uint8),
            "depth_m": np.full((48, 64), 1.5 + i, np.float32), "lidar_points": rng.random((100, 4), np.float32),
            "odom.x_m": 0.1 * i, "odom.y_m": -0.05 * i, "odom.yaw_rad": 0.2 * i,
            "hazards": ((1, "bump_front_left"),) if i == 3 else (), "hazard.bump": i == 3}


def write_run(path, steps: int, flush_period_s: float = 1.0, close: bool = True) -> Recorder:
    rec = Recorder(path, flush_period_s=flush_period_s)
    for i in range(steps):
        t_ns = 1_000_000_000 + i * 250_000_000
        rec.write_observation(observation(i), t_ns)
        rec.write(T.POLICY, {"probs": [0.1, 0.7, 0.1, 0.1], "value": 0.5, "goal": "white box"}, t_ns)
        rec.write(T.STEP, {"step": i, "action": 1}, t_ns)
    if close:
        rec.close()
    return rec


def test_round_trip_with_foxglove_schemas(tmp_path):
    path = tmp_path / "run.mcap"
    write_run(path, steps=6)
    rec = read_recording(path)
    assert rec.complete and not rec.truncated
    counts = rec.summary()["topics"]
    assert counts[T.RGB] == counts[T.GOAL_MASK] == counts[T.LIDAR] == counts[T.TF] == 6
    image = rec.topic(T.RGB)[2].message
    assert image.format == "jpeg" and image.data[:2] == b"\xff\xd8"
    import cv2

    decoded = cv2.imdecode(np.frombuffer(image.data, np.uint8), cv2.IMREAD_COLOR)[..., ::-1]
    assert np.abs(decoded[10, 2].astype(int) - (200, 30, 30)).max() < 20
    mask = rec.topic(T.GOAL_MASK)[1].message
    assert mask.encoding == "mono8"
    np.testing.assert_array_equal(np.frombuffer(mask.data, np.uint8).reshape(48, 64) > 0,
                                  observation(1)["goal_mask"] > 0)
    depth = rec.topic(T.DEPTH)[4].message
    assert depth.encoding == "32FC1" and np.frombuffer(depth.data, np.float32)[0] == 5.5
    cloud = rec.topic(T.LIDAR)[0].message
    assert [f.name for f in cloud.fields] == ["x", "y", "z", "intensity"] and cloud.point_stride == 16
    np.testing.assert_array_equal(np.frombuffer(cloud.data, np.float32).reshape(-1, 4), observation(0)["lidar_points"])
    tf = rec.topic(T.TF)[5].message
    assert (tf.parent_frame_id, tf.child_frame_id) == ("odom", "base_link")
    assert tf.translation.x == pytest.approx(0.5) and tf.rotation.z == pytest.approx(np.sin(0.5))
    assert rec.topic(T.POSE)[5].message.pose.position.y == pytest.approx(-0.25)
    assert rec.topic(T.HAZARDS)[3].message["bump"] is True
    assert rec.topic(T.POLICY)[0].message["goal"] == "white box"
    assert [m.log_time_ns for m in rec.topic(T.STEP)] == sorted(m.log_time_ns for m in rec.topic(T.STEP))


def test_killed_writer_leaves_a_file_readable_up_to_the_last_chunk(tmp_path):
    path = tmp_path / "killed.mcap"
    rec = write_run(path, steps=12, flush_period_s=0.5, close=False)
    rec._file.flush()  # what the OS holds when the process dies: flushed chunks + part of the open one
    data = path.read_bytes()
    (tmp_path / "copy.mcap").write_bytes(data)
    got = read_recording(tmp_path / "copy.mcap")
    assert got.truncated and got.chunks >= 4
    steps = [m.message["step"] for m in got.topic(T.STEP)]
    assert steps == list(range(len(steps))) and 8 <= len(steps) < 12
    rec.close()
    # cut a closed file in the middle of a chunk: everything before that chunk survives
    full = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(full[: len(full) * 2 // 3])
    partial = read_recording(cut)
    assert partial.truncated and partial.truncated_reason
    assert 0 < len(partial.topic(T.STEP)) < 12
    assert len(partial.topic(T.RGB)) == len(partial.topic(T.STEP))


def test_not_an_mcap_file(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"hello world, not an mcap")
    with pytest.raises(UserError, match="not an MCAP"):
        read_recording(bad)
    with pytest.raises(UserError, match=".mcap"):
        Recorder(tmp_path / "x.bag")


KILLED_CHILD = """
import sys, time
import numpy as np
from ovnav.recording.writer import Recorder
rec = Recorder(sys.argv[1], flush_period_s=0.1)
for i in range(10_000):
    t_ns = 1_000_000_000 + i * 50_000_000
    rec.write_rgb(np.full((32, 32, 3), i % 255, np.uint8), t_ns)
    rec.write("/step", {"step": i}, t_ns)
    if i == 20:
        print("ready", flush=True)
    time.sleep(0.005)
"""


def test_sigkilled_writer(tmp_path):
    import subprocess
    import sys

    path = tmp_path / "sigkill.mcap"
    child = subprocess.Popen([sys.executable, "-c", KILLED_CHILD, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready"
    finally:
        child.kill()
        child.wait()
    rec = read_recording(path)
    assert rec.truncated and rec.chunks >= 5
    steps = [m.message["step"] for m in rec.topic("/step")]
    assert steps == list(range(len(steps))) and len(steps) >= 10
