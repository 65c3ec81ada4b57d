"""The free-space input (``PolicyConfig.free_space_input``): the near and horizon distances of each strip of the
depth image, their step features, a trained network given the input without changing what it computes, training
from such a checkpoint, the navigator refusing observations without depth, the ONNX graph with the extra input,
and ``platform run`` giving such a policy the depth it needs."""

import dataclasses

import numpy as np
import onnx
import pytest
import torch

from added_input import (check_navigator_reads_the_depth, check_runs_and_replays, check_starts_as_the_same_function,
                         check_train_init_adds, grown_policy_dir)
from policy_chunks import random_chunk
from ovnav.errors import UserError
from ovnav.policy.config import config_from_dict, preset
from ovnav.policy.export import INPUTS, check_onnx, export_onnx
from ovnav.policy.free_space import COLUMNS, FEATURES, free_space_features, free_space_m
from ovnav.policy.model import OVSegDT, build_policy, with_bump_input, with_free_space_input, with_goal_depth_input


def test_free_space_is_the_least_depth_of_each_strip_and_the_median_at_the_horizon():
    # 16 rows x 18 columns: nine strips of two columns; the horizon band is rows 7 and 8 (0.125 of 16 = 2 rows)
    depth = np.full((16, 18), 4.0, np.float32)
    depth[12:, :] = 2.0  # the floor, near the bottom of the frame
    depth[:, 0:2] = 0.6  # a wall close on the left
    depth[7:9, 8:10] = 9.0  # an open door straight ahead
    depth[3, 8] = 1.2  # something hanging in front of it, above the horizon band
    depth[7, 16:18] = np.nan  # no depth: counts as far
    depth[8, 16] = 0.0
    out = free_space_m(depth)
    assert out.shape == (1, 2, COLUMNS) and out.dtype == np.float32
    near, horizon = out[0]
    np.testing.assert_allclose(near, [0.6, 2.0, 2.0, 2.0, 1.2, 2.0, 2.0, 2.0, 2.0], rtol=1e-6)
    np.testing.assert_allclose(horizon, [0.6, 4.0, 4.0, 4.0, 9.0, 4.0, 4.0, 4.0, np.inf], rtol=1e-6)
    nowhere = free_space_m(np.full((2, 16, 18), np.nan, np.float32))
    assert nowhere.shape == (2, 2, COLUMNS) and np.isinf(nowhere).all()
    with pytest.raises(UserError, match=r"at least 9 pixels wide, got shape \(16, 4\)"):
        free_space_m(depth[:, :4])


def test_free_space_features_step_at_each_threshold_per_strip():
    distance = torch.full((2, COLUMNS), float("inf"))
    distance[0, 0] = 0.6  # strip 0 near: below 0.75, 1.0 and 1.5 m
    distance[1, 4] = 2.0  # strip 4 horizon: 2.0 m is not below 2.0 m, below 3 and 5 m
    features = free_space_features(distance[None])
    assert features.shape == (1, FEATURES)
    near, horizon = features[0, :4 * COLUMNS].view(COLUMNS, 4), features[0, 4 * COLUMNS:].view(COLUMNS, 4)
    assert near[0].tolist() == [0, 1, 1, 1] and near[1:].sum() == 0
    assert horizon[4].tolist() == [0, 0, 1, 1] and horizon.sum() == 2


def test_with_free_space_input_starts_as_the_same_function():
    torch.manual_seed(0)
    model = with_goal_depth_input(with_bump_input(build_policy("tiny"))).eval()
    free = with_free_space_input(model)
    assert free.cfg == dataclasses.replace(model.cfg, free_space_input=True)
    assert config_from_dict(free.cfg.to_dict()) == free.cfg
    x = {**random_chunk(model.cfg), "goal_depth_m": torch.full((2, 6), 0.6)}
    wall, open_view = torch.full((2, 6, 2, COLUMNS), 0.4), torch.full((2, 6, 2, COLUMNS), 8.0)
    # column 0 ("an obstacle nearer than 0.5 m on the left") moved: training can now tell the two apart
    check_starts_as_the_same_function(model, with_free_space_input, x, "free_space_m", (wall, open_view),
                                      "free_space_embedding", 0, "free-space input")


def test_train_init_with_free_space_input(tmp_path):
    check_train_init_adds(tmp_path, "free_space_input", "free_space_embedding", "--free-space-input",
                          "--free-space-lr-scale", "30")


def test_navigator_reads_the_free_space_and_refuses_observations_without_depth(tmp_path):
    policy_dir = grown_policy_dir(tmp_path / "free", with_free_space_input, "free_space_embedding")
    check_navigator_reads_the_depth(policy_dir, np.zeros((64, 48), np.uint8), (0.4, 8.0))


def test_onnx_graph_takes_the_free_space_after_the_goal_depth(tmp_path):
    torch.manual_seed(0)
    for goal_depth in (False, True):
        model = OVSegDT(dataclasses.replace(preset("tiny"), context=8, mask_px=32, goal_depth_input=goal_depth,
                                            free_space_input=True)).eval()
        path = export_onnx(model, tmp_path / f"step_{goal_depth}.onnx", n_envs=1)
        names = [i.name for i in onnx.load(str(path)).graph.input]
        assert names == [*INPUTS, *(["goal_depth_m"] if goal_depth else []), "free_space_m"]
        assert check_onnx(model, path, n_envs=2, steps=10) <= 5e-4  # float32 rounding, logits of order 1


def test_run_gives_a_free_space_policy_the_depth_image(tmp_path, capsys):
    policy_dir = grown_policy_dir(tmp_path / "free", with_free_space_input, "free_space_embedding")
    check_runs_and_replays(policy_dir, tmp_path, capsys)
