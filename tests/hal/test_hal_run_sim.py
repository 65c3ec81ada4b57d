"""``platform run --backend sim`` end to end, then the recording replayed (``platform replay`` and
``platform run --backend replay``) with a random policy and an OVSegDT checkpoint."""

import json

import cv2
import numpy as np
import pytest

from ovnav.cli import main
from ovnav.hal.policies import CheckpointPolicy
from ovnav.recording import topics as T
from ovnav.recording.reader import read_recording


@pytest.fixture(scope="module")
def sim_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("simrun")
    code = main(["run", "--backend", "sim", "--scene", "studio", "--policy", "expert", "--goal", "bed",
                 "--goal", "tv", "--max-steps", "40", "--record", str(out / "run.mcap"),
                 "--topdown", str(out / "top.png"), "--quiet", "--json"])
    return code, out


@pytest.fixture(scope="module")
def tiny_policy_dir(tmp_path_factory):
    from ovnav.policy.checkpoint import save_checkpoint
    from ovnav.policy.model import build_policy

    return save_checkpoint(tmp_path_factory.mktemp("tiny") / "tiny", build_policy("tiny"), data="random init")


def test_expert_reaches_sequential_goals_and_records(sim_run):
    code, out = sim_run
    assert code == 0
    rec = read_recording(out / "run.mcap")
    assert rec.complete
    steps = rec.topic(T.STEP)
    goals = [s.message["goal"] for s in steps]
    assert goals[0] == "bed" and goals[-1] == "tv"
    assert [s.message["action"] for s in steps if s.message["action"] == 0] == [0, 0]  # one STOP per goal
    n = len(steps)
    assert len(rec.topic(T.RGB)) == len(rec.topic(T.GOAL_MASK)) == len(rec.topic(T.LIDAR)) == n
    assert any(np.frombuffer(m.message.data, np.uint8).any() for m in rec.topic(T.GOAL_MASK))  # GT goal masks seen
    assert len(rec.topic(T.CMD_VEL)) == n - 2
    commands = iter(rec.topic(T.CMD_VEL))
    expected_bump = 0
    for step in steps:  # the policy's bump input is whether the previous move was a blocked forward move
        assert step.message["bumped"] == (0 if step.message["step"] == 0 else expected_bump)
        if step.message["action"] != 0:
            command = next(commands).message
            expected_bump = int(command["collided"] and step.message["action"] == 1)
    poses = [(m.message.translation.x, m.message.translation.y) for m in rec.topic(T.TF)]
    assert np.linalg.norm(np.subtract(poses[-1], poses[0])) > 0.5
    picture = cv2.imread(str(out / "top.png"))
    assert picture is not None and picture.shape[0] > 100


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("short")
    code = main(["run", "--backend", "sim", "--policy", "expert", "--goal", "bed", "--max-steps", "20",
                 "--topdown", str(out / "t.png"), "--quiet", "--json", "--max-speed", "0.2",
                 "--record", str(out / "short.mcap"), "--image-size", "90x160"])
    return code, out


def test_sim_summary_reports_success(short_run, capfd):
    code, out = short_run
    assert code == 0
    rec = read_recording(out / "short.mcap")
    assert rec.topic(T.STEP)[-1].message["action"] == 0
    goal = rec.topic(T.RUN)[-1].message["summary"]["goals"][0]
    assert goal["stopped"] and goal["success"] and goal["distance_m"] <= 0.25
    # --max-speed 0.2: no twist above it was sent, and the forward moves did use it
    fastest = max(m.message["max_linear_mps"] for m in rec.topic(T.CMD_VEL))
    assert 0.15 < fastest <= 0.2 + 1e-9
    jpeg = np.frombuffer(rec.topic(T.RGB)[0].message.data, np.uint8)  # --image-size: sim renders 90 x 160
    assert cv2.imdecode(jpeg, cv2.IMREAD_COLOR).shape == (160, 90, 3)


def test_replay_agreement(sim_run, capsys, tmp_path):
    _, out = sim_run
    capsys.readouterr()
    assert main(["replay", str(out / "run.mcap"), "--policy", "random", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    n = len(read_recording(out / "run.mcap").topic(T.STEP))
    assert report["steps"] == report["recorded_steps"] == n and report["recording_complete"]
    assert 0.0 <= report["agreement"] <= 1.0
    assert np.array(report["confusion_recorded_x_policy"]).sum() == n
    assert main(["replay", str(out / "run.mcap"), "--policy", "random", "--image-size", "90x160", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["steps"] == n
    # the same loop through 'platform run --backend replay', lidar occupancy picture from the recorded clouds
    assert main(["run", "--backend", "replay", "--log", str(out / "run.mcap"), "--policy", "random",
                 "--topdown", str(tmp_path / "replay.png"), "--quiet", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert [g["goal"] for g in summary["goals"]] == ["bed", "tv"]
    assert sum(g["steps"] for g in summary["goals"]) == n
    assert (tmp_path / "replay.png").is_file()


def test_checkpoint_policy_replays_a_recording(short_run, tiny_policy_dir, capsys):
    _, out = short_run
    capsys.readouterr()
    assert main(["replay", str(out / "short.mcap"), "--policy", str(tiny_policy_dir), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["steps"] == report["recorded_steps"]
    policy = CheckpointPolicy(tiny_policy_dir)
    policy.reset("bed")
    decision = policy.act({"rgb": np.zeros((64, 48, 3), np.uint8), "goal_mask": np.zeros((64, 48), np.uint8),
                           "goal_embedding": np.zeros(policy.config.text_dim, np.float32), "prev_action": 0})
    assert decision.probs.shape == (4,) and decision.probs.sum() == pytest.approx(1.0, abs=1e-5)


def test_a_policy_with_the_visit_input_reads_each_backends_odometry(short_run, tmp_path, capsys):
    from ovnav.policy.checkpoint import save_checkpoint
    from ovnav.policy.model import build_policy, with_visit_input

    _, out = short_run
    policy_dir = save_checkpoint(tmp_path / "visits", with_visit_input(build_policy("tiny")), data="random init")
    capsys.readouterr()
    assert main(["run", "--backend", "sim", "--policy", str(policy_dir), "--goal", "bed", "--max-steps", "6",
                 "--image-size", "90x160", "--topdown", str(tmp_path / "t.png"), "--quiet", "--json"]) == 0
    assert sum(g["steps"] for g in json.loads(capsys.readouterr().out)["goals"]) >= 1
    assert main(["replay", str(out / "short.mcap"), "--policy", str(policy_dir), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["steps"] == report["recorded_steps"]


def test_bad_inputs_are_user_errors(tmp_path, capsys):
    assert main(["run", "--backend", "sim", "--policy", "expert", "--goal", "unicorn", "--quiet"]) == 2
    assert "unicorn" in capsys.readouterr().err
    assert main(["run", "--backend", "replay", "--goal", "x"]) == 2
    assert "--log" in capsys.readouterr().err
    assert main(["run", "--backend", "sim", "--policy", str(tmp_path), "--goal", "bed", "--quiet"]) == 2
    assert "model.safetensors" in capsys.readouterr().err
    assert main(["run", "--backend", "sim", "--goal", "bed", "--temperature", "-1", "--quiet"]) == 2
    assert "--temperature -1" in capsys.readouterr().err
    assert main(["run", "--backend", "replay", "--odometry-noise", "0.01,0.02", "--goal", "x", "--quiet"]) == 2
    assert "only the sim backend" in capsys.readouterr().err
    assert main(["run", "--backend", "sim", "--odometry-noise", "0.01", "--goal", "bed", "--quiet"]) == 2
    assert "SLIP,NOISE" in capsys.readouterr().err


def test_only_the_simulators_masks_keep_the_arrival_stop(sim_run):
    from types import SimpleNamespace

    from ovnav.hal.replay_robot import ReplayRobot
    from ovnav.hal.run_cli import masks_are_predicted

    _, out = sim_run
    robot = ReplayRobot(out / "run.mcap")
    assert robot.recorded_segmenter == "gt"
    assert not masks_are_predicted("recorded", robot)  # a sim run on GT masks, replayed as it ran
    assert not masks_are_predicted("gt", robot) and not masks_are_predicted("none", robot)
    assert masks_are_predicted("embedded", robot) and masks_are_predicted("yoloe", robot)
    assert masks_are_predicted("recorded", SimpleNamespace())  # a recording that does not say: a model's masks


def test_replay_reports_the_recorded_bumps_whatever_the_policy_chooses(tmp_path):
    from ovnav.hal.loop import EndOfRun
    from ovnav.hal.replay_robot import ReplayRobot
    from ovnav.sim.actions import Action

    log = tmp_path / "random.mcap"
    assert main(["run", "--backend", "sim", "--scene", "studio", "--policy", "random", "--goal", "bed",
                 "--max-steps", "40", "--record", str(log), "--topdown", str(tmp_path / "t.png"), "--quiet"]) == 0
    recorded = sum(m.message["collided"] and m.message["action"] == "MOVE_FORWARD"
                   for m in read_recording(log).topic(T.CMD_VEL))
    assert recorded > 0  # this seeded random run drives into the bed
    robot, bumps = ReplayRobot(log), 0
    try:
        while True:
            robot.get_observation()
            bumps += robot.execute_recorded(Action.TURN_LEFT)[0].bumped  # a turn, yet the robot had bumped
    except EndOfRun:
        pass
    assert bumps == recorded


def test_the_sim_robots_odometry_drifts_with_noise():
    import math

    from ovnav.hal.motion import execute_action
    from ovnav.hal.sim_robot import SimRobot
    from ovnav.sim.actions import Action
    from ovnav.sim.odometry import OdometryNoise

    errors_m = {}
    for noise in (None, OdometryNoise(slip_std=0.03, noise_std=0.05)):
        with SimRobot("studio", seed=3, lidar=False, odometry_noise=noise) as robot:
            for action in (Action.MOVE_FORWARD, Action.TURN_LEFT, Action.MOVE_FORWARD):
                execute_action(robot, action)
            odometry = robot.get_odometry()
            x, y, _ = odometry["gt.pose"]
            errors_m[noise is None] = math.hypot(odometry["odom.x_m"] - x, odometry["odom.y_m"] - y)
    assert errors_m[True] < 0.001 < errors_m[False]  # exact wheels: the physics' own slip, well under a mm


@pytest.mark.parametrize("segmenter, arrival", [("gt", "1 m"), ("embedded", "off on the embedded segmenter's masks")])
def test_a_run_of_the_shipped_policy_says_whether_its_arrival_stop_is_on(segmenter, arrival, tmp_path, capsys):
    assert main(["run", "--backend", "sim", "--goal", "bed", "--max-steps", "2", "--image-size", "90x160",
                 "--segmenter", segmenter, "--topdown", str(tmp_path / "t.png"), "--quiet", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["arrival_stop"] == arrival


def test_the_depth_explorer_is_placed_for_each_robots_camera(tiny_policy_dir, tmp_path, capsys):
    from dataclasses import asdict
    from types import SimpleNamespace

    from ovnav.hal.config import ZedXConfig
    from ovnav.hal.policies import policy_camera
    from ovnav.hal.replay_robot import ReplayRobot
    from ovnav.sim.camera import ZEDX

    explorer = tmp_path / "explorer"
    assert main(["policy", "stop-offset", str(tiny_policy_dir), "--offset", "0", "--explore", "on",
                 "--out", str(explorer)]) == 0
    capsys.readouterr()
    assert main(["run", "--backend", "sim", "--policy", str(explorer), "--camera", "zedx", "--goal", "bed",
                 "--max-steps", "3", "--image-size", "160x100", "--topdown", str(tmp_path / "t.png"), "--quiet",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["explorer"] == ("drives until the goal is seen (depth from a camera "
                                                               "0.8 m above the floor)")
    cropped = policy_camera(SimpleNamespace(config=SimpleNamespace(zedx=ZedXConfig(mount_height_m=0.75))))
    assert (cropped.mount_height_m, cropped.hfov_deg) == (0.75, 42.0)  # the ZED X cut to the ovon view
    whole = policy_camera(SimpleNamespace(config=SimpleNamespace(zedx=ZedXConfig(crop_to="none"))))
    assert (whole.mount_height_m, whole.hfov_deg) == (0.8, 105.0)
    recorded = ReplayRobot.__new__(ReplayRobot)
    recorded.steps = [SimpleNamespace(messages={T.RUN: {"camera": {"sim_profile": asdict(ZEDX)}}})]
    assert policy_camera(recorded) == ZEDX
    assert policy_camera(None) is None
