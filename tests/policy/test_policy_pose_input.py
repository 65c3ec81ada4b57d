"""The pose input (``PolicyConfig.pose_input``): the sin/cos features of the start-frame pose, a trained network
given the input without changing what it computes, training from such a checkpoint, the navigator turning the
odometry into the pose (and refusing observations without it), the ONNX graph with the extra input, and
``platform run`` driving and replaying such a policy."""

import dataclasses
import math

import numpy as np
import onnx
import pytest
import torch

from added_input import (check_runs_and_replays, check_starts_as_the_same_function, check_train_init_adds,
                         grown_policy_dir)
from policy_chunks import random_chunk
from ovnav.errors import UserError
from ovnav.policy.config import preset
from ovnav.policy.export import INPUTS, check_onnx, export_onnx
from ovnav.policy.model import OVSegDT, build_policy, with_pose_input
from ovnav.policy.navigator import NavigationPolicy
from ovnav.policy.pose_input import FEATURES, WAVELENGTHS_M, pose_features


def test_pose_features_are_sin_and_cos_of_each_wavelength_and_the_heading():
    features = pose_features(torch.tensor([[0.5, 2.0, math.pi / 2]]))
    assert features.shape == (1, FEATURES) and FEATURES == 22 and WAVELENGTHS_M == (1.0, 2.0, 4.0, 8.0, 16.0)
    sin, cos, heading = features[0, :10], features[0, 10:20], features[0, 20:]
    # forward 0.5 m: half of the 1 m period, a quarter of the 2 m one ...; left 2 m: two periods of 1 m, one of 2 m
    expected_phase = 2 * math.pi * torch.tensor([0.5, 0.25, 0.125, 0.0625, 0.03125, 2.0, 1.0, 0.5, 0.25, 0.125])
    torch.testing.assert_close(sin, torch.sin(expected_phase))
    torch.testing.assert_close(cos, torch.cos(expected_phase))
    torch.testing.assert_close(heading, torch.tensor([0.0, 1.0]), atol=1e-6, rtol=0)
    # two places 16 m apart along one axis look alike only at the wavelengths that divide 16 m: all of them here
    torch.testing.assert_close(pose_features(torch.tensor([16.0, 0.0, 0.0])), pose_features(torch.zeros(3)),
                               atol=1e-5, rtol=0)


def test_with_pose_input_starts_as_the_same_function():
    torch.manual_seed(0)
    model = build_policy("tiny").eval()
    grown = with_pose_input(model)
    assert grown.cfg == dataclasses.replace(model.cfg, pose_input=True)
    here, elsewhere = torch.zeros(2, 6, 3), torch.tensor([0.25, 0.0, 0.0]).expand(2, 6, 3)
    # column 0 (sin of forward at 1 m) moved: training can now tell the two apart
    check_starts_as_the_same_function(model, with_pose_input, random_chunk(model.cfg), "pose", (here, elsewhere),
                                      "pose_embedding", 0, "pose input")


def test_train_init_with_pose_input(tmp_path):
    trained = check_train_init_adds(tmp_path, "pose_input", "pose_embedding", "--pose-input", "--pose-lr-scale", "30",
                                    steps=16)
    assert trained.pose_embedding.weight.any()  # the input was learned


def test_navigator_takes_the_pose_from_odometry_in_the_episodes_start_frame(tmp_path):
    policy_dir = grown_policy_dir(tmp_path / "pose", with_pose_input, "pose_embedding")
    policy = NavigationPolicy(policy_dir)
    h, w = 64, 48
    obs = {"rgb": np.zeros((h, w, 3), np.uint8), "goal_mask": np.zeros((h, w), np.uint8), "prev_action": 0,
           "goal_embedding": np.zeros(policy.config.text_dim, np.float32)}

    def two_steps(start: tuple[float, float, float], after: tuple[float, float, float]) -> np.ndarray:
        policy.reset()
        keys = ("odom.x_m", "odom.y_m", "odom.yaw_rad")
        policy.decide({**obs, **dict(zip(keys, start))})
        return policy.decide({**obs, "prev_action": 2, **dict(zip(keys, after))})[1]

    # 0.25 m ahead of the start, whatever the odometry frame's origin and heading: the same decision
    ahead = two_steps((0.0, 0.0, 0.0), (0.25, 0.0, 0.0))
    np.testing.assert_allclose(two_steps((3.0, -1.0, math.pi / 2), (3.0, -0.75, math.pi / 2)), ahead, atol=1e-6)
    assert not np.allclose(two_steps((0.0, 0.0, 0.0), (0.0, 0.5, 0.0)), ahead)  # elsewhere: half a metre left
    policy.reset()
    with pytest.raises(UserError, match="takes the pose input, but the observation has no odom.x_m"):
        policy.decide(obs)


def test_onnx_graph_takes_the_pose_last(tmp_path):
    torch.manual_seed(0)
    model = OVSegDT(dataclasses.replace(preset("tiny"), context=8, mask_px=32, free_space_input=True,
                                        pose_input=True)).eval()
    path = export_onnx(model, tmp_path / "step.onnx", n_envs=1)
    assert [i.name for i in onnx.load(str(path)).graph.input] == [*INPUTS, "free_space_m", "pose"]
    assert check_onnx(model, path, n_envs=2, steps=10) <= 5e-4  # float32 rounding, logits of order 1


def test_run_drives_and_replays_a_pose_policy(tmp_path, capsys):
    policy_dir = grown_policy_dir(tmp_path / "pose", with_pose_input, "pose_embedding")
    check_runs_and_replays(policy_dir, tmp_path, capsys)
