"""The goal-depth input (``PolicyConfig.goal_depth_input``): the goal's distance from the depth image under the
mask, its step features, a trained network given the input without changing what it computes, the
navigator refusing observations without depth, the ONNX graph with the extra input, and ``platform run``
giving such a policy the depth it needs."""

import dataclasses

import numpy as np
import onnx
import pytest
import torch

from added_input import (check_navigator_reads_the_depth, check_runs_and_replays, check_starts_as_the_same_function,
                         check_train_init_adds, grown_policy_dir)
from policy_chunks import random_chunk
from ovnav.cli import main
from ovnav.errors import UserError
from ovnav.learning.train_cli import policy_config_of
from ovnav.paths import REPO_ROOT
from ovnav.policy.checkpoint import read_config
from ovnav.policy.config import config_from_dict, preset
from ovnav.policy.export import INPUTS, check_onnx, export_onnx
from ovnav.policy.goal_depth import FEATURES, goal_depth_features, goal_depth_m
from ovnav.policy.model import OVSegDT, build_policy, with_bump_input, with_goal_depth_input


def test_goal_depth_is_the_near_percentile_of_valid_depths_under_the_mask():
    depth = np.full((4, 5), 3.0, np.float32)
    depth[0] = [0.8, 1.0, 1.2, 1.4, np.nan]
    depth[1, 0], depth[1, 1] = np.inf, 0.0  # no depth: left out
    mask = np.zeros((4, 5), np.uint8)
    mask[:2] = 1
    # valid depths under the mask: 0.8, 1.0, 1.2, 1.4, 3.0, 3.0, 3.0; their 10th percentile (linear) is 0.92
    assert goal_depth_m(depth, mask)[0] == pytest.approx(0.92)
    batch = goal_depth_m(np.stack([depth, depth]), np.stack([mask, np.zeros_like(mask)]))
    assert batch.shape == (2,) and batch[0] == pytest.approx(0.92) and np.isnan(batch[1])
    only_invalid = np.zeros_like(mask)
    only_invalid[0, 4] = only_invalid[1, 0] = 1
    assert np.isnan(goal_depth_m(depth, only_invalid)[0])
    with pytest.raises(UserError, match=r"\(4, 5\) but the goal mask \(2, 5\)"):
        goal_depth_m(depth, mask[:2])


def test_goal_depth_features_are_a_flag_and_one_step_per_threshold():
    features = goal_depth_features(torch.tensor([0.6, 1.0, 4.5, float("nan")]))
    assert features.shape == (4, FEATURES)
    assert features.tolist() == [
        [1, 0, 1, 1, 1, 1, 1, 1, 1],  # 0.6 m: nearer than every threshold from 0.75 m
        [1, 0, 0, 0, 1, 1, 1, 1, 1],  # 1.0 m is not nearer than 1.0 m
        [1, 0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 0, 0],  # not seen
    ]


def test_with_goal_depth_input_starts_as_the_same_function():
    torch.manual_seed(0)
    model = with_bump_input(build_policy("tiny")).eval()
    deep = with_goal_depth_input(model)
    assert deep.cfg == dataclasses.replace(model.cfg, goal_depth_input=True)
    assert config_from_dict(deep.cfg.to_dict()) == deep.cfg
    near, far = torch.full((2, 6), 0.6), torch.full((2, 6), float("nan"))
    # column 2 ("nearer than 0.75 m") moved: training can now tell the two apart
    check_starts_as_the_same_function(model, with_goal_depth_input, random_chunk(model.cfg), "goal_depth_m",
                                      (near, far), "goal_depth_embedding", 2, "goal-depth input")


def test_train_init_with_goal_depth_input(tmp_path):
    check_train_init_adds(tmp_path, "goal_depth_input", "goal_depth_embedding", "--goal-depth-input",
                          "--goal-depth-lr-scale", "30")
    assert policy_config_of({"policy": "tiny", "goal_depth_input": True}).goal_depth_input


def test_navigator_reads_the_goal_depth_and_refuses_observations_without_it(tmp_path):
    mask = np.zeros((64, 48), np.uint8)
    mask[20:40, 10:30] = 1
    policy_dir = grown_policy_dir(tmp_path / "deep", with_goal_depth_input, "goal_depth_embedding")
    check_navigator_reads_the_depth(policy_dir, mask, (0.6, 3.5))


def test_onnx_graph_takes_the_goal_depth(tmp_path):
    torch.manual_seed(0)
    model = OVSegDT(dataclasses.replace(preset("tiny"), context=8, mask_px=32, goal_depth_input=True)).eval()
    path = export_onnx(model, tmp_path / "step.onnx", n_envs=1)
    assert [i.name for i in onnx.load(str(path)).graph.input] == [*INPUTS, "goal_depth_m"]
    assert check_onnx(model, path, n_envs=3, steps=12) <= 1e-4


def test_run_gives_a_depth_policy_the_depth_image(tmp_path, capsys):
    policy_dir = grown_policy_dir(tmp_path / "deep", with_goal_depth_input, "goal_depth_embedding")
    assert read_config(policy_dir).goal_depth_input
    check_runs_and_replays(policy_dir, tmp_path, capsys)
    assert main(["run", "--backend", "sim", "--scene", "studio", "--policy", "random", "--goal", "bed",
                 "--max-steps", "2", "--topdown", str(tmp_path / "t2.png"), "--record", str(tmp_path / "plain.mcap"),
                 "--quiet"]) == 0
    capsys.readouterr()
    assert main(["run", "--backend", "replay", "--log", str(tmp_path / "plain.mcap"), "--policy", str(policy_dir),
                 "--topdown", str(tmp_path / "replay2.png"), "--quiet"]) == 2
    assert "gives no depth image" in capsys.readouterr().err
    # a robot config that retrieves no depth: refused before anything connects, with the fix
    shipped = (REPO_ROOT / "robots/create3/robot.toml").read_text(encoding="utf-8")
    assert "\ndepth = true" in shipped  # the shipped policy needs it
    no_depth = tmp_path / "no_depth.toml"
    no_depth.write_text(shipped.replace("\ndepth = true", "\ndepth = false"), encoding="utf-8")
    assert main(["run", "--backend", "real", "--robot-config", str(no_depth), "--policy",
                 str(policy_dir), "--goal", "bed", "--quiet"]) == 2
    assert "depth = true under [zedx]" in capsys.readouterr().err
